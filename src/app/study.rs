//! Studies: a sweep over the varied keys, and the optimiser beyond the grid; the bundled
//! seed files by name.

use super::{Error, assignments};
use crate::bundled;
use crate::scenario::{Scenario, ValidScenario};
use crate::sim::Lanes;
use crate::study::{Columns, Outcome, Study, classify, optimize, sweep};
use serde_json::{Map, Value};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// A study file with `KEY=VALUE` overrides (study keys, axes or base-scenario keys).
pub fn load_study(path: &Path, sets: &[String]) -> Result<Study, Error> {
    Study::load(path, &assignments(sets)?)
}

/// Study TOML `text` (what a Python dict becomes), named `name` in errors, with
/// `KEY=VALUE` overrides as for [`load_study`]; a `scenario_file` in it is relative to
/// the working directory.
pub fn study_from_text(text: &str, name: &str, sets: &[String]) -> Result<Study, Error> {
    Study::parse(text, name, Path::new("."), &assignments(sets)?)
}

fn bundled_file(path: &str) -> Result<bundled::Bundled, Error> {
    bundled::get(path).ok_or_else(|| Error::failure(format!("{path}: not bundled")))
}

/// A bundled scenario (`scenarios/<name>.toml`), as the file pins it.
pub fn bundled_scenario(path: &str) -> Result<ValidScenario, Error> {
    bundled_scenario_with(path, &[])
}

/// A bundled scenario with `key = value` overrides, as `--scenario FILE --set ...`.
pub fn bundled_scenario_with(path: &str, sets: &[(&str, &str)]) -> Result<ValidScenario, Error> {
    let b = bundled_file(path)?;
    let sets: Vec<_> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    Scenario::resolve_text(b.text, b.path, Path::new("scenarios"), &sets)
}

/// A bundled study (`studies/<name>.toml`), as the file pins it.
pub fn bundled_study(path: &str) -> Result<Study, Error> {
    let b = bundled_file(path)?;
    let dir = Path::new("studies");
    let mut table = crate::text::parse_table(b.text, b.path)?;
    // Its component file is bundled too: taken out and read from memory (under the name
    // the CLI gives it), so that the study runs from any working directory, as the
    // server's /report/ does.
    let named = match table.get_mut("scenario") {
        Some(toml::Value::Table(t)) => t.remove("components"),
        _ => None,
    };
    let mut study = Study::from_table(table, dir, &[])?;
    if let Some(toml::Value::String(rel)) = named {
        let name = dir.join(&rel).display().to_string();
        let model = bundled::MODELS
            .iter()
            .find(|m| m.path == lexical(&name))
            .ok_or_else(|| Error::failure(format!("{path}: components = {rel:?}: not bundled")))?;
        study.base = study.base.with_components_text(&name, model.text)?;
        study.base.validate()?;
    }
    Ok(study)
}

/// `studies/../models/x.toml` as `models/x.toml`: `.` and `dir/..` taken out.
fn lexical(path: &str) -> String {
    let mut parts: Vec<&str> = vec![];
    for p in path.split('/') {
        match p {
            "." | "" => {}
            ".." if parts.last().is_some_and(|l| *l != "..") => {
                parts.pop();
            }
            _ => parts.push(p),
        }
    }
    parts.join("/")
}

/// A request to run every variant of a study.
pub struct Sweep<'a> {
    pub study: &'a Study,
    /// Where variants.csv (and the round files) stream to.
    pub out: Option<PathBuf>,
    /// Carry on an interrupted sweep in `out`.
    pub resume: bool,
    /// Told after each block of rows: a front-end draws its progress with it.
    pub progress: Option<&'a dyn Fn(crate::study::Progress<'_>)>,
    /// Keep every round's rows in memory, for [`variants_table`].
    pub keep_rows: bool,
    /// Run one slice of the grid and write its manifest (`dicycle sweep --shard`); the
    /// source is where `merge` loads the study again.
    pub shard: Option<(crate::study::shard::Shard, crate::study::shard::Source)>,
    /// Also write each round as Parquet (feature `parquet`; else bad input).
    pub parquet: bool,
}

/// A finished sweep: the summary (counts, best, boundaries, rounds), the unit of every
/// column, what the study asked to find but the grid did not bracket, and the time taken.
pub struct Swept {
    pub summary: sweep::Summary,
    pub units: Map<String, Value>,
    pub warnings: Vec<String>,
    pub elapsed: Duration,
}

/// Runs every variant of `req.study` in parallel, then the refinement rounds.
///
/// ```
/// use dicycle::app;
///
/// let study = app::bundled_study("studies/table4.toml")?;
/// let req = app::Sweep { study: &study, out: None, resume: false, progress: None, keep_rows: false, shard: None, parquet: false };
/// let swept = app::sweep(req)?;
/// // F from 30 to 100 N in 0.5 N steps (seed Table 4).
/// assert_eq!(swept.summary.counts().variants, 141);
/// // The fall direction flips at the linear model's trim force A·g·β (docs/model.md).
/// let base = study.base.clone().validated()?;
/// let trim = dicycle::model::linear::trim_linear(&base.planar()).force;
/// let flip = swept.summary.boundaries.last().expect("located").at;
/// assert!((flip - trim).abs() < 1e-6 * trim);
/// assert_eq!(swept.units["input.force"], "N");
/// # Ok::<(), dicycle::error::Error>(())
/// ```
pub fn sweep(req: Sweep<'_>) -> Result<Swept, Error> {
    sweep_with(req, None, Lanes::Auto)
}

