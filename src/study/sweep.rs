//! Runs a study: variants in parallel (rayon), rows streamed in order to CSV, flushed
//! per chunk, resumable. Memory stays flat: one chunk of rows at a time.
//!
//! ```text
//! variant k ─(par_iter over a chunk)─▶ Row ─(in order)─▶ variants.csv, Tally
//! Tally ─▶ best, counts; transitions ─bisect─▶ boundaries; best ─zoom─▶ refine-r.csv
//! ```

use super::axis::AxisValue;
use super::classify::{self, Boundary, Indicator};
use super::row::{Columns, MemorySink, Progress, ProgressSink, Row, RowSink};
use super::select::Metric;
use super::{Study, resume, zoom_axis};
use crate::scenario::ValidScenario;
use crate::sim::{Lanes, Run, Setup, StopRule};
use serde_json::{Map, Value, json};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// Rows per parallel chunk: large enough to keep both cores busy, small enough that a
/// kill loses little and memory stays flat.
const CHUNK: u64 = 4096;

#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// Bad input: exit status 2.
    #[error("{0}")]
    Input(String),
    /// Failure while running (I/O): exit status 1.
    #[error("{0}")]
    Io(String),
    /// Stopped by [`Options::cancel`] after a block of rows (all written).
    #[error("sweep: cancelled")]
    Cancelled,
}

#[derive(Clone, Copy)]
pub struct Options<'a> {
    pub out: Option<&'a Path>,
    pub resume: bool,
    /// Told after each block of rows; a front-end draws its progress bar with it.
    pub progress: Option<&'a dyn Fn(Progress<'_>)>,
    /// Keep every round's rows in memory ([`Round::rows`]): for a front-end that hands
    /// them on as a table (the Python package) rather than reading variants.csv.
    pub keep_rows: bool,
    /// Set (by another thread) to stop after the current block; its rows are written.
    pub cancel: Option<&'a std::sync::atomic::AtomicBool>,
    /// SIMD lanes for the variants that allow them (`--lanes`); the rows are the same.
    pub lanes: Lanes,
}

/// Stops the sweep after a block once its flag is set: the last sink of a round, so
/// the block's rows are in the file first.
struct CancelSink<'a>(&'a std::sync::atomic::AtomicBool);

impl RowSink for CancelSink<'_> {
    fn put(&mut self, _rows: &[Row]) -> Result<(), SweepError> {
        match self.0.load(std::sync::atomic::Ordering::Relaxed) {
            true => Err(SweepError::Cancelled),
            false => Ok(()),
        }
    }
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Counts {
    pub variants: u64,
    pub feasible: u64,
    pub failed: u64,
}

/// The best feasible variant of a round.
#[derive(Debug, Clone, PartialEq)]
pub struct Best {
    /// The objective, signed so that larger is better.
    pub score: f64,
    pub index: u64,
    pub row: Row,
}

/// One round (the grid, or a refinement) as it was streamed.
#[derive(Debug, Clone)]
pub struct Round {
    pub study: Study,
    pub file: Option<PathBuf>,
    pub counts: Counts,
    pub best: Option<Best>,
    /// Consecutive variants whose indicators differ (single-axis studies).
    transitions: Vec<(f64, f64, Indicator)>,
    /// Every row of the round, in order, with [`Options::keep_rows`] (else empty).
    pub rows: Vec<Row>,
}

#[derive(Debug, Clone)]
pub struct Summary {
    pub columns: Vec<String>,
    pub rounds: Vec<Round>,
    pub boundaries: Vec<Boundary>,
    pub notes: Vec<String>,
}

/// The column names: varied keys, then outputs, feasible, class, error.
pub fn columns(study: &Study) -> Vec<String> {
    Columns::of(study).names()
}

/// Unit of every column.
pub fn column_units(study: &Study) -> Map<String, Value> {
    let mut m = Map::new();
    for a in &study.axes {
        m.insert(a.key().to_string(), a.unit().into());
    }
    for metric in study.metric_columns() {
        m.insert(metric.path().into(), metric.dim().si_unit().into());
    }
    m
}

