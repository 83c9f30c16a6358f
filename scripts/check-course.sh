#!/usr/bin/env bash
# The course check CI runs: `gearscope publish` writes the built-in course,
# `publish --serve` serves it on the loopback, and headless Chromium (Debian's
# package, installed with apt when missing) opens the landing page and one
# lesson in the web viewer over the DevTools protocol (scripts/check-course.py):
# a broken link, a lesson number that differs from `gearscope run`, or a viewer
# that shows no recording fails.
#   usage: scripts/check-course.sh GEARSCOPE OUT_DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
gs="$1"
out="$2"
mkdir -p "$out"
if ! command -v chromium >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ]; then
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) >/dev/null
  else
    echo "chromium is missing and this is not root: install Debian's chromium" >&2
    exit 1
  fi
fi
bin=$("$here/viewer-env.sh" --render | tail -n 1)
"$bin/python" -c "import websocket" 2>/dev/null || "$bin/pip" install --quiet websocket-client
t0=$(date +%s)
"$gs" publish "$out/site"
port=8765
"$gs" publish "$out/site" --serve --no-write --port "$port" 2> "$out/serve.log" &
server=$!
chromium --headless=new --no-sandbox --use-angle=swiftshader --enable-unsafe-swiftshader \
  --ignore-gpu-blocklist --remote-debugging-port=9223 --window-size=1280,800 \
  --user-data-dir="$out/chromium-profile" about:blank > "$out/chromium.log" 2>&1 &
browser=$!
trap 'kill $server $browser 2>/dev/null || true' EXIT
for _ in $(seq 50); do curl -fs "http://127.0.0.1:$port/" > /dev/null && break; sleep 0.2; done
timeout 900 "$bin/python" "$here/check-course.py" --site "http://127.0.0.1:$port/" \
  --gearscope "$gs" --out "$out" --lesson 4 --wait 240
echo "course: published, served and shown in headless Chromium in $(( $(date +%s) - t0 )) s"
