"""Bad input raises ValueError with the message the CLI prints (after `error: `, exit
2); a failure while running raises dicycle.DicycleError with the CLI's message (exit 1)."""

from __future__ import annotations

import pytest

import dicycle
from conftest import cli_error


def raised(exc_type, f, *args, **kwargs) -> str:
    with pytest.raises(exc_type) as info:
        f(*args, **kwargs)
    assert type(info.value) is exc_type
    return str(info.value)


def test_an_unknown_key_names_the_key():
    status, want = cli_error("simulate", "--set", "input.forc=82")
    assert status == 2
    got = raised(ValueError, dicycle.simulate, set={"input.forc": 82})
    assert got == want and got.startswith("input.forc")
    assert raised(ValueError, dicycle.simulate, input={"forc": 82}) == want


def test_a_bad_value_names_the_range():
    status, want = cli_error("simulate", "--set", "vehicle.user_mass=-5")
    assert status == 2 and "(0 < value < inf)" in want
    assert raised(ValueError, dicycle.simulate, vehicle={"user_mass": -5}) == want
    assert raised(ValueError, dicycle.linearize, vehicle={"user_mass": -5}) == want


def test_a_bare_angle_over_two_pi_asks_for_degrees():
    status, want = cli_error("simulate", "--theta0", "15")
    assert status == 2 and "15deg" in want
    assert raised(ValueError, dicycle.simulate, initial={"theta": 15}) == want


def test_a_missing_file_is_bad_input_with_the_cli_message():
    _, want = cli_error("simulate", "--scenario", "nope.toml")
    assert raised(ValueError, dicycle.simulate, "nope.toml") == want
    _, want = cli_error("sweep", "nope.toml")
    assert raised(ValueError, dicycle.sweep, "nope.toml") == want


def test_a_bad_study_override_names_it():
    _, want = cli_error("sweep", "studies/table4.toml", "--set", "vary.input.forc=1:2:0.5")
    got = raised(ValueError, dicycle.sweep, "studies/table4.toml", vary={"input.forc": "1:2:0.5"})
    assert got == want


def test_lqr_bad_input_is_the_cli_message():
    _, want = cli_error("control", "design", "--set", "vehicle.com_distance=0")
    assert raised(ValueError, dicycle.lqr, vehicle={"com_distance": 0}) == want


def test_a_solver_failure_is_a_dicycle_error():
    status, want = cli_error("simulate", "--set", "initial.xdot=1e300")
    assert status == 1
    got = raised(dicycle.DicycleError, dicycle.simulate, initial={"xdot": 1e300})
    assert got == want
    assert issubclass(dicycle.DicycleError, Exception)
    assert not issubclass(dicycle.DicycleError, ValueError)
    with pytest.raises(dicycle.DicycleError, match="params row 1: "):
        dicycle.ensemble(["initial.xdot"], [[0.0], [1e300]], ["end.x"])


def test_ensemble_keys_and_outcomes_are_named():
    with pytest.raises(ValueError, match=r"^input\.forc: unknown parameter; a study can vary"):
        dicycle.ensemble(["input.forc"], [[1.0]], ["end.x"])
    with pytest.raises(ValueError, match=r'^outcomes: unknown output "end\.y"; outputs are'):
        dicycle.ensemble(["input.force"], [[1.0]], ["end.y"])
    msg = "params row 1: vehicle.user_mass = -5: must be positive and finite (0 < value < inf)"
    assert raised(ValueError, dicycle.ensemble, ["vehicle.user_mass"], [[80.0], [-5.0]],
                  ["end.x"]) == msg


def test_a_value_without_a_toml_form_is_refused():
    with pytest.raises(ValueError, match="input.force: NoneType None has no TOML form"):
        dicycle.simulate(input={"force": None})
    with pytest.raises(TypeError, match="scenario: expected a file path or a dict"):
        dicycle.simulate(42)
