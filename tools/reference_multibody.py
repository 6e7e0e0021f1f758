#!/usr/bin/env python3
"""Independent hand reduction of the two multibody vehicles to the cart/inverted pendulum.

Reads models/seed-transporter.toml and tests/data/modified-transporter.toml only for their
numbers (checked against the values below), reduces each vehicle by hand to the lumped
constants A, B, C of the planar cart/inverted-pendulum model, and integrates that model with
the machinery of tools/reference.py (DOP853 at rtol 2.3e-14, restarts at input corners,
terminal stop events refined by Newton, exact max |xdot|).  Output:

  tests/data/reference_multibody.json

Nothing here is shared with the Rust crate; the reduction is written from textbook mechanics.

Geometry (planar: x forward, z up, rotations about y).  Generalised coordinates x (base on
its prismatic joint) and theta (lean joint); phi = theta + beta with beta constant, so
phid = thd.  Parts:

  base      mass m_b, translates with x, does not rotate:        T = 1/2 m_b xd^2
  2 wheels  solid cylinders (m_w, r), centres on the axle, rolling without slip, psi = x/r,
            spin inertia J = 1/2 m_w r^2 each:                   T = 2 (1/2 m_w xd^2 + 1/2 J (xd/r)^2)
  handlebar solid cylinder (m_h, r_h, L_h), lower end on the pivot (axle), axis at phi from
            vertical; centroid at d_h = L_h/2 along it, transverse inertia about the centroid
            I_h = m_h (3 r_h^2 + L_h^2)/12
  user      body of mass m_u, Iyy = I_u about its own centre, fixed on the handlebar line at
            l_u from the pivot, rotating with the handlebar
  mass-less cuboids (legs, torso, head) contribute nothing.

A point at distance d along the handlebar line sits at (x + d sin phi, z0 + d cos phi), so its
speed squared is xd^2 + 2 d cos(phi) xd thd + d^2 thd^2.  A rigid body (m, I about its centre)
whose centre is there contributes 1/2 m (xd^2 + 2 d cos(phi) xd thd + d^2 thd^2) + 1/2 I thd^2
to T and m g d cos(phi) to V.  Summing:

  T = 1/2 A xd^2 + B cos(phi) xd thd + 1/2 C thd^2,   V = B g cos(phi)  (+ const)
  A = m_b + 2 m_w + 2 J / r^2 + m_h + m_u
  B = m_u l_u + m_h L_h / 2
  C = I_u + m_u l_u^2 + m_h (3 r_h^2 + L_h^2)/12 + m_h (L_h/2)^2

Lagrange's equations with the generalised force F on x (the thrust on the base; no work on theta):

  d/dt dL/dxd  - dL/dx  = A xdd + B cos(phi) thdd - B sin(phi) thd^2 = F
  d/dt dL/dthd - dL/dth = C thdd + B cos(phi) xdd - B g sin(phi)      = 0

which is the nonlinear model of tools/reference.py with these A, B, C.  Linearised about
phi = 0 (cos -> 1, sin phi -> phi, thd^2 -> 0): [[A, B], [B, C]] [xdd, thdd] = [F, B g (theta + beta)],
written as ydot = A_s y + B_s [F, beta]^T exactly as reference.linearize() does.

Usage:  pip install scipy numpy mpmath && python3 tools/reference_multibody.py
"""
import argparse
import math
import os
import sys
import tomllib

import mpmath
import numpy as np
import scipy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import reference  # noqa: E402  (tools/reference.py, used unchanged)

ROOT = reference.ROOT
G = 9.81
DEG5 = 5.0 * math.pi / 180.0
DEG15 = 15.0 * math.pi / 180.0

# (key in this script, TOML path, expected parts)
VEHICLES = {
    "seed": ("models/seed-transporter.toml",
             dict(m_b=5.0, m_w=15.0, r=0.127, m_h=1.5, r_h=0.01, L_h=1.0, m_u=61.0, I_u=20.0, l_u=1.0)),
    "modified": ("tests/data/modified-transporter.toml",
                 dict(m_b=5.0, m_w=20.0, r=0.127, m_h=2.5, r_h=0.01, L_h=1.2, m_u=75.0, I_u=24.0, l_u=0.9)),
}
STATE_SPACE_BETA = 0.01  # tag only: A_s and B_s do not depend on beta


