//! A `dicycle serve` process for the tests, and the client (`client.rs`).

#![allow(dead_code)]

mod client;
pub use client::*;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

pub struct Server {
    pub child: Child,
    pub addr: String,
    pub data: PathBuf,
}

/// `dicycle ARGS` run in `dir`; it must succeed.
pub fn cli_in(dir: &Path, args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_dicycle"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("dicycle");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

pub fn data_dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("serve-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Starts `dicycle serve --port 0 --data-dir DATA ARGS` and reads its URL.
pub fn start(data: &Path, args: &[&str]) -> Server {
    start_env(data, args, &[])
}

/// [`start`] with these environment variables set.
pub fn start_env(data: &Path, args: &[&str], env: &[(&str, std::ffi::OsString)]) -> Server {
    let mut child = Command::new(env!("CARGO_BIN_EXE_dicycle"))
        .args(["serve", "--port", "0", "--data-dir"])
        .arg(data)
        .args(args)
        .envs(env.iter().map(|(k, v)| (k, v)))
        .current_dir(env!("CARGO_TARGET_TMPDIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn dicycle serve");
    let mut line = String::new();
    let out = child.stdout.take().expect("stdout");
    BufReader::new(out)
        .read_line(&mut line)
        .expect("the URL line");
    let addr = line
        .trim()
        .strip_prefix("dicycle serve: http://")
        .and_then(|a| a.strip_suffix('/'))
        .unwrap_or_else(|| panic!("no URL in {line:?}"))
        .to_string();
    Server {
        child,
        addr,
        data: data.to_path_buf(),
    }
}
