#!/bin/bash
# Alternating A/B timing of two skyport binaries on the same render, for changes whose effect
# is smaller than this shared machine's run-to-run noise (up to 30%).
#
#   docs/bench/throughput/ab.sh N BINARY_A BINARY_B -- RENDER ARGS...
#
# Runs `BINARY render RENDER ARGS --quiet` N times for each binary, A and B in turn, and
# prints each binary's CPU seconds (from the render's summary line), their median and
# minimum, and the ratios A/B of the medians and of the minima (> 1: B is faster).
# The last images go to /tmp/ab-A.exr and /tmp/ab-B.exr: `skyport compare` them.
set -euo pipefail
if [ $# -lt 4 ] || [ "$4" != "--" ]; then
  sed -n '2,11p' "$0"
  exit 2
fi
n=$1 a=$2 b=$3
shift 4
echo "A: $a"
echo "B: $b"
for _ in $(seq "$n"); do
  for label in A B; do
    x=$a
    [ "$label" = B ] && x=$b
    line=$("$x" render "$@" --quiet -o "/tmp/ab-$label.exr" 2>&1 | grep "rendered in")
    cpu=$(echo "$line" | grep -o "([0-9.]* CPU s)" | grep -o "[0-9.]*")
    echo "$label $cpu"
  done
done | python3 -c '
import statistics as st, sys
runs = {}
for line in sys.stdin:
    name, cpu = line.split()
    runs.setdefault(name, []).append(float(cpu))
names = list(runs)
for k in names:
    print(f"{k}: median {st.median(runs[k]):.2f} CPU s, min {min(runs[k]):.2f}  {runs[k]}")
ratio = lambda x, y: f"{x / y:.3f}" if y > 0 else "n/a (too short to time)"
if len(names) == 2:
    a, b = runs["A"], runs["B"]
    print("A/B: medians", ratio(st.median(a), st.median(b)) + ", minima", ratio(min(a), min(b)))
'