def read_parts(relpath):
    """Pick the numbers out of a vehicle TOML (no reduction logic here)."""
    with open(os.path.join(ROOT, relpath), "rb") as fh:
        doc = tomllib.load(fh)
    bodies = {b["name"]: b for b in doc["body"]}
    bind = doc["bind"]
    base = next(b for b in doc["body"] if b["joint"]["name"] == bind["translation"])
    bar = bodies[bind["handlebar"]]
    assert bar["joint"]["name"] == bind["lean"] and bar["parent"] == base["name"], bar
    assert bar["joint"]["kind"] == "revolute" and bar["joint"]["axis"] == "y", bar
    assert bar["joint"].get("at", [0.0, 0.0, 0.0]) == [0.0, 0.0, 0.0], bar  # pivot at base centre
    assert bar["place"]["anchor"] == "-z", bar  # its lower end on the pivot
    cyl = bar["shape"]["cylinder"]
    assert cyl["axis"] == "z", cyl
    wheels = [bodies[w["wheel"]] for w in doc["rolling"]]
    assert len(wheels) == 2 and all(w["parent"] == base["name"] for w in wheels), wheels
    radii = {w["radius"] for w in doc["rolling"]} | {w["shape"]["cylinder"]["radius"] for w in wheels}
    masses = {w["mass"] for w in wheels}
    assert len(radii) == 1 and len(masses) == 1, (radii, masses)
    assert all(w["shape"]["cylinder"]["axis"] == "y" and w["joint"]["axis"] == "y" for w in wheels)
    massive = [b for b in doc["body"] if b["mass"] != 0.0]
    users = [b for b in massive if b["name"] not in (base["name"], bar["name"], *(w["name"] for w in wheels))]
    assert len(users) == 1, [b["name"] for b in users]
    user = users[0]
    assert user["parent"] == bar["name"] and user["joint"]["kind"] == "fixed", user
    at = user["joint"].get("at", [0.0, 0.0, 0.0])
    assert at[0] == 0.0 and at[1] == 0.0, at  # on the handlebar line
    anchor = user["joint"]["anchor"]
    l_u = {"+z": cyl["height"] + at[2], "-z": at[2]}[anchor]  # measured from the lower end = pivot
    inertia = user["shape"]["general"]["inertia"]
    assert inertia[0][1] == inertia[1][0] == inertia[1][2] == inertia[2][1] == 0.0, inertia
    assert doc["gravity"] == G, doc["gravity"]
    return dict(m_b=base["mass"], m_w=masses.pop(), r=radii.pop(), m_h=bar["mass"], r_h=cyl["radius"],
                L_h=cyl["height"], m_u=user["mass"], I_u=inertia[1][1], l_u=l_u)


def reduce_parts(p):
    """Lumped A, B, C (30 digits) and the linearised state-space matrices, from the parts."""
    mpmath.mp.dps = 30
    q = {k: mpmath.mpf(repr(float(v))) for k, v in p.items()}
    g = mpmath.mpf(repr(G))
    j_w = q["m_w"] * q["r"] ** 2 / 2  # spin inertia of one solid-cylinder wheel
    a = q["m_b"] + 2 * q["m_w"] + 2 * j_w / q["r"] ** 2 + q["m_h"] + q["m_u"]
    b = q["m_u"] * q["l_u"] + q["m_h"] * q["L_h"] / 2
    c = (q["I_u"] + q["m_u"] * q["l_u"] ** 2
         + q["m_h"] * (3 * q["r_h"] ** 2 + q["L_h"] ** 2) / 12 + q["m_h"] * (q["L_h"] / 2) ** 2)
    mass = mpmath.matrix([[a, b], [b, c]])
    acc = lambda rhs: mpmath.lu_solve(mass, mpmath.matrix(rhs))  # [xdd, thdd]
    col_theta, col_f, col_beta = acc([0, b * g]), acc([1, 0]), acc([0, b * g])
    am = mpmath.zeros(4, 4)
    am[0, 1] = am[2, 3] = 1
    am[1, 2], am[3, 2] = col_theta[0], col_theta[1]
    bm = mpmath.matrix([[0, 0], [col_f[0], col_beta[0]], [0, 0], [col_f[1], col_beta[1]]])
    ss = dict(beta=STATE_SPACE_BETA, A=np.array(am.tolist(), dtype=float).tolist(),
              B=np.array(bm.tolist(), dtype=float).tolist())
    return dict(A=float(a), B=float(b), C=float(c)), ss


