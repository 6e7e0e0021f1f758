//! The `dicycle` command line: clap parses ([`args`]), `dicycle::app` runs, `output`
//! formats ([`commands`]); nothing of its own. Exit status: 0 success, 2 bad input, 1 a
//! failure while running (the error's kind).

#[path = "main/args.rs"]
mod args;
#[path = "main/cluster.rs"]
mod cluster;
#[path = "main/commands.rs"]
mod commands;
#[path = "main/fmu.rs"]
mod fmu;

use args::Cli;
use clap::Parser;
use commands::note;
use std::io::Write as _;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // --help and --version print to stdout, usage errors to stderr (exit 2).
        Err(e) => {
            let printed = e.print().and_then(|()| std::io::stdout().flush());
            return match (e.use_stderr(), printed) {
                (true, _) => ExitCode::from(2),
                (false, Err(io)) if io.kind() != std::io::ErrorKind::BrokenPipe => {
                    note(&format!("error: stdout: cannot write: {io}"));
                    ExitCode::from(1)
                }
                (false, _) => ExitCode::SUCCESS,
            };
        }
    };
    match commands::run(cli) {
        Ok(text) => emit(&text),
        Err(e) => {
            note(&format!("error: {}", e.one_line()));
            ExitCode::from(e.kind().exit_code())
        }
    }
}

/// Writes `text` to stdout and flushes it. A reader that has gone (EPIPE) ends the
/// program quietly (`dicycle simulate | head -c1` is not an error); any other error
/// (ENOSPC on a full disk) is a failure.
fn emit(text: &str) -> ExitCode {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            note(&format!("error: stdout: cannot write: {e}"));
            ExitCode::from(1)
        }
    }
}