/// sha256 of the resolved study and the crate version: what `--resume` checks.
pub fn study_hash(study: &Study) -> String {
    let text =
        serde_json::to_string(&json!({ "study": study.to_json(), "version": crate::VERSION }))
            .expect("json");
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// How a variant's validated scenario becomes a solve: [`ValidScenario::setup`] for the
/// built-in plants; a caller with its own plant passes its own ([`stream_planned`]).
pub type Planner<'p> = dyn Fn(&ValidScenario) -> Result<Setup, crate::error::Error> + Sync + 'p;

/// Variant `k` of a study, run: its typed row.
pub fn evaluate(study: &Study, metrics: &[Metric], k: u64) -> Row {
    evaluate_planned(study, metrics, k, &|s: &ValidScenario| s.setup())
}

/// [`evaluate`] with `plan` making each variant's setup.
pub fn evaluate_planned(study: &Study, metrics: &[Metric], k: u64, plan: &Planner<'_>) -> Row {
    let (values, setup) = variant_setup(study, k, plan);
    let result = setup.and_then(|s| s.run().map_err(|e| e.to_string()));
    row_of(study, metrics, k, values, result)
}

/// Variant `k`'s axis values and setup (or why it has none).
pub(super) fn variant_setup(
    study: &Study,
    k: u64,
    plan: &Planner<'_>,
) -> (Vec<AxisValue>, Result<Setup, String>) {
    let mut idx = vec![0; study.axes.len()];
    study.indices(k, &mut idx);
    let values = study
        .axes
        .iter()
        .zip(&idx)
        .map(|(a, &i)| a.value(i))
        .collect();
    let setup = study
        .variant_at(&idx)
        .map_err(|e| e.to_string())
        .and_then(|s| plan(&s).map_err(|e| e.to_string()));
    (values, setup)
}

/// Variant `k`'s row from its run.
pub(super) fn row_of(
    study: &Study,
    metrics: &[Metric],
    k: u64,
    values: Vec<AxisValue>,
    result: Result<Run, String>,
) -> Row {
    match result {
        Ok(run) => Row::of_run(study, metrics, k, values, &run),
        Err(e) => Row::failed(k, values, &e),
    }
}

/// Runs variants `start..` of the study in parallel chunks and gives each chunk's rows,
/// in order, to every sink; then finishes them.
pub fn stream(study: &Study, start: u64, sinks: &mut [&mut dyn RowSink]) -> Result<(), SweepError> {
    stream_lanes(study, start, sinks, Lanes::Auto)
}

/// [`stream`] solving in `lanes` where the variants allow (docs/studies.md).
pub fn stream_lanes(
    study: &Study,
    start: u64,
    sinks: &mut [&mut dyn RowSink],
    lanes: Lanes,
) -> Result<(), SweepError> {
    stream_in(study, start, sinks, &|s: &ValidScenario| s.setup(), lanes)
}

/// [`stream`] with `plan` making each variant's setup: a sweep of any plant.
pub fn stream_planned(
    study: &Study,
    start: u64,
    sinks: &mut [&mut dyn RowSink],
    plan: &Planner<'_>,
) -> Result<(), SweepError> {
    stream_in(study, start, sinks, plan, Lanes::Auto)
}

fn stream_in(
    study: &Study,
    start: u64,
    sinks: &mut [&mut dyn RowSink],
    plan: &Planner<'_>,
    lanes: Lanes,
) -> Result<(), SweepError> {
    let metrics = study.metric_columns();
    let total = study.count();
    let mut k0 = start;
    while k0 < total {
        let k1 = (k0 + CHUNK).min(total);
        let rows = super::lanes::rows(study, &metrics, k0..k1, plan, lanes).0;
        for s in sinks.iter_mut() {
            s.put(&rows)?;
        }
        k0 = k1;
    }
    sinks.iter_mut().try_for_each(|s| s.finish())
}

/// Every row of a study, in memory (no files).
pub fn rows(study: &Study) -> Result<Vec<Row>, SweepError> {
    let mut mem = MemorySink::default();
    stream(study, 0, &mut [&mut mem])?;
    Ok(mem.0)
}

/// Running totals over the rows in order; rebuilt from the CSV on resume.
struct Tally<'a> {
    study: &'a Study,
    cols: &'a Columns,
    objective_col: Option<usize>,
    counts: Counts,
    best: Option<Best>,
    prev: Option<Row>,
    transitions: Vec<(f64, f64, Indicator)>,
}

