# The service on PostgreSQL: the API, two workers and the database.
#   docker compose -f docker/compose.yml up --build
# Not run here (no Docker engine on the development machines).
services:
  db:
    image: postgres:15
    environment:
      POSTGRES_USER: smg
      POSTGRES_PASSWORD: smg
      POSTGRES_DB: smg
    volumes: ["pgdata:/var/lib/postgresql/data"]
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U smg"]
      interval: 2s
      retries: 30
  api:
    build: {context: .., dockerfile: docker/Dockerfile}
    command: ["serve", "--host", "0.0.0.0", "--port", "8000", "--workers", "0",
              "--db", "postgresql+psycopg://smg:smg@db:5432/smg"]
    ports: ["8000:8000"]
    environment:
      SMG_API_TOKEN: ${SMG_API_TOKEN:-}
      SMG_ALLOWED_HOSTS: ${SMG_ALLOWED_HOSTS:-}
    depends_on: {db: {condition: service_healthy}}
  worker:
    build: {context: .., dockerfile: docker/Dockerfile}
    command: ["worker", "--db", "postgresql+psycopg://smg:smg@db:5432/smg"]
    deploy: {replicas: 2}
    depends_on: {db: {condition: service_healthy}, api: {condition: service_started}}
volumes:
  pgdata: {}
