//! A 1,000,000-variant grid (1000 forces × 1000 initial tilts on the nonlinear model,
//! handlebar rule, rtol 1e-6), streamed to CSV like `dicycle sweep --out`.
//!
//! cargo run --release --features timing --example million [-- OUT_DIR]
//! cargo run --release --features timing,parquet --example million -- OUT_DIR --parquet
//!
//! Prints the time and the peak resident memory (VmHWM).

use dicycle::study::{Study, sweep};
use std::path::PathBuf;
use std::time::Instant;

const STUDY: &str = r#"
name = "one million variants"
max_variants = 1000000
constraints = ["max_speed.v <= 20 km/h"]
objective = "maximize end.x"

[scenario]
model = "nonlinear"
stop.rule = "handlebar"
input.beta = 0.01
solver.rtol = 1e-6
solver.atol = 1e-9

[vary]
"initial.theta" = { from = 0.0003, to = 0.3, step = 0.0003 }
"input.force" = { from = 200, to = 349.85, step = 0.15 }
"#;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let parquet = args.iter().any(|a| a == "--parquet");
    let out = (args.iter().find(|a| !a.starts_with("--")))
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("dicycle-million"));
    let table = dicycle::scenario::parse_table(STUDY, "million").expect("valid TOML");
    let study = Study::from_table(table, std::path::Path::new("."), &[]).expect("valid study");
    assert_eq!(study.count(), 1_000_000);
    let t = Instant::now();
    // A line per 10 % (the library draws nothing itself).
    let tell = |p: dicycle::study::Progress<'_>| {
        if p.done % (p.total / 10).max(1) < 4096 || p.finished {
            eprintln!("{}: {}/{} variants", p.label, p.done, p.total);
        }
    };
    let summary = sweep::sweep(
        &study,
        &sweep::Options {
            out: Some(&out),
            progress: Some(&tell),
            parquet,
            ..Default::default()
        },
    )
    .expect("sweep runs");
    let secs = t.elapsed().as_secs_f64();
    println!(
        "{} variants in {secs:.2} s ({:.2} µs per variant, {} threads) -> {}",
        summary.counts().variants,
        secs * 1e6 / summary.counts().variants as f64,
        rayon::current_num_threads(),
        out.join("variants.csv").display()
    );
    println!("best: {}", summary.to_json()["best"]);
    // Flat memory means the peak stays at a chunk's worth, whatever the variant count.
    if let Some(peak) = peak_rss_kib() {
        println!("peak RSS: {:.1} MiB", peak as f64 / 1024.0);
    }
}

/// The process's peak resident set (VmHWM) on Linux, in KiB.
fn peak_rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}
