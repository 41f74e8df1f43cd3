"""SciPy's solve_ivp (DOP853) on the same drum model as benches/model.rs.

Usage: python3 scipy_model.py DURATION FS RTOL OUT.f64
The exact planar model of docs/model.md §3 with Table I, gravity on, A = B = 0,
the tub counterclockwise from rest at t = 0. Writes y, z, alpha at the
sample times (float64, row-major, 3 per sample) and prints the seconds the
solve took (best of 2) as JSON.
"""
import json
import math
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

duration, fs, rtol, out = float(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
M, I, abar, N, m_u, k, c = 23.4, 0.1416, 0.23, 1053.0, 0.5, 3297.3, 55.32
V1, H1, V2, H2, d1, d2, d3, d4, tau = 0.2, 0.06, 0.24, 0.05, 0.3018, 0.3202, 0.4348, 0.2468, 1.8
g = 9.81
P = np.array([[-d1, d2], [d1, d2], [d4, -d3], [-d4, -d3]])
PA = np.array([[H1, -V1], [-H1, -V1], [-H2, V2], [H2, V2]])
R0 = P + PA
L0 = np.hypot(PA[:, 0], PA[:, 1])
uz = PA[:, 1] / L0
T0 = M * g / (-(uz[0] + uz[1]))
pre = np.array([T0, T0, 0.0, 0.0])
spring = np.array([True, True, False, False])
W = 2 * math.pi * N / 60


def rhs(t, x):
    y, z, al, yd, zd, ald = x
    ca, sa = math.cos(al), math.sin(al)
    rr = np.column_stack((ca * R0[:, 0] - sa * R0[:, 1], sa * R0[:, 0] + ca * R0[:, 1]))
    e = np.column_stack((y + rr[:, 0] - P[:, 0], z + rr[:, 1] - P[:, 1]))
    l = np.hypot(e[:, 0], e[:, 1])
    u = e / l[:, None]
    ad = np.column_stack((yd - ald * rr[:, 1], zd + ald * rr[:, 0]))
    ld = (u * ad).sum(axis=1)
    T = np.where(spring, k * (l - L0) + pre, c * ld)
    F = -T[:, None] * u
    tq = (rr[:, 0] * F[:, 1] - rr[:, 1] * F[:, 0]).sum()
    ex = math.exp(-t / tau)
    p = W * (t - tau * (1 - ex))
    pd = W * (1 - ex)
    pdd = W / tau * ex
    fy = m_u * abar * (pd * pd * math.cos(p) + pdd * math.sin(p))
    fz = m_u * abar * (pd * pd * math.sin(p) - pdd * math.cos(p))
    return [yd, zd, ald, (F[:, 0].sum() + fy) / M, (F[:, 1].sum() + fz - M * g) / M, tq / I]


times = np.arange(int(round(duration * fs)) + 1) / fs
best = float("inf")
for _ in range(2):
    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, times[-1]), np.zeros(6), method="DOP853", rtol=rtol, atol=rtol * 1e-3, t_eval=times)
    best = min(best, time.perf_counter() - t0)
np.ascontiguousarray(sol.y[:3].T).astype("<f8").tofile(out)
print(json.dumps({"seconds": best, "nfev": int(sol.nfev)}))
