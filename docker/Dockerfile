# simstack as a service: `simstack serve` on Zenoh, accepting connections from outside the container.
#   docker build -f docker/Dockerfile -t simstack .
#   docker run --rm -p 127.0.0.1:7447:7447 -v "$PWD/logs:/app/logs" simstack
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1
WORKDIR /app

COPY pyproject.toml setup.py MANIFEST.in README.md ./
COPY simstack ./simstack
COPY drivers ./drivers
COPY missions ./missions
RUN pip install . \
    && useradd --create-home --uid 10001 --user-group simstack \
    && mkdir -p /app/logs/serve && chown -R simstack:simstack /app/logs
# the service runs as an unprivileged user (it only ever writes under /app/logs)
USER simstack

EXPOSE 7447/tcp
VOLUME ["/app/logs"]
# listen on all interfaces of the container (the port is published explicitly);
# SIGTERM (docker stop) cancels the runs and closes their logs cleanly
STOPSIGNAL SIGTERM
# healthy while the Zenoh listener accepts TCP connections on 7447
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
    CMD ["python", "-c", "import socket; socket.create_connection(('127.0.0.1', 7447), 3).close()"]
CMD ["simstack", "serve", "--listen", "tcp/0.0.0.0:7447", "--logs", "/app/logs/serve"]
