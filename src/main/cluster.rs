//! `--shard` on `sweep` and `control robustness`, and `dicycle merge`: the CLI side of
//! running on a cluster scheduler (docs/studies.md, "On a cluster").

use super::args::{MergeArgs, RobustnessArgs, SweepArgs};
use super::commands::{note, pretty, sweep_text, warn, write, write_sweep, wrote};
use dicycle::app::{self, Error, Merged};
use dicycle::output::{self, owned};
use dicycle::study::Study;
use dicycle::study::shard::{Shard, Source};
use std::path::Path;

/// Where the study came from, for `merge` to load it again: the file made absolute
/// (a merge may run in another working directory) and the `--set`s.
pub fn source(a: &SweepArgs) -> Result<Source, Error> {
    let file = std::path::absolute(&a.study)
        .map_err(|e| Error::input(format!("{}: {e}", a.study.display())))?;
    Ok(Source {
        file,
        sets: a.sets.clone(),
    })
}

/// A finished shard of a sweep: what it wrote, and one line on stdout.
pub fn shard_done(
    shard: Shard,
    study: &Study,
    dir: &Path,
    swept: &app::Swept,
) -> Result<String, Error> {
    let span = shard.range(study.count());
    for f in ["study.json", "variants.csv", "shard.json"] {
        wrote(&dir.join(f));
    }
    let c = swept.summary.counts();
    Ok(format!(
        "shard {shard}: variants {}..{} of {}: {} run, {} feasible, {} failed ({:.3} s); merge every shard with `dicycle merge`\n",
        span.start,
        span.end,
        study.count(),
        c.variants,
        c.feasible,
        c.failed,
        swept.elapsed.as_secs_f64()
    ))
}

/// A shard of the Monte Carlo: its riders to DIR/robustness.csv, then its manifest with
/// the slice's tally.
pub fn robustness_shard(
    req: &app::RobustnessRequest,
    shard: Shard,
    dir: &Path,
) -> Result<String, Error> {
    let _lock = owned::open_out_dir(dir, Some(owned::ROBUSTNESS))?;
    app::robustness_manifest(req, shard, None).write(dir)?;
    let mut csv = output::control::RobustnessCsv::create(dir)?;
    let tally = app::robustness_shard(req, shard, |block| csv.write(block))?;
    csv.commit()?;
    let (passed, failed) = (tally.passed, tally.failed);
    app::robustness_manifest(req, shard, Some(tally)).write(dir)?;
    wrote(&dir.join("robustness.csv"));
    wrote(&dir.join("shard.json"));
    let span = shard.range(req.samples);
    Ok(format!(
        "shard {shard}: riders {}..{} of {}: {passed} passed, {failed} failed runs; merge every shard with `dicycle merge`\n",
        span.start, span.end, req.samples
    ))
}

/// `dicycle merge DIR... --out OUT`.
pub fn merge(a: MergeArgs) -> Result<String, Error> {
    let _lock = owned::open_out_dir(&a.out, None)?;
    match app::merge(&a.dirs, &a.out)? {
        Merged::Sweep { study, swept } => {
            let json = output::sweep_json(&swept);
            if a.plot {
                // Stale plots of an earlier merge go; the new ones replace them.
                owned::clear_stale(&a.out, owned::PLOTS).map_err(Error::failure)?;
            }
            warn(&swept);
            write_sweep(&study, &a.out, &json, &swept, a.plot)?;
            Ok(sweep_text(&study, &json, &swept, a.format))
        }
        Merged::Robustness(summary) => {
            if a.plot {
                note("warning: --plot: a Monte Carlo has no plots");
            }
            let json = output::control::robustness_json(&summary);
            write(&a.out.join("summary.json"), &pretty(&json))?;
            wrote(&a.out.join("robustness.csv"));
            wrote(&a.out.join("summary.json"));
            Ok(match a.format {
                super::args::Format::Json => pretty(&json),
                _ => output::control::robustness_line(&summary),
            })
        }
    }
}

impl SweepArgs {
    /// --shard I/N, or the scheduler's variables with --shard-from-env.
    pub fn shard(&self) -> Result<Option<dicycle::study::shard::Shard>, Error> {
        shard_of(self.shard.as_deref(), self.shard_from_env)
    }
}

impl RobustnessArgs {
    /// As [`SweepArgs::shard`].
    pub fn shard(&self) -> Result<Option<dicycle::study::shard::Shard>, Error> {
        shard_of(self.shard.as_deref(), self.shard_from_env)
    }
}

fn shard_of(flag: Option<&str>, env: bool) -> Result<Option<dicycle::study::shard::Shard>, Error> {
    use dicycle::study::shard::Shard;
    let shard = match (flag, env) {
        (Some(text), _) => Some(Shard::parse(text)?),
        (None, true) => Some(Shard::from_env(|k| std::env::var(k).ok())?),
        (None, false) => None,
    };
    Ok(shard)
}
