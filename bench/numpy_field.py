#!/usr/bin/env python3
"""NumPy baseline for `snakephase field`: the height function dA_x (or any
row's curl) over a grid, evaluated the way a researcher would vectorise it.

Two methods:
  general  the m×m constraint system of eq 3 built for every grid point and
           solved with batched np.linalg.solve; the curl from the derivative
           system dX = M⁻¹(d rhs − dM X) (exact, like snakephase), m ≥ 3.
  closed   the 3-link closed form of eq 9 with central finite differences.

Writes the field as .npy (shape (ny, nx)) so the result can be compared with
snakephase's. Usage:
  python3 bench/numpy_field.py --links 3 --res 1024 [--method general|closed] [--npy F]
"""
import argparse
import sys
import time

import numpy as np


def general(links, ci, cj, ai, aj, slices, R, row):
    n = ai.size
    m = links
    # joint angles (N, m-1)
    b = np.zeros((n, m - 1))
    for l in range(m - 1):
        if l == ci:
            b[:, l] = ai
        elif l == cj:
            b[:, l] = aj
        else:
            b[:, l] = slices.get(l, 0.0)
    # duals as (N, 3): value, d/dai, d/daj
    phi = np.zeros((n, 3))
    dirs, cens, jnts = [], [], []
    half = 0.5 * R
    p = np.zeros((n, 2, 3))
    u = np.zeros((n, 2, 3))
    u[:, 0, 0] = 1.0
    dirs.append(u.copy())
    cens.append(p.copy())
    for l in range(m - 1):
        q = p + half * u
        jnts.append(q.copy())
        a = np.zeros((n, 3))
        a[:, 0] = b[:, l]
        if l == ci:
            a[:, 1] = 1.0
        if l == cj:
            a[:, 2] = 1.0
        phi = phi + a
        s, c = np.sin(phi[:, 0]), np.cos(phi[:, 0])
        u = np.zeros((n, 2, 3))
        u[:, 0, 0] = c
        u[:, 0, 1:] = -s[:, None] * phi[:, 1:]
        u[:, 1, 0] = s
        u[:, 1, 1:] = c[:, None] * phi[:, 1:]
        p = q + half * u
        dirs.append(u.copy())
        cens.append(p.copy())

    def dmul(x, y):
        out = np.empty_like(x)
        out[:, 0] = x[:, 0] * y[:, 0]
        out[:, 1:] = x[:, 1:] * y[:, 0:1] + x[:, 0:1] * y[:, 1:]
        return out

    def dot(uu, vv):
        return dmul(uu[:, 0], vv[:, 0]) + dmul(uu[:, 1], vv[:, 1])

    passive = [l for l in range(m - 1) if l not in (ci, cj)]
    M = np.zeros((n, m, m, 3))
    rhs = np.zeros((n, m, 2, 3))
    for k in range(m):
        uk = dirs[k]
        M[:, k, 0] = -uk[:, 1]
        M[:, k, 1] = uk[:, 0]
        M[:, k, 2] = dot(uk, cens[k])
        for col, l in enumerate([ci, cj]):
            if l < k:
                rhs[:, k, col] = -dot(uk, cens[k] - jnts[l])
        for col, l in enumerate(passive):
            if l < k:
                M[:, k, 3 + col] = dot(uk, cens[k] - jnts[l])
    A = M[..., 0].copy()
    # singular points (e.g. the diagonal α_i = α_j): solve a stand-in, mask after
    sing = np.abs(np.linalg.det(A)) < 1e-12
    A[sing] = np.eye(m)
    X = np.linalg.solve(A, rhs[..., 0])  # (N, m, 2)
    # curl: d_i column 2 minus d_j column 1
    w = (rhs[:, :, 1, 1] - np.einsum("nkc,nc->nk", M[..., 1], X[:, :, 1])) - (
        rhs[:, :, 0, 2] - np.einsum("nkc,nc->nk", M[..., 2], X[:, :, 0])
    )
    curl = np.linalg.solve(A, w[..., None])[..., 0]
    out = curl[:, row]
    out[sing] = np.nan
    return out


def closed(ai, aj, R, row, h=1e-5):
    def neg_a(a1, a2):
        d = 2.0 / R * (-np.sin(a1) - np.sin(a1 - a2) + np.sin(a2))
        if row == 0:
            return (np.cos(a1) + np.cos(a1 - a2)) / d, (1 + np.cos(a1)) / d
        if row == 2:
            return 2 / R * (np.sin(a1) + np.sin(a1 - a2)) / d, 2 / R * np.sin(a1) / d
        return np.zeros_like(a1), np.zeros_like(a1)

    _, c2p = neg_a(ai + h, aj)
    _, c2m = neg_a(ai - h, aj)
    c1p, _ = neg_a(ai, aj + h)
    c1m, _ = neg_a(ai, aj - h)
    return (c2p - c2m) / (2 * h) - (c1p - c1m) / (2 * h)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--links", type=int, default=3)
    ap.add_argument("--res", type=int, default=512)
    ap.add_argument("--range", default="-2.5:2.5")
    ap.add_argument("--row", default="x", choices=["x", "y", "theta"])
    ap.add_argument("--method", default="general", choices=["general", "closed"])
    ap.add_argument("--chunk", type=int, default=1 << 18, help="points per batch (bounds memory)")
    ap.add_argument("--npy")
    args = ap.parse_args()
    lo, hi = (float(v) for v in args.range.split(":"))
    row = {"x": 0, "y": 1, "theta": 2}[args.row]
    t0 = time.perf_counter()
    g = np.linspace(lo, hi, args.res)
    AI, AJ = np.meshgrid(g, g)  # [iy, ix]
    ai, aj = AI.ravel(), AJ.ravel()
    out = np.empty(ai.size)
    for s in range(0, ai.size, args.chunk):
        e = min(ai.size, s + args.chunk)
        if args.method == "closed":
            out[s:e] = closed(ai[s:e], aj[s:e], 1.0, row)
        else:
            with np.errstate(all="ignore"):
                out[s:e] = general(args.links, 0, 1, ai[s:e], aj[s:e], {}, 1.0, row)
    field = out.reshape(args.res, args.res)
    dt = time.perf_counter() - t0
    if args.npy:
        np.save(args.npy, field)
    print(f"{args.method} m={args.links} {args.res}^2: {dt:.3f} s, {ai.size / dt / 1e6:.3f} Mpts/s", file=sys.stderr)


if __name__ == "__main__":
    main()
