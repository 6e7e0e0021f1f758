"""The sweep of 10^5 variants from Python against the CLI (docs/python.md, "Speed"):
`dicycle sweep python/bench/sweep-1e5.toml` and `dicycle.sweep(...)` into a pandas
DataFrame, alternated so that both see the same machine load; medians of REPEATS.

    python python/bench/sweep_timing.py [REPEATS] [DICYCLE_BIN]
"""

import statistics
import subprocess
import sys
import time
from pathlib import Path

import dicycle

root = Path(__file__).resolve().parents[2]
study = root / "python" / "bench" / "sweep-1e5.toml"
repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 5
exe = sys.argv[2] if len(sys.argv) > 2 else str(root / "target" / "release" / "dicycle")

cli, py = [], []
for i in range(repeats):
    t = time.perf_counter()
    subprocess.run([exe, "sweep", str(study)], check=True, capture_output=True)
    cli.append(time.perf_counter() - t)
    t = time.perf_counter()
    s = dicycle.sweep(study)
    py.append(time.perf_counter() - t)
    print(f"run {i + 1}: CLI {cli[-1]:.3f} s, Python {py[-1]:.3f} s ({s.counts['variants']} variants)")
c, p = statistics.median(cli), statistics.median(py)
print(f"median: CLI {c:.3f} s, Python {p:.3f} s, ratio {p / c:.2f}")
