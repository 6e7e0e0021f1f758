"""The examples in python/examples run and write what they say."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.parametrize(
    "script,wrote",
    [("plot_run.py", "run.png"), ("sweep_pandas.py", "table5.csv"), ("optimize_ensemble.py", None)],
)
def test_the_example_runs(script, wrote, tmp_path):
    pytest.importorskip("matplotlib" if script == "plot_run.py" else "scipy")
    p = subprocess.run([sys.executable, str(EXAMPLES / script), str(tmp_path)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    if wrote:
        assert (tmp_path / wrote).stat().st_size > 1000
    if script == "optimize_ensemble.py":
        grid = float(p.stdout.split("grid best:")[1].split("x = ")[1].split()[0])
        best = float(p.stdout.split("optimum:")[1].split("x = ")[1].split()[0])
        assert best >= grid  # the search starts at the grid's best and only improves
