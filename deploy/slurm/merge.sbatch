#!/bin/bash
# The merge of a split render, after all passes succeeded; submit.sh submits it:
#
#   sbatch --dependency=afterok:<passes job id> merge.sbatch OUT N
#
# Merges OUT/pass-1.exr .. OUT/pass-N.exr (their .state files beside them: bit-exact) into
# OUT/final.exr. The passes are named one by one, not globbed: a missing pass is an error, and
# passes left over from a split into more parts are not taken in.
#SBATCH --job-name=skyport-merge
set -eu

if [ $# -ne 2 ]; then
    echo "usage: sbatch --dependency=afterok:<jobid> merge.sbatch OUT N" >&2
    exit 2
fi
out=$1 n=$2
inputs=()
for ((i = 1; i <= n; i++)); do
    inputs+=("$out/pass-$i.exr")
done
echo "merge of $n passes: job ${SLURM_JOB_ID:-none}, $(date -Is)"
"${SKYPORT:-skyport}" merge "${inputs[@]}" -o "$out/final.exr"
echo "merge: wrote $out/final.exr, $(date -Is)"
