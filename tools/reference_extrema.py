#!/usr/bin/env python3
"""Independent reference values for events that a sign test at step ends can miss.

Writes tests/data/reference_extrema.json:

  graze:  the open-loop nonlinear run of seed eq. (A)-(B) with a 50 N step (beta = 5 deg,
          theta0 = 0, the seed's vehicle). x rises to a local peak and falls back. For each
          fraction eps, x_max = peak * (1 - eps) is crossed at t_cross, before the peak; a
          solver must stop there (reason x_max), not at the later fall.
  heavy_rider_max_force:  scenarios/heavy-rider.toml (a 120 kg rider on LQR gains designed
          for the 61 kg rider, target 4 m/s), max |F| of the motor and when.

Everything is solved here from the model's definitions with scipy's DOP853 at rtol 1e-13
and root-polished with scipy.optimize.brentq on the dense output; no dicycle output is read.
State y = [x, xdot, theta, thetadot], phi = theta + beta.
  A = M + Iw/R^2 + Mu,  B = Mu*L,  C = Iu + Mu*L^2
  A xdd + B cos(phi) thdd - B sin(phi) thd^2 = F
  C thdd + B cos(phi) xdd - B g sin(phi)      = 0

Usage:  pip install scipy numpy && python3 tools/reference_extrema.py
"""
import json
import math
import os

import numpy as np
import scipy
import scipy.linalg as sla
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SEED = dict(base_mass=35.0, user_mass=61.0, wheel_radius=0.127, wheel_inertia=2.0e-6,
            user_inertia=20.0, com_distance=1.0, gravity=9.81)
DEG5 = 5.0 * math.pi / 180.0
TOL = dict(method="DOP853", rtol=1e-13, atol=1e-15, dense_output=True)


def constants(v):
    a = v["base_mass"] + v["wheel_inertia"] / v["wheel_radius"] ** 2 + v["user_mass"]
    b = v["user_mass"] * v["com_distance"]
    return a, b, v["user_inertia"] + v["user_mass"] * v["com_distance"] ** 2


def rhs(v, beta, force):
    a, b, c = constants(v)
    g = v["gravity"]

    def f(t, y):
        phi = y[2] + beta
        cp, sp = math.cos(phi), math.sin(phi)
        m = np.array([[a, b * cp], [b * cp, c]])
        q = np.array([force(t, y) + b * sp * y[3] ** 2, b * g * sp])
        xdd, thdd = np.linalg.solve(m, q)
        return [y[1], xdd, y[3], thdd]

    return f


def graze():
    f = rhs(SEED, DEG5, lambda t, y: 50.0)
    # The speed's first zero after the start is x's peak.
    stop = lambda t, y: y[1]
    stop.direction = -1
    stop.terminal = True
    sol = solve_ivp(f, (0.0, 2.0), [0.0, 0.0, 0.0, 0.0], events=stop, **TOL)
    t_peak = float(sol.t_events[0][0])
    x_peak = float(sol.y_events[0][0][0])
    cases = []
    for eps in (1e-3, 1e-6, 1e-9):
        x_max = x_peak * (1.0 - eps)
        t_cross = brentq(lambda t: sol.sol(t)[0] - x_max, 0.0, t_peak, xtol=1e-16, rtol=1e-15)
        cases.append(dict(eps=eps, x_max=x_max, t_cross=t_cross))
    return dict(force=50.0, beta=DEG5, x_peak=x_peak, t_peak=t_peak, cases=cases)


def lqr_gain(v, q, r):
    a, b, c = constants(v)
    m = np.array([[a, b], [b, c]])
    a23, a43 = np.linalg.solve(m, [0.0, b * v["gravity"]])
    bx, bt = np.linalg.solve(m, [1.0, 0.0])
    As = np.array([[0, 1, 0, 0], [0, 0, a23, 0], [0, 0, 0, 1], [0, 0, a43, 0]], float)
    bs = np.array([[0.0], [bx], [0.0], [bt]])
    p = sla.solve_continuous_are(As, bs, np.diag(q), np.array([[r]]))
    return (bs.T @ p / r).ravel()


def heavy_rider():
    plant = dict(SEED, user_mass=120.0, user_inertia=20.0 * 120.0 / 61.0)
    k = lqr_gain(SEED, [1.0, 1.0, 10.0, 1.0], 0.01)
    mass_ff = constants(SEED)[0]  # the feed-forward is designed on the 61 kg rider
    g, beta, v_target, rate, limit = SEED["gravity"], DEG5, 4.0, 0.5, 400.0
    t_ramp = v_target / rate

    def reference(t):
        if t < t_ramp:
            return 0.5 * rate * t * t, rate * t, rate
        return 0.5 * rate * t_ramp ** 2 + v_target * (t - t_ramp), v_target, 0.0

    def motor(t, y, ramping):
        xr, vr, ar = reference(t) if ramping else reference(max(t, t_ramp))
        theta_ref = math.atan(ar / g) - beta
        e = np.array([y[0] - xr, y[1] - vr, y[2] - theta_ref, y[3]])
        return min(max(mass_ff * ar - k @ e, -limit), limit)

    best = (0.0, 0.0)
    y0 = [0.0, 0.0, 0.0, 0.0]
    for a, b, ramping in ((0.0, t_ramp, True), (t_ramp, 30.0, False)):
        f = rhs(plant, beta, lambda t, y, r=ramping: motor(t, y, r))
        sol = solve_ivp(f, (a, b), y0, **TOL)
        y0 = sol.y[:, -1]
        force = lambda t: abs(motor(t, sol.sol(t), ramping))
        ts = np.linspace(a, b, 200001)
        fs = np.array([force(t) for t in ts])
        i = int(np.argmax(fs))
        lo, hi = ts[max(i - 1, 0)], ts[min(i + 1, len(ts) - 1)]
        # dF/dt = 0 by a central difference, polished with brentq.
        dfdt = lambda t: (force(t + 1e-7) - force(t - 1e-7)) / 2e-7
        t_max = brentq(dfdt, lo, hi, xtol=1e-14) if dfdt(lo) * dfdt(hi) < 0 else ts[i]
        if force(t_max) > best[0]:
            best = (force(t_max), float(t_max))
        assert abs(y0[2] + beta) < math.pi / 2, "the heavy rider should stay up"
    return dict(max_force=best[0], t=best[1], gain=list(k))


def main():
    out = dict(
        generator="tools/reference_extrema.py",
        scipy=scipy.__version__,
        numpy=np.__version__,
        graze=graze(),
        heavy_rider_max_force=heavy_rider(),
    )
    path = os.path.join(ROOT, "tests", "data", "reference_extrema.json")
    with open(path, "w") as fh:
        json.dump(out, fh, indent=2)
        fh.write("\n")
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
