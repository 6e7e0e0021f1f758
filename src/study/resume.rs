//! The rows of a sweep on disk, in checksummed blocks, so that `--resume` carries on
//! from what it can prove was written by this study (docs/studies.md, "Resume").
//!
//! ```text
//! variants.csv          header, then rows, flushed a block (one chunk) at a time
//! variants.csv.sha256   per block: "<rows> <bytes> <sha256>" after the block is flushed
//! ```
//! A block whose bytes do not hash to its line, a block without a line (killed between
//! the two flushes) and everything after either is cut off and run again.

use super::row::{Columns, Row, RowSink};
use super::sweep::SweepError;
use crate::files;
use sha2::{Digest, Sha256};
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

/// The checksum file beside a CSV.
pub fn sums_path(csv: &Path) -> PathBuf {
    let name = csv
        .file_name()
        .map_or("rows".into(), |n| n.to_string_lossy());
    csv.with_file_name(format!("{name}.sha256"))
}

fn hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn io(path: &Path, e: impl std::fmt::Display) -> SweepError {
    SweepError::Io(format!("{}: {e}", path.display()))
}

/// The CSV file sink: appends blocks of rows to the CSV and their checksums to the
/// `.sha256` file.
pub struct CsvSink {
    cols: Columns,
    csv_path: PathBuf,
    csv: BufWriter<File>,
    sums: File,
    rows: u64,
    bytes: u64,
}

impl CsvSink {
    /// A new CSV with its header as the first block.
    pub fn create(path: &Path, cols: &Columns) -> Result<CsvSink, SweepError> {
        let open = |p: &Path| files::create_file(p).map_err(SweepError::Io);
        let mut w = CsvSink {
            cols: cols.clone(),
            csv_path: path.to_path_buf(),
            csv: BufWriter::new(open(path)?),
            sums: open(&sums_path(path))?,
            rows: 0,
            bytes: 0,
        };
        w.write_block(&[cols.names()], 0)?;
        Ok(w)
    }

    /// Carries on after `verified` (the files are cut back to it first).
    fn append(path: &Path, cols: &Columns, verified: &Verified) -> Result<CsvSink, SweepError> {
        let sums_path = sums_path(path);
        for (p, len) in [(path, verified.bytes), (&sums_path, verified.sums_bytes)] {
            let f = files::open_append(p).map_err(SweepError::Io)?;
            f.set_len(len).map_err(|e| io(p, e))?;
        }
        let open = |p: &Path| files::open_append(p).map_err(SweepError::Io);
        Ok(CsvSink {
            cols: cols.clone(),
            csv_path: path.to_path_buf(),
            csv: BufWriter::new(open(path)?),
            sums: open(&sums_path)?,
            rows: verified.rows,
            bytes: verified.bytes,
        })
    }

    /// Writes `recs` (of which `rows` are data rows), flushes them, then their checksum.
    fn write_block(&mut self, recs: &[Vec<String>], rows: u64) -> Result<(), SweepError> {
        let path = self.csv_path.clone();
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(Vec::new());
        for r in recs {
            w.write_record(r).map_err(|e| io(&path, e))?;
        }
        let buf = w.into_inner().map_err(|e| io(&path, e))?;
        self.csv.write_all(&buf).map_err(|e| io(&path, e))?;
        self.csv.flush().map_err(|e| io(&path, e))?;
        self.rows += rows;
        self.bytes += buf.len() as u64;
        let line = format!("{} {} {}\n", self.rows, self.bytes, hex(&buf));
        self.sums
            .write_all(line.as_bytes())
            .and_then(|_| self.sums.flush())
            .map_err(|e| io(&sums_path(&path), e))
    }
}

/// What `--resume` could prove: the first `rows` data rows (`bytes` of the CSV, and
/// `sums_bytes` of the checksum file). `damaged`: a block did not match its checksum.
#[derive(Debug, Default)]
pub struct Verified {
    pub rows: u64,
    pub bytes: u64,
    sums_bytes: u64,
    pub damaged: bool,
}

