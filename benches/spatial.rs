//! The spatial model beside the planar one (issue 13): a 5 s turning ride on the spatial
//! LQR against a 5 s controlled ride on the planar nonlinear model, both at rtol 1e-6.

use criterion::{Criterion, criterion_group, criterion_main};
use dicycle::scenario::Scenario;
use std::hint::black_box;
use std::path::Path;

fn resolve(file: Option<&str>, sets: &[(&str, &str)]) -> dicycle::sim::Setup {
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    Scenario::resolve(file.map(Path::new), &sets)
        .unwrap()
        .setup()
        .unwrap()
}

fn rides(c: &mut Criterion) {
    let tol = [
        ("solver.rtol", "1e-6"),
        ("solver.atol", "1e-9"),
        ("stop.t_end", "5"),
    ];
    let turn = resolve(Some("scenarios/turn-circle.toml"), &tol);
    let planar_sets = [
        &tol[..],
        &[("control.kind", "lqr"), ("control.target_speed", "3")],
    ]
    .concat();
    let planar = resolve(None, &planar_sets);
    for (name, s) in [("spatial turn", &turn), ("planar nonlinear", &planar)] {
        let r = s.run().unwrap();
        eprintln!(
            "{name}: {} rhs evaluations, {} steps, ends {:?}",
            r.stats.rhs_evals, r.stats.steps, r.end.reason
        );
    }
    c.bench_function("5 s ride, spatial turn-circle LQR, rtol 1e-6", |b| {
        b.iter(|| black_box(&turn).run().unwrap())
    });
    c.bench_function("5 s ride, planar nonlinear LQR, rtol 1e-6", |b| {
        b.iter(|| black_box(&planar).run().unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = rides
}
criterion_main!(benches);
