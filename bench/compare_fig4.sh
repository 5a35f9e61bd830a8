#!/usr/bin/env bash
# Whole-process comparison of the Fig 4 figure (3 links, dA_x and dA_theta,
# 1024² grid, arctan k = 10, 7 contour levels, two panels): `snakephase
# field --png` (release) against bench/matplotlib_fig4.py (NumPy and
# matplotlib at the same pixel size). Both in one hyperfine run; medians.
# Usage: bench/compare_fig4.sh [SNAKEPHASE_BIN] [RUNS] [BACKEND]
set -euo pipefail
bin=${1:-target/release/snakephase}
runs=${2:-5}
backend=${3:-vulkan}
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
out=$(mktemp -d)
hyperfine -N --warmup 2 --runs "$runs" --export-json "$out/fig4.json" \
  -n "matplotlib" "python3 bench/matplotlib_fig4.py $out/mpl.png --res 1024" \
  -n "snakephase $backend" "$bin field --links 3 --commanded 1,2 --component dA_x,dA_theta --range=-2.5:2.5 --res 1024 --arctan 10 --contours 7 --backend $backend --png $out/sp.png"
python3 - "$out/fig4.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))["results"]
base = r[0]["median"]
for x in r:
    print(f'{x["command"]:22s} median {x["median"]:7.3f} s   matplotlib/this = {base / x["median"]:6.2f}x')
PY
"$bin" field --links 3 --commanded 1,2 --component dA_x,dA_theta --range=-2.5:2.5 --res 1024 \
  --arctan 10 --contours 7 --backend "$backend" --png "$out/sp.png" --timing
