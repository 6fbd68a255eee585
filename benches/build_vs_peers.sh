#!/usr/bin/env bash
# Build time and peak RSS on one extract, side by side in one run: ecoroute build (release),
# OSRM (extract + partition + customize, MLD) and Valhalla (build_tiles), each under
# /usr/bin/time -v. Needs the peers' venv (../shared/peers/setup_venv.sh, under
# ~/.cache/ecoroute-peers) and GNU time.
#
# usage: benches/build_vs_peers.sh [EXTRACT.osm.pbf]   (default ../shared/osm/malta.osm.pbf)
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
PBF="$(realpath "${1:-$ROOT/../shared/osm/malta.osm.pbf}")"
PEERS="$(realpath "$ROOT/../shared/peers")"
OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT
TIME=/usr/bin/time
[ -x "$TIME" ] || { echo "needs GNU time: apt-get install -y time" >&2; exit 1; }

cargo build --release --quiet --manifest-path "$ROOT/Cargo.toml" --bin ecoroute
BIN="$ROOT/target/release/ecoroute"

measure() {  # measure <label> <cmd...>: wall seconds and peak RSS from /usr/bin/time -v
  local label="$1"; shift
  "$TIME" -v "$@" > "$OUT/$label.out" 2> "$OUT/$label.time"
  local wall rss
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/{print $2}' "$OUT/$label.time" |
         awk -F: '{ if (NF==3) print $1*3600+$2*60+$3; else print $1*60+$2 }')
  rss=$(awk -F': ' '/Maximum resident set size/{print $2}' "$OUT/$label.time")
  printf '%-22s %8.2f s %8.1f MiB\n' "$label" "$wall" "$(echo "$rss / 1024" | bc -l)"
}

echo "extract: $PBF ($(nproc) cores; load: $(cut -d' ' -f1-3 /proc/loadavg))"
measure "ecoroute build" "$BIN" build "$PBF" -o "$OUT/graph.bin" --json
measure "ecoroute load" "$BIN" inspect "$OUT/graph.bin" --stops --geojson -o "$OUT/stops.json"
"$PEERS/osrm_prepare.sh" "$PBF" "$OUT/osrm" | grep -E '^(extract|partition|customize):'
"$PEERS/valhalla_prepare.sh" "$PBF" "$OUT/valhalla" | grep -E '^build_tiles:'
