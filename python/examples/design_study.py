#!/usr/bin/env python3
"""Design study: the best steady gait for every commanded pair of the 4-,
5- and 6-link robots, one optimisation per (robot, pair), mapped through
any ``concurrent.futures.Executor``.

The study is a plain ``executor.map`` over picklable tasks, so the same
code runs on

- a process pool on one machine (the default here)::

      python design_study.py --workers 4

- a Dask cluster (``--dask tcp://scheduler:8786``, or ``--dask local``):
  ``study(client.get_executor(), tasks(...))`` with
  ``client = dask.distributed.Client(...)``. On a local cluster of two
  worker processes the 9 tasks of the 4- and 5-link robots (budget 300)
  give the process pool's results exactly, in about the same time (2.0 s
  against 1.9 s);
- Ray: an ``Executor`` whose ``submit`` runs ``ray.remote(best_gait)``
  and returns the task's ``ObjectRef.future()``.

Each task imports snakephase in its own worker and runs the kinematic
optimisation on the CPU: the search simulates on the CPU and evaluates its
candidates in parallel on the worker's cores, so no GPU context is opened.
The seed is fixed, so a result depends neither on the executor nor on the
order. ``--budget`` sets the simulations per task.

What a task costs (release build, a 2-core machine shared with other
work, one harmonic, amplitude bound 0.7, --budget 600): alone on the
machine 1.3 s for the 4-link robot's pair 1,2, 2.0 s for the 5-link
robot's 3,4 and 2.9 s for the 6-link robot's 1,2; a pair without a steady
gait ends early (about 0.1 s). Through a 2-process pool the 19 tasks took
27 s (2.5-7.6 s a feasible task, the two processes sharing the cores).
The cost grows about linearly with the budget (152, the least the search
takes: 0.3-0.5 s a task).

The summary is printed as a table; with matplotlib installed, ``--plot
FILE`` draws the best displacement per period of every pair.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import itertools
import time
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

Task = Tuple[int, Tuple[int, int], int, int]


def tasks(
    links: Iterable[int] = (4, 5, 6), budget: int = 600, harmonics: int = 1
) -> List[Task]:
    """Every commanded pair (i < j among the m - 1 joints) of each robot."""
    return [
        (m, pair, budget, harmonics)
        for m in links
        for pair in itertools.combinations(range(1, m), 2)
    ]


def best_gait(task: Task) -> Dict[str, object]:
    """One optimisation: the best steady gait of one robot and pair.

    Runs in a worker: the import is here so that every worker (a process,
    a Dask or Ray worker) loads snakephase itself.
    """
    import snakephase as sp

    links, pair, budget, harmonics = task
    t0 = time.perf_counter()
    try:
        best, log = sp.optimize_kinematic(
            links=links,
            commanded=pair,
            harmonics=harmonics,
            amplitude_max=0.7,
            budget=budget,
            seed=0,
        )
    except RuntimeError as e:
        # No steady gait for this pair (every candidate infeasible).
        return {
            "links": links,
            "pair": pair,
            "displacement": None,
            "gait": None,
            "seconds": time.perf_counter() - t0,
            "note": str(e).split(":")[0],
        }
    return {
        "links": links,
        "pair": pair,
        "displacement": float(log["best"][-1]),
        "gait": best["gait"],
        "init": best.get("init", []),
        "evaluations": int(log["evaluations"][-1]),
        "seconds": time.perf_counter() - t0,
        "note": "",
    }


def study(executor: concurrent.futures.Executor, todo: Sequence[Task]) -> List[Dict[str, object]]:
    """Maps :func:`best_gait` over ``todo`` through ``executor``."""
    return list(executor.map(best_gait, todo))


def table(rows: Sequence[Dict[str, object]]) -> str:
    """The summary as text, one line per (robot, pair)."""
    lines = [f"{'links':>5} {'pair':>5} {'|d| per period (R)':>19} {'time (s)':>9}  gait"]
    for r in rows:
        d = r["displacement"]
        pair = "{},{}".format(*r["pair"])
        shown = f"{d:19.6f}" if d is not None else f"{'none':>19}"
        gait = "; ".join(r["gait"]) if r["gait"] else r["note"]
        lines.append(f"{r['links']:>5} {pair:>5} {shown} {r['seconds']:9.2f}  {gait}")
    return "\n".join(lines)


def plot(rows: Sequence[Dict[str, object]], path: str) -> bool:
    """A bar chart of the best displacement per pair; False without matplotlib."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    fig, ax = plt.subplots(figsize=(8, 3.5))
    labels = [f"{r['links']}:{r['pair'][0]},{r['pair'][1]}" for r in rows]
    values = [r["displacement"] or 0.0 for r in rows]
    colours = {4: "tab:blue", 5: "tab:orange", 6: "tab:green"}
    ax.bar(labels, values, color=[colours.get(r["links"], "grey") for r in rows])
    ax.set_ylabel("best |d| per period (R)")
    ax.set_xlabel("links : commanded pair")
    ax.tick_params(axis="x", rotation=60)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return True


def main(argv: Optional[Sequence[str]] = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--links", type=int, nargs="+", default=[4, 5, 6])
    ap.add_argument("--budget", type=int, default=600, help="simulations per task")
    ap.add_argument("--harmonics", type=int, default=1)
    ap.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    ap.add_argument("--plot", default=None, help="PNG of the summary (needs matplotlib)")
    ap.add_argument(
        "--dask",
        default=None,
        metavar="ADDRESS",
        help="run on a Dask cluster: its scheduler's address, or 'local' for a local one "
        "of --workers processes (needs dask.distributed)",
    )
    a = ap.parse_args(argv)
    todo = tasks(a.links, a.budget, a.harmonics)
    t0 = time.perf_counter()
    if a.dask:
        from dask.distributed import Client, LocalCluster

        if a.dask == "local":
            cluster = LocalCluster(
                n_workers=a.workers, threads_per_worker=1, processes=True, dashboard_address=None
            )
            with cluster, Client(cluster) as client:
                rows = study(client.get_executor(), todo)
        else:
            with Client(a.dask) as client:
                rows = study(client.get_executor(), todo)
    else:
        with concurrent.futures.ProcessPoolExecutor(max_workers=a.workers) as ex:
            rows = study(ex, todo)
    print(table(rows))
    print(f"{len(rows)} tasks in {time.perf_counter() - t0:.1f} s")
    if a.plot:
        print(f"plot: {a.plot}" if plot(rows, a.plot) else "plot: matplotlib is not installed")


if __name__ == "__main__":
    main()