def sim_case(consts, c):
    """The dict reference.simulate() wants: constants passed directly (see lumped_constants)."""
    return dict(c, vehicle=dict(consts, gravity=G))


_orig_constants = reference.constants


def lumped_constants(v):
    """reference.constants, but taking A, B, C directly when the vehicle dict carries them."""
    if "A" in v:
        return v["A"], v["B"], v["C"]
    return _orig_constants(v)


def case(name, vehicle, inp, stop, beta, theta0, t_end=30.0):
    return dict(name=name, vehicle=vehicle, model="nonlinear", stop=stop, beta=beta, theta0=theta0,
                x0=0.0, xdot0=0.0, thetadot0=0.0, t_end=t_end, x_max=None, input=inp)


def step(value, t0=0.0):
    return dict(kind="step", value=value, t0=t0)


def build_cases():
    return [
        case("seed-table5-best", "seed", step(294.4), "handlebar", 0.01, 0.24, t_end=30.0),
        case("seed-fig11", "seed", step(82.0), "handlebar", DEG5, DEG15),
        case("seed-theta-rule", "seed", step(65.0), "theta", DEG5, 0.0),
        case("seed-pulse", "seed", dict(kind="pulse", value=300.0, t0=0.2, duration=0.5), "handlebar", 0.01, 0.24),
        case("seed-table5-iter1-corner", "seed", step(250.0), "handlebar", 0.01, 0.10),
        case("modified-step", "modified", step(150.0), "handlebar", 0.05, 0.1),
        case("modified-ramp", "modified", dict(kind="ramp", slope=40.0, t0=0.2, initial=10.0), "theta", DEG5, 0.0),
        case("modified-table", "modified",
             dict(kind="table", points=[[0.0, 0.0], [0.5, 250.0], [1.0, 150.0], [1.5, 200.0]]), "handlebar", 0.01, 0.2),
    ]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rtol", type=float, default=2.3e-14, help="reference tolerance (scipy min 100*eps)")
    ap.add_argument("--atol", type=float, default=1e-15)
    ap.add_argument("--check-rtol", type=float, default=1e-13, help="second run for est_error")
    ap.add_argument("--out", default=os.path.join(ROOT, "tests", "data", "reference_multibody.json"))
    args = ap.parse_args()

    reference.constants = lumped_constants  # make_rhs looks it up at call time

    vehicles = {}
    for key, (relpath, expect) in VEHICLES.items():
        parts = read_parts(relpath)
        if parts != expect:
            raise SystemExit(f"{relpath}: parts {parts} differ from the expected {expect}")
        consts, ss = reduce_parts(parts)
        vehicles[key] = dict(file=relpath, g=G, parts=parts, state_space=ss, **consts)
        print(f"{key:9s} A={consts['A']!r} B={consts['B']!r} C={consts['C']!r}", file=sys.stderr)

    cases = build_cases()
    for c in cases:
        v = vehicles[c["vehicle"]]
        consts = dict(A=v["A"], B=v["B"], C=v["C"])
        c["constants"] = consts
        sc = sim_case(consts, c)
        c["expected"] = reference.simulate(sc, args.rtol, args.atol)
        c["est_error"] = reference.rel_diff(c["expected"], reference.simulate(sc, args.check_rtol, args.atol))
        e = c["expected"]
        print(f"{c['name']:26s} {e['reason']:13s} t={e['t']:<20.15g} x={e['x']:<20.15g}"
              f" est={c['est_error']:.2e}", file=sys.stderr)
        assert c["est_error"] <= 1e-11, (c["name"], c["est_error"])
    worst = max(cases, key=lambda c: c["est_error"])
    print(f"{len(cases)} cases, max est_error {worst['est_error']:.3e} ({worst['name']})", file=sys.stderr)

    reference.write_json(args.out, dict(
        generator="tools/reference_multibody.py", scipy=scipy.__version__, numpy=np.__version__,
        mpmath=mpmath.__version__, method="DOP853", rtol=args.rtol, atol=args.atol,
        check_rtol=args.check_rtol, precision_digits=30, vehicles=vehicles, cases=cases))


if __name__ == "__main__":
    main()
