#!/usr/bin/env python3
"""Cross-check tests/data/reference_runs.json with an arbitrary-precision Taylor integrator.

Independent of scipy: each case is re-integrated with mpmath.odefun (Taylor series,
--dps digits), events are bracketed on a fine grid and solved with mpmath.findroot,
and the stop time/state and max speed are compared with the stored `expected` values.
Slow (seconds per case).  Usage:  python3 tools/reference_check.py [--jobs N] [NAME ...]
"""
import argparse
import json
import multiprocessing
import os
import sys

import mpmath as mp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import reference  # noqa: E402  (reuses only the input -> segments compilation)

GRID = 400  # event-bracketing points per segment


def truth(c, dps):
    mp.mp.dps = dps
    v = {k: mp.mpf(repr(x)) for k, x in c["vehicle"].items()}
    A = v["base_mass"] + v["wheel_inertia"] / v["wheel_radius"] ** 2 + v["user_mass"]
    B, C, g = v["user_mass"] * v["com_distance"], v["user_inertia"] + v["user_mass"] * v["com_distance"] ** 2, v["gravity"]
    beta, lin = mp.mpf(repr(c["beta"])), c["model"] == "linear"
    off = beta if c["stop"] == "handlebar" else 0
    xmax = None if c["x_max"] is None else mp.mpf(repr(c["x_max"]))
    y = [mp.mpf(repr(c[k])) for k in ("x0", "xdot0", "theta0", "thetadot0")]
    cand = [(mp.mpf(0), abs(y[1]))]
    for a, b, f0, sl in reference.segments(c["input"], c["t_end"]):
        a, b, f0, sl = (mp.mpf(repr(z)) for z in (a, b, f0, sl))

        def acc(t, Y):
            phi = Y[2] + beta
            if lin:
                bc, r1, r2 = B, f0 + sl * (t - a), B * g * phi
            else:
                bc, r1, r2 = B * mp.cos(phi), f0 + sl * (t - a) + B * mp.sin(phi) * Y[3] ** 2, B * g * mp.sin(phi)
            d = A * C - bc * bc
            return (C * r1 - bc * r2) / d, (A * r2 - bc * r1) / d

        sol = mp.odefun(lambda t, Y: [Y[1], acc(t, Y)[0], Y[3], acc(t, Y)[1]], a, y)
        stops = [("fell_forward", lambda t: sol(t)[2] + off - mp.pi / 2, 1),
                 ("fell_backward", lambda t: sol(t)[2] + off + mp.pi / 2, -1)]
        if xmax is not None:
            stops.append(("x_max", lambda t: sol(t)[0] - xmax, 1))
        xdd = lambda t: acc(t, sol(t))[0]
        t_prev = a
        gp = [s[1](a) for s in stops] + [xdd(a)]
        for i in range(1, GRID + 1):
            t = a + (b - a) * i / GRID
            gn = [s[1](t) for s in stops] + [xdd(t)]
            if gp[-1] * gn[-1] < 0:
                tr = mp.findroot(xdd, (t_prev, t), solver="anderson")
                cand.append((tr, abs(sol(tr)[1])))
            for (reason, fn, direction), p, q in zip(stops, gp, gn):
                if (direction > 0 and p < 0 <= q) or (direction < 0 and p > 0 >= q):
                    te = mp.findroot(fn, (t_prev, t), solver="anderson")
                    ye = sol(te)
                    cand = [cc for cc in cand if cc[0] <= te] + [(te, abs(ye[1]))]
                    return reason, te, ye, max(cand, key=lambda cc: cc[1])
            t_prev, gp = t, gn
        y = sol(b)
        cand.append((b, abs(y[1])))
    return "t_end", b, y, max(cand, key=lambda cc: cc[1])


def check(args):
    c, dps = args
    reason, t, y, best = truth(c, dps)
    ref = dict(t=t, x=y[0], xdot=y[1], theta=y[2], thetadot=y[3], max_speed_v=best[1], max_speed_t=best[0])
    e = c["expected"]
    rel = {k: float(abs(ref[k] - e[k]) / max(abs(ref[k]), mp.mpf(1e-300))) for k in ref}
    return c["name"], reason == e["reason"], rel


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("names", nargs="*")
    ap.add_argument("--dps", type=int, default=25)
    ap.add_argument("--jobs", type=int, default=os.cpu_count())
    ap.add_argument("--file", default=os.path.join(reference.ROOT, "tests", "data", "reference_runs.json"))
    args = ap.parse_args()
    cases = [c for c in json.load(open(args.file))["cases"] if not args.names or c["name"] in args.names]
    worst, bad = 0.0, 0
    with multiprocessing.Pool(args.jobs) as pool:
        for name, same, rel in pool.imap(check, [(c, args.dps) for c in cases]):
            k = max(rel, key=rel.get)
            worst, bad = max(worst, rel[k]), bad + (not same)
            print(f"{name:50s} {'ok' if same else 'REASON DIFFERS'} max rel {rel[k]:.2e} ({k})", flush=True)
    print(f"{len(cases)} cases, worst relative deviation {worst:.3e}, reason mismatches {bad}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