impl Tally<'_> {
    fn indicator(&self, row: &Row, ind: Indicator) -> Option<bool> {
        let ran = row.ran()?;
        let metric = |m| self.cols.metric(m).map(|i| ran.metrics[i]);
        match ind {
            Indicator::StartXddot => metric(Metric::StartXddot).map(|v| v > 0.0),
            Indicator::EndX => metric(Metric::EndX).map(|v| v >= 0.0),
            Indicator::FallDirection => Some(ran.reason == crate::sim::EndReason::FellBackward),
        }
    }

    fn add(&mut self, row: &Row) {
        self.counts.variants += 1;
        if row.ran().is_none() {
            self.counts.failed += 1;
        }
        if let Some(ran) = row.ran().filter(|r| r.feasible) {
            self.counts.feasible += 1;
            if let (Some(obj), Some(col)) = (self.study.objective, self.objective_col) {
                let score = obj.score(ran.metrics[col]);
                if self.best.as_ref().is_none_or(|b| score > b.score) {
                    self.best = Some(Best {
                        score,
                        index: row.index,
                        row: row.clone(),
                    });
                }
            }
        }
        if self.study.classify.is_some_and(|c| c.boundaries) {
            if let Some(prev) = &self.prev {
                for ind in Indicator::ALL {
                    if let (Some(a), Some(b)) =
                        (self.indicator(prev, ind), self.indicator(row, ind))
                        && a != b
                    {
                        let at = |r: &Row| r.values[0].num().unwrap_or(f64::NAN);
                        self.transitions.push((at(prev), at(row), ind));
                    }
                }
            }
            self.prev = Some(row.clone());
        }
    }
}

impl RowSink for Tally<'_> {
    fn put(&mut self, rows: &[Row]) -> Result<(), SweepError> {
        rows.iter().for_each(|r| self.add(r));
        Ok(())
    }
}

fn run_round(
    study: &Study,
    file: Option<PathBuf>,
    opts: &Options<'_>,
    label: &str,
    notes: &mut Vec<String>,
) -> Result<Round, SweepError> {
    let cols = Columns::of(study);
    let total = study.count();
    let mut tally = Tally {
        study,
        cols: &cols,
        objective_col: study.objective.and_then(|o| cols.metric(o.metric)),
        counts: Counts::default(),
        best: None,
        prev: None,
        transitions: vec![],
    };
    let mut start = 0u64;
    let mut csv = None;
    if let Some(path) = &file {
        let w = if opts.resume && path.exists() {
            let (w, v) = resume::resume(path, &cols, |row| tally.add(&row))?;
            if v.rows > total {
                return Err(SweepError::Input(format!(
                    "--resume: {} has more rows than the study has variants",
                    path.display()
                )));
            }
            if v.damaged {
                notes.push(format!(
                    "--resume: {} did not match its checksums after row {} (changed after it was written); the rest was run again",
                    path.display(),
                    v.rows
                ));
            }
            start = v.rows;
            w
        } else {
            resume::CsvSink::create(path, &cols)?
        };
        csv = Some(w);
    }
    let mut progress = opts
        .progress
        .map(|on| ProgressSink::new(label, start, total, on));
    let mut sinks: Vec<&mut dyn RowSink> = vec![];
    if let Some(w) = csv.as_mut() {
        sinks.push(w);
    }
    sinks.push(&mut tally);
    if let Some(p) = progress.as_mut() {
        sinks.push(p);
    }
    let mut kept = MemorySink::default();
    if opts.keep_rows {
        sinks.push(&mut kept);
    }
    let mut cancel = opts.cancel.map(CancelSink);
    if let Some(c) = cancel.as_mut() {
        sinks.push(c);
    }
    stream_lanes(study, start, &mut sinks, opts.lanes)?;
    Ok(Round {
        study: study.clone(),
        file,
        counts: tally.counts,
        best: tally.best,
        transitions: tally.transitions,
        rows: kept.0,
    })
}

