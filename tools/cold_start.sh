#!/usr/bin/env bash
# Cold start, side by side: `phongview render` of the bundled scene against the floor process
# (tools/floor_process.py), interleaved, N runs each (default 7); prints the medians and
# their ratio. Run from a checkout with phongview installed in the active Python.
#
# The jobs run in a scratch folder, so that `python -m phongview` imports the installed
# package, not a checkout's source beside the working directory; with PYTHONDONTWRITEBYTECODE
# unset, so that Python keeps the compiled modules it would keep for any user; and once each,
# untimed, before the rounds (writing those, and warming the disk's and Mesa's shader caches).
set -euo pipefail
unset PYTHONDONTWRITEBYTECODE
n=${1:-7}
here=$(cd "$(dirname "$0")" && pwd)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
python3=${PYTHON:-python3}
case $python3 in */*) python3=$(cd "$(dirname "$python3")" && pwd)/$(basename "$python3") ;; esac
cd "$out"
"$python3" "$here/floor_process.py" "$out/f.png"
"$python3" -m phongview render -q -o "$out/p.png"
for _ in $(seq "$n"); do
  for job in floor phongview; do
    start=$(date +%s.%N)
    if [ "$job" = floor ]; then "$python3" "$here/floor_process.py" "$out/f.png"
    else "$python3" -m phongview render -q -o "$out/p.png"; fi
    echo "$job $(echo "$(date +%s.%N) - $start" | bc)"
  done
done | "$python3" -c '
import statistics, sys
times = {}
for line in sys.stdin:
    job, seconds = line.split()
    times.setdefault(job, []).append(float(seconds))
f, p = (statistics.median(times[k]) for k in ("floor", "phongview"))
runs = len(times["floor"])
print(f"floor process {f:.2f} s, phongview render {p:.2f} s (medians of {runs}): {p / f:.2f}x")
'
