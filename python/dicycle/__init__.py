"""dicycle from Python: the simulator and design tool for two-wheeled self-balancing
transporters, over the same core as the ``dicycle`` command line.

>>> import dicycle
>>> run = dicycle.simulate(input={"force": 82, "beta": "5deg"})
>>> run.end["reason"]
'fell_forward'

Every function releases the GIL while it computes. Bad input raises ``ValueError``
with the message the CLI prints; a failure while running valid input raises
:class:`DicycleError`. See docs/python.md.
"""

from __future__ import annotations

import json
import os
import re
from typing import Any, Callable, Iterator, Mapping, Optional, Sequence, Union

import numpy as np

from . import _core
from ._core import DicycleError

__all__ = [
    "DicycleError",
    "Design",
    "Run",
    "Sweep",
    "design",
    "ensemble",
    "linearize",
    "lqr",
    "simulate",
    "sweep",
]
__version__: str = _core.__version__

Source = Union[str, "os.PathLike[str]", Mapping[str, Any], None]
Progress = Callable[[str, int, int, bool], Any]

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.match(key) else json.dumps(key)


def _toml_value(v: Any, where: str) -> str:
    """``v`` as a TOML value (inline tables and arrays nest)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        # repr is the shortest text that reads back as the same double; TOML reads it so.
        f = float(v)
        return repr(f) if np.isfinite(f) else ("nan" if f != f else ("inf" if f > 0 else "-inf"))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, Mapping):
        inner = ", ".join(
            f"{_toml_key(str(k))} = {_toml_value(x, f'{where}.{k}')}" for k, x in v.items()
        )
        return "{ " + inner + " }" if inner else "{}"
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml_value(x, where) for x in list(v)) + "]"
    raise ValueError(f"{where}: {type(v).__name__} {v!r} has no TOML form")


def _toml_document(d: Mapping[str, Any], what: str) -> str:
    """A dict with the structure of a scenario or study file as that file's text."""
    return "".join(f"{_toml_key(str(k))} = {_toml_value(v, str(k))}\n" for k, v in d.items())


def _set_text(v: Any, key: str) -> str:
    """A ``--set`` value: a str as typed (``"5deg"``), anything else as TOML."""
    return v if isinstance(v, str) else _toml_value(v, key)


def _source(obj: Any, what: str) -> tuple[Optional[str], Optional[str]]:
    """(file, text) for a path, a dict or None."""
    if obj is None:
        return None, None
    if isinstance(obj, Mapping):
        return None, _toml_document(obj, what)
    if isinstance(obj, (str, os.PathLike)):
        return os.fspath(obj), None
    raise TypeError(f"{what}: expected a file path or a dict, got {type(obj).__name__}")


def _sets(set: Optional[Mapping[str, Any]], groups: Mapping[str, Any]) -> list[tuple[str, str]]:
    """``set`` then each group's keys (``input={"force": 82}`` is ``input.force``)."""
    pairs: list[tuple[str, str]] = []
    for k, v in (set or {}).items():
        pairs.append((str(k), _set_text(v, str(k))))
    for group, table in groups.items():
        if isinstance(table, Mapping):
            for k, v in table.items():
                key = f"{group}.{k}"
                pairs.append((key, _set_text(v, key)))
        else:
            pairs.append((group, _set_text(table, group)))
    return pairs


def _scenario(
    scenario: Source, set: Optional[Mapping[str, Any]], groups: Mapping[str, Any]
) -> tuple[Optional[str], Optional[str], list[tuple[str, str]]]:
    """What the core takes for a scenario: (file, text, sets)."""
    file, text = _source(scenario, "scenario")
    return file, text, _sets(set, groups)


