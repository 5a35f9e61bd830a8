#!/usr/bin/env python3
"""SciPy baseline for `snakephase simulate kinematic` .

The same problem as the Rust run: an m-link wheeled snake, alpha1 and alpha2
commanded (0.3 cos t + 0.4, 0.3 cos(t + pi/6) - 0.4), passive joints from a
+-0.4 zig-zag, state (x, y, theta, zeta_x, zeta_y, zeta_theta, passive...),
the general m x m constraint solve of eq 4 (row-normalised, numpy.linalg.solve)
in every right-hand side, solve_ivp RK45 with rtol 1e-8, atol 1e-10, the same
two terminal events (|det/det0| = 1e-3, |alpha_p| = pi - 1e-3), samples every
0.01 s, written as CSV.

    python3 bench/scipy_kinematic.py --links 8 --t-end 40 --csv out/scipy.csv
"""
import argparse
import math

import numpy as np
from scipy.integrate import solve_ivp

R = 1.0


def pfaffian(b):
    """omega_xi (m x 3) and omega_b (m x (m-1)) of eq 3 in link 1's frame."""
    m = len(b) + 1
    phi = np.concatenate(([0.0], np.cumsum(b)))
    u = np.stack((np.cos(phi), np.sin(phi)), axis=1)
    p = np.zeros((m, 2))
    q = np.zeros((m - 1, 2))
    for l in range(m - 1):
        q[l] = p[l] + 0.5 * R * u[l]
        p[l + 1] = q[l] + 0.5 * R * u[l + 1]
    w_xi = np.stack((-u[:, 1], u[:, 0], np.sum(u * p, axis=1)), axis=1)
    w_b = np.zeros((m, m - 1))
    for k in range(m):
        for l in range(k):
            w_b[k, l] = u[k] @ (p[k] - q[l])
    return w_xi, w_b


def simulate(m, t_end, dt_out=0.01):
    """The run: solve_ivp's solution and the CSV's table (t, x, y, theta, a1..)."""
    cmd = [0, 1]
    passive = list(range(2, m - 1))

    def commanded(t):
        ang = np.array([0.3 * math.cos(t) + 0.4, 0.3 * math.cos(t + math.pi / 6) - 0.4])
        rate = np.array([-0.3 * math.sin(t), -0.3 * math.sin(t + math.pi / 6)])
        return ang, rate

    def system(t, y):
        ang, rate = commanded(t)
        b = np.zeros(m - 1)
        b[cmd] = ang
        b[passive] = y[6:]
        w_xi, w_b = pfaffian(b)
        mat = np.hstack((w_xi, w_b[:, passive]))
        rhs = -w_b[:, cmd]
        s = 1.0 / np.linalg.norm(mat, axis=1)
        mat = mat * s[:, None]
        rhs = rhs * s[:, None]
        return mat, rhs, rate

    def f(t, y):
        mat, rhs, rate = system(t, y)
        x = np.linalg.solve(mat, rhs) @ rate
        xi = x[:3]
        c, s = math.cos(y[2]), math.sin(y[2])
        return np.concatenate(([c * xi[0] - s * xi[1], s * xi[0] + c * xi[1], xi[2]], xi, x[3:]))

    y0 = np.concatenate((np.zeros(6), [0.4 if k % 2 == 0 else -0.4 for k in range(len(passive))]))
    det0 = abs(np.linalg.det(system(0.0, y0)[0]))

    def singular(t, y):
        return abs(np.linalg.det(system(t, y)[0])) / det0 - 1e-3

    singular.terminal = True

    def lock(t, y):
        w = (y[6:] + math.pi) % (2 * math.pi) - math.pi
        return float(np.min(math.pi - np.abs(w))) - 1e-3 if len(w) else 1.0

    lock.terminal = True
    n = int(math.floor(t_end / dt_out * (1 + 1e-12)))
    t_eval = np.arange(n + 1) * dt_out
    if t_eval[-1] < t_end - 1e-9 * dt_out:
        t_eval = np.append(t_eval, t_end)
    t_eval[-1] = min(t_eval[-1], t_end)
    sol = solve_ivp(f, (0.0, t_end), y0, method="RK45", rtol=1e-8, atol=1e-10,
                    t_eval=t_eval, events=[singular, lock])
    ang = np.array([commanded(t)[0] for t in sol.t])
    out = np.column_stack((sol.t, sol.y[0], sol.y[1], sol.y[2], ang, sol.y[6:].T))
    return sol, out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--links", type=int, default=8)
    ap.add_argument("--t-end", type=float, default=40.0)
    ap.add_argument("--dt-out", type=float, default=0.01)
    ap.add_argument("--csv")
    a = ap.parse_args()
    m = a.links
    sol, out = simulate(m, a.t_end, a.dt_out)
    if a.csv:
        hdr = "t,x,y,theta," + ",".join(f"a{k + 1}" for k in range(m - 1))
        np.savetxt(a.csv, out, delimiter=",", header=hdr, comments="")
    print(f"status {sol.status} nfev {sol.nfev} t_last {sol.t[-1]} g_final {sol.y[:3, -1]}")


if __name__ == "__main__":
    main()
