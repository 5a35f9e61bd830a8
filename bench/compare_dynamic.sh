#!/usr/bin/env bash
# Whole-process comparison, both in one hyperfine run (medians): the release
# binary (first argument) against bench/scipy_dynamic.py, the Fig 13
# dynamic run (m = 4, a1 = 0.3 cos 0.5t, every parameter 1, t = 0..80 s,
# samples every 0.01 s), then the final states of the two CSVs side by side.
# Usage: bench/compare_dynamic.sh SNAKEPHASE_BIN [RUNS]
set -euo pipefail
bin=${1:?path to a release snakephase binary}
runs=${2:-5}
out=$(mktemp -d)
hyperfine -N --warmup 1 --runs "$runs" --export-json "$out/d4.json" \
  -n "scipy" "python3 bench/scipy_dynamic.py $out/scipy_d4.csv --links 4 --t-end 80" \
  -n "snakephase" "$bin simulate dynamic --links 4 --gait a1=0.3*cos(0.5*t) --t-end 80 --csv $out/rust_d4.csv"
python3 bench/ratios.py "$out/d4.json"
# The final states must agree (both integrate at rtol 1e-8, atol 1e-10).
python3 - "$out" <<'PY'
import sys
import numpy as np
r = np.loadtxt(f"{sys.argv[1]}/rust_d4.csv", delimiter=",", skiprows=1)
p = np.loadtxt(f"{sys.argv[1]}/scipy_d4.csv", delimiter=",", skiprows=1)
assert r.shape == p.shape, (r.shape, p.shape)
d = np.abs(r[-1] - p[-1]).max()
print(f"final state max |rust - scipy| {d:.3e} (x {r[-1, 1]:.10f} y {r[-1, 2]:.10f} theta {r[-1, 3]:.10f})")
assert d < 1e-6, "final states disagree"
PY
