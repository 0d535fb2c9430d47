#!/usr/bin/env bash
# Renders one scene with Mitsuba 3 and with skyport at the same spp and compares them:
#   render.sh SCENE.xml SPP OUTDIR [skyport render options...]
# Writes OUTDIR/mitsuba.exr and OUTDIR/skyport.exr and prints `skyport compare` (mean ratio,
# relMSE). Mitsuba 3 comes from the virtual environment of run.sh (or $MITSUBA_VENV).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="${MITSUBA_VENV:-$here/.venv}"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet "mitsuba==3.9.1" numpy
fi
scene="$1"; spp="$2"; out="$3"; shift 3
mkdir -p "$out"
"$venv/bin/python" "$here/render.py" "$scene" "$out/mitsuba.exr" --spp "$spp"
skyport="${SKYPORT:-$root/target/release/skyport}"
[ -x "$skyport" ] || (cd "$root" && cargo build --release -p skyport-cli)
"$skyport" render "$scene" --spp "$spp" -o "$out/skyport.exr" "$@"
"$skyport" compare "$out/skyport.exr" "$out/mitsuba.exr"
