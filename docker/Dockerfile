# smg-design image: the same install step CI proves (pip install of the project).
# Build from the repository root:  docker build -f docker/Dockerfile -t smg-design .
# No Docker engine runs on the development machines: this file is not built in CI.
FROM python:3.11-slim

RUN useradd --create-home --uid 10001 smg
WORKDIR /app
COPY pyproject.toml README.md ./
COPY model ./model
COPY optimizer ./optimizer
COPY app ./app
RUN pip install --no-cache-dir .

USER smg
WORKDIR /home/smg
# For now the "service" is the evaluator (the REST service arrives with a later issue).
ENTRYPOINT ["smg"]
CMD ["stiffness", "reference", "--cycle", "9"]
