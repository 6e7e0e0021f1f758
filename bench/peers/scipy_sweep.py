#!/usr/bin/env python3
"""Peer benchmark: the Table 5 iteration-1 sweep as a scipy user would write it today.

Nonlinear cart/inverted-pendulum (Segway) model, default vehicle, beta = 0.01 rad,
step force at t = 0, t_end = 30 s, stop when |theta + beta| reaches pi/2 (either
side, terminal), max |xdot| taken at the roots of xdd (non-terminal event), the
start and the end.  Grid: theta0 = 0.10..0.30 step 0.01 (outer) x F = 250..310 N
step 5 (inner) = 273 variants, integrated serially with
solve_ivp(method="RK45", rtol=1e-6, atol=1e-9).

Standalone on purpose (imports nothing from this repository).  Prints the median
wall time of the whole sweep over --reps repetitions (time.perf_counter) and the
best feasible variant (largest final x with max speed <= 20 km/h).

Usage:  pip install scipy numpy && python3 bench/peers/scipy_sweep.py [--reps 5]
"""
import argparse
import math
import statistics
import time

import scipy
from scipy.integrate import solve_ivp

M, MU, R, IW, IU, L, G = 35.0, 61.0, 0.127, 2.0e-6, 20.0, 1.0, 9.81  # default vehicle
A = M + IW / R ** 2 + MU
B = MU * L
C = IU + MU * L ** 2
BETA = 0.01
T_END = 30.0
LIMIT = 20.0 / 3.6  # 20 km/h in m/s
THETA0S = [round(0.10 + 0.01 * i, 2) for i in range(21)]
FORCES = [250.0 + 5.0 * j for j in range(13)]


def accel(y, f):
    """[xdd, thdd] from the 2x2 mass-matrix system (Cramer's rule)."""
    phi = y[2] + BETA
    s, c = math.sin(phi), math.cos(phi)
    bc = B * c
    r1 = f + B * s * y[3] ** 2
    r2 = B * G * s
    det = A * C - bc * bc
    return (C * r1 - bc * r2) / det, (A * r2 - bc * r1) / det


def rhs(t, y, f):
    xdd, thdd = accel(y, f)
    return [y[1], xdd, y[3], thdd]


def fell_forward(t, y, f):
    return y[2] + BETA - math.pi / 2


def fell_backward(t, y, f):
    return y[2] + BETA + math.pi / 2


def xdd_zero(t, y, f):
    return accel(y, f)[0]


fell_forward.terminal, fell_forward.direction = True, 1
fell_backward.terminal, fell_backward.direction = True, -1


def run(theta0, f):
    sol = solve_ivp(rhs, (0.0, T_END), [0.0, 0.0, theta0, 0.0], method="RK45", rtol=1e-6, atol=1e-9,
                    events=[fell_forward, fell_backward, xdd_zero], args=(f,))
    if not sol.success:
        raise RuntimeError(sol.message)
    vmax = max(abs(sol.y[1, 0]), abs(sol.y[1, -1]), *(abs(ye[1]) for ye in sol.y_events[2]))
    reason = "fell_forward" if len(sol.t_events[0]) else "fell_backward" if len(sol.t_events[1]) else "t_end"
    return dict(theta0=theta0, force=f, reason=reason, t=sol.t[-1], x=sol.y[0, -1], max_speed_v=vmax)


def sweep():
    return [run(th, f) for th in THETA0S for f in FORCES]  # theta0 outer, force inner


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reps", type=int, default=5)
    args = ap.parse_args()
    times, res = [], None
    for _ in range(args.reps):
        t0 = time.perf_counter()
        res = sweep()
        times.append((time.perf_counter() - t0) * 1e3)
    feas = [(i, v) for i, v in enumerate(res) if v["max_speed_v"] <= LIMIT]
    i, b = max(feas, key=lambda p: (p[1]["x"], -p[0]))
    print(f"scipy RK45 {len(res)} variants: {statistics.median(times):.1f} ms (median of {args.reps})")
    print(f"scipy best feasible: #{i} theta0={b['theta0']:.2f} F={b['force']:g} N x={b['x']:.6f} m"
          f" max_speed={b['max_speed_v']:.6f} m/s ({len(feas)} of {len(res)} feasible; scipy {scipy.__version__})")


if __name__ == "__main__":
    main()
