#!/usr/bin/env python3
"""Peer benchmark: the Table 5 iteration-1 sweep in a numba-compiled Dormand-Prince 5(4),
the fastest a Python user gets without leaving Python.

The same problem as scipy_sweep.py: seed eq. A-B on the default vehicle, beta = 0.01 rad,
step force at t = 0, t_end = 30 s, stop when |theta + beta| reaches pi/2 (the handlebar
rule; rising at +pi/2, falling at -pi/2, terminal), max |xdot| over the start, the end and
the roots of xdd (a non-terminal event). Grid: theta0 = 0.10..0.30 step 0.01 (outer) x
F = 250..310 N step 5 (inner) = 273 variants, rtol = 1e-6, atol = 1e-9.

The integrator is dicycle's algorithm written in numba: the Dormand-Prince 5(4) tableau,
Hairer's initial step (hinit), Hairer's PI step control (beta = 0.04, safety 0.9, factors
0.2..10), the RMS error norm with scale atol + rtol*max(|y|, |y_new|), Shampine's
4th-order dense output, and events located by a sign change at the step ends refined by
the Illinois method on the dense output (scipy's approach; dicycle also finds a root pair
inside one step). The variants run in a numba prange on --threads threads.

Standalone on purpose (imports nothing from this repository). Prints the median wall time
of the whole sweep over --reps repetitions (time.perf_counter, after a warm-up that
compiles) and the best feasible variant (largest final x with max speed <= 20 km/h).

Usage:  pip install numba numpy && python3 bench/peers/numba_sweep.py [--threads 1] [--reps 200]
"""
import argparse
import math
import statistics
import time

import numba
import numpy as np
from numba import njit, prange

M, MU, R, IW, IU, L, G = 35.0, 61.0, 0.127, 2.0e-6, 20.0, 1.0, 9.81  # default vehicle
A = M + IW / R ** 2 + MU
B = MU * L
C = IU + MU * L ** 2
BETA = 0.01
T_END = 30.0
RTOL, ATOL = 1e-6, 1e-9
LIMIT = 20.0 / 3.6  # 20 km/h in m/s
THETA0S = np.array([round(0.10 + 0.01 * i, 2) for i in range(21)])
FORCES = np.array([250.0 + 5.0 * j for j in range(13)])

# Dormand-Prince 5(4): nodes, stages, weights, error weights (b - b*), dense output
# (Shampine; scipy's RK45.P).
CC = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
AA = np.array([
    [0, 0, 0, 0, 0, 0, 0],
    [1 / 5, 0, 0, 0, 0, 0, 0],
    [3 / 40, 9 / 40, 0, 0, 0, 0, 0],
    [44 / 45, -56 / 15, 32 / 9, 0, 0, 0, 0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0, 0, 0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0, 0],
    [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0],
])
BB = AA[6].copy()
EE = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
PP = np.array([
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
])


@njit(inline="always", cache=True)
def rhs(y, f, out):
    phi = y[2] + BETA
    s, c = math.sin(phi), math.cos(phi)
    bc = B * c
    r1 = f + B * s * y[3] * y[3]
    r2 = B * G * s
    inv = 1.0 / (A * C - bc * bc)
    out[0] = y[1]
    out[1] = (C * r1 - bc * r2) * inv
    out[2] = y[3]
    out[3] = (A * r2 - bc * r1) * inv


@njit(inline="always", cache=True)
def dense(y0, k, h, s, out):
    """State at the fraction s of the step (Shampine's dense output)."""
    for i in range(4):
        acc = 0.0
        for j in range(7):
            w = 0.0
            sp = s
            for m in range(4):
                w += PP[j, m] * sp
                sp *= s
            acc += k[j, i] * w
        out[i] = y0[i] + h * acc


@njit(inline="always", cache=True)
def event_g(which, y, f, tmp):
    if which == 0:
        return y[2] + BETA - math.pi / 2
    if which == 1:
        return y[2] + BETA + math.pi / 2
    rhs(y, f, tmp)
    return tmp[1]


@njit(cache=True)
def locate(which, y0, k, h, f, g0, g1, ys, tmp):
    """Illinois (regula falsi) on the dense output: the fraction s of the root."""
    a, b, ga, gb = 0.0, 1.0, g0, g1
    side = 0
    s = 1.0
    for _ in range(60):
        s = (a * gb - b * ga) / (gb - ga)
        dense(y0, k, h, s, ys)
        gs = event_g(which, ys, f, tmp)
        if gs == 0.0 or abs(b - a) < 1e-15:
            break
        if (gs > 0.0) == (gb > 0.0):
            b, gb = s, gs
            if side == -1:
                ga *= 0.5
            side = -1
        else:
            a, ga = s, gs
            if side == 1:
                gb *= 0.5
            side = 1
    return s


@njit(cache=True)
def rms_sq(v, sk):
    acc = 0.0
    for i in range(4):
        acc += (v[i] / sk[i]) ** 2
    return acc / 4.0


