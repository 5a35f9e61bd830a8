#!/usr/bin/env bash
# Whole-process timing, median of N runs: the release binary (first
# argument) against bench/scipy_dynamic.py, the Fig 13 dynamic run (m = 4,
# a1 = 0.3 cos 0.5t, every parameter 1, t = 0..80 s, samples every 0.01 s),
# then the final states of the two CSVs side by side.
set -euo pipefail
BIN=${1:?path to a release snakephase binary}
N=${2:-5}
mkdir -p out
med() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
run_rust() {
  "$BIN" simulate dynamic --links 4 --gait 'a1=0.3*cos(0.5*t)' --t-end 80 \
    --csv out/rust_d4.csv
}
run_py() { python3 bench/scipy_dynamic.py out/scipy_d4.csv --links 4 --t-end 80 2>/dev/null; }
t() { local s e; s=$(date +%s.%N); "$@"; e=$(date +%s.%N); echo "$e - $s" | bc -l; }
R=$(for i in $(seq "$N"); do t run_rust; done | med)
P=$(for i in $(seq "$N"); do t run_py; done | med)
echo "rust_median_s $R"
echo "scipy_median_s $P"
echo "ratio $(echo "$P / $R" | bc -l)"
# The final states must agree (both integrate at rtol 1e-8, atol 1e-10).
python3 - <<'PY'
import numpy as np
r = np.loadtxt("out/rust_d4.csv", delimiter=",", skiprows=1)
p = np.loadtxt("out/scipy_d4.csv", delimiter=",", skiprows=1)
assert r.shape == p.shape, (r.shape, p.shape)
d = np.abs(r[-1] - p[-1]).max()
print(f"final state max |rust - scipy| {d:.3e} (x {r[-1, 1]:.10f} y {r[-1, 2]:.10f} theta {r[-1, 3]:.10f})")
assert d < 1e-6, "final states disagree"
PY