/// [`sweep()`] with the variants that allow it solved in `lanes` (the CLI's `--lanes`;
/// the rows are the same at every width, docs/studies.md).
pub fn sweep_lanes(req: Sweep<'_>, lanes: Lanes) -> Result<Swept, Error> {
    sweep_with(req, None, lanes)
}

/// [`sweep()`], stopped after the block of rows running when `cancel` is set (its rows
/// are in variants.csv; `--resume` carries on from there): a server's cancellable job.
pub fn sweep_until(req: Sweep<'_>, cancel: &std::sync::atomic::AtomicBool) -> Result<Swept, Error> {
    sweep_with(req, Some(cancel), Lanes::Auto)
}

fn sweep_with(
    req: Sweep<'_>,
    cancel: Option<&std::sync::atomic::AtomicBool>,
    lanes: Lanes,
) -> Result<Swept, Error> {
    let started = Instant::now();
    let opts = sweep::Options {
        out: req.out.as_deref(),
        resume: req.resume,
        progress: req.progress,
        keep_rows: req.keep_rows,
        cancel,
        shard: req.shard.as_ref().map(|(s, src)| (*s, src)),
        parquet: req.parquet,
        lanes,
    };
    let summary = sweep::sweep(req.study, &opts)?;
    let elapsed = started.elapsed();
    Ok(Swept {
        units: sweep::column_units(req.study),
        warnings: classify::missing_boundaries(req.study, &summary.boundaries),
        summary,
        elapsed,
    })
}

/// A request to search the study's numeric ranges for the best feasible point.
pub struct Optimize<'a> {
    pub study: &'a Study,
    /// The final mesh as a fraction of each variable's range, in (0, 1).
    pub tol: f64,
}

/// The optimum, the unit of every field, and the objective's output and unit.
pub struct Optimized {
    pub optimum: optimize::Optimum,
    pub units: Map<String, Value>,
    pub objective: (&'static str, &'static str),
}

/// A bounded pattern search started from the grid's best (docs/studies.md).
pub fn optimize(req: Optimize<'_>) -> Result<Optimized, Error> {
    let tol = req.tol;
    if !(tol > 0.0 && tol < 1.0) {
        return Err(Error::input(format!("--tol = {tol}: must be in (0, 1)")));
    }
    let settings = optimize::Settings {
        tol,
        ..Default::default()
    };
    let optimum = optimize::optimize(req.study, &settings)?;
    let mut units = sweep::column_units(req.study);
    let objective = req
        .study
        .objective
        .map_or(("", ""), |o| (o.metric.path(), o.metric.dim().si_unit()));
    units.insert("improvement".into(), objective.1.into());
    Ok(Optimized {
        optimum,
        units,
        objective,
    })
}

/// One column of [`variants_table`].
#[derive(Debug, Clone, PartialEq)]
pub enum TableColumn {
    /// Numbers in SI; NaN where the variant did not run.
    Num(Vec<f64>),
    /// Names (the model, `end.reason`, `class`, `error`): empty where there is none.
    Text(Vec<String>),
    Bool(Vec<bool>),
}

/// The rows a round kept ([`Sweep::keep_rows`]) as columns, named and ordered as in its
/// variants.csv: the varied keys, `end.reason`, the outputs, `feasible`, `class` (when
/// classifying) and `error`.
pub fn variants_table(round: &sweep::Round) -> Vec<(String, TableColumn)> {
    let cols = Columns::of(&round.study);
    let rows = &round.rows;
    let text =
        |f: &dyn Fn(&crate::study::Row) -> String| TableColumn::Text(rows.iter().map(f).collect());
    let mut out = Vec::new();
    for (a, (key, model)) in cols.axes.iter().enumerate() {
        let col = match model {
            true => text(&|r| r.values[a].text()),
            false => TableColumn::Num(
                rows.iter()
                    .map(|r| r.values[a].num().unwrap_or(f64::NAN))
                    .collect(),
            ),
        };
        out.push((key.clone(), col));
    }
    let reason = text(&|r| r.ran().map_or("", |x| x.reason.name()).to_string());
    out.push(("end.reason".into(), reason));
    for (i, m) in cols.metrics.iter().enumerate() {
        let v = rows
            .iter()
            .map(|r| r.ran().map_or(f64::NAN, |x| x.metrics[i]));
        out.push((m.path().into(), TableColumn::Num(v.collect())));
    }
    let feasible = rows.iter().map(|r| r.feasible()).collect();
    out.push(("feasible".into(), TableColumn::Bool(feasible)));
    if cols.classify {
        let class = |r: &crate::study::Row| r.ran().and_then(|x| x.class).map_or("", |c| c.name());
        out.push(("class".into(), text(&|r| class(r).to_string())));
    }
    let error = text(&|r| match &r.outcome {
        Outcome::Failed(e) => e.clone(),
        Outcome::Ran(_) => String::new(),
    });
    out.push(("error".into(), error));
    out
}
