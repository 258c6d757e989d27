# syntax=docker/dockerfile:1
# The hexguard service image: built in the Rust image, run from a slim Debian image as an
# unprivileged user, probed by `hexguard healthcheck` (no curl in the image).
# Build from the repository root:
#   docker build -f docker/Dockerfile -t hexguard .
# Run (it listens on 0.0.0.0, and a public bind is refused without tokens):
#   docker run --rm -p 8080:8080 -v $PWD/tokens.json:/run/secrets/tokens.json:ro \
#     -e HEXGUARD_TOKENS=/run/secrets/tokens.json hexguard
# or, on a network you trust: docker run --rm -p 8080:8080 hexguard serve --insecure-no-auth

FROM rust:1.95-bookworm AS build
WORKDIR /src

# 1. Dependencies only: the manifest and lock file with empty targets, so this layer is
#    rebuilt only when Cargo.toml or Cargo.lock change, not on every source edit.
COPY Cargo.toml Cargo.lock docker/stub-workspace.sh ./
RUN sh stub-workspace.sh \
 && cargo build --locked --profile image --bin hexguard \
 && rm -rf src benches stub-workspace.sh target/image/deps/hexguard-* \
      target/image/deps/libhexguard-* target/image/.fingerprint/hexguard-*

# 2. The service itself (the schema and the console page are compiled in).
COPY src ./src
COPY migrations ./migrations
COPY benches ./benches
RUN cargo build --locked --profile image --bin hexguard

FROM debian:bookworm-slim
RUN useradd --system --uid 10001 --home-dir /var/lib/hexguard --create-home hexguard
COPY --from=build /src/target/image/hexguard /usr/local/bin/hexguard
USER 10001:10001
WORKDIR /var/lib/hexguard
EXPOSE 8080
ENV HEXGUARD_ADDR=0.0.0.0:8080 \
    HEXGUARD_DATABASE=sqlite:///var/lib/hexguard/hexguard.db
# Liveness through the binary itself; readiness is for the orchestrator (/readyz).
HEALTHCHECK --interval=10s --timeout=4s --start-period=10s --retries=3 \
  CMD ["/usr/local/bin/hexguard", "healthcheck", "--timeout-s", "3"]
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/hexguard"]
CMD ["serve"]
