#!/bin/bash
# Submits a render split into N passes (an array job) and its merge (afterok on all of them).
#
#   deploy/slurm/submit.sh SCENE SPP N OUT [skyport render options...]
#
# e.g. deploy/slurm/submit.sh scene.xml 4096 16 /shared/out --seed 0 --width 1920 --height 1080
#
# OUT must be on storage every node sees. Writes OUT/pass-I.exr (+ .state) and OUT/final.exr,
# the logs under OUT/logs/, and prints the two job ids ("passes <id>" and "merge <id>").
# Environment: SKYPORT (the binary, default: skyport on PATH, made absolute here),
# CPUS_PER_TASK (threads per pass, default 1), SBATCH_EXTRA (more sbatch options for both jobs,
# e.g. "--partition=render --time=2:00:00"); sbatch's own SBATCH_* variables apply too.
set -euo pipefail

if [ $# -lt 4 ]; then
    sed -n '2,12p' "$0" >&2
    exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
scene=$(realpath "$1") spp=$2 n=$3 out=$4
shift 4
[ -f "$scene" ] || { echo "submit.sh: no scene $scene" >&2; exit 2; }
[[ $n =~ ^[1-9][0-9]*$ ]] || { echo "submit.sh: N must be a positive integer, not '$n'" >&2; exit 2; }
mkdir -p "$out/logs"
out=$(cd "$out" && pwd)
SKYPORT=$(command -v "${SKYPORT:-skyport}") || { echo "submit.sh: no skyport binary (set SKYPORT)" >&2; exit 2; }
export SKYPORT
cpus=${CPUS_PER_TASK:-1}
read -r -a extra <<<"${SBATCH_EXTRA:-}"

passes=$(sbatch --parsable "${extra[@]}" --array="1-$n" --cpus-per-task="$cpus" \
    --output="$out/logs/pass-%a.log" "$here/render-passes.sbatch" "$scene" "$spp" "$n" "$out" "$@")
passes=${passes%%;*}
merge=$(sbatch --parsable "${extra[@]}" --dependency="afterok:$passes" --kill-on-invalid-dep=yes \
    --output="$out/logs/merge.log" "$here/merge.sbatch" "$out" "$n")
merge=${merge%%;*}
echo "passes $passes"
echo "merge $merge"
