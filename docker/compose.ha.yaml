# Three binpickd replicas on one PostgreSQL, HAProxy 2.6 in front (docker/haproxy.cfg), from the repository root:
#   BINPICK_ADMIN_TOKEN=... BINPICK_PG_PASSWORD=... docker compose -f docker/compose.ha.yaml up -d
# Clients that balance themselves (binpick, binpick-cell, the Python client) may also list the replicas' ports
# (--server 127.0.0.1:50061,127.0.0.1:50062,127.0.0.1:50063); everything else uses HAProxy on 50051.
# binpickd needs the PostgreSQL store (--db postgresql://..., issue #18 part 1) for this file; see
# docs/scale-out-replicas.md. Checked by ctest DeploymentFilesAreConsistent (tests/deploy/deploy_files_test.py).
x-binpickd: &binpickd
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: binpick:latest
  restart: unless-stopped
  environment:
    BINPICK_ADMIN_TOKEN: ${BINPICK_ADMIN_TOKEN:?set BINPICK_ADMIN_TOKEN}
    BINPICK_DB: postgresql://binpick:${BINPICK_PG_PASSWORD:?set BINPICK_PG_PASSWORD}@postgres:5432/binpick
    BINPICK_LISTEN: 0.0.0.0:50051
    BINPICK_DRAIN_GRACE_S: "10"
    BINPICK_MAX_CONNECTION_AGE_S: "300"
    BINPICK_MAX_MESSAGE_MIB: "256"
  # SIGTERM, then --drain-grace-s for calls in flight; docker's SIGKILL only after this.
  stop_grace_period: 20s
  depends_on:
    postgres:
      condition: service_healthy

services:
  postgres:
    image: postgres:15
    restart: unless-stopped
    environment:
      POSTGRES_USER: binpick
      POSTGRES_DB: binpick
      POSTGRES_PASSWORD: ${BINPICK_PG_PASSWORD:?set BINPICK_PG_PASSWORD}
    volumes:
      - binpick-pg:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "binpick", "-d", "binpick"]
      interval: 2s
      timeout: 2s
      retries: 15
  binpickd-1:
    <<: *binpickd
    ports:
      - "50061:50051"
  binpickd-2:
    <<: *binpickd
    ports:
      - "50062:50051"
  binpickd-3:
    <<: *binpickd
    ports:
      - "50063:50051"
  haproxy:
    image: haproxy:2.6
    restart: unless-stopped
    volumes:
      - ./haproxy.cfg:/usr/local/etc/haproxy/haproxy.cfg:ro
    ports:
      - "50051:50051"
    depends_on:
      - binpickd-1
      - binpickd-2
      - binpickd-3

volumes:
  binpick-pg:
