"""dicycle.ensemble against `dicycle simulate --format json`, row by row."""

from __future__ import annotations

import numpy as np
import pytest

import dicycle
from conftest import cli_json


def test_each_row_equals_the_cli():
    keys = ["input.force", "initial.theta"]
    params = np.array([[294.4, 0.24], [250.0, 0.1], [310.0, 0.3]])
    outcomes = ["end.x", "end.t", "max_speed.v", "start.xddot"]
    base = dict(input={"beta": 0.01}, stop={"rule": "handlebar"})
    out = dicycle.ensemble(keys, params, outcomes, **base)
    assert out.shape == (3, 4) and out.dtype == np.float64
    for row, got in zip(params, out):
        j = cli_json("simulate", "--force", repr(float(row[0])), "--theta0", repr(float(row[1])),
                     "--beta", "0.01", "--stop", "handlebar")
        want = [j["end"]["x"], j["end"]["t"], j["max_speed"]["v"], j["start"]["xddot"]]
        assert list(got) == want


def test_a_scenario_file_is_the_base():
    path = "scenarios/fig08-simulink-82N.toml"
    out = dicycle.ensemble(["vehicle.user_mass"], [[70.0], [90.0]], ["end.x"], scenario=path)
    for m, x in zip([70, 90], out[:, 0]):
        j = cli_json("simulate", "--scenario", path, "--set", f"vehicle.user_mass={m}")
        assert x == j["end"]["x"]


def test_one_key_takes_a_vector_and_nan_marks_a_failed_row():
    out = dicycle.ensemble("vehicle.user_mass", [80.0, -5.0, 70.0], "end.x", on_error="nan")
    assert out.shape == (3, 1)
    assert np.isnan(out[1, 0]) and np.isfinite(out[[0, 2], 0]).all()


def test_shapes_are_checked():
    with pytest.raises(ValueError, match=r"params: 1 columns for 2 keys"):
        dicycle.ensemble(["input.force", "input.beta"], [[1.0], [2.0]], ["end.x"])
    with pytest.raises(ValueError, match=r"expected an \(N, 2\) array"):
        dicycle.ensemble(["input.force", "input.beta"], [1.0, 2.0], ["end.x"])
    with pytest.raises(ValueError, match="on_error"):
        dicycle.ensemble(["input.force"], [[1.0]], ["end.x"], on_error="skip")
    empty = dicycle.ensemble(["input.force"], np.zeros((0, 1)), ["end.x", "end.t"])
    assert empty.shape == (0, 2)
