"""scipy.optimize over dicycle.ensemble: the thrust force F and initial tilt θ0 that
carry the rider furthest before the handlebar reaches the ground (seed Table 5's
question, on the nonlinear model), with the speed kept under 20 km/h by a penalty.
Each objective call is one row; the Nelder-Mead simplex asks for one point at a
time, so the start is chosen from a coarse ensemble of 400 runs in one call.

    python python/examples/optimize_ensemble.py
"""

from typing import Any

import numpy as np
from scipy.optimize import minimize

import dicycle

KEYS = ["input.force", "initial.theta"]
OUT = ["end.x", "max_speed.v"]
BASE: dict[str, Any] = dict(input={"beta": 0.01}, stop={"rule": "handlebar"})
V_MAX = 20 / 3.6  # m/s


def objective(p: np.ndarray) -> float:
    x, v = dicycle.ensemble(KEYS, p.reshape(1, 2), OUT, on_error="nan", **BASE)[0]
    if not np.isfinite(x):
        return 1e3
    return -x + 1e3 * max(0.0, v - V_MAX)  # maximise x subject to v <= 20 km/h


# A coarse grid in one parallel call, for the start.
F, T = np.meshgrid(np.linspace(250, 310, 20), np.linspace(0.10, 0.30, 20))
grid = np.column_stack([F.ravel(), T.ravel()])
x, v = dicycle.ensemble(KEYS, grid, OUT, **BASE).T
x[v > V_MAX] = -np.inf
start = grid[np.argmax(x)]
print(f"grid best: F = {start[0]:.2f} N, theta0 = {start[1]:.4f} rad, x = {x.max():.5f} m")

res = minimize(objective, start, method="Nelder-Mead", options={"xatol": 1e-6, "fatol": 1e-9})
f, th = res.x
print(f"optimum:   F = {f:.4f} N, theta0 = {th:.6f} rad, x = {-res.fun:.6f} m ({res.nfev} runs)")
