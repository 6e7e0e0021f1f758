"""dicycle.simulate against `dicycle simulate --out DIR --format json` for the same input:
every trajectory column, the summary and the scenario, equal to the last digit."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

import dicycle
from conftest import cli, read_csv

CASES = [
    # (CLI arguments, the same as Python arguments)
    (["--force", "82", "--beta", "5deg"], dict(input={"force": 82, "beta": "5deg"})),
    (
        ["--scenario", "scenarios/fig08-simulink-82N.toml", "--set", "vehicle.user_mass=80"],
        dict(scenario="scenarios/fig08-simulink-82N.toml", set={"vehicle.user_mass": 80}),
    ),
    (
        ["--set", "drive.kind=motor", "--set", "control.kind=lqr", "--set", "stop.t_end=3"],
        dict(drive={"kind": "motor"}, control={"kind": "lqr"}, stop={"t_end": 3}),
    ),
    (
        ["--model", "spatial", "--set", "drive.kind=torque", "--set", "input.torque_left=2",
         "--set", "input.torque_right=6", "--set", "initial.theta=0.03"],
        dict(model="spatial", drive={"kind": "torque"},
             set={"input.torque_left": 2, "input.torque_right": 6.0, "initial.theta": 0.03}),
    ),
]


def cli_run(args, tmp_path):
    import json

    out = tmp_path / "run"
    p = cli("simulate", *args, "--out", str(out), "--format", "json")
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout), read_csv(out / "trajectory.csv"), (out / "scenario.toml").read_text()


@pytest.mark.parametrize("args,kwargs", CASES, ids=["fig8", "file+set", "motor-lqr", "spatial"])
def test_simulate_equals_the_cli(args, kwargs, tmp_path):
    summary, (header, rows), toml = cli_run(args, tmp_path)
    run = dicycle.simulate(**kwargs)
    assert [f"{c} [{run.units[c]}]" for c in run.columns] == header
    for j, c in enumerate(run.columns):
        want = np.array([float(r[j]) for r in rows])
        # Exact: the CSV's shortest round-trip text reads back as the same double.
        assert np.array_equal(run[c], want), c
        assert run[c] is getattr(run, c)
    assert run.summary == summary
    assert run.end == summary["end"] and run.max_speed == summary["max_speed"]
    assert run.scenario == summary["scenario"]
    assert run.scenario_toml == toml
    assert run.units["end.x"] == "m" and run.units["t"] == "s"


def test_a_dict_scenario_is_its_file():
    path = "scenarios/fig08-simulink-82N.toml"
    with open(path, "rb") as f:
        as_dict = tomllib.load(f)
    a = dicycle.simulate(path, set={"input.force": 80})
    b = dicycle.simulate(as_dict, set={"input.force": 80})
    assert a.summary == b.summary
    assert all(np.array_equal(a[c], b[c]) for c in a.columns)


def test_set_groups_and_units_are_the_same_overrides():
    a = dicycle.simulate(set={"input.force": 82, "input.beta": "5deg"})
    b = dicycle.simulate(input={"force": 82.0, "beta": np.deg2rad(5.0)})
    c = dicycle.simulate(set={"input.force": "82 N", "input.beta": 0.08726646259971647})
    assert a.end == b.end == c.end


def test_the_result_reads_as_a_mapping_and_names_its_columns():
    run = dicycle.simulate(input={"force": 82})
    assert list(run) == run.columns == ["t", "x", "xdot", "theta", "thetadot", "force"]
    assert "theta" in run and len(run) == 6
    assert run.t[0] == 0.0 and run.t[-1] == run.end["t"]
    with pytest.raises(KeyError, match="the columns are t, x"):
        run["nope"]
    with pytest.raises(AttributeError, match="the columns are"):
        run.nope
    assert "fell_forward" in repr(run)
