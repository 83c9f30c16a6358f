#!/usr/bin/env bash
# Wall-time figures of the main commands (release build). usage: scripts/timing.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q
bin=target/release/gearscope
for cmd in "stiffness --preset seed" "stiffness --preset seed-spur" "geometry" "run --quiet --out /tmp/gearscope-timing.rrd"; do
  s=$(date +%s.%N); $bin $cmd > /dev/null; e=$(date +%s.%N)
  printf '%-45s %6.3f s\n' "$cmd" "$(echo "$e - $s" | bc)"
done
ls -l /tmp/gearscope-timing.rrd | awk '{printf "recording size %.1f MB\n", $5/1e6}'
