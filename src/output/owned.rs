//! The files dicycle writes into an `--out DIR`, so that a new run can clear what an
//! earlier one left there (a nonlinear plot.png beside a multibody scenario.toml) without
//! touching anything else in the folder.

use std::path::{Path, PathBuf};

/// `simulate --out DIR`.
pub const RUN: &[&str] = &[
    "trajectory.csv",
    "scenario.toml",
    "summary.json",
    "plot.svg",
    "plot.png",
    "poses.csv",
    "bodies.json",
];

/// `sweep --out DIR` (and `refine-<i>.csv`, see `is_owned`).
pub const SWEEP: &[&str] = &[
    "variants.csv",
    "variants.csv.sha256",
    "variants.parquet",
    "study.json",
    "summary.json",
    "shard.json",
    "sweep.svg",
    "sweep.png",
    "heatmap.svg",
    "heatmap.png",
    "comparison.svg",
    "comparison.png",
];

/// `control robustness --out DIR`.
pub const ROBUSTNESS: &[&str] = &["robustness.csv", "summary.json", "shard.json"];

/// The plots `sweep --plot` (and `merge --plot`) draw.
pub const PLOTS: &[&str] = &[
    "sweep.svg",
    "sweep.png",
    "heatmap.svg",
    "heatmap.png",
    "comparison.svg",
    "comparison.png",
];

/// Creates and locks `--out DIR` for this run (bad input if it cannot be written), then
/// removes what an earlier run of the same command left there (`stale`; none when a run
/// carries on). The lock is held until the returned guard is dropped.
pub fn open_out_dir(
    dir: &Path,
    stale: Option<&[&str]>,
) -> Result<crate::files::OutLock, crate::error::Error> {
    use crate::error::Error;
    crate::files::prepare_out_dir(dir).map_err(Error::input)?;
    let lock = crate::files::lock_out_dir(dir).map_err(Error::input)?;
    if let Some(owned) = stale {
        clear_stale(dir, owned).map_err(Error::failure)?;
    }
    Ok(lock)
}

/// Whether `name` is one of `owned`, or a sweep's refinement file `refine-<i>.csv`.
fn is_owned(name: &str, owned: &[&str]) -> bool {
    let refine = owned == SWEEP
        && name
            .strip_prefix("refine-")
            .and_then(|r| r.strip_suffix(".csv"))
            .is_some_and(|i| !i.is_empty() && i.bytes().all(|b| b.is_ascii_digit()));
    refine || owned.contains(&name)
}

/// Removes the files of `owned` that an earlier run left in `dir` (a link is removed,
/// never what it points to); other files stay. Returns what it removed.
pub fn clear_stale(dir: &Path, owned: &[&str]) -> Result<Vec<PathBuf>, String> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(vec![]),
        Err(e) => return Err(format!("--out {}: cannot list: {e}", dir.display())),
    };
    let mut removed = vec![];
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        let is_file = entry.file_type().is_ok_and(|t| !t.is_dir());
        if is_file && is_owned(name, owned) {
            let path = entry.path();
            std::fs::remove_file(&path)
                .map_err(|e| format!("--out {}: cannot remove {name}: {e}", dir.display()))?;
            removed.push(path);
        }
    }
    removed.sort();
    Ok(removed)
}

/// Files under `dir` (recursively, not following links) modified at or after `since`:
/// what a run that rewrote the folder wrote, for its "wrote …" lines.
pub fn written_since(dir: &Path, since: std::time::SystemTime) -> Vec<PathBuf> {
    let mut out = vec![];
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let Ok(meta) = std::fs::symlink_metadata(entry.path()) else {
                continue;
            };
            // The folder's lock is not an output. Its time stamp may fall on either side
            // of `since` (the file system's clock is coarser), so it is left out by name.
            if entry.file_name() == crate::files::LOCK_FILE {
                continue;
            }
            if meta.is_dir() {
                stack.push(entry.path());
            } else if meta.is_file() && meta.modified().is_ok_and(|m| m >= since) {
                out.push(entry.path());
            }
        }
    }
    out.sort();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_owned_names_are_cleared() {
        let dir = std::env::temp_dir().join(format!("dicycle-owned-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("plot.png.d")).unwrap();
        for f in ["plot.png", "notes.txt", "refine-2.csv", "refine-x.csv"] {
            std::fs::write(dir.join(f), "x").unwrap();
        }
        let removed = clear_stale(&dir, RUN).unwrap();
        assert_eq!(removed, vec![dir.join("plot.png")]);
        let removed = clear_stale(&dir, SWEEP).unwrap();
        assert_eq!(removed, vec![dir.join("refine-2.csv")]);
        assert!(dir.join("notes.txt").exists() && dir.join("refine-x.csv").exists());
        assert!(dir.join("plot.png.d").is_dir());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_lock_is_not_listed_as_written() {
        let dir = std::env::temp_dir().join(format!("dicycle-written-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        let since = std::time::UNIX_EPOCH;
        for f in [crate::files::LOCK_FILE, "index.html", "sub/summary.json"] {
            std::fs::write(dir.join(f), "x").unwrap();
        }
        let got = written_since(&dir, since);
        assert_eq!(
            got,
            vec![dir.join("index.html"), dir.join("sub/summary.json")]
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
