#!/usr/bin/env bash
# The picture check CI runs: renders the default recording, a comparison, a
# sweep and the measured-signal dashboard (opened with --show) in the real
# Rerun Viewer 0.36.3 (headless, software Vulkan) at 1600 × 1000, and fails
# when a picture is blank, a stored view is missing, or one of the viewer's
# own time-series views shows fewer than three value-axis tick labels (read
# by Tesseract OCR, scripts/axis-ticks.py). The self-drawn 2D plots (spectra,
# plane of action, spectrogram, sweep curves) are checked from their logged
# geometry by tests/viz.rs: every label inside its view and clear of the others.
#   usage: scripts/check-pictures.sh GEARSCOPE OUT_DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
gs="$1"
out="$2"
mkdir -p "$out"
bin=$("$here/viewer-env.sh" --render | tail -n 1)
if ! command -v tesseract >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ]; then
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq tesseract-ocr) >/dev/null
  else
    echo "tesseract-ocr is missing and this is not root: install it to read the axes" >&2
    exit 1
  fi
fi
shot() { timeout 600 "$bin/python" "$here/screenshot.py" "$@" --size 1600x1000 --wait 15; }
ticks() { "$bin/python" "$here/axis-ticks.py" "$@"; }

echo "-- the default recording (teach layout)"
"$gs" run --quiet --out "$out/run.rrd"
shot "$out/run.png" "$out/run.rrd" \
  --view "Plane of action=$out/run-plane.png" \
  --view "Gears (=$out/run-gears.png" \
  --view "Mesh stiffness (FE teeth) [N/µm]=$out/run-stiffness.png" \
  --view "Dynamic transmission error [µm], 2 rev=$out/run-dte.png" \
  --view "Vibration acceleration [m/s²], 2 rev=$out/run-acc.png" \
  --view "Vibration velocity [mm/s], 2 rev=$out/run-vel.png" \
  --view "Acceleration spectrum [dB re 1 µm/s² vs Hz], faulty=$out/run-spectrum.png" \
  --view "Spectrogram=$out/run-spectrogram.png" \
  --view "What to look at=$out/run-guide.png" \
  --require-views "Gears,Mesh zone,Plane of action,Spectrogram,Acceleration spectrum,Sidebands of 1f_m,Order spectrum,Envelope spectrum,Cepstrum,whole record,difference"
ticks "$out"/run-{stiffness,dte,acc,vel}.png

echo "-- a comparison (compare layout)"
"$gs" compare seed seed-crack --quiet --out "$out/compare.rrd"
shot "$out/compare.png" "$out/compare.rrd" \
  --view "Dynamic transmission error [µm]: every condition overlaid=$out/compare-dte.png" \
  --view "Mesh stiffness (FE teeth) [N/µm]=$out/compare-stiffness.png" \
  --require-views "every condition overlaid,on its own range,faulty − healthy,difference seed-crack − seed,Level difference,Sidebands of 1f_m"
# The viewer takes pictures of the views on open tabs only: open the
# acceleration on each run's own range (which tab opens first depends on how
# far the runs' peaks differ).
"$gs" compare seed seed-crack --quiet --show "seed: Vibration acceleration [m/s²] on its own range" --out "$out/compare-own.rrd"
shot "$out/compare-own.png" "$out/compare-own.rrd" \
  --view "seed: Vibration acceleration [m/s²] on its own range=$out/compare-acc-a.png" \
  --view "seed-crack: Vibration acceleration [m/s²] on its own range=$out/compare-acc-b.png"
ticks "$out"/compare-{dte,acc-a,acc-b,stiffness}.png

echo "-- a sweep"
"$gs" sweep "$here/../assets/sweeps/break-depth.toml" --quiet --out-dir "$out/sweep"
shot "$out/sweep.png" "$out/sweep/sweep.rrd" --require-views "FM4 against,max DTE [µm] against,Sweep table"

echo "-- the measured-signal dashboard, opened on the NA4 trend"
python3 "$here/synthetic-measurement.py" "$out/meas.csv"
python3 "$here/synthetic-measurement.py" "$out/base.csv" --healthy
"$gs" analyze "$out/meas.csv" --rpm 3785 --teeth 19 --column accel --mesh 19:47 \
  --baseline "$out/base.csv" --show "NA4 per revolution" --out "$out/analyze.rrd" > /dev/null
shot "$out/analyze.png" "$out/analyze.rrd" \
  --view "NA4 per revolution, meas.csv=$out/analyze-na4.png" \
  --view "NA4 per revolution, base.csv=$out/analyze-na4-base.png" \
  --require-views "Order spectrum,Envelope spectrum,Cepstrum,NA4 per revolution"
ticks "$out"/analyze-na4.png "$out"/analyze-na4-base.png

echo "-- the measured-signal dashboard in its trend layout (the indicators large)"
"$gs" analyze "$out/meas.csv" --rpm 3785 --teeth 19 --column accel --mesh 19:47 \
  --baseline "$out/base.csv" --layout trend --out "$out/analyze-trend.rrd" > /dev/null
shot "$out/analyze-trend.png" "$out/analyze-trend.rrd" \
  --view "NA4 per revolution, meas.csv=$out/analyze-trend-na4.png" \
  --view "meas.csv (accel) [signal units vs time]=$out/analyze-trend-raw.png" \
  --require-views "Order spectrum,Envelope spectrum,Cepstrum,NA4 per revolution,Kurtosis per revolution"
ticks "$out"/analyze-trend-na4.png "$out"/analyze-trend-raw.png
echo "pictures: all views drawn, every time-series value axis with three or more labelled ticks"