/// The checksum lines: (rows, end offset, hash, end of the line in the file).
fn read_sums(path: &Path) -> Result<Vec<(u64, u64, String, u64)>, SweepError> {
    let text = match crate::scenario::read_text(path, "--resume") {
        Ok(t) => t,
        Err(_) if !path.exists() => return Ok(vec![]),
        Err(e) => return Err(SweepError::Input(e.to_string())),
    };
    let mut out = Vec::new();
    let mut at = 0u64;
    // A line without its newline was cut by a kill: it does not count.
    for line in text.split_inclusive('\n').filter(|l| l.ends_with('\n')) {
        at += line.len() as u64;
        let f: Vec<&str> = line.split_whitespace().collect();
        let parsed = match f[..] {
            [r, b, h] => r.parse().ok().zip(b.parse().ok()).map(|(r, b)| (r, b, h)),
            _ => None,
        };
        let Some((rows, end, hash)) = parsed else {
            break;
        };
        out.push((rows, end, hash.to_string(), at));
    }
    Ok(out)
}

impl RowSink for CsvSink {
    fn put(&mut self, rows: &[Row]) -> Result<(), SweepError> {
        let recs: Vec<Vec<String>> = rows.iter().map(|r| self.cols.record(r)).collect();
        self.write_block(&recs, rows.len() as u64)
    }
}

/// Reads back the verified blocks of `path`, giving each data row to `add` in order;
/// the first row is variant `first` (a shard's rows start inside the grid).
pub fn read_verified(
    path: &Path,
    cols: &Columns,
    first: u64,
    mut add: impl FnMut(Row),
) -> Result<Verified, SweepError> {
    let sums = read_sums(&sums_path(path))?;
    let names = cols.names();
    let mut v = Verified::default();
    let mut rdr = BufReader::new(File::open(path).map_err(|e| io(path, e))?);
    let input = |e: String| SweepError::Input(format!("--resume: {}: {e}", path.display()));
    for (i, (rows, end, hash, sums_end)) in sums.into_iter().enumerate() {
        let Some(len) = end.checked_sub(v.bytes).filter(|&l| l <= 1 << 32) else {
            v.damaged = true;
            break;
        };
        let mut buf = Vec::with_capacity(len as usize);
        let got = (&mut rdr).take(len).read_to_end(&mut buf);
        if got.is_err() || buf.len() as u64 != len {
            break; // cut short by a kill
        }
        if hex(&buf) != hash {
            v.damaged = true;
            break;
        }
        let mut recs = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .from_reader(&buf[..])
            .into_records()
            .map(|r| r.map(|r| r.iter().map(String::from).collect::<Vec<_>>()))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| input(e.to_string()))?;
        if i == 0 {
            if recs != [names.clone()] {
                return Err(input(
                    "the header does not match this study's columns".into(),
                ));
            }
            recs.clear();
        }
        if rows != v.rows + recs.len() as u64 || recs.iter().any(|r| r.len() != names.len()) {
            v.damaged = true;
            break;
        }
        // A block that hashes right was written by this codec: it parses back.
        let parsed = (recs.iter().enumerate())
            .map(|(j, r)| cols.parse(first + v.rows + j as u64, r))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| input(format!("row {}: {e}", v.rows)))?;
        v.rows += parsed.len() as u64;
        parsed.into_iter().for_each(&mut add);
        v.bytes = end;
        v.sums_bytes = sums_end;
    }
    Ok(v)
}

/// Reads back the verified blocks of `path`, giving each data row to `add` in order,
/// and returns a sink that carries on after them (a fresh file when none verified).
pub fn resume(
    path: &Path,
    cols: &Columns,
    first: u64,
    add: impl FnMut(Row),
) -> Result<(CsvSink, Verified), SweepError> {
    let v = read_verified(path, cols, first, add)?;
    if v.bytes == 0 {
        // Not even the header is proven: start again.
        return Ok((CsvSink::create(path, cols)?, v));
    }
    Ok((CsvSink::append(path, cols, &v)?, v))
}

/// The rows of a finished CSV (as far as its checksums prove it).
pub fn read_rows(path: &Path, cols: &Columns) -> Result<Vec<Row>, SweepError> {
    let mut rows = Vec::new();
    read_verified(path, cols, 0, |r| rows.push(r))?;
    Ok(rows)
}
