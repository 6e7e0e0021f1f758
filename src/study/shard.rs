//! Deterministic slices of a study (or a Monte Carlo) for a cluster scheduler, and the
//! manifest each slice leaves beside its rows (docs/studies.md, "On a cluster").
//!
//! ```text
//! --shard I/N | SLURM_ARRAY_TASK_* | JOB_COMPLETION_INDEX ─▶ Shard ─range(total)─▶ start..end
//! a shard's --out DIR: study.json, variants.csv (its rows), shard.json (this manifest)
//! ```

use super::Study;
use super::sweep::SweepError;
use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// The most slices a run may be cut into (Slurm's own array limit is far below it).
pub const MAX_SHARDS: u64 = 1_000_000;

/// The file a shard writes beside its rows.
pub const MANIFEST: &str = "shard.json";

/// The Kubernetes Indexed Job gives the index alone; the count comes from this variable,
/// which `deploy/k8s/sweep-job.yaml` sets to the Job's `completions`.
pub const COUNT_VAR: &str = "DICYCLE_SHARD_COUNT";

/// Slice `index` of `count` (0 ≤ index < count).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

fn input(msg: String) -> SweepError {
    SweepError::Input(msg)
}

fn whole(name: &str, text: &str) -> Result<u64, SweepError> {
    text.trim()
        .parse::<u64>()
        .map_err(|_| input(format!("{name} = {text:?}: not a whole number ≥ 0")))
}

impl Shard {
    fn new(index: u64, count: u64, name: &str) -> Result<Shard, SweepError> {
        if !(1..=MAX_SHARDS).contains(&count) {
            return Err(input(format!(
                "{name}: {count} shards: the count must be in [1, {MAX_SHARDS}]"
            )));
        }
        if index >= count {
            return Err(input(format!(
                "{name}: shard {index} of {count}: the index must be in [0, {}]",
                count - 1
            )));
        }
        Ok(Shard { index, count })
    }

    /// `--shard I/N`.
    pub fn parse(text: &str) -> Result<Shard, SweepError> {
        let Some((i, n)) = text.split_once('/') else {
            return Err(input(format!(
                "--shard = {text:?}: expected I/N, such as 0/4 (the first of four slices)"
            )));
        };
        Shard::new(whole("--shard I", i)?, whole("--shard N", n)?, "--shard")
    }

    /// From a Slurm job array (`SLURM_ARRAY_TASK_ID` less `SLURM_ARRAY_TASK_MIN`, of
    /// `SLURM_ARRAY_TASK_COUNT`) or a Kubernetes Indexed Job (`JOB_COMPLETION_INDEX` of
    /// [`COUNT_VAR`]); `var` reads a variable.
    pub fn from_env(var: impl Fn(&str) -> Option<String>) -> Result<Shard, SweepError> {
        let num = |name: &str| var(name).map(|v| whole(name, &v)).transpose();
        let need = |name: &str, with: &str| {
            num(name)?
                .ok_or_else(|| input(format!("--shard-from-env: {with} is set but {name} is not")))
        };
        if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            let count = need("SLURM_ARRAY_TASK_COUNT", "SLURM_ARRAY_TASK_ID")?;
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            if let Some(step) = num("SLURM_ARRAY_TASK_STEP")?.filter(|&s| s != 1) {
                return Err(input(format!(
                    "SLURM_ARRAY_TASK_STEP = {step}: a stepped array leaves gaps between shards; submit --array=0-{}",
                    count.saturating_sub(1)
                )));
            }
            if let Some(max) = num("SLURM_ARRAY_TASK_MAX")?
                && max.checked_sub(min).map(|d| d + 1) != Some(count)
            {
                return Err(input(format!(
                    "SLURM_ARRAY_TASK_MAX = {max}: with SLURM_ARRAY_TASK_MIN = {min} that is not SLURM_ARRAY_TASK_COUNT = {count} tasks (an array with gaps, such as --array=0,2,5, cannot be sharded)"
                )));
            }
            let index = id.checked_sub(min).ok_or_else(|| {
                input(format!(
                    "SLURM_ARRAY_TASK_ID = {id}: below SLURM_ARRAY_TASK_MIN = {min}"
                ))
            })?;
            return Shard::new(index, count, "SLURM_ARRAY_TASK_ID");
        }
        if let Some(index) = num("JOB_COMPLETION_INDEX")? {
            let count = need(COUNT_VAR, "JOB_COMPLETION_INDEX")?;
            return Shard::new(index, count, "JOB_COMPLETION_INDEX");
        }
        Err(input(format!(
            "--shard-from-env: neither SLURM_ARRAY_TASK_ID (a Slurm job array) nor JOB_COMPLETION_INDEX (a Kubernetes Indexed Job, with {COUNT_VAR}) is set"
        )))
    }

    /// The variants of this slice: contiguous, in order, sizes differing by at most one.
    pub fn range(self, total: u64) -> Range<u64> {
        let at = |i: u64| ((i as u128 * total as u128) / self.count as u128) as u64;
        at(self.index)..at(self.index + 1)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Where the study came from, so that `merge` can load it again (for the summary and
/// the Table 4 bisection) and check that it has not changed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Source {
    /// The study file, absolute.
    pub file: PathBuf,
    /// The `--set KEY=VALUE` overrides, in order.
    pub sets: Vec<String>,
}

/// What a shard has done: `shard.json`. Written (atomically) before the first row and
/// again when the slice is complete.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// "sweep" or "robustness".
    pub kind: String,
    /// The study's hash (`study.json`), or the Monte Carlo's.
    pub hash: String,
    pub shard: Shard,
    /// The slice's first variant (or sample) and one past its last.
    pub start: u64,
    pub end: u64,
    /// Every row of the slice is written.
    pub complete: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<Source>,
    /// Kind-specific results of the slice (the Monte Carlo's partial tally).
    #[serde(default, skip_serializing_if = "serde_json::Value::is_null")]
    pub partial: serde_json::Value,
    pub version: String,
}

