#!/usr/bin/env python3
"""SciPy baseline for the Fig 13 dynamic run (4 links, a1 = 0.3 cos 0.5t, every
parameter 1, t = 0..80 s): solve_ivp RK45 at rtol 1e-8, atol 1e-10 driving a
NumPy right-hand side equivalent to src/model/dynamics.rs (mass matrix from
link/joint Jacobians, constraint forces by multipliers through the Schur
complement, Baumgarte rate 10/s, commanded joint prescribed), sampled every
0.01 s and written as CSV like `snakephase simulate dynamic --csv`.

Usage: python3 bench/scipy_dynamic.py OUT.csv [--links M] [--t-end T]
"""
import sys

import numpy as np
from scipy.integrate import solve_ivp

M_LINK = M_JOINT = INERTIA = 1.0
R = 1.0
BETA = 10.0


def perp(v):
    return np.array([-v[1], v[0]])


def pfaffian(b):
    """omega_xi (m x 3) and omega_b (m x (m-1)) of eq 3, body frame of link 1."""
    m = len(b) + 1
    phi, p = 0.0, np.zeros(2)
    u = np.array([1.0, 0.0])
    dirs, cents, joints = [u], [p], []
    for a in b:
        q = p + 0.5 * R * u
        joints.append(q)
        phi += a
        u = np.array([np.cos(phi), np.sin(phi)])
        p = q + 0.5 * R * u
        dirs.append(u)
        cents.append(p)
    wxi = np.array([[-d[1], d[0], d @ c] for d, c in zip(dirs, cents)])
    wb = np.zeros((m, m - 1))
    for k in range(m):
        for l in range(k):
            wb[k, l] = dirs[k] @ (cents[k] - joints[l])
    return wxi, wb


def dynamics_terms(q, qd):
    m = len(q) - 2
    n = m + 2
    half = 0.5 * R
    mass = np.zeros((n, n))
    cor = np.zeros(n)
    wdq = np.zeros(m)
    r0 = q[:2]
    psi, psid = q[2], qd[2]
    p, a0 = r0.copy(), np.zeros(2)
    joints = []

    def jac_of(pt):
        j = np.zeros((2, n))
        j[0, 0] = 1.0
        j[1, 1] = 1.0
        j[:, 2] = perp(pt - r0)
        for l, qj in enumerate(joints):
            j[:, 3 + l] = perp(pt - qj)
        return j

    for k in range(m):
        u = np.array([np.cos(psi), np.sin(psi)])
        if k > 0:
            p = p + half * u
            a0 = a0 - half * psid * psid * u
        j = jac_of(p)
        mass += M_LINK * j.T @ j
        cor += M_LINK * j.T @ a0
        mass[2:3 + k, 2:3 + k] += INERTIA
        vel = j @ qd
        wdq[k] = -psid * (u @ vel) + perp(u) @ a0
        if k + 1 < m:
            p = p + half * u
            a0 = a0 - half * psid * psid * u
            j = jac_of(p)
            mass += M_JOINT * j.T @ j
            cor += M_JOINT * j.T @ a0
            joints.append(p.copy())
            psi += q[3 + k]
            psid += qd[3 + k]
    return mass, cor, wdq


def constraint_matrix(q):
    wxi, wb = pfaffian(q[3:])
    s, c = np.sin(q[2]), np.cos(q[2])
    w = np.zeros((len(wxi), len(q)))
    w[:, 0] = wxi[:, 0] * c - wxi[:, 1] * s
    w[:, 1] = wxi[:, 0] * s + wxi[:, 1] * c
    w[:, 2] = wxi[:, 2]
    w[:, 3:] = wb
    return w


def make_rhs(m, spring, damping):
    n = m + 2
    cc = 3
    free = [i for i in range(n) if i != cc]

    def rhs(t, y):
        nf = n - 1
        q = np.empty(n)
        qd = np.empty(n)
        q[free] = y[:nf]
        qd[free] = y[nf:]
        q[cc] = 0.3 * np.cos(0.5 * t)
        qd[cc] = -0.15 * np.sin(0.5 * t)
        acc = -0.075 * np.cos(0.5 * t)
        mass, cor, wdq = dynamics_terms(q, qd)
        w = constraint_matrix(q)
        h = -cor[free] - mass[free, cc] * acc
        h[3:] -= spring[1:] * q[4:] + damping[1:] * qd[4:]
        # free coords: x, y, theta, a2.. -> spring/damping of a2.. only
        r = -wdq - w[:, cc] * acc - BETA * (w @ qd)
        mff = mass[np.ix_(free, free)]
        wf = w[:, free]
        chol = np.linalg.cholesky(mff)
        minv_wt = np.linalg.solve(chol.T, np.linalg.solve(chol, wf.T))
        minv_h = np.linalg.solve(chol.T, np.linalg.solve(chol, h))
        g = wf @ minv_wt
        lam = np.linalg.solve(g, r - wf @ minv_h)
        qdd = minv_h + minv_wt @ lam
        return np.concatenate([y[nf:], qdd])

    return rhs


def main():
    args = sys.argv[1:]
    if not args:
        print(__doc__)
        return 2
    out = args[0]
    m = int(args[args.index("--links") + 1]) if "--links" in args else 4
    t_end = float(args[args.index("--t-end") + 1]) if "--t-end" in args else 80.0
    spring = np.ones(m - 1)
    damping = np.ones(m - 1)
    rhs = make_rhs(m, spring, damping)
    nf = m + 1
    y0 = np.zeros(2 * nf)  # a1(0) = 0.3, rate 0: the impulsive start is at rest
    t_eval = np.linspace(0.0, t_end, int(round(t_end / 0.01)) + 1)
    sol = solve_ivp(rhs, (0.0, t_end), y0, method="RK45", rtol=1e-8, atol=1e-10, t_eval=t_eval)
    if not sol.success:
        print(sol.message, file=sys.stderr)
        return 1
    t = sol.t
    y = sol.y
    a1 = 0.3 * np.cos(0.5 * t)
    da1 = -0.15 * np.sin(0.5 * t)
    cols = [t, y[0], y[1], y[2], a1] + [y[3 + k] for k in range(m - 2)]
    cols += [da1] + [y[nf + 3 + k] for k in range(m - 2)]
    header = "t,x,y,theta," + ",".join(f"a{k}" for k in range(1, m)) + "," + ",".join(f"da{k}" for k in range(1, m))
    np.savetxt(out, np.column_stack(cols), delimiter=",", header=header, comments="")
    print(f"nfev {sol.nfev}, final x {y[0, -1]:.10f} y {y[1, -1]:.10f} theta {y[2, -1]:.10f}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
