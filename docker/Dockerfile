# binpickd image. Build from the repository root:  docker build -f docker/Dockerfile -t binpick .
# Stage 1 builds with the same install script as README and CI; stage 2 carries only the runtime libraries.
FROM debian:12 AS build
COPY docker/install-deps.sh /src/docker/install-deps.sh
RUN bash /src/docker/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . /src
WORKDIR /src
# Parallel compile jobs (docker build --build-arg BUILD_JOBS=N); 2 by default, a small machine's cores.
ARG BUILD_JOBS=2
RUN rm -rf build && cmake --preset release && cmake --build --preset release -j "$BUILD_JOBS" --target binpickd binpick

FROM debian:12
COPY docker/install-deps.sh /tmp/install-deps.sh
RUN bash /tmp/install-deps.sh --runtime && rm -rf /var/lib/apt/lists/* /tmp/install-deps.sh \
 && useradd --system --uid 10001 --home-dir /var/lib/binpick binpick \
 && mkdir -p /var/lib/binpick && chown binpick:binpick /var/lib/binpick
COPY --from=build /src/build/bin/binpickd /src/build/bin/binpick /usr/local/bin/
USER binpick
VOLUME ["/var/lib/binpick"]
ENV BINPICK_LISTEN=0.0.0.0:50051 \
    BINPICK_DB=/var/lib/binpick/binpick.db \
    BINPICK_LOG_LEVEL=info
EXPOSE 50051
# Set BINPICK_ADMIN_TOKEN in the environment (compose.yaml reads it from .env).
ENTRYPOINT ["/usr/local/bin/binpickd"]
