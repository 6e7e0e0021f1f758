#!/usr/bin/env python3
"""Reference data for the seed's Table 5, iteration 1: a theta0 x force sweep.

Uses the machinery of tools/reference.py (scipy DOP853 at rtol 2.3e-14, terminal
stop events refined by Newton on true integrator steps, exact max |xdot| over
start / end / restart points / roots of xdd) on the grid

  nonlinear model, stop rule "handlebar", beta = 0.01 rad, default vehicle,
  theta0 = 0.10, 0.11, ..., 0.30 rad (outer loop, 21 values),
  F = 250, 255, ..., 310 N step at t0 = 0 (inner loop, 13 values),
  t_end = 30 s, x0 = xdot0 = thetadot0 = 0          -> 273 variants.

A variant is feasible when max_speed_v <= 20/3.6 m/s (20 km/h).  `best` is the
feasible variant with the largest final x (earliest index on ties).  `margin` is
|max_speed_v - 20/3.6| for each variant, so a test can skip feasibility flags
that are too close to call.  Every variant is also run at --check-rtol and the
largest relative difference of (t, x, max_speed_v) is stored as `est_error`.

Writes tests/data/reference_table5_iter1.json (sorted keys, floats via repr).
Usage:  pip install scipy numpy mpmath && python3 tools/reference_sweep.py
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import reference as ref  # noqa: E402  (tools/reference.py)
import scipy  # noqa: E402

LIMIT = 20.0 / 3.6  # m/s
BETA = 0.01
THETA0S = [round(0.10 + 0.01 * i, 2) for i in range(21)]
FORCES = [250.0 + 5.0 * j for j in range(13)]
KEYS = ("t", "x", "max_speed_v")


def build_variants():
    return [ref.case(f"table5_iter1-theta0_{th:g}-step{f:g}", "nonlinear", ref.step(f), "handlebar",
                     BETA, th, t_end=30.0, vehicle=ref.DEFAULT_VEHICLE)
            for th in THETA0S for f in FORCES]  # theta0 outer, force inner


def rel(p, q):
    if p["reason"] != q["reason"]:
        raise RuntimeError(f"stop reason differs between tolerances: {p['reason']} vs {q['reason']}")
    return max(abs(p[k] - q[k]) / max(abs(p[k]), abs(q[k])) if p[k] != q[k] else 0.0 for k in KEYS)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rtol", type=float, default=2.3e-14)
    ap.add_argument("--atol", type=float, default=1e-15)
    ap.add_argument("--check-rtol", type=float, default=1e-13)
    ap.add_argument("--out", default=os.path.join(ref.ROOT, "tests", "data", "reference_table5_iter1.json"))
    args = ap.parse_args()

    assert len(THETA0S) == 21 and THETA0S[0] == 0.1 and THETA0S[-1] == 0.3
    variants = []
    for i, c in enumerate(build_variants()):
        e = ref.simulate(c, args.rtol, args.atol)
        est = rel(e, ref.simulate(c, args.check_rtol, args.atol))
        v = dict(index=i, theta0=c["theta0"], force=c["input"]["value"], reason=e["reason"],
                 t=e["t"], x=e["x"], max_speed_v=e["max_speed_v"], feasible=e["max_speed_v"] <= LIMIT,
                 margin=abs(e["max_speed_v"] - LIMIT), est_error=est)
        variants.append(v)
        print(f"{i:3d} theta0={v['theta0']:.2f} F={v['force']:5.1f} {v['reason']:13s} t={v['t']:<18.14g}"
              f" x={v['x']:<18.14g} vmax={v['max_speed_v']:.14g} {'ok ' if v['feasible'] else 'OVER'}"
              f" est={est:.1e}", file=sys.stderr)

    feas = [v for v in variants if v["feasible"]]
    b = max(feas, key=lambda v: (v["x"], -v["index"]))  # largest x, earliest index on ties
    best = {k: b[k] for k in ("index", "theta0", "force", "x", "max_speed_v")}
    runner = max((v for v in feas if v is not b), key=lambda v: v["x"])
    tight = min(variants, key=lambda v: v["margin"])
    summary = dict(count=len(variants), feasible=len(feas), min_margin=tight["margin"],
                   min_margin_index=tight["index"], max_est_error=max(v["est_error"] for v in variants),
                   best_x_gap_to_next=b["x"] - runner["x"])
    print(f"{len(variants)} variants, {len(feas)} feasible; best #{b['index']} theta0={b['theta0']}"
          f" F={b['force']} x={b['x']!r} vmax={b['max_speed_v']!r}; min margin {tight['margin']:.3e}"
          f" (#{tight['index']}); max est_error {summary['max_est_error']:.2e}", file=sys.stderr)
    ref.write_json(args.out, dict(
        generator="tools/reference_sweep.py", scipy=scipy.__version__, method="DOP853",
        rtol=args.rtol, atol=args.atol, check_rtol=args.check_rtol, limit=LIMIT,
        grid=dict(model="nonlinear", stop="handlebar", beta=BETA, t_end=30.0, input="step at t0 = 0",
                  vehicle=ref.DEFAULT_VEHICLE, x0=0.0, xdot0=0.0, thetadot0=0.0,
                  theta0=THETA0S, force=FORCES, order="theta0 outer, force inner"),
        variants=variants, best=best, summary=summary))


if __name__ == "__main__":
    main()
