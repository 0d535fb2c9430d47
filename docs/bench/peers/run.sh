#!/usr/bin/env bash
# Peer benchmark, skyport against Mitsuba 3 on the same scene files (README.md):
#   docs/bench/peers/run.sh [sponza] [livingroom] [livingroom-sun]     (no names: all)
#   QUICK=1 docs/bench/peers/run.sh                                     (smoke test, 80x45, seconds)
# Makes the virtual environment of tools/mitsuba-parity (Mitsuba 3.9.1) unless $MITSUBA_VENV
# names one; Mitsuba's llvm variant needs LLVM 19 (Debian 12: apt-get install libllvm19).
# skyport is $SKYPORT, else target/release/skyport (built if missing).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
venv="${MITSUBA_VENV:-$root/tools/mitsuba-parity/.venv}"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet "mitsuba==3.9.1" numpy
fi
export SKYPORT="${SKYPORT:-$root/target/release/skyport}"
[ -x "$SKYPORT" ] || (cd "$root" && cargo build --release -p skyport-cli)
exec "$venv/bin/python" "$here/peers.py" "$@"
