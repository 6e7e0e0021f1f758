"""Plot one run with matplotlib: x, θ and ẋ against t for seed Fig. 8 (82 N, β = 5°).

    python python/examples/plot_run.py [OUT_DIR]      # writes OUT_DIR/run.png (default out/python)
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt

import dicycle

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/python")
out.mkdir(parents=True, exist_ok=True)

run = dicycle.simulate(input={"force": 82, "beta": "5deg"})
fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 7))
for ax, name in zip(axes, ["x", "theta", "xdot"]):
    ax.plot(run.t, run[name])
    ax.set_ylabel(f"{name} [{run.units[name]}]")
    ax.grid(True)
axes[-1].set_xlabel(f"t [{run.units['t']}]")
fig.suptitle(f"82 N, beta = 5 deg: {run.end['reason']} at t = {run.end['t']:.3f} s")
fig.savefig(out / "run.png", dpi=100)
print(f"wrote {out / 'run.png'}")
