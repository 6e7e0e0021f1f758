"""The exported FMUs from outside, with FMPy (docs/fmu.md): every unit passes
fmpy.validation, and FMPy's own drivers reproduce `dicycle simulate`.

Run by .ci/run: DICYCLE is the dicycle binary (default target/release/dicycle), with
the FMU binary (`cargo build --release -p dicycle-fmu`) beside it.
"""

import csv
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

ROOT = Path(__file__).resolve().parents[2]
DICYCLE = os.environ.get("DICYCLE", str(ROOT / "target" / "release" / "dicycle"))
MODELS = ["linear", "nonlinear", "multibody"]
# The units driven by the hub torque (`export-fmu --drive torque`).
TORQUE = ["nonlinear-torque", "multibody-torque"]
VERSIONS = ["2", "3"]

# The README's S1 run (nonlinear), the seed's Fig. 8 run (linear) and its SimulationX
# run of Fig. 11 (multibody, the built-in seed transporter).
RUNS = {
    "s1": dict(
        model="nonlinear",
        flags=["--force", "294.4", "--beta", "0.01", "--theta0", "0.24", "--stop", "handlebar"],
        start={"input.force": 294.4, "input.beta": 0.01, "theta": 0.24, "stop.rule": 2},
    ),
    "linear-82N": dict(
        model="linear",
        flags=["--force", "82", "--beta", "5deg"],
        start={"input.force": 82.0, "input.beta": np.radians(5.0)},
    ),
    "multibody-fig11": dict(
        model="multibody",
        flags=["--force", "82", "--beta", "5deg", "--theta0", "15deg", "--stop", "handlebar"],
        start={"input.force": 82.0, "input.beta": np.radians(5.0), "theta": np.radians(15.0), "stop.rule": 2},
    ),
    # The hub torque, its reaction on the pitching chassis.
    "s1-torque": dict(
        model="nonlinear",
        fmu="nonlinear-torque",
        flags=["--set", "drive.kind=torque", "--set", "input.torque=40", "--beta", "0.01", "--theta0", "0.24", "--stop", "handlebar"],
        start={"input.torque": 40.0, "input.beta": 0.01, "theta": 0.24, "stop.rule": 2},
    ),
    "multibody-torque": dict(
        model="multibody",
        fmu="multibody-torque",
        flags=["--set", "drive.kind=torque", "--set", "input.torque=40", "--beta", "5deg", "--theta0", "15deg", "--stop", "handlebar"],
        start={"input.torque": 40.0, "input.beta": np.radians(5.0), "theta": np.radians(15.0), "stop.rule": 2},
    ),
}


def dicycle(*args):
    return subprocess.run([DICYCLE, *args], check=True, capture_output=True, text=True)


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("fmus")
    paths = {}
    for fmi in VERSIONS:
        for m in MODELS:
            p = out / f"{m}-fmi{fmi}.fmu"
            dicycle("export-fmu", "--model", m, "--fmi", fmi, "--out", str(p))
            paths[m, fmi] = str(p)
        for name in TORQUE:
            p = out / f"{name}-fmi{fmi}.fmu"
            m = name.removesuffix("-torque")
            dicycle("export-fmu", "--model", m, "--drive", "torque", "--fmi", fmi, "--out", str(p))
            paths[name, fmi] = str(p)
    return paths


def reference(tmp_path, run):
    """dicycle simulate's trajectory.csv: t, x, xdot, theta, thetadot, force."""
    dicycle("simulate", "--model", run["model"], *run["flags"], "--out", str(tmp_path))
    with open(tmp_path / "trajectory.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0][:4] == ["t [s]", "x [m]", "xdot [m/s]", "theta [rad]"]
    return np.array([[float(v) for v in r] for r in rows[1:]])


@pytest.mark.parametrize("fmi", VERSIONS)
@pytest.mark.parametrize("model", MODELS + TORQUE)
def test_every_fmu_passes_fmpy_validation(fmus, model, fmi):
    problems = validate_fmu(fmus[model, fmi])
    assert problems == []
    md = read_model_description(fmus[model, fmi])
    assert md.fmiVersion == ("2.0" if fmi == "2" else "3.0")
    assert md.modelExchange is not None and md.coSimulation is not None
    names = {v.name for v in md.modelVariables}
    command = "input.torque" if model in TORQUE else "input.force"
    assert {"x", "xdot", "theta", "thetadot", "lean", "fallen", command, "input.beta"} <= names
    other = "input.force" if model in TORQUE else "input.torque"
    assert other not in names


def deviations(result, ref):
    """Largest |x| and |theta| differences at the reference's output points before the
    fall (its last row), and the result's held state after it."""
    t_fall = ref[-1, 0]
    dx = dth = 0.0
    matched = 0
    for row in ref[:-1]:
        i = np.flatnonzero(np.abs(result["time"] - row[0]) < 1e-9)
        if len(i) == 0:
            continue
        i = i[0]
        dx = max(dx, abs(result["x"][i] - row[1]))
        dth = max(dth, abs(result["theta"][i] - row[3]))
        matched += 1
    assert matched == len(ref) - 1, f"{matched} of {len(ref) - 1} output points found"
    after = result[result["time"] > t_fall + 1e-9]
    return dx, dth, after, t_fall


@pytest.mark.parametrize("fmi", VERSIONS)
@pytest.mark.parametrize("name", list(RUNS))
# Co-Simulation steps with dicycle's own integrator at the scenario's rtol (1e-9).
# Model Exchange: CVode at its default 1e-9 (the FMU's DefaultExperiment) is 9e-5 off
# on the linear run, whose unstable mode grows e^7.7-fold before the fall; 1e-11 is
# within 1e-6 on both runs (docs/fmu.md).
@pytest.mark.parametrize("kind,tol,rtol", [("CoSimulation", 1e-6, None), ("ModelExchange", 1e-5, 1e-11)])
def test_fmpy_reproduces_dicycle_simulate(fmus, tmp_path, name, kind, tol, rtol, fmi):
    run = RUNS[name]
    ref = reference(tmp_path, run)
    result = simulate_fmu(
        fmus[run.get("fmu", run["model"]), fmi],
        fmi_type=kind,
        start_values=run["start"],
        output_interval=0.01,
        stop_time=ref[-1, 0] + 0.1,
        output=["x", "theta", "fallen"],
        relative_tolerance=rtol,
    )
    dx, dth, after, t_fall = deviations(result, ref)
    print(f"{name} {kind} FMI {fmi}: max |dx| = {dx:.3e} m, max |dtheta| = {dth:.3e} rad")
    assert dx <= tol and dth <= tol
    # Past the fall: fallen, and the state held where the fall happened.
    assert len(after) > 0 and all(after["fallen"])
    assert np.all(np.abs(after["x"] - ref[-1, 1]) <= tol)
    assert np.all(np.abs(after["theta"] - ref[-1, 3]) <= tol)
    # (Model Exchange records the event where CVode located it, within its tolerance.)
    before = result[result["time"] < t_fall - 1e-6]
    assert not any(before["fallen"])
