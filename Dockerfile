# syntax=docker/dockerfile:1
# Build:  docker build -t head-impact .
# Run:    docker run -p 8080:8080 head-impact

FROM rust:1.95-slim-bookworm AS builder
WORKDIR /src
# The manifest first, so that dependency downloads are cached across source edits.
COPY Cargo.toml Cargo.lock ./
COPY benches benches
COPY assets assets
COPY config config
COPY src src
RUN cargo build --release --locked --bin head-impact \
    && cp target/release/head-impact /usr/local/bin/head-impact

FROM debian:bookworm-slim
RUN groupadd --system --gid 10001 head-impact \
    && useradd --system --uid 10001 --gid 10001 --no-create-home --shell /usr/sbin/nologin head-impact
COPY --from=builder /usr/local/bin/head-impact /usr/local/bin/head-impact
USER 10001:10001
# Listen on every interface inside the container (the default is 127.0.0.1:8080).
ENV HEAD_IMPACT_SERVER__BIND=0.0.0.0:8080
EXPOSE 8080
# The binary probes GET /health itself, so the image needs no curl.
HEALTHCHECK --interval=10s --timeout=5s --start-period=5s --retries=3 \
    CMD ["head-impact", "health-check"]
ENTRYPOINT ["head-impact"]
CMD ["serve"]
