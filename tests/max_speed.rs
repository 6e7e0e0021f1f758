//! max |ẋ| is found exactly: at restarts, at ẍ = 0 peaks between steps, at the ends.

mod common;
use common::{load_json, rel_err, scenario_from_case};
use dicycle::input::Force;
use dicycle::scenario::Scenario;
use dicycle::sim::Method;

#[test]
fn pulse_peak_at_its_falling_edge_is_exact() {
    let data = load_json("reference_runs.json");
    let case = data["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "pulse_peak_at_falling_edge")
        .unwrap();
    let exp = &case["expected"];
    let edge = case["input"]["t0"].as_f64().unwrap() + case["input"]["duration"].as_f64().unwrap();
    assert_eq!(
        exp["max_speed_t"].as_f64().unwrap(),
        edge,
        "the reference peaks at the edge"
    );
    for (rtol, tol) in [(1e-12, 1e-11), (1e-6, 1e-6)] {
        for method in [Method::Dp5, Method::Dop853] {
            let run = scenario_from_case(case, rtol, rtol * 1e-3, method)
                .setup()
                .unwrap()
                .run()
                .unwrap();
            // The restart lands on the edge exactly, so the time is exact at any tolerance.
            assert_eq!(run.max_speed.t, edge, "{method:?} rtol {rtol}");
            let e = rel_err(run.max_speed.v, exp["max_speed_v"].as_f64().unwrap());
            assert!(e < tol, "{method:?} rtol {rtol}: {e:e}");
        }
    }
}

/// An interior peak (ẍ = 0 between steps) beats every step end and every dense sample.
#[test]
fn interior_peak_is_not_missed_by_step_sampling() {
    let mut s = Scenario::default();
    s.input.force = Force::Step {
        value: 294.4,
        t0: 0.0,
    };
    s.input.beta = 0.01;
    s.initial.theta = 0.24;
    s.stop.rule = dicycle::sim::StopRule::Handlebar;
    s.solver.rtol = 1e-6;
    s.solver.atol = 1e-9;
    let setup = s.setup().unwrap();
    let run = setup.run().unwrap();
    assert!(
        run.max_speed.t < run.end.t - 0.05,
        "the nonlinear peak comes before the fall: {:?}",
        run.max_speed
    );
    let (_, samples) = setup.run_sampled(1e-5).unwrap();
    let sampled = samples.iter().map(|p| p.y[1].abs()).fold(0.0, f64::max);
    assert!(
        run.max_speed.v >= sampled - 1e-9,
        "{} < sampled {sampled}",
        run.max_speed.v
    );
    assert!(
        run.max_speed.v - sampled < 1e-7,
        "peak {} vs dense max {sampled}",
        run.max_speed.v
    );
}
