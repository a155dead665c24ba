# Build:  docker build -t head-impact .
# Run:    docker run --read-only --cap-drop ALL -p 8080:8080 head-impact
# Stop:   docker stop -t 35 <container>   (a request may take server.request_timeout_ms, 30 s by
#         default; Docker's default grace of 10 s would cut it. Keep the grace above the timeout.)

FROM rust:1.95-slim-bookworm AS builder
WORKDIR /src
# Dependencies first, built against stub sources (the library, the binary and every [[bench]]
# of Cargo.toml): a source edit then rebuilds only this crate. The workspace's other member, the
# Python module, is not built here: its manifest (and a stub source) only lets Cargo load the
# workspace.
COPY Cargo.toml Cargo.lock ./
COPY python/Cargo.toml python/
RUN mkdir -p src benches python/src \
    && echo 'fn main() {}' > src/main.rs \
    && touch src/lib.rs python/src/lib.rs \
    && for bench in $(awk '/^\[\[bench\]\]/ {b = 1; next} b && /^name/ {gsub(/"/, "", $3); print $3; b = 0}' Cargo.toml); do \
         echo 'fn main() {}' > "benches/$bench.rs"; \
       done \
    && cargo build --release --locked --bin head-impact \
    && rm -rf src benches
COPY benches benches
COPY assets assets
COPY config config
COPY src src
# The stubs' build outputs are older than the real sources, so cargo rebuilds the crate; the
# binary loses its debuginfo (about 50 MB) on the way into the image.
RUN touch src/lib.rs src/main.rs \
    && cargo build --release --locked --bin head-impact \
    && strip --strip-debug target/release/head-impact \
    && cp target/release/head-impact /usr/local/bin/head-impact

FROM debian:bookworm-slim
RUN groupadd --system --gid 10001 head-impact \
    && useradd --system --uid 10001 --gid 10001 --no-create-home --shell /usr/sbin/nologin head-impact
COPY --from=builder /usr/local/bin/head-impact /usr/local/bin/head-impact
# Streamed answers a client does not read yet are spooled here (server.spool_dir): a volume, so
# that a read-only root filesystem leaves it writable, on disk rather than in memory.
RUN mkdir /spool && chown 10001:10001 /spool
VOLUME /spool
USER 10001:10001
# Listen on every interface inside the container (the default is 127.0.0.1:8080).
ENV HEAD_IMPACT_SERVER__BIND=0.0.0.0:8080 \
    HEAD_IMPACT_SERVER__SPOOL_DIR=/spool
EXPOSE 8080
# The binary probes GET /health itself, so the image needs no curl.
HEALTHCHECK --interval=10s --timeout=5s --start-period=5s --retries=3 \
    CMD ["head-impact", "health-check"]
STOPSIGNAL SIGTERM
ENTRYPOINT ["head-impact"]
CMD ["serve"]
