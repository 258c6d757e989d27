# Multi-stage build of the hexguard service: compile in the Rust image, run from a slim
# Debian image as an unprivileged user. Build from the repository root:
#   docker build -f docker/Dockerfile -t hexguard .
#   docker run --rm -p 8080:8080 hexguard
FROM rust:1.95-bookworm AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src ./src
COPY benches ./benches
COPY examples ./examples
COPY tests ./tests
COPY openapi ./openapi
COPY README.md ./
RUN cargo build --locked --release --bin hexguard

FROM debian:bookworm-slim
RUN useradd --system --uid 10001 hexguard
COPY --from=build /src/target/release/hexguard /usr/local/bin/hexguard
USER hexguard
EXPOSE 8080
ENV HEXGUARD_ADDR=0.0.0.0:8080
# Probe GET /healthz from the orchestrator (the slim image carries no HTTP client).
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/hexguard"]
CMD ["serve"]
