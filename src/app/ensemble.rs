//! An ensemble: one scenario run N times with P numeric keys set per run, M outputs
//! read from each run. For a caller's own optimiser or Monte Carlo loop (the Python
//! package's `dicycle.ensemble`): no study file, no grid, no files.

use super::Error;
use crate::scenario::{Scenario, ValidScenario};
use crate::study::axis::param_of;
use crate::study::param::Param;
use crate::study::select::Metric;
use rayon::prelude::*;

/// What a run that fails, or a row whose values make no valid scenario, gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OnError {
    /// The first such row (lowest index) ends the ensemble with its error.
    #[default]
    Raise,
    /// Its outputs are NaN; the other rows are unaffected.
    Nan,
}

/// A request: the base scenario, the keys set per run and the outputs read.
#[derive(Debug, Clone)]
pub struct Ensemble<'a> {
    pub scenario: &'a ValidScenario,
    /// P numeric scenario keys (those a study can vary, `parts.<body>.<field>` too).
    pub keys: &'a [String],
    /// N rows of P values each, row after row, in SI (radians, not `5deg`).
    pub values: &'a [f64],
    /// M outputs by the names studies use (`end.x`, `max_speed.v`, ...).
    pub outcomes: &'a [String],
    pub on_error: OnError,
}

/// The keys and outputs of a request, checked before anything runs.
struct Checked {
    params: Vec<(String, Param)>,
    metrics: Vec<Metric>,
}

fn check(req: &Ensemble<'_>) -> Result<Checked, Error> {
    let params = req
        .keys
        .iter()
        .map(|k| param_of(k).map(|p| (k.clone(), p)))
        .collect::<Result<Vec<_>, _>>()?;
    let metrics = req
        .outcomes
        .iter()
        .map(|o| Metric::parse(o).map_err(|m| Error::input(format!("outcomes: {m}"))))
        .collect::<Result<Vec<_>, _>>()?;
    let p = params.len();
    if p == 0 {
        return Err(Error::input("keys: give at least one key to set per run"));
    }
    if !req.values.len().is_multiple_of(p) {
        return Err(Error::input(format!(
            "params: {} values do not make rows of {p} (one value per key)",
            req.values.len()
        )));
    }
    Ok(Checked { params, metrics })
}

/// Runs every row in parallel; returns N·M outputs, row after row, in SI.
///
/// ```
/// use dicycle::app::{self, Ensemble, OnError, ScenarioSpec};
///
/// let base = ScenarioSpec::new().resolve()?;
/// let keys = ["input.force".to_string()];
/// let outcomes = ["end.x".to_string()];
/// let out = app::ensemble(&Ensemble {
///     scenario: &base,
///     keys: &keys,
///     values: &[82.0, 90.0],
///     outcomes: &outcomes,
///     on_error: OnError::Raise,
/// })?;
/// // Row by row what `simulate --force F` gives.
/// for (f, x) in [82.0, 90.0].iter().zip(&out) {
///     let s = ScenarioSpec::new().set("input.force", &f.to_string()).resolve()?;
///     assert_eq!(app::simulate(app::Simulate::new(s))?.run.end.x, *x);
/// }
/// # Ok::<(), dicycle::error::Error>(())
/// ```
pub fn ensemble(req: &Ensemble<'_>) -> Result<Vec<f64>, Error> {
    let c = check(req)?;
    let m = c.metrics.len();
    let p = c.params.len();
    let base: &Scenario = req.scenario;
    let rows: Vec<Result<Vec<f64>, Error>> = req
        .values
        .par_chunks(p)
        .enumerate()
        .map(|(i, row)| run_row(base, &c, row).map_err(|e| in_row(i, e)))
        .collect();
    let mut out = Vec::with_capacity(rows.len() * m);
    for r in rows {
        match (r, req.on_error) {
            (Ok(v), _) => out.extend(v),
            (Err(e), OnError::Raise) => return Err(e),
            (Err(_), OnError::Nan) => out.extend(std::iter::repeat_n(f64::NAN, m)),
        }
    }
    Ok(out)
}

/// `e` naming its row, of the same kind (bad input or a failure).
fn in_row(i: usize, e: Error) -> Error {
    Error::Message {
        kind: e.kind(),
        msg: format!("params row {i}: {e}"),
    }
}

/// One row: the base with the row's values, validated, planned and run.
fn run_row(base: &Scenario, c: &Checked, row: &[f64]) -> Result<Vec<f64>, Error> {
    let mut s = base.clone();
    for ((key, param), &v) in c.params.iter().zip(row) {
        param
            .apply(key, &mut s, v)
            .map_err(|e| Error::input(format!("{key}: {e}")))?;
    }
    let run = s.validated()?.setup()?.run()?;
    Ok(c.metrics.iter().map(|m| m.of(&run)).collect())
}
