#!/usr/bin/env bash
# Coarse FE check of gearscope's potential-energy tooth compliances (issue 16).
#   scripts/fe/ci.sh [GEARSCOPE_BINARY]     (or GEARSCOPE=... scripts/fe/ci.sh)
# Creates scripts/fe/.venv (scikit-fem, triangle, numpy, scipy) on first use,
# runs the cantilever check, then the gear FE at one coarse mesh (h = 0.4 mm,
# about 10-30 s on 2 cores; crack faces in frictionless contact and outside
# the load patch, as in the Rust FE and the committed reference) against the PE terms that the given binary
# exports (`gearscope geometry --profile-json`); exits non-zero when the FE
# is wrong on the cantilever or PE and FE disagree beyond the bands of
# fe_check.py (BANDS).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
bin="${1:-${GEARSCOPE:-}}"
if [ -z "$bin" ]; then
    echo "usage: $0 GEARSCOPE_BINARY (or set GEARSCOPE)" >&2
    exit 2
fi
bin="$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")"
if [ ! -x "$bin" ]; then
    echo "$0: gearscope binary \`$bin\` is not executable" >&2
    exit 2
fi
venv="$here/.venv"
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import skfem, triangle, scipy" 2>/dev/null; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet scikit-fem triangle numpy scipy
fi
cd "$here"
export OMP_NUM_THREADS=2 OPENBLAS_NUM_THREADS=2
"$venv/bin/python" check_cantilever.py
"$venv/bin/python" fe_check.py --gearscope "$bin" --h-mm 0.4 --band
