//! The live ride (`app::ride`, the web lab's Ride page): its physics against the
//! governor's limit and against one run of the same command history.

use dicycle::app::ride::Ride;
use dicycle::app::{self, ScenarioSpec};
use dicycle::control::SPEED_LIMIT;
use dicycle::sim::EndReason;

const FRAME: f64 = 1.0 / 60.0;

fn ride(sets: &[(&str, &str)]) -> Ride {
    let mut spec = ScenarioSpec::new().set("input.beta", "5deg");
    for (k, v) in sets {
        spec = spec.set(k, v);
    }
    Ride::new(&spec.resolve().expect("valid")).expect("a ride")
}

/// Held full forward for 12 s: the speed rises, the rider stays up, and the speed never
/// passes 20 km/h (the governor's limit), settling just under it.
#[test]
fn held_forward_stays_under_the_limit() {
    let mut r = ride(&[("stop.rule", "handlebar")]);
    r.command(SPEED_LIMIT);
    let (mut peak, mut last) = (0.0f64, 0.0);
    for _ in 0..(12.0 / FRAME) as usize {
        let f = r.step(FRAME).expect("steps");
        assert_eq!(f.ended, None, "fell at t = {}", f.t);
        peak = peak.max(f.speed.abs());
        last = f.speed;
    }
    assert!(peak <= SPEED_LIMIT * (1.0 + 1e-6), "peak {peak} m/s");
    assert!(last > 0.95 * SPEED_LIMIT, "settled at {last} m/s");
    assert!((r.time() - 12.0).abs() < 1e-6);
}

/// Frames of 1/60 s with a constant command trace the same trajectory as one run of the
/// scenario with that target speed, to the solver's tolerance.
#[test]
fn frames_equal_one_run() {
    let v = 3.0;
    let mut r = ride(&[]);
    r.command(v);
    let mut frame = None;
    for _ in 0..(5.0 / FRAME).round() as usize {
        frame = Some(r.step(FRAME).expect("steps"));
    }
    let frame = frame.expect("stepped");
    let spec = ScenarioSpec::new()
        .set("input.beta", "5deg")
        .set("control.kind", "lqr")
        .set("control.target_speed", &v.to_string())
        .set("stop.t_end", &frame.t.to_string());
    let sim = app::simulate(app::Simulate::new(spec.resolve().expect("valid"))).expect("runs");
    let end = sim.run.end;
    assert_eq!(end.reason, EndReason::TEnd);
    let scale: [f64; 4] = [1.0, 1.0, 0.1, 0.1];
    for (i, (a, b)) in frame.state.iter().zip(end.state.iter()).enumerate() {
        assert!(
            (a - b).abs() < 1e-5 * scale[i].max(b.abs()),
            "state {i}: {a} vs {b}"
        );
    }
}

/// A push forward with no command: the controller brings the transporter back to rest at
/// the reference (x = 0) within 30 s; a far harder one ends the ride with a fall.
#[test]
fn push_recovers_or_falls() {
    let mut r = ride(&[]);
    r.push(100.0, 0.2);
    let mut f = r.step(FRAME).expect("steps");
    let mut moved = 0.0f64;
    for _ in 0..(30.0 / FRAME) as usize {
        f = r.step(FRAME).expect("steps");
        moved = moved.max(f.state[0].abs());
    }
    assert_eq!(f.ended, None);
    assert!(moved > 0.05, "the push moved it {moved} m");
    assert!(
        f.speed.abs() < 0.02 && f.lean.abs() < 0.01 && f.state[0].abs() < 0.05,
        "{f:?}"
    );
    let mut r = ride(&[("control.force_limit", "200")]);
    r.push(3000.0, 0.5);
    let ended = (0..600).find_map(|_| r.step(FRAME).expect("steps").ended);
    assert!(ended.is_some(), "survived a 3 kN push");
    // An ended ride stays where it ended; reset starts it again.
    let t = r.time();
    assert_eq!(r.step(FRAME).expect("steps").t, t);
    r.reset();
    assert_eq!((r.time(), r.ended()), (0.0, None));
}

/// The end state of `simulate` with the ride's controller at target speed `v` to `t_end`.
fn simulated(v: f64, t_end: f64, sets: &[(&str, &str)]) -> [f64; 4] {
    let mut spec = ScenarioSpec::new()
        .set("input.beta", "5deg")
        .set("control.kind", "lqr")
        .set("control.target_speed", &v.to_string())
        .set("stop.t_end", &t_end.to_string());
    for (k, val) in sets {
        spec = spec.set(k, val);
    }
    let sim = app::simulate(app::Simulate::new(spec.resolve().expect("valid"))).expect("runs");
    assert_eq!(sim.run.end.reason, EndReason::TEnd);
    let s = sim.run.end.state;
    [s[0], s[1], s[2], s[3]]
}

fn gap(a: &[f64], b: &[f64]) -> f64 {
    let scale: [f64; 4] = [1.0, 1.0, 0.1, 0.1];
    a.iter()
        .zip(b)
        .zip(scale)
        .map(|((a, b), s)| (a - b).abs() / s.max(b.abs()))
        .fold(0.0, f64::max)
}

/// A digital controller (`control.sample_rate` = 20 Hz) samples and holds in the ride as
/// in `simulate`: frames of 1/60 s trace the run of the same command, and that run is
/// far from the continuous controller's (so the comparison tells the two apart).
#[test]
fn digital_frames_equal_one_sampled_run() {
    let (v, rate) = (2.0, [("control.sample_rate", "20")]);
    let mut r = ride(&[("control.kind", "lqr"), rate[0]]);
    r.command(v);
    let mut frame = None;
    for _ in 0..(4.0 / FRAME).round() as usize {
        frame = Some(r.step(FRAME).expect("steps"));
    }
    let frame = frame.expect("stepped");
    let periods = frame.t * 20.0;
    assert!(
        (periods - periods.round()).abs() < 1e-9,
        "t = {} s",
        frame.t
    );
    assert!((frame.t - 4.0).abs() <= 0.05 + 1e-9, "t = {} s", frame.t);
    let digital = simulated(v, frame.t, &rate);
    let continuous = simulated(v, frame.t, &[]);
    assert!(
        gap(&frame.state[..4], &digital) < 1e-5,
        "{:?} vs {digital:?}",
        frame.state
    );
    assert!(
        gap(&continuous, &digital) > 1e-3,
        "20 Hz is far from continuous: {continuous:?} vs {digital:?}"
    );
}

/// A delay or sensor noise would not carry across frames: the ride refuses them by key.
#[test]
fn digital_ride_refuses_delay_and_noise() {
    for (key, value) in [("control.delay", "0.01"), ("sensor.pitch_noise", "0.001")] {
        let spec = ScenarioSpec::new()
            .set("control.kind", "lqr")
            .set("control.sample_rate", "100")
            .set(key, value);
        let e = Ride::new(&spec.resolve().expect("valid")).expect_err(key);
        assert!(e.to_string().starts_with(key), "{e}");
    }
}
