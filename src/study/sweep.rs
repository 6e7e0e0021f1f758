//! Runs a study: variants in parallel (rayon), rows streamed in order to CSV, flushed
//! per chunk, resumable. Memory stays flat: one chunk of rows at a time.
//!
//! ```text
//! variant k ─(par_iter over a chunk)─▶ Row ─(in order)─▶ variants.csv, Tally
//! Tally ─▶ best, counts; transitions ─bisect─▶ boundaries; best ─zoom─▶ refine-r.csv
//! ```

use super::classify::{self, Boundary, Indicator};
use super::row::{Columns, MemorySink, Progress, ProgressSink, Row, RowSink};
use super::select::Metric;
use super::shard::{self, Shard, Source};
use super::sinks::{CancelSink, no_parquet, parquet_sink};
use super::tally::Tally;
use super::{Study, lanes, resume, zoom_axis};
use crate::scenario::ValidScenario;
use crate::sim::{Lanes, Setup, StopRule};
use serde_json::{Map, Value, json};
use sha2::{Digest, Sha256};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Rows per parallel chunk: large enough to keep both cores busy, small enough that a
/// kill loses little and memory stays flat.
pub const CHUNK: u64 = 4096;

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

#[derive(Clone, Copy, Default)]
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
    /// Run only this slice of the grid, and say where the study came from in its
    /// manifest (docs/studies.md, "On a cluster").
    pub shard: Option<(Shard, &'a Source)>,
    /// Also write each round as Parquet beside its CSV (`variants.parquet`; feature
    /// `parquet`).
    pub parquet: bool,
    /// SIMD lanes for the variants that allow them (`--lanes`); the rows are the same.
    pub lanes: Lanes,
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
    pub(super) transitions: Vec<(f64, f64, Indicator)>,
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
    let (values, setup) = lanes::variant_setup(study, k, plan);
    let result = setup.and_then(|s| s.run().map_err(|e| e.to_string()));
    lanes::row_of(study, metrics, k, values, result)
}

/// Runs variants `start..` of the study in parallel chunks and gives each chunk's rows,
/// in order, to every sink; then finishes them.
pub fn stream(study: &Study, start: u64, sinks: &mut [&mut dyn RowSink]) -> Result<(), SweepError> {
    stream_planned(study, start, sinks, &|s: &ValidScenario| s.setup())
}

/// [`stream`] with `plan` making each variant's setup: a sweep of any plant.
pub fn stream_planned(
    study: &Study,
    start: u64,
    sinks: &mut [&mut dyn RowSink],
    plan: &Planner<'_>,
) -> Result<(), SweepError> {
    stream_span(study, start..study.count(), sinks, plan)
}

/// [`stream_planned`] over the variants `span` alone (a shard's slice).
pub fn stream_span(
    study: &Study,
    span: Range<u64>,
    sinks: &mut [&mut dyn RowSink],
    plan: &Planner<'_>,
) -> Result<(), SweepError> {
    stream_in(study, span, sinks, plan, Lanes::Auto)
}

/// [`stream_span`] in SIMD `lanes` where the variants allow (docs/studies.md).
fn stream_in(
    study: &Study,
    span: Range<u64>,
    sinks: &mut [&mut dyn RowSink],
    plan: &Planner<'_>,
    lanes: Lanes,
) -> Result<(), SweepError> {
    let metrics = study.metric_columns();
    let total = span.end;
    let mut k0 = span.start;
    while k0 < total {
        // Chunks end on multiples of CHUNK, so that a shard's checksum blocks line up
        // with those of a run on one machine.
        let k1 = ((k0 / CHUNK + 1) * CHUNK).min(total);
        let rows = lanes::rows(study, &metrics, k0..k1, plan, lanes).0;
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

fn run_round(
    study: &Study,
    file: Option<PathBuf>,
    opts: &Options<'_>,
    label: &str,
    notes: &mut Vec<String>,
) -> Result<Round, SweepError> {
    let cols = Columns::of(study);
    let span = match opts.shard {
        Some((shard, _)) => shard.range(study.count()),
        None => 0..study.count(),
    };
    let mut tally = Tally::new(study, &cols);
    let mut start = span.start;
    let mut csv = None;
    let mut pq = parquet_sink(study, file.as_deref(), opts.parquet)?;
    if let Some(path) = &file {
        let w = if opts.resume && path.exists() {
            // The Parquet file is rebuilt from the rows the CSV proves.
            let (mut buf, mut failed) = (vec![], None);
            let (w, v) = resume::resume(path, &cols, span.start, |row| {
                tally.add(&row);
                if let Some(p) = pq.as_mut() {
                    buf.push(row);
                    if buf.len() as u64 == CHUNK {
                        failed = failed.take().or(p.put(&buf).err());
                        buf.clear();
                    }
                }
            })?;
            if let Some(p) = pq.as_mut() {
                failed = failed.take().or(p.put(&buf).err());
            }
            failed.map_or(Ok(()), Err)?;
            if v.rows > span.end - span.start {
                return Err(SweepError::Input(format!(
                    "--resume: {} has more rows than the study (or its shard) has variants",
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
            start += v.rows;
            w
        } else {
            resume::CsvSink::create(path, &cols)?
        };
        csv = Some(w);
    }
    let mut progress = (opts.progress)
        .map(|on| ProgressSink::new(label, start - span.start, span.end - span.start, on));
    let mut sinks: Vec<&mut dyn RowSink> = vec![];
    if let Some(w) = csv.as_mut() {
        sinks.push(w);
    }
    if let Some(p) = pq.as_mut() {
        sinks.push(p.as_mut());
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
    let plan = |s: &ValidScenario| s.setup();
    stream_in(study, start..span.end, &mut sinks, &plan, opts.lanes)?;
    Ok(tally.into_round(file, kept.0))
}

/// The whole study: the grid, refinement rounds, boundaries.
pub fn sweep(study: &Study, opts: &Options<'_>) -> Result<Summary, SweepError> {
    let mut notes = Vec::new();
    // Bad input before --out is touched.
    if opts.parquet && !cfg!(feature = "parquet") {
        return Err(no_parquet());
    }
    if let Some((shard, _)) = opts.shard {
        shard::check_shardable(study, shard, opts.out)?;
    }
    let resume = match opts.out {
        Some(dir) => prepare(study, dir, opts, &mut notes)?,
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
    if let (Some((shard, source)), Some(dir)) = (opts.shard, opts.out) {
        shard::manifest(study, shard, source, true).write(dir)?;
        // The boundaries and notes come from the whole grid: `merge` adds them.
        return Ok(Summary {
            columns: columns(study),
            rounds,
            boundaries: vec![],
            notes,
        });
    }
    finish(study, rounds, notes)
}

/// What follows the grid and its refinements: the Table 4 boundaries by bisection
/// between the grid neighbours that bracket them, and the notes. Also `merge`'s last step.
pub(super) fn finish(
    study: &Study,
    rounds: Vec<Round>,
    mut notes: Vec<String>,
) -> Result<Summary, SweepError> {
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
pub(super) fn prepare(
    study: &Study,
    dir: &Path,
    opts: &Options<'_>,
    notes: &mut Vec<String>,
) -> Result<bool, SweepError> {
    crate::files::prepare_out_dir(dir).map_err(SweepError::Input)?;
    let path = dir.join("study.json");
    let hash = study_hash(study);
    let shard = opts.shard.map(|(s, _)| s);
    if opts.resume && path.exists() {
        shard::check_same_shard(dir, shard)?;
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
    // The manifest first: a folder with a study.json of a shard always has its manifest.
    match opts.shard {
        Some((shard, source)) => shard::manifest(study, shard, source, false).write(dir)?,
        None => shard::remove_manifest(dir)?,
    }
    if opts.resume {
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
                    // Relative to the output folder, so that a merged run writes the same bytes.
                    "file": r.file.as_ref().and_then(|p| p.file_name()).map(|n| n.to_string_lossy()),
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
