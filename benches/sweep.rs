//! The seed's Table 5 iteration-1 sweep (273 variants) on all cores, at the peer's
//! tolerances (rtol 1e-6, atol 1e-9) and at the study's own (rtol 1e-9); and the peer's
//! case on exactly 1 and 2 threads, to set beside `bench/compare.sh`'s numba peer; and
//! the peer's case at each forced lane width (scalar, 1, 2, 4, 8) on 1 and 2 threads,
//! with the wasted lane-steps printed.

use criterion::{Criterion, criterion_group, criterion_main};
use dicycle::sim::{Lanes, Setup, WIDTHS, solve_lanes};
use dicycle::study::{Study, lanes::lane_work, sweep};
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
            lanes(c, &study);
            solves_only(c, &study);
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

/// The peer's case at each lane width (a width the CPU lacks is emulated) on 1 and 2
/// threads.
fn lanes(c: &mut Criterion, study: &Study) {
    let mut all = vec![Lanes::Scalar];
    all.extend(WIDTHS.iter().map(|&w| Lanes::Width(w)));
    for lanes in all {
        if let Lanes::Width(w) = lanes {
            let work = lane_work(study, lanes);
            let native = if Lanes::native(w) { "" } else { ", emulated" };
            eprintln!(
                "lanes {w}{native}: {} lane-steps, {} idle ({:.1} %)",
                work.lane_steps,
                work.idle,
                100.0 * work.idle as f64 / work.lane_steps as f64
            );
        }
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let label =
                format!("table5 iteration 1, 273 variants, rtol1e-6, {lanes:?}, {threads} threads");
            let opts = || sweep::Options { lanes, ..quiet() };
            c.bench_function(&label, |b| {
                b.iter(|| pool.install(|| sweep::sweep(study, &opts()).unwrap()))
            });
        }
    }
}

/// The solves alone (setups built once), one thread: 273 `Setup::run` against
/// `solve_lanes` at each width, so that the integrator's gain shows without the
/// per-variant work (scenario, setup, row) a sweep also does.
fn solves_only(c: &mut Criterion, study: &Study) {
    let setups: Vec<Setup> = (0..study.count())
        .map(|k| {
            let mut idx = vec![0; study.axes.len()];
            study.indices(k, &mut idx);
            study.variant_at(&idx).unwrap().setup().unwrap()
        })
        .collect();
    let refs: Vec<&Setup> = setups.iter().filter(|s| s.lane_ready()).collect();
    assert_eq!(refs.len(), setups.len());
    c.bench_function("table5 iteration 1, 273 solves, rtol1e-6, scalar", |b| {
        b.iter(|| refs.iter().map(|s| s.run().is_ok() as u32).sum::<u32>())
    });
    for w in WIDTHS {
        c.bench_function(
            &format!("table5 iteration 1, 273 solves, rtol1e-6, {w} lanes"),
            |b| b.iter(|| solve_lanes(&refs, w).1),
        );
    }
}

/// No files, no progress, no rows kept.
fn quiet() -> sweep::Options<'static> {
    sweep::Options::default()
}

// No HTML plots: criterion draws them with plotters, whose text would need a system font
// (dicycle builds plotters with its embedded font only).
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = sweeps
}
criterion_main!(benches);
