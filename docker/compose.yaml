# docker compose -f docker/compose.yaml up -d   (needs BINPICK_ADMIN_TOKEN in the environment or an .env file)
services:
  binpickd:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: binpick:latest
    restart: unless-stopped
    environment:
      BINPICK_ADMIN_TOKEN: ${BINPICK_ADMIN_TOKEN:?set BINPICK_ADMIN_TOKEN}
      BINPICK_MAX_MESSAGE_MIB: "256"
    ports:
      - "${BINPICK_HOST_PORT:-50051}:50051"   # host port: BINPICK_HOST_PORT (default 50051)
    volumes:
      - binpick-data:/var/lib/binpick
    # Healthy = binpickd answers an authenticated ListParts (serving, database readable, token accepted).
    healthcheck:
      test: ["CMD-SHELL", "BINPICK_TOKEN=\"$$BINPICK_ADMIN_TOKEN\" binpick --server 127.0.0.1:50051 parts list --page-size 1 >/dev/null"]
      interval: 10s
      timeout: 5s
      retries: 3
      start_period: 10s
volumes:
  binpick-data:
