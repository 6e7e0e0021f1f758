"""dicycle.sweep against `dicycle sweep --out DIR --format json`: the variants equal
variants.csv cell by cell, the summary equals summary.json; a dict study, overrides,
the numpy fallback without pandas, progress."""

from __future__ import annotations

import json
import sys
import tomllib

import numpy as np
import pytest

import dicycle
from conftest import cli, read_csv


def cli_sweep(tmp_path, study, *sets):
    out = tmp_path / "sweep"
    args = [a for s in sets for a in ("--set", s)]
    p = cli("sweep", study, *args, "--out", str(out), "--format", "json")
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout), read_csv(out / "variants.csv")


def without_files(summary):
    """The summary less the round files, which only the CLI writes."""
    s = json.loads(json.dumps(summary))
    for r in s["rounds"]:
        r["file"] = None
    return s


def column_text(values, i):
    """A table cell as variants.csv writes it."""
    v = values[i]
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, str):
        return v
    return "" if np.isnan(v) else None


def assert_same_table(names, columns, header, rows):
    assert list(names) == header
    for j, name in enumerate(names):
        values = columns(name)
        assert len(values) == len(rows)
        for i, r in enumerate(rows):
            text = column_text(values, i)
            if text is None:
                assert float(values[i]) == float(r[j]), (name, i)
            else:
                assert text == r[j], (name, i)


def test_table4_equals_the_cli(tmp_path):
    summary, (header, rows) = cli_sweep(tmp_path, "studies/table4.toml")
    s = dicycle.sweep("studies/table4.toml")
    df = s.variants
    assert_same_table(df.columns, lambda c: df[c].to_numpy(), header, rows)
    assert without_files(s.summary) == without_files(summary)
    assert s.counts["variants"] == 141 and len(s.boundaries) == 3
    assert s.units["input.force"] == "N"


def test_overrides_and_refinement_equal_the_cli(tmp_path):
    sets = ["vary.input.force=[250, 280, 310]", "vary.initial.theta=0.1:0.3:0.05",
            "model=nonlinear", "refine.rounds=1"]
    study = "studies/table5-iteration1.toml"
    out = tmp_path / "sweep"
    p = cli("sweep", study, *[a for s in sets for a in ("--set", s)], "--out", str(out),
            "--format", "json")
    assert p.returncode == 0, p.stderr
    summary = json.loads(p.stdout)
    s = dicycle.sweep(
        study,
        set={"vary.input.force": [250, 280, 310], "refine.rounds": 1},
        vary={"initial.theta": "0.1:0.3:0.05"},
        model="nonlinear",
    )
    assert without_files(s.summary) == without_files(summary)
    assert len(s.rounds) == 2
    for df, name in zip(s.rounds, ["variants.csv", "refine-1.csv"]):
        header, rows = read_csv(out / name)
        assert_same_table(df.columns, lambda c: df[c].to_numpy(), header, rows)


def test_a_dict_study_is_its_file():
    with open("studies/table4.toml", "rb") as f:
        as_dict = tomllib.load(f)
    a = dicycle.sweep("studies/table4.toml")
    b = dicycle.sweep(as_dict)
    assert without_files(a.summary) == without_files(b.summary)
    assert a.variants.equals(b.variants)


def test_without_pandas_the_variants_are_a_structured_array(tmp_path, monkeypatch):
    summary, (header, rows) = cli_sweep(tmp_path, "studies/table4.toml")
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas raises ImportError
    s = dicycle.sweep("studies/table4.toml")
    v = s.variants
    assert isinstance(v, np.ndarray) and v.dtype.names is not None
    assert v["input.force"].dtype == np.float64 and v["feasible"].dtype == np.bool_
    assert_same_table(v.dtype.names, lambda c: v[c], header, rows)


def test_progress_is_told_until_finished():
    seen = []
    dicycle.sweep("studies/table4.toml", progress=lambda *a: seen.append(a))
    assert seen[0] == ("grid", 0, 141, False)
    assert seen[-1] == ("grid", 141, 141, True)
    assert all(label == "grid" for label, *_ in seen)


def test_a_progress_error_is_raised_after_the_sweep():
    def boom(*_):
        raise RuntimeError("stop")

    with pytest.raises(RuntimeError, match="stop"):
        dicycle.sweep("studies/table4.toml", progress=boom)
