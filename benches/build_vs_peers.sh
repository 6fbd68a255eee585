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

report() {  # report <label> <time -v log>: wall, CPU (user+sys) and peak RSS
  awk -F': ' -v label="$1" '
    /Elapsed \(wall clock\)/ { n = split($2, t, ":"); wall = (n == 3) ? t[1]*3600 + t[2]*60 + t[3] : t[1]*60 + t[2] }
    /User time \(seconds\)/ { cpu += $2 }
    /System time \(seconds\)/ { cpu += $2 }
    /Maximum resident set size/ { rss = $2 / 1024 }
    END { printf "%-28s wall %7.2f s   cpu %7.2f s   peak RSS %7.1f MiB\n", label, wall, cpu, rss }' "$2"
}

measure() {  # measure <label> <cmd...>
  local label="$1"; shift
  "$TIME" -v "$@" > "$OUT/$label.out" 2> "$OUT/$label.time"
  report "$label" "$OUT/$label.time"
}

echo "extract: $PBF ($(nproc) cores; load average before: $(cut -d' ' -f1-3 /proc/loadavg))"
measure "ecoroute build" "$BIN" build "$PBF" -o "$OUT/graph.bin" --json
measure "ecoroute load (inspect)" "$BIN" inspect "$OUT/graph.bin" --stops --geojson -o "$OUT/stops.json"
"$PEERS/osrm_prepare.sh" "$PBF" "$OUT/osrm" > "$OUT/osrm.out"
for step in extract partition customize; do report "osrm-$step" "$OUT/osrm/$step.log"; done
"$PEERS/valhalla_prepare.sh" "$PBF" "$OUT/valhalla" > "$OUT/valhalla.out"
report "valhalla_build_tiles" "$OUT/valhalla/build_tiles.log"
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
