#!/usr/bin/env bash
# Whole-process timing, median of N runs: the release binary (first
# argument) against bench/scipy_kinematic.py, m = 8 kinematic run to t = 40.
set -euo pipefail
BIN=${1:?path to a release snakephase binary}
N=${2:-5}
mkdir -p out
med() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
run_rust() {
  "$BIN" simulate kinematic --links 8 --commanded 1,2 --gait 'a1=0.3*cos(t)+0.4' \
    --gait 'a2=0.3*cos(t+pi/6)-0.4' --init a3=0.4 --init a4=-0.4 --init a5=0.4 \
    --init a6=-0.4 --init a7=0.4 --t-end 40 --csv out/rust_k8.csv
}
run_py() { python3 bench/scipy_kinematic.py --links 8 --t-end 40 --csv out/scipy_k8.csv >/dev/null; }
t() { local s e; s=$(date +%s.%N); "$@"; e=$(date +%s.%N); echo "$e - $s" | bc -l; }
R=$(for i in $(seq "$N"); do t run_rust; done | med)
P=$(for i in $(seq "$N"); do t run_py; done | med)
echo "rust_median_s $R"
echo "scipy_median_s $P"
echo "ratio $(echo "$P / $R" | bc -l)"