/// The whole study: the grid, refinement rounds, boundaries.
pub fn sweep(study: &Study, opts: &Options<'_>) -> Result<Summary, SweepError> {
    let mut notes = Vec::new();
    let resume = match opts.out {
        Some(dir) => prepare(study, dir, opts.resume, &mut notes)?,
        None => false,
    };
    let opts = &Options { resume, ..*opts };
    let file = |name: &str| opts.out.map(|d| d.join(name));
    let mut rounds = vec![run_round(
        study,
        file("variants.csv"),
        opts,
        "grid",
        &mut notes,
    )?];
    if let Some(r) = study.refine {
        for i in 1..=r.rounds {
            let last = rounds.last().expect("a round ran");
            let Some(best) = &last.best else { break };
            let mut idx = vec![0; last.study.axes.len()];
            last.study.indices(best.index, &mut idx);
            let mut next = last.study.clone();
            next.mode = super::Mode::Grid;
            next.axes = last
                .study
                .axes
                .iter()
                .zip(&idx)
                .map(|(a, &j)| zoom_axis(a, j, r))
                .collect::<Result<_, _>>()
                .map_err(|e| SweepError::Input(e.to_string()))?;
            if next.count() > study.max_variants {
                return Err(SweepError::Input(format!(
                    "refine: round {i} has {} variants, over max_variants",
                    next.count()
                )));
            }
            let round = run_round(
                &next,
                file(&format!("refine-{i}.csv")),
                opts,
                &format!("refine {i}"),
                &mut notes,
            )?;
            rounds.push(round);
        }
    }
    let mut boundaries = Vec::new();
    if let (Some(_), Some(p)) = (study.classify, study.axes[0].param()) {
        for &(a, b, ind) in &rounds[0].transitions {
            boundaries.push(classify::bisect(study, p, ind, a, b).map_err(SweepError::Io)?);
        }
    }
    let keys: Vec<&str> = study.axes.iter().map(|a| a.key()).collect();
    if study.base.stop.rule == StopRule::Handlebar
        && keys.contains(&"initial.theta")
        && keys.contains(&"input.beta")
    {
        notes.push(
            "under the handlebar stop rule initial.theta and input.beta enter only through their sum: variants with equal theta0 + beta are the same run, so the objective is flat along theta0 - beta".into(),
        );
    }
    Ok(Summary {
        columns: columns(study),
        rounds,
        boundaries,
        notes,
    })
}

/// Creates the output folder and `study.json`, or checks it when resuming. Returns
/// whether there is a run to resume: a folder without `study.json` (the first run was
/// stopped before it wrote it) starts from the beginning.
fn prepare(
    study: &Study,
    dir: &Path,
    resume: bool,
    notes: &mut Vec<String>,
) -> Result<bool, SweepError> {
    crate::files::prepare_out_dir(dir).map_err(SweepError::Input)?;
    let path = dir.join("study.json");
    let hash = study_hash(study);
    if resume && path.exists() {
        let text = crate::scenario::read_text(&path, "--resume")
            .map_err(|e| SweepError::Input(e.to_string()))?;
        let old: Value = serde_json::from_str(&text)
            .map_err(|e| SweepError::Input(format!("--resume: {}: {e}", path.display())))?;
        if old["hash"].as_str() != Some(hash.as_str()) {
            return Err(SweepError::Input(format!(
                "--resume: the study changed since {} was written (hash {} there, {hash} now); rerun without --resume",
                path.display(),
                old["hash"].as_str().unwrap_or("?")
            )));
        }
        return Ok(true);
    }
    if resume {
        notes.push(format!(
            "--resume: {} did not exist (the first run stopped before writing it); the sweep started from the beginning",
            path.display()
        ));
    }
    let doc = json!({
        "study": study.to_json(),
        "hash": hash,
        "columns": columns(study),
        "units": column_units(study),
        "version": crate::VERSION,
    });
    // Atomic: a kill leaves either no study.json or a whole one.
    crate::files::write_file(&path, format!("{doc:#}\n").as_bytes()).map_err(SweepError::Io)?;
    Ok(false)
}

impl Summary {
    pub fn counts(&self) -> Counts {
        self.rounds.iter().fold(Counts::default(), |a, r| Counts {
            variants: a.variants + r.counts.variants,
            feasible: a.feasible + r.counts.feasible,
            failed: a.failed + r.counts.failed,
        })
    }

    /// The best feasible variant over all rounds (the first of equals).
    pub fn best(&self) -> Option<(&Round, &Best)> {
        let mut out: Option<(&Round, &Best)> = None;
        for r in &self.rounds {
            if let Some(b) = &r.best
                && out.is_none_or(|(_, o)| b.score > o.score)
            {
                out = Some((r, b));
            }
        }
        out
    }

    pub fn to_json(&self) -> Value {
        let rounds: Vec<Value> = self
            .rounds
            .iter()
            .map(|r| {
                json!({
                    "file": r.file.as_ref().map(|p| p.display().to_string()),
                    "counts": r.counts,
                    "best": r.best.as_ref().map(|b| Columns::of(&r.study).json(&b.row)),
                })
            })
            .collect();
        json!({
            "counts": self.counts(),
            "best": self.best().map(|(r, b)| Columns::of(&r.study).json(&b.row)),
            "rounds": rounds,
            "boundaries": self.boundaries,
            "notes": self.notes,
            "version": crate::VERSION,
        })
    }
}
