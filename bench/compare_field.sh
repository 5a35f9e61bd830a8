#!/usr/bin/env bash
# Whole-process comparison: `snakephase field` (release) against the NumPy
# baseline bench/numpy_field.py on the same grid. Medians via hyperfine.
# Usage: bench/compare_field.sh [SNAKEPHASE_BIN] [RES] [RUNS]
set -euo pipefail
bin=${1:-target/release/snakephase}
res=${2:-1024}
runs=${3:-5}
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
out=$(mktemp -d)
for m in 3 8; do
  hyperfine --warmup 1 --runs "$runs" --export-json "$out/m$m.json" \
    -n "numpy m=$m" "python3 bench/numpy_field.py --links $m --res $res --npy $out/np.npy" \
    -n "snakephase lavapipe m=$m" "$bin field --links $m --res $res --component dA_x --backend vulkan --npy $out/a.npy" \
    -n "snakephase llvmpipe m=$m" "$bin field --links $m --res $res --component dA_x --backend gl --npy $out/b.npy" \
    -n "snakephase cpu m=$m" "$bin field --links $m --res $res --component dA_x --cpu --npy $out/c.npy"
  python3 bench/ratios.py "$out/m$m.json"
done
