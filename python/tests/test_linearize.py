"""dicycle.linearize and dicycle.lqr against `dicycle linearize` and `dicycle control
design`, and dicycle.lqr against python-control's lqr on dicycle's own (A, B)."""

from __future__ import annotations

import numpy as np
import pytest

import dicycle
from conftest import cli_json


@pytest.mark.parametrize(
    "args,kwargs",
    [
        ([], {}),
        (["--beta", "3deg", "--set", "vehicle.user_mass=100"],
         dict(input={"beta": "3deg"}, vehicle={"user_mass": 100})),
        (["--model", "multibody"], dict(model="multibody")),
    ],
)
def test_linearize_equals_the_cli(args, kwargs):
    j = cli_json("linearize", *args)
    a, b = dicycle.linearize(**kwargs)
    assert a.shape == (4, 4) and b.shape == (4, 2)
    assert a.tolist() == j["A"] and b.tolist() == j["B"]


def test_numeric_linearize_equals_the_cli():
    j = cli_json("linearize", "--scenario", "scenarios/motor-ride.toml", "--numeric")
    a, b = dicycle.linearize("scenarios/motor-ride.toml", numeric=True)
    assert a.tolist() == j["A"] and b.tolist() == j["B"]


def test_the_spatial_model_asks_for_numeric():
    with pytest.raises(ValueError, match="numeric=True"):
        dicycle.linearize(model="spatial")


@pytest.mark.parametrize(
    "args,kwargs",
    [([], {}), (["--q", "1,1,100,1", "--r", "0.001"], dict(q=[1, 1, 100, 1], r=0.001))],
)
def test_lqr_equals_control_design(args, kwargs):
    j = cli_json("control", "design", *args)
    d = dicycle.lqr(**kwargs)
    assert d.json == j
    assert d.K.tolist() == j["K"] and d.P.tolist() == j["P"]
    assert [(p.real, p.imag) for p in d.poles] == [(p["re"], p["im"]) for p in j["poles"]]
    k, p, poles = d
    assert k is d.K and p is d.P and poles is d.poles


@pytest.mark.parametrize("q,r", [([1, 1, 10, 1], 0.01), ([1, 1, 100, 1], 0.001), ([5, 2, 50, 3], 0.1)])
def test_python_control_lqr_on_dicycles_a_b_is_dicycles_lqr(q, r):
    control = pytest.importorskip("control")
    d = dicycle.lqr(q=q, r=r)
    # The design model: the controlled cruise's vehicle, linearised by dicycle.
    a, b = dicycle.linearize(set={"control.kind": "lqr"})
    assert np.array_equal(a, d.A) and np.array_equal(b[:, 0], d.b)
    k, s, e = control.lqr(a, b[:, :1], np.diag(q), r)
    np.testing.assert_allclose(np.ravel(k), d.K, rtol=1e-9)
    np.testing.assert_allclose(s, d.P, rtol=1e-9)
    np.testing.assert_allclose(np.sort_complex(e), np.sort_complex(d.poles), rtol=1e-9)