impl Manifest {
    pub fn write(&self, dir: &Path) -> Result<(), SweepError> {
        let text = serde_json::to_string_pretty(self).expect("plain data") + "\n";
        crate::files::write_file(&dir.join(MANIFEST), text.as_bytes()).map_err(SweepError::Io)
    }

    /// `dir/shard.json`, or None when there is none.
    pub fn read(dir: &Path) -> Result<Option<Manifest>, SweepError> {
        let path = dir.join(MANIFEST);
        if !path.exists() {
            return Ok(None);
        }
        let text = crate::scenario::read_text(&path, "shard manifest")
            .map_err(|e| input(e.to_string()))?;
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| input(format!("{}: not a shard manifest: {e}", path.display())))
    }
}

/// A shard runs one slice of the grid; refinement needs the whole previous round.
pub(super) fn check_shardable(
    study: &Study,
    shard: Shard,
    out: Option<&Path>,
) -> Result<(), SweepError> {
    if let Some(r) = study.refine {
        return Err(SweepError::Input(format!(
            "--shard {shard}: the study has refine rounds (refine.rounds = {}): each round zooms around the best variant of the whole previous round, which no shard sees; run it on one machine, or remove [refine], shard the grid, and refine with a second study over the merged best",
            r.rounds
        )));
    }
    if out.is_none() {
        return Err(SweepError::Input(format!(
            "--shard {shard}: needs --out DIR, where the shard's rows and manifest go"
        )));
    }
    Ok(())
}

pub(super) fn manifest(study: &Study, shard: Shard, source: &Source, complete: bool) -> Manifest {
    let span = shard.range(study.count());
    Manifest {
        kind: "sweep".into(),
        hash: super::sweep::study_hash(study),
        shard,
        start: span.start,
        end: span.end,
        complete,
        source: Some(source.clone()),
        partial: serde_json::Value::Null,
        version: crate::VERSION.into(),
    }
}

/// `--resume` carries on the same slice it started (or the whole grid).
pub(super) fn check_same_shard(dir: &Path, shard: Option<Shard>) -> Result<(), SweepError> {
    let had = Manifest::read(dir)?.map(|m| m.shard);
    if had == shard {
        return Ok(());
    }
    let name = |s: Option<Shard>| s.map_or("the whole study".into(), |s| format!("shard {s}"));
    Err(SweepError::Input(format!(
        "--resume: {} holds {}, not {}; resume it with {}",
        dir.display(),
        name(had),
        name(shard),
        had.map_or("no --shard".into(), |s| format!("--shard {s}"))
    )))
}

/// A run of the whole study in a folder that held a shard: its manifest goes.
pub(super) fn remove_manifest(dir: &Path) -> Result<(), SweepError> {
    let path = dir.join(MANIFEST);
    match std::fs::remove_file(&path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(SweepError::Io(format!(
            "{}: cannot remove: {e}",
            path.display()
        ))),
        _ => Ok(()),
    }
}

/// The hash of a Monte Carlo: its base scenario, sample count and seed, and the version.
pub fn robustness_hash(base: &crate::scenario::Scenario, samples: u64, seed: u64) -> String {
    use sha2::{Digest, Sha256};
    let doc = serde_json::json!({
        "scenario": base.to_json(),
        "samples": samples,
        "seed": seed,
        "version": crate::VERSION,
    });
    Sha256::digest(doc.to_string().as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
