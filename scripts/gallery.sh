#!/usr/bin/env bash
# Renders the gallery, assets/gallery/*.png, with the real Rerun Viewer
# (headless, software Vulkan): both layouts of the seed run, its views one by
# one (each opened on its tab with `run --show`), a comparison and a sweep.
#   usage: scripts/gallery.sh [GEARSCOPE]   (default: target/release/gearscope)
set -euo pipefail
cd "$(dirname "$0")/.."
gs="${1:-${CARGO_TARGET_DIR:-target}/release/gearscope}"
bin=$(scripts/viewer-env.sh --render | tail -n 1)
shot() { timeout 600 "$bin/python" -u scripts/screenshot.py "$@" --size 1600x1000; }
g=assets/gallery
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$g"

"$gs" run --quiet --out "$tmp/teach.rrd"
shot "$g/teach.png" "$tmp/teach.rrd" \
  --view "Gears (=$g/gears.png" --view "Plane of action=$g/plane-of-action.png" \
  --view "Mesh stiffness=$g/stiffness.png" \
  --view "Dynamic transmission error [µm], 2 rev=$g/dte.png" \
  --view "Acceleration spectrum [dB re 1 µm/s² vs Hz], faulty=$g/spectrum.png" \
  --view "Spectrogram=$g/spectrogram.png" --view "What to look at=$g/guide.png"
"$gs" run --quiet --layout diagnose --out "$tmp/diagnose.rrd"
shot "$g/diagnose.png" "$tmp/diagnose.rrd"
# Views behind a tab: one recording each, opened on that tab.
while IFS='|' read -r show file; do
  "$gs" run --quiet --layout diagnose --show "$show" --out "$tmp/show.rrd"
  shot "$tmp/whole.png" "$tmp/show.rrd" --view "$show=$g/$file.png"
done <<'LIST'
Mesh zone|mesh-zone
Load share|load-share
Order spectrum [dB re 1 µm/s² vs pinion order], faulty|order-spectrum
Envelope spectrum of the band f_m ± 3.5 f_r [m/s² vs Hz], faulty|envelope
Sidebands of 1f_m|sidebands
Cepstrum [vs quefrency ms; rahmonics k/f_r], faulty|cepstrum
Dynamic transmission error [µm], whole record|dte-whole-record
LIST
"$gs" run --preset seed-crack --quiet --show "Tooth under load" --out "$tmp/fe.rrd"
shot "$tmp/whole.png" "$tmp/fe.rrd" --view "Tooth under load (FE)=$g/fe-tooth.png"
"$gs" compare seed seed-crack --quiet --out "$tmp/compare.rrd"
shot "$g/compare.png" "$tmp/compare.rrd"
"$gs" compare seed seed-crack --quiet --show "transmission error [µm] faulty − healthy" --out "$tmp/compare-effect.rrd"
shot "$g/compare-effect.png" "$tmp/compare-effect.rrd"
"$gs" sweep assets/sweeps/break-depth.toml --quiet --out-dir "$tmp/sweep"
shot "$g/sweep.png" "$tmp/sweep/sweep.rrd"
# The measured-signal dashboard: a synthetic slipping record, its baseline and the model.
python3 scripts/synthetic-measurement.py "$tmp/meas.csv"
python3 scripts/synthetic-measurement.py "$tmp/base.csv" --healthy
"$gs" analyze "$tmp/meas.csv" --rpm 3785 --teeth 19 --column accel --mesh 19:47 \
  --baseline "$tmp/base.csv" --simulate seed --out "$tmp/analyze.rrd" > /dev/null
shot "$g/analyze.png" "$tmp/analyze.rrd"
"$gs" analyze "$tmp/meas.csv" --rpm 3785 --teeth 19 --column accel --mesh 19:47 \
  --baseline "$tmp/base.csv" --layout trend --out "$tmp/analyze-trend.rrd" > /dev/null
shot "$g/analyze-trend.png" "$tmp/analyze-trend.rrd"
ls -la "$g"
