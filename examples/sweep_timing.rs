//! Times the seed's Table 5 iteration-1 sweep (273 variants) at the peer's tolerances
//! (rtol 1e-6, atol 1e-9), on all cores, for `bench/compare.sh`.
//!
//! cargo run --release --features timing --example sweep_timing [-- REPEATS]

use dicycle::study::{Study, sweep};
use std::path::Path;
use std::time::Instant;

fn main() {
    let repeats: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(200);
    // The peer integrates seed eq. A-B, so this times the nonlinear model.
    let sets = [
        ("model".to_string(), "nonlinear".to_string()),
        ("solver.rtol".to_string(), "1e-6".to_string()),
        ("solver.atol".to_string(), "1e-9".to_string()),
    ];
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/table5-iteration1.toml");
    let study = Study::load(&path, &sets).expect("bundled study loads");
    let opts = sweep::Options::default();
    let mut times = Vec::with_capacity(repeats);
    let mut summary = None;
    for _ in 0..repeats {
        let t = Instant::now();
        summary = Some(sweep::sweep(&study, &opts).expect("sweep runs"));
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    let s = summary.expect("ran at least once");
    println!(
        "dicycle {} variants: {:.3} ms (median of {repeats})",
        s.counts().variants,
        times[repeats / 2]
    );
    println!(
        "threads: {}, best: {}",
        rayon::current_num_threads(),
        s.to_json()["best"]
    );
}
