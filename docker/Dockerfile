# smg-design image: the same install step CI proves (pip install of the project), non-root.
# Build from the repository root:   docker build -f docker/Dockerfile -t smg-design .
# No Docker engine runs on the development machines: this file is not built in CI.
FROM python:3.11-slim

RUN useradd --create-home --uid 10001 smg
WORKDIR /app
COPY pyproject.toml README.md ./
COPY model ./model
COPY optimizer ./optimizer
COPY app ./app
RUN pip install --no-cache-dir ".[dask]" "psycopg[binary]>=3.1"

USER smg
WORKDIR /home/smg
# The compiled kernels' cache (numba): the installed package is read-only to this user, so the
# kernels compile once per container into this folder (mount a volume here to keep them).
ENV NUMBA_CACHE_DIR=/home/smg/.cache/numba
EXPOSE 8000
ENTRYPOINT ["smg"]
# The API with no local worker; workers run as their own containers (see compose.yml).
CMD ["serve", "--host", "0.0.0.0", "--port", "8000", "--workers", "0"]
