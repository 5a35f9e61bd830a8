#!/usr/bin/env bash
# The trajectory files of two release binaries (before, after) for the
# kinematic m = 8 and dynamic Fig 13 runs of compare_*.sh, with rates and
# summaries: byte-identical CSVs, equal summaries (but for the command line
# and provenance), or the first difference and the largest change per column.
set -euo pipefail
A=${1:?first binary}
B=${2:?second binary}
mkdir -p out/same
kin() {
  "$1" simulate kinematic --links 8 --commanded 1,2 --gait 'a1=0.3*cos(t)+0.4' \
    --gait 'a2=0.3*cos(t+pi/6)-0.4' --init a3=0.4 --init a4=-0.4 --init a5=0.4 \
    --init a6=-0.4 --init a7=0.4 --t-end 40 --rates --csv "out/same/$2_k8.csv" \
    --summary "out/same/$2_k8.json" --timing
}
dyn() {
  "$1" simulate dynamic --links 4 --gait 'a1=0.3*cos(0.5*t)' --t-end 80 \
    --csv "out/same/$2_d4.csv" --summary "out/same/$2_d4.json" --timing
}
for run in kin dyn; do
  "$run" "$A" a
  "$run" "$B" b
done
for f in k8.csv d4.csv; do
  if cmp -s "out/same/a_$f" "out/same/b_$f"; then
    echo "identical: $f"
  else
    echo "DIFFERENT: $f"; cmp "out/same/a_$f" "out/same/b_$f" || true
    # How far the values moved: per column, the largest |a - b| (same rows).
    python3 - "out/same/a_$f" "out/same/b_$f" <<'PY'
import sys
import numpy as np
a, b = (np.genfromtxt(p, delimiter=",", names=True) for p in sys.argv[1:3])
if a.shape != b.shape:
    print(f"  rows differ: {a.shape} vs {b.shape}")
else:
    worst = {n: float(np.max(np.abs(a[n] - b[n]))) for n in a.dtype.names}
    print("  max |diff| per column: " + ", ".join(f"{n} {v:.3g}" for n, v in worst.items()))
    print(f"  max |diff| overall: {max(worst.values()):.3g}")
PY
  fi
done
# Summaries: equal but for the command line and provenance.
python3 - <<'PY'
import json
for f in ("k8", "d4"):
    a, b = (json.load(open(f"out/same/{s}_{f}.json")) for s in "ab")
    for d in (a, b):
        d.pop("command_line", None)
        d.pop("provenance", None)
    print(("identical" if a == b else "DIFFERENT") + f": {f}.json (without command line, provenance)")
PY
