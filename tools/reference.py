#!/usr/bin/env python3
"""Independent reference-data generator for the dicycle (Segway) simulator.

Integrates the linear and nonlinear cart/inverted-pendulum model with scipy's
DOP853 at (nearly) its tightest tolerance and writes the results as JSON that
the Rust test-suite compares against:

  tests/data/reference_runs.json       stop reason/time/state and max speed
  tests/data/reference_linearize.json  state-space matrices, eigenvalues, trim

State y = [x, xdot, theta, thetadot] (SI units, radians), phi = theta + beta.
  A = M + Iw/R^2 + Mu,  B = Mu*L,  C = Iu + Mu*L^2
  nonlinear: A xdd + B cos(phi) thdd - B sin(phi) thd^2 = F(t)
             C thdd + B cos(phi) xdd - B g sin(phi)      = 0
  linear:    A xdd + B thdd = F(t),   C thdd + B xdd - B g phi = 0

The input force is compiled to pieces F = f0 + slope*(t - start); the
integrator is restarted at every piece boundary so no step straddles a
discontinuity or corner.  Every case is run twice (--rtol and --check-rtol)
and the largest relative difference of its outputs is stored as `est_error`.

Usage:  pip install scipy numpy mpmath && python3 tools/reference.py
"""
import argparse
import json
import math
import os
import sys

import mpmath
import numpy as np
import scipy
from scipy.integrate import solve_ivp

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEG5 = 5.0 * math.pi / 180.0
HALF_PI = math.pi / 2.0
EPS = np.finfo(float).eps
DEFAULT_VEHICLE = dict(base_mass=35.0, user_mass=61.0, wheel_radius=0.127, wheel_inertia=2.0e-6,
                       user_inertia=20.0, com_distance=1.0, gravity=9.81)
MODIFIED_VEHICLE = dict(DEFAULT_VEHICLE, user_mass=80.0, com_distance=1.1, user_inertia=25.0,
                        wheel_inertia=0.24, base_mass=40.0)
OUTPUTS = ("t", "x", "xdot", "theta", "thetadot", "max_speed_v", "max_speed_t")


def constants(v):
    a = v["base_mass"] + v["wheel_inertia"] / v["wheel_radius"] ** 2 + v["user_mass"]
    return a, v["user_mass"] * v["com_distance"], v["user_inertia"] + v["user_mass"] * v["com_distance"] ** 2


def force_pieces(inp):
    """Input -> list of (start, f0, slope); piece i is valid on [start_i, start_{i+1})."""
    k = inp["kind"]
    if k == "step":
        return [(-math.inf, 0.0, 0.0), (inp["t0"], inp["value"], 0.0)]
    if k == "ramp":
        return [(-math.inf, inp["initial"], 0.0), (inp["t0"], inp["initial"], inp["slope"])]
    if k == "pulse":
        return [(-math.inf, 0.0, 0.0), (inp["t0"], inp["value"], 0.0),
                (inp["t0"] + inp["duration"], 0.0, 0.0)]
    if k == "table":
        p = inp["points"]
        out = [(-math.inf, p[0][1], 0.0)]
        for (ta, fa), (tb, fb) in zip(p, p[1:]):
            out.append((ta, fa, (fb - fa) / (tb - ta)))
        return out + [(p[-1][0], p[-1][1], 0.0)]
    raise ValueError(k)


def segments(inp, t_end):
    """Integration segments (a, b, f0, slope) covering [0, t_end]."""
    pcs = force_pieces(inp)
    out = []
    for i, (start, f0, slope) in enumerate(pcs):
        stop = pcs[i + 1][0] if i + 1 < len(pcs) else math.inf
        a, b = max(start, 0.0), min(stop, t_end)
        if a < b:  # shift the reference point of the linear piece to a
            out.append((a, b, f0 + slope * (a - start) if slope else f0, slope))
    return out


