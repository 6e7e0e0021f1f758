//! `dicycle._core`: the compiled half of the Python package. Each function takes a
//! scenario or study (a file, or TOML text the Python half made from a dict) and
//! `--set` pairs, calls `dicycle::app` with the GIL released ([`Python::detach`]), and
//! hands back what the CLI's `output` functions give, as Python objects. The Python
//! half (`dicycle/__init__.py`) shapes the arguments and the results
//! (docs/python.md, docs/decisions.md "Python package").

mod convert;

use convert::{json_to_py, table_to_py};
use dicycle::app::{self, Error, Kind, ScenarioSpec};
use dicycle::output;
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Mutex;

create_exception!(
    _core,
    DicycleError,
    PyException,
    "A failure while running valid input (the CLI's exit status 1): a solver that could \
     not finish, a file that could not be written."
);

/// Bad input is a `ValueError`, a failure a [`DicycleError`]; the message is the one the
/// CLI prints after `error: `.
fn py_err(e: Error) -> PyErr {
    match e.kind() {
        Kind::Input => PyValueError::new_err(e.one_line()),
        Kind::Failure => DicycleError::new_err(e.one_line()),
    }
}

/// A scenario as the Python half passes it: `(file, text, sets)`, a file or TOML text
/// (or neither: the defaults), then the `--set` pairs in order.
type Source = (Option<PathBuf>, Option<String>, Vec<(String, String)>);

/// The scenario request of a [`Source`].
fn spec((file, text, sets): Source) -> ScenarioSpec {
    let mut s = ScenarioSpec::new();
    if let Some(f) = file {
        s = s.file(f);
    }
    if let Some(t) = text {
        s = s.text(t);
    }
    s.sets = sets;
    s
}

/// One run, sampled every `output.dt`: `(columns, summary, scenario_toml)` with
/// `columns` a list of `(name, unit, float64 array)` as trajectory.csv heads them and
/// `summary` the object `simulate --format json` prints.
#[pyfunction]
fn simulate<'py>(py: Python<'py>, source: Source) -> PyResult<Bound<'py, PyAny>> {
    let (cols, json, toml) = py
        .detach(|| {
            let scenario = spec(source).resolve()?;
            let sim = app::simulate(app::Simulate::new(scenario).sampled(true))?;
            let samples = sim.samples.as_deref().unwrap_or_default();
            let cols = output::trajectory_columns(&sim.run, samples);
            let json = output::run_json(&sim.scenario, &sim.run);
            let toml = sim.scenario.to_toml().map_err(Error::failure)?;
            Ok((cols, json, toml))
        })
        .map_err(py_err)?;
    let columns = cols
        .into_iter()
        .map(|c| (c.name, c.unit, PyArray1::from_vec(py, c.values)))
        .collect::<Vec<_>>();
    Ok((columns, json_to_py(py, &json)?, toml)
        .into_pyobject(py)?
        .into_any())
}

/// A study's sweep: `(summary, rounds, warnings)`, `summary` as `sweep --format json`
/// prints it and `rounds` one list of `(column, values)` per round (the grid, then each
/// refinement), columns as in variants.csv. `progress(label, done, total, finished)`
/// is called after each block of variants, with the GIL held.
#[pyfunction]
#[pyo3(signature = (file, text, sets, progress=None))]
fn sweep<'py>(
    py: Python<'py>,
    file: Option<PathBuf>,
    text: Option<String>,
    sets: Vec<String>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let failed: Mutex<Option<PyErr>> = Mutex::new(None);
    let result = py.detach(|| {
        let study = match (&file, &text) {
            (Some(f), _) => app::load_study(f, &sets)?,
            (None, Some(t)) => app::study_from_text(t, "study", &sets)?,
            (None, None) => return Err(Error::input("study: give a study file or a dict")),
        };
        let tell = |p: dicycle::study::Progress<'_>| {
            let Some(cb) = &progress else { return };
            Python::attach(|py| {
                let args = (p.label, p.done, p.total, p.finished);
                if let Err(e) = cb.call1(py, args) {
                    let mut slot = failed.lock().unwrap_or_else(|p| p.into_inner());
                    slot.get_or_insert(e);
                }
            });
        };
        let swept = app::sweep(app::Sweep {
            study: &study,
            out: None,
            resume: false,
            progress: progress.is_some().then_some(&tell as _),
            keep_rows: true,
            shard: None,
            parquet: false,
        })?;
        let tables: Vec<_> = swept
            .summary
            .rounds
            .iter()
            .map(app::variants_table)
            .collect();
        Ok((output::sweep_json(&swept), tables, swept.warnings))
    });
    if let Some(e) = failed.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    let (json, tables, warnings) = result.map_err(py_err)?;
    let rounds = tables
        .into_iter()
        .map(|t| table_to_py(py, t))
        .collect::<PyResult<Vec<_>>>()?;
    Ok((json_to_py(py, &json)?, rounds, warnings)
        .into_pyobject(py)?
        .into_any())
}

