//! `input.push` on the spatial model: a force along the heading at the chassis's (the
//! rider's) centre of mass. Its work is the energy the vehicle gains; the controlled
//! ride takes it and stays up.

use dicycle::sim::EndReason;

use crate::common::scenario_with as scenario;

#[test]
fn the_push_does_its_work_and_nothing_else_does() {
    // Unforced but for the push, straight (the push's direction stays fixed), with the
    // rolling constraints' checks off: E(t0 + d) − E(t0) = F (x_c(t0 + d) − x_c(t0)),
    // x_c the chassis's centre of mass along the heading, and E constant outside.
    for components in [
        "models/seed-transporter.toml",
        "models/recommended-transporter.toml",
    ] {
        let (t0, d, force) = (0.25, 0.125, 120.0);
        let sets = [
            ("model", "spatial"),
            ("components", components),
            ("drive.kind", "torque"),
            ("initial.theta", "0.05"),
            ("initial.xdot", "0.3"),
            (
                "input.push",
                "{ force = 120.0, t0 = 0.25, duration = 0.125 }",
            ),
            ("stop.t_end", "0.5"),
            ("stop.wheel_lift", "false"),
            ("stop.slip", "false"),
            ("solver.rtol", "1e-12"),
            ("solver.atol", "1e-14"),
        ];
        let s = scenario(None, &sets);
        let plant = *s.spatial().unwrap();
        let (run, samples) = s.setup().unwrap().run_sampled(0.125).unwrap();
        assert_eq!(run.end.reason, EndReason::TEnd);
        let state = |t: f64| {
            let s = samples.iter().find(|s| s.t == t).expect("a sample at t");
            dicycle::ode::State::<8>::from_fn(|i, _| s.y[i])
        };
        let energy = |t: f64| plant.energy(&state(t));
        let c = plant.params.chassis.com;
        let x_c = |t: f64| {
            let y = state(t);
            let th = y[2];
            y[4] + c[0] * th.cos() + c[2] * th.sin()
        };
        let work = force * (x_c(t0 + d) - x_c(t0));
        let gained = energy(t0 + d) - energy(t0);
        assert!(
            work.abs() > 1.0,
            "{components}: the push does work ({work} J)"
        );
        assert!(
            (gained - work).abs() < 1e-9 * work.abs(),
            "{components}: gained {gained} J, push did {work} J"
        );
        for (a, b) in [(0.0, t0), (t0 + d, 0.5)] {
            let drift = energy(b) - energy(a);
            assert!(
                drift.abs() < 1e-9 * work.abs(),
                "{components}: {drift} J from {a} to {b} s"
            );
        }
    }
}

#[test]
fn the_controlled_ride_takes_a_push_and_a_harder_push_throws_it() {
    let ride = |force: &str| {
        let push = format!("{{ force = {force}, t0 = 4.0, duration = 0.2 }}");
        let s = scenario(
            Some("scenarios/turn-circle.toml"),
            &[("input.push", push.as_str()), ("stop.t_end", "12")],
        );
        s.setup().unwrap().run_sampled(0.05).unwrap()
    };
    let (calm, a) = ride("0");
    let (pushed, b) = ride("150");
    assert_eq!(calm.end.reason, EndReason::TEnd);
    assert_eq!(pushed.end.reason, EndReason::TEnd);
    // The same ride up to the push; a forward push pitches the rider back as the
    // controller rolls the wheels under it, and it settles again.
    let pitch = |s: &[dicycle::sim::Sample], t: f64| s.iter().find(|s| s.t >= t).unwrap().y[2];
    assert_eq!(pitch(&a, 3.9), pitch(&b, 3.9));
    let moved = (0..40)
        .map(|k| (pitch(&b, 4.0 + 0.05 * k as f64) - pitch(&a, 4.0 + 0.05 * k as f64)).abs())
        .fold(0.0, f64::max);
    assert!(moved > 0.01, "the push moves the pitch by {moved} rad");
    let left = (pitch(&b, 11.9) - pitch(&a, 11.9)).abs();
    assert!(left < 0.05 * moved, "{left} rad left of {moved}");
    let (thrown, _) = ride("3000");
    assert_ne!(thrown.end.reason, EndReason::TEnd);
}
