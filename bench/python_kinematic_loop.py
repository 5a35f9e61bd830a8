#!/usr/bin/env python3
"""A Python loop of kinematic simulations: `snakephase.simulate_kinematic`
against SciPy's `solve_ivp` on the same equations (bench/scipy_kinematic.py:
the general constraint solve of eq 4 in every right-hand side, RK45, rtol
1e-8, atol 1e-10, the same terminal events, samples every --dt-out).

The robot is m = 4 (one passive joint, a3 starting at 0.4), alpha1 and
alpha2 commanded (0.3 cos t + 0.4, 0.3 cos(t + pi/6) - 0.4), one gait
period (t_end = 2 pi; --links and --t-end change both sides alike).
snakephase runs --loops times; SciPy runs
--scipy-loops times (default all of them; fewer extrapolates per run,
which the output says).

    python3 bench/python_kinematic_loop.py --loops 1000
"""
import argparse
import math
import os
import sys
import time

import numpy as np

import snakephase as sp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scipy_kinematic  # noqa: E402

GAITS = ["a1=0.3*cos(t)+0.4", "a2=0.3*cos(t+pi/6)-0.4"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--loops", type=int, default=1000)
    ap.add_argument("--scipy-loops", type=int, default=None)
    ap.add_argument("--links", type=int, default=4)
    ap.add_argument("--dt-out", type=float, default=0.05)
    ap.add_argument("--t-end", type=float, default=2 * math.pi)
    a = ap.parse_args()
    t_end = a.t_end
    init = {f"a{k + 3}": (0.4 if k % 2 == 0 else -0.4) for k in range(a.links - 3)}
    run = sp.simulate_kinematic(links=a.links, gait=GAITS, init=init, t_end=t_end, dt_out=a.dt_out)
    _, ref = scipy_kinematic.simulate(a.links, t_end, a.dt_out)
    # The same run: the final pose agrees to the integrators' tolerance.
    dev = float(np.max(np.abs(run.data[-1, 1:4] - ref[-1, 1:4])))
    t0 = time.perf_counter()
    for _ in range(a.loops):
        sp.simulate_kinematic(links=a.links, gait=GAITS, init=init, t_end=t_end, dt_out=a.dt_out)
    ours = time.perf_counter() - t0
    n = a.scipy_loops or a.loops
    t0 = time.perf_counter()
    for _ in range(n):
        scipy_kinematic.simulate(a.links, t_end, a.dt_out)
    theirs = (time.perf_counter() - t0) * a.loops / n
    print(f"m = {a.links}, t_end = {t_end:.4g}, dt_out {a.dt_out}, {a.loops} runs; final pose differs by {dev:.1e}")
    print(f"  snakephase.simulate_kinematic: {ours:8.3f} s ({ours / a.loops * 1e3:.3f} ms a run)")
    extra = "" if n == a.loops else f" (extrapolated from {n} runs)"
    print(f"  scipy solve_ivp:               {theirs:8.3f} s ({theirs / a.loops * 1e3:.3f} ms a run){extra}")
    print(f"  ratio: {theirs / ours:.1f}x")


if __name__ == "__main__":
    main()
