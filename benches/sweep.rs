//! The seed's Table 5 iteration-1 sweep (273 variants) on all cores, at the peer's
//! tolerances (rtol 1e-6, atol 1e-9) and at the study's own (rtol 1e-9); and the peer's
//! case on exactly 1 and 2 threads, to set beside `bench/compare.sh`'s numba peer.

use criterion::{Criterion, criterion_group, criterion_main};
use dicycle::study::{Study, sweep};
use std::path::Path;

fn sweeps(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/table5-iteration1.toml");
    let opts = quiet();
    for (name, model, rtol, atol) in [
        ("rtol1e-6", "nonlinear", "1e-6", "1e-9"),
        ("rtol1e-9", "nonlinear", "1e-9", "1e-12"),
        ("multibody rtol1e-6", "multibody", "1e-6", "1e-9"),
        ("multibody rtol1e-9", "multibody", "1e-9", "1e-12"),
    ] {
        let sets = [
            ("model".to_string(), model.to_string()),
            ("solver.rtol".to_string(), rtol.to_string()),
            ("solver.atol".to_string(), atol.to_string()),
        ];
        let study = Study::load(&path, &sets).unwrap();
        c.bench_function(&format!("table5 iteration 1, 273 variants, {name}"), |b| {
            b.iter(|| sweep::sweep(&study, &opts).unwrap())
        });
        if name == "rtol1e-6" {
            for threads in [1, 2] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let label = format!("table5 iteration 1, 273 variants, {name}, {threads} threads");
                c.bench_function(&label, |b| {
                    // Options holds a non-Sync progress callback: made on the pool's thread.
                    b.iter(|| pool.install(|| sweep::sweep(&study, &quiet()).unwrap()))
                });
            }
        }
    }
}

/// No files, no progress, no rows kept.
fn quiet() -> sweep::Options<'static> {
    sweep::Options {
        out: None,
        resume: false,
        progress: None,
        keep_rows: false,
        cancel: None,
        lanes: Default::default(),
    }
}

// No HTML plots: criterion draws them with plotters, whose text would need a system font
// (dicycle builds plotters with its embedded font only).
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = sweeps
}
criterion_main!(benches);