def make_rhs(case, f0, slope, a):
    A, B, C = constants(case["vehicle"])
    g, beta, lin = case["vehicle"]["gravity"], case["beta"], case["model"] == "linear"

    def accel(t, y):
        """Solve the 2x2 mass-matrix system [[A, Bc], [Bc, C]] [xdd, thdd] = r (Cramer)."""
        phi = y[2] + beta
        if lin:
            bc, r1, r2 = B, f0 + slope * (t - a), B * g * phi
        else:
            s, c = math.sin(phi), math.cos(phi)
            bc, r1, r2 = B * c, f0 + slope * (t - a) + B * s * y[3] ** 2, B * g * s
        det = A * C - bc * bc
        return (C * r1 - bc * r2) / det, (A * r2 - bc * r1) / det

    def rhs(t, y):
        xdd, thdd = accel(t, y)
        return [y[1], xdd, y[3], thdd]
    return rhs, accel


def stop_events(case):
    """Terminal events as (reason, state index, offset, level, direction)."""
    off = case["beta"] if case["stop"] == "handlebar" else 0.0
    ev = [("fell_forward", 2, off, HALF_PI, 1), ("fell_backward", 2, off, -HALF_PI, -1)]
    if case["x_max"] is not None:
        ev.append(("x_max", 0, 0.0, case["x_max"], 1))
    return ev


def step_to(rhs, sol, t, opts):
    """State at t from a fresh integration started at the last accepted mesh point of
    `sol` before t (scipy's dense output is one order less accurate than its steps)."""
    k = max(int(np.searchsorted(sol.t, t, side="right")) - 1, 0)
    k = min(k, len(sol.t) - 2)  # sol.t[-1] of a terminated run is the interpolated event
    if sol.t[k] == t:
        return sol.y[:, k]
    return solve_ivp(rhs, (sol.t[k], t), sol.y[:, k], **opts).y[:, -1]


def simulate(case, rtol, atol):
    """Integrate one case; return the `expected` dict."""
    opts = dict(method="DOP853", rtol=rtol, atol=atol, dense_output=True)
    stops = stop_events(case)
    y = np.array([case["x0"], case["xdot0"], case["theta0"], case["thetadot0"]], float)
    cand = [(0.0, abs(y[1]))]  # (t, |xdot|) max-speed candidates
    reason = "t_end"
    for a, b, f0, slope in segments(case["input"], case["t_end"]):
        rhs, accel = make_rhs(case, f0, slope, a)
        evs = []
        for _, idx, off, level, direction in stops:
            e = (lambda t, y, i=idx, o=off, lv=level: y[i] + o - lv)
            e.terminal, e.direction = True, direction
            evs.append(e)
        xdd_ev = lambda t, y: accel(t, y)[0]
        evs.append(xdd_ev)  # non-terminal, both directions
        sol = solve_ivp(rhs, (a, b), y, events=evs, **opts)
        assert sol.success, sol.message
        # |xdot| at roots of xdd: re-integrated (not interpolated) for full step accuracy
        cand += [(te, abs(step_to(rhs, sol, te, opts)[1])) for te in sol.t_events[-1]]
        if sol.status == 1:  # a terminal event fired: refine it on true integrator steps
            k = next(i for i in range(len(stops)) if len(sol.t_events[i]))
            reason, idx, off, level, _ = stops[k]
            te = sol.t_events[k][0]
            for _ in range(8):  # Newton on g(t) = y_idx(t) + off - level, g' = y_{idx+1}
                ye = step_to(rhs, sol, te, opts)
                dt = -(ye[idx] + off - level) / ye[idx + 1]
                te += dt
                if abs(dt) <= 2 * EPS * abs(te):
                    break
            y, t = step_to(rhs, sol, te, opts), te
            cand = [c for c in cand if c[0] <= t]
            cand.append((t, abs(y[1])))
            break
        y, t = sol.y[:, -1], b
        cand.append((t, abs(y[1])))
    best = max(cand, key=lambda c: c[1])  # earliest wins on exact ties
    return dict(reason=reason, t=float(t), x=float(y[0]), xdot=float(y[1]), theta=float(y[2]),
                thetadot=float(y[3]), max_speed_v=float(best[1]), max_speed_t=float(best[0]))