/// `params` (N, P) float64 → (N, M) float64: one run per row with the row's values for
/// `keys`, the `outcomes` of each. `nan`: a failing row gives NaN instead of raising.
#[pyfunction]
fn ensemble<'py>(
    py: Python<'py>,
    keys: Vec<String>,
    params: PyReadonlyArray2<'py, f64>,
    outcomes: Vec<String>,
    source: Source,
    nan: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let (n, p) = (params.shape()[0], params.shape()[1]);
    if p != keys.len() {
        return Err(PyValueError::new_err(format!(
            "params: {p} columns for {} keys (one column per key)",
            keys.len()
        )));
    }
    let values: Vec<f64> = params.as_array().iter().copied().collect();
    let m = outcomes.len();
    let out = py
        .detach(|| {
            let scenario = spec(source).resolve()?;
            app::ensemble(&app::Ensemble {
                scenario: &scenario,
                keys: &keys,
                values: &values,
                outcomes: &outcomes,
                on_error: match nan {
                    true => app::OnError::Nan,
                    false => app::OnError::Raise,
                },
            })
        })
        .map_err(py_err)?;
    let out = if n == 0 { vec![] } else { out };
    Ok(PyArray1::from_vec(py, out).reshape([n, m])?.into_any())
}

/// `f` with the GIL released; its JSON as Python objects.
fn json_call<'py>(
    py: Python<'py>,
    f: impl FnOnce() -> Result<serde_json::Value, Error> + Send,
) -> PyResult<Bound<'py, PyAny>> {
    let json = py.detach(f).map_err(py_err)?;
    json_to_py(py, &json)
}

/// The object `linearize --format json` prints (with `numeric`, `linearize --numeric`).
#[pyfunction]
fn linearize<'py>(py: Python<'py>, source: Source, numeric: bool) -> PyResult<Bound<'py, PyAny>> {
    json_call(py, || {
        let scenario = spec(source).resolve()?;
        if numeric {
            let lin = app::linearize_numeric(&scenario)?;
            return Ok(output::linearize::numeric_json(&lin, None));
        }
        if scenario.model == dicycle::model::ModelKind::Spatial {
            let (p, l) = app::linearize_spatial(&scenario)?;
            return Ok(output::spatial::linearize_json(&p, &l));
        }
        let planar = app::linearize(&scenario)?;
        Ok(output::linearize_json(&scenario, &planar))
    })
}

/// The object `control design --format json` prints: K, P, the closed-loop poles.
#[pyfunction]
fn design<'py>(py: Python<'py>, source: Source) -> PyResult<Bound<'py, PyAny>> {
    json_call(py, || {
        let scenario = app::control_scenario(&spec(source), &[])?;
        Ok(output::control::design_json(&app::design(&scenario)?))
    })
}

#[pymodule]
#[pyo3(name = "_core")]
fn core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("DicycleError", m.py().get_type::<DicycleError>())?;
    m.add("__version__", dicycle::VERSION)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(ensemble, m)?)?;
    m.add_function(wrap_pyfunction!(linearize, m)?)?;
    m.add_function(wrap_pyfunction!(design, m)?)?;
    Ok(())
}
