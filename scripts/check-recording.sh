#!/usr/bin/env bash
# Checks a gearscope recording with the Rerun Viewer's own tools:
# installs rerun-sdk 0.36.3 (the version of the rerun crate) into a virtualenv,
# runs `rerun rrd verify`, then reads the file back in Python and asserts the
# required entities and archetypes exist.
#   usage: scripts/check-recording.sh FILE.rrd
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
venv="${GEARSCOPE_RERUN_VENV:-$HOME/.cache/gearscope/rerun-venv-0.36.3}"
if ! "$venv/bin/python" -c "import rerun, sys; sys.exit(rerun.__version__ != '0.36.3')" 2>/dev/null; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q "rerun-sdk==0.36.3"
fi
"$venv/bin/rerun" rrd verify "$1"
"$venv/bin/python" "$here/check_rrd.py" "$1"
