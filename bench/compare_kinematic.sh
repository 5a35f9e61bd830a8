#!/usr/bin/env bash
# Whole-process comparison, both in one hyperfine run (medians): the release
# binary (first argument) against bench/scipy_kinematic.py, the m = 8
# kinematic run to t = 40 with its CSV.
# Usage: bench/compare_kinematic.sh SNAKEPHASE_BIN [RUNS]
set -euo pipefail
bin=${1:?path to a release snakephase binary}
runs=${2:-7}
out=$(mktemp -d)
hyperfine -N --warmup 2 --runs "$runs" --export-json "$out/k8.json" \
  -n "scipy" "python3 bench/scipy_kinematic.py --links 8 --t-end 40 --csv $out/scipy_k8.csv" \
  -n "snakephase" "$bin simulate kinematic --links 8 --commanded 1,2 --gait a1=0.3*cos(t)+0.4 --gait a2=0.3*cos(t+pi/6)-0.4 --init a3=0.4 --init a4=-0.4 --init a5=0.4 --init a6=-0.4 --init a7=0.4 --t-end 40 --csv $out/rust_k8.csv"
python3 bench/ratios.py "$out/k8.json"