class Run:
    """One simulation: the trajectory, sampled every ``output.dt``, and its summary.

    ``run.t``, ``run.x``, ``run["theta"]``: one float64 array per column of
    trajectory.csv, named as there without the unit (``run.columns`` lists them).
    ``run.end``, ``run.max_speed``, ``run.start``, ``run.stats``: the summary's fields
    (``simulate --format json``); ``run.summary`` is all of it. ``run.units``: the
    unit of every column and of every summary field (``"x"``, ``"end.x"``).
    ``run.scenario``: the resolved scenario as a dict; ``run.scenario_toml`` as the
    TOML file that reproduces it.
    """

    def __init__(self, columns: list, summary: dict, scenario_toml: str) -> None:
        self._arrays = {name: values for name, _, values in columns}
        self.columns: list[str] = [name for name, _, _ in columns]
        self.summary: dict = summary
        self.units: dict[str, str] = {name: unit for name, unit, _ in columns}
        self.units.update(summary.get("units", {}))
        self.scenario: dict = summary["scenario"]
        self.scenario_toml: str = scenario_toml

    @property
    def end(self) -> dict:
        """Why and where the run ended: ``reason``, ``t`` and every state."""
        return self.summary["end"]

    @property
    def max_speed(self) -> dict:
        """The largest |ẋ| [m/s] (``v``) and when [s] (``t``)."""
        return self.summary["max_speed"]

    @property
    def start(self) -> dict:
        return self.summary["start"]

    @property
    def stats(self) -> dict:
        return self.summary["stats"]

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self._arrays[name]
        except KeyError:
            raise KeyError(f"{name!r}: the columns are {', '.join(self.columns)}") from None

    def __getattr__(self, name: str) -> np.ndarray:
        arrays = self.__dict__.get("_arrays", {})
        if name in arrays:
            return arrays[name]
        raise AttributeError(f"{name!r}: the columns are {', '.join(arrays)}")

    def __contains__(self, name: object) -> bool:
        return name in self._arrays

    def __iter__(self) -> Iterator[str]:
        return iter(self.columns)

    def __len__(self) -> int:
        return len(self.columns)

    def keys(self) -> list[str]:
        return list(self.columns)

    def __repr__(self) -> str:
        e = self.end
        return f"<dicycle.Run {e['reason']} at t = {e['t']} s, {len(self.t)} samples>"


def simulate(
    scenario: Source = None, set: Optional[Mapping[str, Any]] = None, **groups: Any
) -> Run:
    """Simulates one scenario until a stop rule ends it (``dicycle simulate --out``).

    ``scenario``: a scenario file, or a dict with the file's structure; the defaults
    (the seed's rider) if None. ``set``: ``--set`` overrides by key,
    ``{"input.force": 82, "input.beta": "5deg"}``. Keyword groups are the same keys
    grouped: ``input={"force": 82}``; a plain keyword is a top-level key
    (``model="linear"``). Overrides apply in order: ``set``, then the keywords.
    """
    columns, summary, toml = _core.simulate(_scenario(scenario, set, groups))
    return Run(columns, summary, toml)


class Sweep:
    """A finished sweep: ``variants`` (the grid, as variants.csv has it: a pandas
    DataFrame when pandas is installed, else a numpy structured array), ``rounds``
    (every round in the same form: the grid, then each refinement), ``summary``
    (``sweep --format json``: counts, best, boundaries, notes, units), ``units`` and
    ``warnings``."""

    def __init__(self, summary: dict, rounds: list, warnings: list[str]) -> None:
        self.summary: dict = summary
        self.units: dict[str, str] = summary.get("units", {})
        self.warnings: list[str] = list(warnings)
        self.rounds: list[Any] = [_table(r) for r in rounds]
        self.variants: Any = self.rounds[0]

    @property
    def best(self) -> Optional[dict]:
        return self.summary["best"]

    @property
    def counts(self) -> dict:
        return self.summary["counts"]

    @property
    def boundaries(self) -> list:
        return self.summary["boundaries"]

    def __repr__(self) -> str:
        c = self.counts
        return f"<dicycle.Sweep {c['variants']} variants, {c['feasible']} feasible, {c['failed']} failed>"


def _table(columns: list) -> Any:
    try:
        import pandas as pd  # type: ignore[import-untyped, unused-ignore]
    except ImportError:
        return _structured(columns)
    return pd.DataFrame({name: values for name, values in columns})


def _structured(columns: list) -> np.ndarray:
    """A numpy structured array: float64 numbers, bool flags, fixed-width str names."""
    fields = []
    for name, values in columns:
        if isinstance(values, np.ndarray):
            fields.append((name, values.dtype))
        else:
            fields.append((name, f"U{max([1] + [len(v) for v in values])}"))
    n = len(columns[0][1]) if columns else 0
    out = np.zeros(n, dtype=fields)
    for name, values in columns:
        out[name] = values
    return out


def sweep(
    study: Source,
    set: Optional[Mapping[str, Any]] = None,
    progress: Optional[Progress] = None,
    **keys: Any,
) -> Sweep:
    """Runs every variant of a study in parallel (``dicycle sweep``), no files.

    ``study``: a study file or a dict with its structure. ``set`` and keywords: the
    sweep's ``--set`` overrides: study keys (``max_variants=10**6``), axes
    (``vary={"input.force": "30:200:0.5"}``) and base-scenario keys
    (``model="nonlinear"``, ``solver={"rtol": 1e-8}``). ``progress(label, done, total,
    finished)`` is called after each block of variants.
    """
    file, text = _source(study, "study")
    if file is None and text is None:
        raise ValueError("study: give a study file or a dict")
    sets = [f"{k}={v}" for k, v in _sets(set, keys)]
    summary, rounds, warnings = _core.sweep(file, text, sets, progress)
    return Sweep(summary, rounds, warnings)


