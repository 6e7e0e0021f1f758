//! `dicycle merge DIR...`: the shards of one sweep (or Monte Carlo) put back together
//! into what a run on one machine writes, byte for byte (docs/studies.md, "On a cluster").
//!
//! ```text
//! shard.json × N ─check: one study, every slice once, each complete─▶ slices in order
//! slices' variants.csv ─verified rows, in order─▶ CsvSink (CHUNK-aligned blocks), Tally
//!                      ─▶ Round ─finish (Table 4 bisection, notes)─▶ Summary
//! ```

use super::control::{Robustness, Tally as SampleTally};
use super::row::{Columns, Row, RowSink};
use super::shard::Manifest;
use super::sweep::{self, CHUNK, Options, Summary, SweepError};
use super::tally::Tally;
use super::{Study, resume};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

/// One shard's folder and its manifest.
#[derive(Debug, Clone)]
pub struct Slice {
    pub dir: PathBuf,
    pub manifest: Manifest,
}

fn input(msg: String) -> SweepError {
    SweepError::Input(format!("merge: {msg}"))
}

/// The manifests of `dirs`, checked to be every slice of one run exactly once, each
/// complete, in slice order.
pub fn check(dirs: &[PathBuf], out: &Path) -> Result<Vec<Slice>, SweepError> {
    let mut slices: Vec<Slice> = vec![];
    for dir in dirs {
        if dir == out {
            return Err(input(format!(
                "{}: is also --out; merge into a folder of its own",
                dir.display()
            )));
        }
        let manifest = Manifest::read(dir)?.ok_or_else(|| {
            input(format!(
                "{}: no {} there (not the --out of `dicycle sweep --shard`)",
                dir.display(),
                super::shard::MANIFEST
            ))
        })?;
        slices.push(Slice {
            dir: dir.clone(),
            manifest,
        });
    }
    let Some(first) = slices.first().cloned() else {
        return Err(input("no shard folders given".into()));
    };
    let (m0, d0) = (&first.manifest, first.dir.display());
    for s in &slices {
        let (m, d) = (&s.manifest, s.dir.display());
        if m.kind != m0.kind {
            return Err(input(format!(
                "{d}: a {} shard, but {d0} is a {} shard",
                m.kind, m0.kind
            )));
        }
        if m.hash != m0.hash {
            return Err(input(format!(
                "{d}: shard {} is of a changed study (hash {} there, {} in {d0}); rerun it with the same study and --set",
                m.shard, m.hash, m0.hash
            )));
        }
        if m.shard.count != m0.shard.count {
            return Err(input(format!(
                "{d}: shard {} is one of {}, but {d0} is one of {}",
                m.shard, m.shard.count, m0.shard.count
            )));
        }
    }
    slices.sort_by_key(|s| s.manifest.shard.index);
    for w in slices.windows(2) {
        if w[0].manifest.shard == w[1].manifest.shard {
            return Err(input(format!(
                "shard {} is given twice: {} and {}",
                w[0].manifest.shard,
                w[0].dir.display(),
                w[1].dir.display()
            )));
        }
    }
    let count = m0.shard.count;
    let have: Vec<u64> = slices.iter().map(|s| s.manifest.shard.index).collect();
    if let Some(gap) = (0..count).find(|i| !have.contains(i)) {
        return Err(input(format!(
            "shard {gap}/{count} is missing ({} of {count} given); pass every shard's folder",
            have.len()
        )));
    }
    if let Some(s) = slices.iter().find(|s| !s.manifest.complete) {
        return Err(input(format!(
            "{}: shard {} is incomplete (stopped before its last row); finish it with the same command and --resume",
            s.dir.display(),
            s.manifest.shard
        )));
    }
    Ok(slices)
}

/// Gives rows to the sinks in blocks that end on multiples of [`CHUNK`], as the sweep
/// does, so that the checksum file matches a run on one machine too.
struct Blocks<'s> {
    sinks: Vec<&'s mut dyn RowSink>,
    buf: Vec<Row>,
    failed: Option<SweepError>,
    total: u64,
}

