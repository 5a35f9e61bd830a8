#!/usr/bin/env python3
"""`field` through Python against the command line's in-process time.

The same field (dA_x of the 3-link robot, commanded 1,2, the default range,
GPU f32 unless --cpu) at --res points per axis: the command line with
`--npy` and `--timing` (its stages, measured inside the process: adapter
init, compute, encode, write, total), and `snakephase.field` in one Python
process (the first call makes the process's GPU context; later calls reuse
it). "copy" is what handing the values to NumPy costs on top of the
compute: widening to float64 with NaN where masked, timed here as the
same-size NumPy `np.where(mask, values, nan)` over the result. Medians.

    python3 bench/python_field.py --bin target/release/snakephase --runs 5
"""
import argparse
import re
import statistics
import subprocess
import tempfile
import time

import numpy as np

import snakephase as sp


def cli_stages(binary, res, cpu, out):
    args = [binary, "field", "--res", str(res), "--npy", f"{out}/f.npy", "--timing"]
    if cpu:
        args.append("--cpu")
    p = subprocess.run(args, capture_output=True, text=True, check=True)
    return {
        m.group(1).strip(): float(m.group(2))
        for m in re.finditer(r"^\s*([a-z ()]+):\s+([0-9.]+) ms", p.stderr, re.M)
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True, help="a release snakephase binary")
    ap.add_argument("--res", type=int, default=2048)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--cpu", action="store_true")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as out:
        stages = [cli_stages(a.bin, a.res, a.cpu, out) for _ in range(a.runs)]
    keys = stages[0].keys()
    cli = {k: statistics.median(s.get(k, 0.0) for s in stages) for k in keys}
    t0 = time.perf_counter()
    f = sp.field(res=a.res, cpu=a.cpu)
    first = (time.perf_counter() - t0) * 1e3
    calls = []
    for _ in range(a.runs):
        t0 = time.perf_counter()
        f = sp.field(res=a.res, cpu=a.cpu)
        calls.append((time.perf_counter() - t0) * 1e3)
    copies = []
    v32 = f.values.astype(np.float32)
    for _ in range(a.runs):
        t0 = time.perf_counter()
        np.where(f.mask, v32.astype(np.float64), np.nan)
        copies.append((time.perf_counter() - t0) * 1e3)
    print(f"res {a.res}^2, {'cpu' if a.cpu else 'gpu f32'}, {a.runs} runs, medians (ms)")
    for k, v in cli.items():
        print(f"  cli {k:>20}: {v:9.1f}")
    compute = sum(v for k, v in cli.items() if k.startswith("compute") or k == "pipeline")
    print(f"  cli compute (+pipeline):      {compute:9.1f}")
    print(f"  python first call:            {first:9.1f}  (makes the GPU context)")
    print(f"  python later calls:           {statistics.median(calls):9.1f}")
    print(f"  copy (widen + NaN, NumPy):    {statistics.median(copies):9.1f}")


if __name__ == "__main__":
    main()