def ensemble(
    keys: Sequence[str],
    params: Any,
    outcomes: Sequence[str],
    scenario: Source = None,
    set: Optional[Mapping[str, Any]] = None,
    on_error: str = "raise",
    **groups: Any,
) -> np.ndarray:
    """Runs the scenario once per row of ``params`` and returns the outcomes.

    ``keys``: P numeric scenario keys (those a study can vary). ``params``: an (N, P)
    array of their values, in SI (radians). ``outcomes``: M outputs by the names studies
    use (``end.x``, ``end.t``, ``max_speed.v``, ...). Returns an (N, M) float64 array, in
    SI. The rows run in parallel with the GIL released. ``on_error="nan"``: a row that
    fails (or makes no valid scenario) gives NaN instead of raising. ``scenario``, ``set``
    and keywords: the base scenario, as for :func:`simulate`.
    """
    if on_error not in ("raise", "nan"):
        raise ValueError(f'on_error = {on_error!r}: must be "raise" or "nan"')
    keys = [keys] if isinstance(keys, str) else [str(k) for k in keys]
    outcomes = [outcomes] if isinstance(outcomes, str) else [str(o) for o in outcomes]
    arr = np.asarray(params, dtype=np.float64)
    if arr.ndim == 1 and len(keys) == 1:
        arr = arr.reshape(-1, 1)
    if arr.ndim != 2:
        raise ValueError(f"params: expected an (N, {len(keys)}) array, got shape {arr.shape}")
    source = _scenario(scenario, set, groups)
    return _core.ensemble(keys, np.ascontiguousarray(arr), outcomes, source, on_error == "nan")


def linearize(
    scenario: Source = None,
    set: Optional[Mapping[str, Any]] = None,
    numeric: bool = False,
    **groups: Any,
) -> tuple[np.ndarray, np.ndarray]:
    """The planar model linearised about upright (``dicycle linearize``): (A, B) with
    state [x, ẋ, θ, θ̇] and inputs [F, β], ready for python-control.

    ``numeric=True``: the scenario's own right-hand side (plant and drive) by finite
    differences about its trim (``linearize --numeric``); its inputs are the drive's.
    """
    d = _core.linearize(_scenario(scenario, set, groups), bool(numeric))
    if "A" not in d:
        raise ValueError(
            'model = "spatial": its forward-pitch and yaw blocks are two systems; '
            "dicycle.linearize(..., numeric=True) gives the whole A, B"
        )
    return np.array(d["A"], dtype=np.float64), np.array(d["B"], dtype=np.float64)


class Design:
    """An LQR design (``dicycle control design``): ``K`` (F = −K·e), ``P`` (the
    Riccati solution), ``poles`` (of A − bK, complex), ``A``, ``b``, ``q``, ``r``,
    ``residual``, ``units`` and the whole ``json``. Unpacks as ``K, P, poles``, the
    order of python-control's ``lqr``."""

    def __init__(self, d: dict) -> None:
        self.json: dict = d
        self.K: np.ndarray = np.array(d["K"], dtype=np.float64)
        self.P: np.ndarray = np.array(d["P"], dtype=np.float64)
        self.poles: np.ndarray = np.array([complex(p["re"], p["im"]) for p in d["poles"]])
        self.A: np.ndarray = np.array(d["A"], dtype=np.float64)
        self.b: np.ndarray = np.array(d["b"], dtype=np.float64)
        self.q: np.ndarray = np.array(d["q"], dtype=np.float64)
        self.r: float = float(d["r"])
        self.residual: float = float(d["residual"])
        self.units: dict = d["units"]

    def __iter__(self) -> Iterator[np.ndarray]:
        return iter((self.K, self.P, self.poles))

    def __repr__(self) -> str:
        return f"<dicycle.Design K = {np.array2string(self.K, precision=6)}>"


def lqr(
    scenario: Source = None,
    set: Optional[Mapping[str, Any]] = None,
    q: Optional[Sequence[float]] = None,
    r: Optional[float] = None,
    **groups: Any,
) -> Design:
    """The LQR gains of the balance and speed controller (``dicycle control
    design``) on the scenario's design vehicle: ``q`` the diagonal of Q for
    e = [x, ẋ, θ, θ̇], ``r`` the weight on the force (``control.q``, ``control.r``)."""
    extra: dict[str, Any] = {}
    if q is not None:
        extra["control.q"] = [float(x) for x in q]
    if r is not None:
        extra["control.r"] = r
    file, text, sets = _scenario(scenario, set, groups)
    return Design(_core.design((file, text, _sets(extra, {}) + sets)))


design = lqr
