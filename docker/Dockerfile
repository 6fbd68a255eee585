# syntax=docker/dockerfile:1
# Multi-stage build of the ecoroute service: a Rust build stage, then a slim runtime
# image that runs as an unprivileged user and reports its health.

FROM rust:1.95-bookworm AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src ./src
COPY crates ./crates
COPY benches ./benches
COPY migrations ./migrations
COPY fixtures ./fixtures
COPY openapi.yaml ./openapi.yaml
RUN cargo build --release --locked --bin ecoroute

FROM debian:bookworm-slim AS runtime
RUN apt-get update \
    && apt-get install -y --no-install-recommends ca-certificates curl \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --uid 10001 --create-home --home-dir /var/lib/ecoroute ecoroute \
    && mkdir -p /data /graph \
    && chown ecoroute /data /graph
COPY --from=build /src/target/release/ecoroute /usr/local/bin/ecoroute
# `serve` without --graph or --osm serves the embedded default city, Monaco with its
# heights (fixtures/monaco, looked up under the working directory).
COPY --from=build /src/fixtures/monaco /var/lib/ecoroute/fixtures/monaco
USER ecoroute
WORKDIR /var/lib/ecoroute
EXPOSE 8080
ENV ECOROUTE_BIND=0.0.0.0:8080
HEALTHCHECK --interval=10s --timeout=3s --start-period=30s --retries=3 \
    CMD curl -fsS http://127.0.0.1:8080/health || exit 1
ENTRYPOINT ["ecoroute"]
CMD ["serve"]
