# tfswalk image: agent, MuJoCo stub server and trainer.
# Build from the repository root:  docker build -f docker/Dockerfile -t tfswalk .
# Stage 1 builds the wheel; the final stage has no build tools, runs as a non-root user.
FROM python:3.11-slim AS build
WORKDIR /src
COPY pyproject.toml README.md ./
COPY agent ./agent
COPY server_stub ./server_stub
COPY trainer ./trainer
COPY gaits ./gaits
RUN pip wheel --no-cache-dir --wheel-dir /wheels .

FROM python:3.11-slim
ENV PYTHONUNBUFFERED=1
COPY --from=build /wheels /wheels
RUN pip install --no-cache-dir /wheels/*.whl && rm -rf /wheels \
    && useradd --create-home --uid 10001 tfswalk
COPY gaits /opt/tfswalk/gaits
USER tfswalk
WORKDIR /home/tfswalk
# Stub ports (agent, monitor) when the image runs `tfswalk stub --host 0.0.0.0`.
EXPOSE 3100 3200
ENTRYPOINT ["tfswalk"]
CMD ["--help"]
