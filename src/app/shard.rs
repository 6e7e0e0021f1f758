//! A run cut into shards for a cluster scheduler, and the merge that puts the shards
//! back together (docs/studies.md, "On a cluster").
//!
//! (shard folders) -> merge::check -> sweep: load the study again, merge_sweep -> Swept
//!                                 -> robustness: merge_robustness -> Robustness

use super::control::RobustnessRequest;
use super::{Error, Swept, load_study};
use crate::study::control::{self as cs, Robustness, Sample};
use crate::study::merge::{self, SamplePartial};
use crate::study::shard::{self, Manifest, Shard};
use crate::study::{Study, classify, sweep};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What `merge` put together.
pub enum Merged {
    Sweep { study: Box<Study>, swept: Swept },
    Robustness(Robustness),
}

/// Checks that `dirs` hold every shard of one run, each complete, and writes into `out`
/// what that run on one machine writes: for a sweep, study.json and variants.csv (the
/// front-end adds summary.json), with the Table 4 bisection run here; for a Monte Carlo,
/// robustness.csv.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Merged, Error> {
    let started = Instant::now();
    let slices = merge::check(dirs, out)?;
    let first = &slices[0].manifest;
    if first.kind == "robustness" {
        return Ok(Merged::Robustness(merge::merge_robustness(&slices, out)?));
    }
    let source = first.source.as_ref().ok_or_else(|| {
        Error::input(format!(
            "merge: {}: the manifest does not say which study it ran",
            slices[0].dir.display()
        ))
    })?;
    let study = load_study(&source.file, &source.sets).map_err(|e| {
        Error::input(format!(
            "merge: the study {} the shards ran cannot be loaded again: {}",
            source.file.display(),
            e.one_line()
        ))
    })?;
    let summary = merge::merge_sweep(&study, &slices, out)?;
    let swept = Swept {
        units: sweep::column_units(&study),
        warnings: classify::missing_boundaries(&study, &summary.boundaries),
        summary,
        elapsed: started.elapsed(),
    };
    Ok(Merged::Sweep {
        study: Box::new(study),
        swept,
    })
}

/// The manifest of a Monte Carlo shard: incomplete (`tally` None) before its first
/// sample, complete with the slice's tally after its last.
pub fn robustness_manifest(
    req: &RobustnessRequest,
    shard: Shard,
    tally: Option<cs::Tally>,
) -> Manifest {
    let span = shard.range(req.samples);
    let partial = tally.map(|tally| SamplePartial {
        samples: req.samples,
        seed: req.seed,
        tally,
    });
    Manifest {
        kind: "robustness".into(),
        hash: shard::robustness_hash(&req.scenario, req.samples, req.seed),
        shard,
        start: span.start,
        end: span.end,
        complete: partial.is_some(),
        source: None,
        partial: partial.map_or(serde_json::Value::Null, |p| {
            serde_json::to_value(p).expect("plain data")
        }),
        version: crate::VERSION.into(),
    }
}

/// Runs the riders of `shard`'s slice of `req`; `sink` gets them in index order. Each
/// rider's draw depends on the seed and its index alone, so the merged shards are the
/// same riders as one run.
pub fn robustness_shard(
    req: &RobustnessRequest,
    shard: Shard,
    sink: impl FnMut(&[Sample]) -> Result<(), Error>,
) -> Result<cs::Tally, Error> {
    let span = shard.range(req.samples);
    cs::robustness_slice(&req.scenario, req.samples, req.seed, span, sink).map_err(|e| match e {
        cs::RobustnessError::Scenario(e) | cs::RobustnessError::Sink(e) => e,
    })
}
