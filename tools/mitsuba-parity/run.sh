#!/usr/bin/env bash
# Tabulates Mitsuba 3's BSDFs for the parity tests: `run.sh [NAME...]` (all cases without names).
# Makes a virtual environment with Mitsuba 3 in tools/mitsuba-parity/.venv (or uses $MITSUBA_VENV).
# Mitsuba's llvm variant needs LLVM 19 (Debian: apt-get install libllvm19).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="${MITSUBA_VENV:-$here/.venv}"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet "mitsuba==3.9.1" numpy
fi
exec "$venv/bin/python" "$here/generate.py" "$@"