def rel_diff(p, q):
    if p["reason"] != q["reason"]:
        raise RuntimeError(f"stop reason differs between tolerances: {p['reason']} vs {q['reason']}")
    return max(abs(p[k] - q[k]) / max(abs(p[k]), abs(q[k])) if p[k] != q[k] else 0.0 for k in OUTPUTS)


def case(name, model, inp, stop="theta", beta=DEG5, theta0=0.0, t_end=30.0, x_max=None,
         vehicle=DEFAULT_VEHICLE):
    return dict(name=name, model=model, stop=stop, beta=beta, theta0=theta0, x0=0.0, xdot0=0.0,
                thetadot0=0.0, t_end=t_end, x_max=x_max, vehicle=dict(vehicle), input=inp)


def step(value, t0=0.0):
    return dict(kind="step", value=value, t0=t0)


def build_cases():
    cases = []
    for model in ("linear", "nonlinear"):
        for stop in ("theta", "handlebar"):
            for btag, beta in (("5deg", DEG5), ("0.01", 0.01)):
                for theta0 in (0.0, 0.24):
                    for f in (50.0, 65.0, 82.0, 120.0, 200.0, 294.4):
                        cases.append(case(f"{model}-{stop}-beta{btag}-theta0_{theta0:g}-step{f:g}",
                                          model, step(f), stop, beta, theta0))
    for model in ("linear", "nonlinear"):
        cases += [
            case(f"{model}-step82_at_0.5", model, step(82.0, 0.5)),
            case(f"{model}-ramp40_from_0.2", model, dict(kind="ramp", slope=40.0, t0=0.2, initial=10.0)),
            case(f"{model}-pulse300_0.3_0.4", model, dict(kind="pulse", value=300.0, t0=0.3, duration=0.4)),
            case(f"{model}-table", model,
                 dict(kind="table", points=[[0.0, 0.0], [0.5, 120.0], [1.0, 60.0], [1.5, 90.0]])),
            case(f"{model}-modified_vehicle-step100", model, step(100.0), vehicle=MODIFIED_VEHICLE),
        ]
    cases += [
        case("nonlinear-handlebar-x_max0.5", "nonlinear", step(294.4), "handlebar", 0.01, 0.24, x_max=0.5),
        case("nonlinear-t_end0.8-step10", "nonlinear", step(10.0), beta=0.01, t_end=0.8),
        # With beta = 0 and theta0 = 0 a forward pulse tilts the rider back and the cart keeps
        # accelerating after the pulse (phi, phidot < 0 => xdd > 0), so |xdot| peaks at the end
        # of the run, not at the falling edge.  With beta = 5 deg the 100 N pulse leaves phi > 0
        # at t = 0.3, the cart decelerates afterwards, and |xdot| peaks at the falling edge.
        case("pulse_peak_at_falling_edge", "linear", dict(kind="pulse", value=100.0, t0=0.0, duration=0.3),
             beta=DEG5, t_end=0.6),
    ]
    return cases