impl Blocks<'_> {
    fn push(&mut self, row: Row) {
        let end = row.index + 1;
        self.buf.push(row);
        if (end.is_multiple_of(CHUNK) || end == self.total) && self.failed.is_none() {
            for s in self.sinks.iter_mut() {
                if let Err(e) = s.put(&self.buf) {
                    self.failed = Some(e);
                    break;
                }
            }
            self.buf.clear();
        }
    }
}

/// The sweep `study` from its checked `slices`, into `out`: study.json, variants.csv
/// and its checksums as one run writes them; the summary (with the Table 4 bisection,
/// which runs here).
pub fn merge_sweep(study: &Study, slices: &[Slice], out: &Path) -> Result<Summary, SweepError> {
    let hash = sweep::study_hash(study);
    if let Some(s) = slices.iter().find(|s| s.manifest.hash != hash) {
        return Err(input(format!(
            "{}: the study changed since its shards ran (hash {} there, {hash} now)",
            s.dir.display(),
            s.manifest.hash
        )));
    }
    let opts = Options {
        out: Some(out),
        resume: false,
        progress: None,
        keep_rows: false,
        cancel: None,
        shard: None,
        parquet: false,
        lanes: Default::default(),
    };
    sweep::prepare(study, out, &opts, &mut vec![])?;
    let cols = Columns::of(study);
    let path = out.join("variants.csv");
    let mut csv = resume::CsvSink::create(&path, &cols)?;
    let mut tally = Tally::new(study, &cols);
    let mut blocks = Blocks {
        sinks: vec![&mut csv, &mut tally],
        buf: vec![],
        failed: None,
        total: study.count(),
    };
    for s in slices {
        let m = &s.manifest;
        let file = s.dir.join("variants.csv");
        let v = resume::read_verified(&file, &cols, m.start, |row| blocks.push(row))?;
        if v.rows != m.end - m.start {
            return Err(input(format!(
                "{}: {} of shard {}'s {} rows match their checksums (changed or cut since); rerun the shard with --resume",
                file.display(),
                v.rows,
                m.shard,
                m.end - m.start
            )));
        }
    }
    if let Some(e) = blocks.failed {
        return Err(e);
    }
    drop(blocks);
    csv.finish()?;
    let round = tally.into_round(Some(path), vec![]);
    sweep::finish(study, vec![round], vec![])
}

/// What a Monte Carlo shard keeps in its manifest.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SamplePartial {
    pub samples: u64,
    pub seed: u64,
    pub tally: SampleTally,
}

/// The Monte Carlo from its checked `slices`: `out/robustness.csv` (every shard's rows,
/// in order, under one header) and the summary.
pub fn merge_robustness(slices: &[Slice], out: &Path) -> Result<Robustness, SweepError> {
    crate::files::prepare_out_dir(out).map_err(SweepError::Input)?;
    let path = out.join("robustness.csv");
    let mut staged = crate::files::Staged::new(&path).map_err(SweepError::Io)?;
    let mut whole: Option<(u64, u64, SampleTally)> = None;
    for (i, s) in slices.iter().enumerate() {
        let p: SamplePartial = serde_json::from_value(s.manifest.partial.clone())
            .map_err(|e| input(format!("{}: shard.json: {e}", s.dir.display())))?;
        let file = s.dir.join("robustness.csv");
        let io = |e: std::io::Error| SweepError::Io(format!("{}: {e}", file.display()));
        let mut lines = BufReader::new(std::fs::File::open(&file).map_err(io)?).lines();
        let header = lines.next().transpose().map_err(io)?;
        if i == 0 {
            writeln!(staged.w, "{}", header.unwrap_or_default()).map_err(io)?;
        }
        let mut rows = 0;
        for line in lines {
            writeln!(staged.w, "{}", line.map_err(io)?).map_err(io)?;
            rows += 1;
        }
        if rows != s.manifest.end - s.manifest.start {
            return Err(input(format!(
                "{}: {rows} rows, but shard {} has {} samples",
                file.display(),
                s.manifest.shard,
                s.manifest.end - s.manifest.start
            )));
        }
        whole = Some(match whole {
            None => (p.samples, p.seed, p.tally),
            Some((n, seed, t)) => (n, seed, t.then(p.tally)),
        });
    }
    staged.commit().map_err(SweepError::Io)?;
    let (n, seed, tally) = whole.expect("at least one slice");
    Ok(tally.finish(n, seed))
}
