#!/usr/bin/env python3
"""Baseline for `snakephase field` (the field engine): the Fig 4 figure of
the 3-link robot -- dA_x and dA_theta, arctan-scaled with k = 10, 7 contour
levels, a sinusoidal gait loop with its direction -- computed with NumPy
(closed form of eq 9, curls by central differences) and drawn with
matplotlib at the same 1100 x 470 px size as snakephase's figure.

Usage: python3 bench/matplotlib_fig4.py OUT.png [--res 1024] [--timing]
"""
import argparse
import time

t_start = time.perf_counter()
import numpy as np  # noqa: E402
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def neg_a(a1, a2, r=1.0):
    """-A of eq 9: rows x, theta; columns alpha_1, alpha_2. NaN where D = 0."""
    d = 2.0 / r * (-np.sin(a1) - np.sin(a1 - a2) + np.sin(a2))
    with np.errstate(divide="ignore", invalid="ignore"):
        # Mask a band around the singular line alpha_1 = alpha_2 (D = 0):
        # finite differences across it are meaningless.
        d = np.where(np.abs(d) < 0.02, np.nan, d)
        x1 = (np.cos(a1) + np.cos(a1 - a2)) / d
        x2 = (1.0 + np.cos(a1)) / d
        t1 = 2.0 / r * (np.sin(a1) + np.sin(a1 - a2)) / d
        t2 = 2.0 / r * np.sin(a1) / d
    return (x1, x2), (t1, t2)


def curl(c1, c2, h):
    """d(c2)/d(alpha_1) - d(c1)/d(alpha_2) on a grid with a1 along axis 1."""
    return np.gradient(c2, h, axis=1) - np.gradient(c1, h, axis=0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--res", type=int, default=1024)
    ap.add_argument("--timing", action="store_true")
    args = ap.parse_args()
    t0 = time.perf_counter()
    lo, hi, n, k = -2.5, 2.5, args.res, 10.0
    ax = np.linspace(lo, hi, n)
    h = ax[1] - ax[0]
    a1, a2 = np.meshgrid(ax, ax)  # rows: alpha_2, columns: alpha_1
    (x1, x2), (t1, t2) = neg_a(a1, a2)
    fields = []
    for c1, c2 in ((x1, x2), (t1, t2)):
        v = np.arctan(k * curl(c1, c2, h)) / k
        fields.append(np.ma.masked_invalid(v))
    t1_ = time.perf_counter()

    tt = np.linspace(0, 2 * np.pi, 241)
    loop = (0.3 + np.sin(tt), -0.3 + np.sin(tt + np.pi / 2))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.7), dpi=100)
    for axi, v, name in zip(axes, fields, (r"$dA_x$", r"$dA_\theta$")):
        vmin, vmax = float(v.min()), float(v.max())
        if vmin < 0 < vmax:
            cmap, m = "RdBu", max(-vmin, vmax)
            vmin, vmax = -m, m
        else:
            cmap = "viridis"
        cm = plt.get_cmap(cmap).copy()
        cm.set_bad("#bebebe")
        im = axi.imshow(v, origin="lower", extent=(lo, hi, lo, hi), cmap=cm,
                        vmin=vmin, vmax=vmax, interpolation="bilinear")
        levels = vmin + (vmax - vmin) * np.arange(1, 8) / 8.0
        cs = axi.contour(ax, ax, v, levels=levels, colors="k", linewidths=0.9)
        cb = fig.colorbar(im, ax=axi)
        cb.add_lines(cs)
        cb.set_label(r"atan(10$\cdot$" + name + ")/10")
        axi.plot(*loop, color="k", lw=2.2)
        for j in (40, 120, 200):
            axi.annotate("", xy=(loop[0][j + 1], loop[1][j + 1]), xytext=(loop[0][j], loop[1][j]),
                         arrowprops=dict(arrowstyle="-|>", color="k", lw=2.2, mutation_scale=18))
        axi.plot(loop[0][0], loop[1][0], "o", color="k", mec="w", ms=8)
        axi.set_xlabel(r"$\alpha_1$")
        axi.set_ylabel(r"$\alpha_2$")
        axi.set_title(name)
        axi.set_aspect("equal")
    fig.tight_layout()
    fig.savefig(args.out)
    t2_ = time.perf_counter()
    if args.timing:
        print(f"import {t0 - t_start:.3f} s, compute {t1_ - t0:.3f} s, draw+save {t2_ - t1_:.3f} s, "
              f"total {t2_ - t_start:.3f} s")


if __name__ == "__main__":
    main()
