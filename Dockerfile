# Multi-stage build: compile with the Rust toolchain, run on a slim Debian.
FROM rust:1.95-slim-bookworm AS builder
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src ./src
COPY openapi ./openapi
# Cargo.toml names these targets; cargo refuses a manifest whose target files are missing.
COPY benches ./benches
COPY examples ./examples
COPY loadtest ./loadtest
RUN cargo build --release --locked --bin rover-planner

FROM debian:bookworm-slim
RUN useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin rover \
    && mkdir -p /data && chown rover /data
COPY --from=builder /src/target/release/rover-planner /usr/local/bin/rover-planner
USER rover
WORKDIR /data
VOLUME ["/data"]
EXPOSE 8080
ENV ROVER_PLANNER_DATA_DIR=/data
# bash's /dev/tcp keeps the image free of curl.
HEALTHCHECK --interval=30s --timeout=3s --start-period=5s --retries=3 \
  CMD bash -c 'exec 3<>/dev/tcp/127.0.0.1/8080 && printf "GET /healthz HTTP/1.0\r\n\r\n" >&3 && head -n1 <&3 | grep -q " 200 "'
ENTRYPOINT ["rover-planner"]
CMD ["serve", "--addr", "0.0.0.0:8080"]