@njit(cache=True)
def hinit(y, fy, f, tmp):
    sk = np.empty(4)
    for i in range(4):
        sk[i] = ATOL + RTOL * abs(y[i])
    d0 = math.sqrt(rms_sq(y, sk))
    d1 = math.sqrt(rms_sq(fy, sk))
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    y1 = y + h0 * fy
    rhs(y1, f, tmp)
    d2 = math.sqrt(rms_sq(tmp - fy, sk)) / h0
    dm = max(d1, d2)
    h1 = max(1e-6, h0 * 1e-3) if dm <= 1e-15 else (0.01 / dm) ** 0.2
    return min(100.0 * h0, h1)


@njit(cache=True)
def run(theta0, f):
    """(reason 0 t_end / 1 forward / 2 backward, t, x, max |xdot|, rhs evaluations)."""
    y = np.array([0.0, 0.0, theta0, 0.0])
    k = np.zeros((7, 4))
    ys, ynew, tmp, ys2 = np.empty(4), np.empty(4), np.empty(4), np.empty(4)
    rhs(y, f, k[0])
    nfev = 2
    h = hinit(y, k[0], f, tmp)
    t = 0.0
    vmax = abs(y[1])
    g_old = np.empty(3)
    g_new = np.empty(3)
    for e in range(3):
        g_old[e] = event_g(e, y, f, tmp)
    nfev += 1
    facold = 1e-4
    rejected = False
    while True:
        if t + h >= T_END:
            h = T_END - t
        for s in range(1, 7):
            for i in range(4):
                acc = y[i]
                for j in range(s):
                    acc += h * AA[s, j] * k[j, i]
                ys[i] = acc
            rhs(ys, f, k[s])
        nfev += 6
        for i in range(4):
            ynew[i] = ys[i]  # stage 6 is y_new (FSAL)
        err = 0.0
        for i in range(4):
            sk = ATOL + RTOL * max(abs(y[i]), abs(ynew[i]))
            e = 0.0
            for j in range(7):
                e += EE[j] * k[j, i]
            err += (h * e / sk) ** 2
        err = math.sqrt(err / 4.0)
        if err > 1.0:
            h *= max(0.2, 0.9 * err ** -0.2)
            rejected = True
            continue
        # PI control (Hairer's DOPRI5, beta = 0.04).
        fac = 0.9 * err ** -(0.2 - 0.75 * 0.04) * facold ** 0.04 if err > 0 else 10.0
        fac = min(10.0, max(0.2, fac))
        if rejected:
            fac = min(fac, 1.0)
        facold = max(err, 1e-4)
        rejected = False
        # Events on the accepted step [t, t + h].
        g_new[0] = ynew[2] + BETA - math.pi / 2
        g_new[1] = ynew[2] + BETA + math.pi / 2
        g_new[2] = k[6, 1]
        if g_old[2] != 0.0 and (g_old[2] > 0.0) != (g_new[2] > 0.0):
            sr = locate(2, y, k, h, f, g_old[2], g_new[2], ys2, tmp)
            dense(y, k, h, sr, ys2)
            vmax = max(vmax, abs(ys2[1]))
        fwd = g_old[0] < 0.0 and g_new[0] >= 0.0
        bwd = g_old[1] > 0.0 and g_new[1] <= 0.0
        if fwd or bwd:
            which = 0 if fwd else 1
            sr = locate(which, y, k, h, f, g_old[which], g_new[which], ys2, tmp)
            dense(y, k, h, sr, ys2)
            return 1 if fwd else 2, t + sr * h, ys2[0], max(vmax, abs(ys2[1])), nfev
        t += h
        for i in range(4):
            y[i] = ynew[i]
            k[0, i] = k[6, i]
        for e in range(3):
            g_old[e] = g_new[e]
        vmax = max(vmax, abs(y[1]))
        if t >= T_END:
            return 0, t, y[0], vmax, nfev
        h *= fac


@njit(parallel=True, cache=True)
def sweep(theta0s, forces):
    n = theta0s.size * forces.size
    out = np.empty((n, 5))
    for v in prange(n):
        reason, t, x, vmax, nfev = run(theta0s[v // forces.size], forces[v % forces.size])
        out[v, 0], out[v, 1], out[v, 2], out[v, 3], out[v, 4] = reason, t, x, vmax, nfev
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--reps", type=int, default=200)
    args = ap.parse_args()
    numba.set_num_threads(args.threads)
    res = sweep(THETA0S, FORCES)  # compiles
    times = []
    for _ in range(args.reps):
        t0 = time.perf_counter()
        res = sweep(THETA0S, FORCES)
        times.append((time.perf_counter() - t0) * 1e3)
    n = len(res)
    feas = [i for i in range(n) if res[i, 3] <= LIMIT]
    i = max(feas, key=lambda j: (res[j, 2], -j))
    threads = "thread" if args.threads == 1 else "threads"
    print(f"numba DP5 {n} variants, {args.threads} {threads}: {statistics.median(times):.3f} ms"
          f" (median of {args.reps})")
    print(f"numba best feasible: #{i} theta0={THETA0S[i // 13]:.2f} F={FORCES[i % 13]:g} N"
          f" x={res[i, 2]:.6f} m max_speed={res[i, 3]:.6f} m/s ({len(feas)} of {n} feasible;"
          f" {int(res[:, 4].sum())} rhs evaluations; numba {numba.__version__})")


if __name__ == "__main__":
    main()