def linearize(name, vehicle, beta):
    """State-space form of the LINEAR model from the mass-matrix system, 30 digits (mpmath).

    Eigenvalues come from mpmath.eig (then rounded) and are cross-checked against
    numpy.linalg.eigvals.  Note 0 is a double, defective eigenvalue (x, xdot block)."""
    mp = mpmath.mp
    mp.dps = 30
    v = {k: mpmath.mpf(repr(x)) for k, x in vehicle.items()}
    bt = mpmath.mpf(repr(beta))
    a = v["base_mass"] + v["wheel_inertia"] / v["wheel_radius"] ** 2 + v["user_mass"]
    b, c, g = v["user_mass"] * v["com_distance"], v["user_inertia"] + v["user_mass"] * v["com_distance"] ** 2, v["gravity"]
    mass = mpmath.matrix([[a, b], [b, c]])
    acc = lambda r: mpmath.lu_solve(mass, mpmath.matrix(r))  # [xdd, thdd] for rhs r
    col_theta, col_f, col_beta = acc([0, b * g]), acc([1, 0]), acc([0, b * g])
    am = mpmath.zeros(4, 4)
    am[0, 1] = am[2, 3] = 1
    am[1, 2], am[3, 2] = col_theta[0], col_theta[1]
    bm = mpmath.matrix([[0, 0], [col_f[0], col_beta[0]], [0, 0], [col_f[1], col_beta[1]]])
    af = np.array(am.tolist(), dtype=float)
    eig = sorted((float(mpmath.re(z)), float(mpmath.im(z))) for z in mpmath.eig(am, left=False, right=False))
    eig_np = sorted((float(z.real), float(z.imag)) for z in np.linalg.eigvals(af))
    scale = max(abs(complex(*z)) for z in eig)
    assert all(abs(complex(*p) - complex(*q)) <= 1e-13 * scale for p, q in zip(eig, eig_np)), (eig, eig_np)
    f = lambda x: float(x)
    return dict(name=name, beta=beta, vehicle=dict(vehicle), constants=dict(A=f(a), B=f(b), C=f(c)),
                A=af.tolist(), B=np.array(bm.tolist(), dtype=float).tolist(),
                eigenvalues=[list(e) for e in eig],
                trim_force=f(a * g * bt), trim_acceleration=f(g * bt),
                trim_force_nonlinear=f(a * g * mpmath.tan(bt)), trim_acceleration_nonlinear=f(g * mpmath.tan(bt)))


def write_json(path, obj):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as fh:  # json writes floats with repr(): shortest exact round-trip
        json.dump(obj, fh, indent=1, sort_keys=True, allow_nan=False)
        fh.write("\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rtol", type=float, default=2.3e-14, help="reference tolerance (scipy min 100*eps)")
    ap.add_argument("--atol", type=float, default=1e-15)
    ap.add_argument("--check-rtol", type=float, default=1e-13, help="second run for est_error")
    ap.add_argument("--out-dir", default=os.path.join(ROOT, "tests", "data"))
    args = ap.parse_args()

    cases = build_cases()
    for c in cases:
        c["expected"] = simulate(c, args.rtol, args.atol)
        c["est_error"] = rel_diff(c["expected"], simulate(c, args.check_rtol, args.atol))
        e = c["expected"]
        print(f"{c['name']:48s} {e['reason']:13s} t={e['t']:<20.15g} vmax={e['max_speed_v']:.15g}"
              f" @ {e['max_speed_t']:.15g}  est={c['est_error']:.2e}", file=sys.stderr)
    peak = next(c for c in cases if c["name"] == "pulse_peak_at_falling_edge")
    assert peak["expected"]["max_speed_t"] == 0.3, peak["expected"]
    worst = max(cases, key=lambda c: c["est_error"])
    print(f"{len(cases)} cases, max est_error {worst['est_error']:.3e} ({worst['name']})", file=sys.stderr)
    write_json(os.path.join(args.out_dir, "reference_runs.json"),
               dict(generator="tools/reference.py", scipy=scipy.__version__, method="DOP853",
                    rtol=args.rtol, atol=args.atol, check_rtol=args.check_rtol, cases=cases))

    lin = [linearize(f"default-beta{t}", DEFAULT_VEHICLE, b)
           for t, b in (("5deg", DEG5), ("0.01", 0.01), ("0", 0.0), ("-0.1", -0.1))]
    lin.append(linearize("modified_vehicle-beta5deg", MODIFIED_VEHICLE, DEG5))
    write_json(os.path.join(args.out_dir, "reference_linearize.json"),
               dict(generator="tools/reference.py", numpy=np.__version__, mpmath=mpmath.__version__,
                    precision_digits=30, cases=lin))


if __name__ == "__main__":
    main()
