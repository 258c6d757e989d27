# Two hexguard replicas on one PostgreSQL, nginx in front:
#   docker compose -f docker/compose.yaml up --build
# then http://localhost:8080/ (the console page) with the token whose SHA-256 is in
# docker/tokens.example.json. The replicas are stateless: the registry, the records and the
# job queue (claimed with a lease, FOR UPDATE SKIP LOCKED) live in PostgreSQL.
name: hexguard

services:
  postgres:
    image: postgres:16-bookworm
    environment:
      POSTGRES_USER: hexguard
      POSTGRES_PASSWORD_FILE: /run/secrets/pg_password
      POSTGRES_DB: hexguard
    secrets: [pg_password]
    volumes: [pgdata:/var/lib/postgresql/data]
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "hexguard", "-d", "hexguard"]
      interval: 5s
      timeout: 3s
      retries: 10

  hexguard:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: hexguard:latest
    deploy:
      replicas: 2
      resources:
        limits: { cpus: "2", memory: 2g }
    environment:
      HEXGUARD_ADDR: 0.0.0.0:8080
      # The password is the example's; set your own in docker/pg_password.txt.
      HEXGUARD_DATABASE: postgres://hexguard:change-me@postgres:5432/hexguard
      HEXGUARD_TOKENS: /run/secrets/tokens.json
      HEXGUARD_SHUTDOWN_GRACE_S: "20"
      RUST_LOG: info
    secrets:
      - source: tokens
        target: tokens.json
    depends_on:
      postgres: { condition: service_healthy }
    stop_grace_period: 30s
    # The image's HEALTHCHECK (hexguard healthcheck) applies.

  nginx:
    image: nginx:1.27-bookworm
    ports: ["8080:8080"]
    volumes: ["./nginx.conf:/etc/nginx/nginx.conf:ro"]
    depends_on: [hexguard]

secrets:
  tokens:
    file: ./tokens.example.json
  pg_password:
    file: ./pg_password.txt

volumes:
  pgdata: {}
