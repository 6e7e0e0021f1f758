//! The live ride (`app::ride`, the web lab's Ride page): its physics against the
//! governor's limit and against one run of the same command history.

use dicycle::app::ride::{MAX_YAW_RATE, Ride, YAW_RATE_RAMP};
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

/// A digital controller with a delay of 2.5 periods and noise on both sensors carries
/// across frames: frames of 1/60 s equal one `simulate` run with the same keys (the same
/// draws, in order, and the same commands in flight), and that run is far from the one
/// without delay and noise (so the comparison tells a ride that restarted the noise or
/// dropped the commands in flight apart).
#[test]
fn digital_ride_carries_delay_and_noise_across_frames() {
    let keys = [
        ("control.sample_rate", "100"),
        ("control.delay", "0.025"),
        ("sensor.pitch_noise", "0.01"),
        ("sensor.rate_noise", "0.05"),
        ("sensor.seed", "7"),
    ];
    let v = 2.0;
    let mut sets = vec![("control.kind", "lqr")];
    sets.extend(keys);
    let mut r = ride(&sets);
    r.command(v);
    let mut frame = None;
    for _ in 0..(3.0 / FRAME).round() as usize {
        frame = Some(r.step(FRAME).expect("steps"));
    }
    let frame = frame.expect("stepped");
    assert_eq!(frame.ended, None);
    let noisy = simulated(v, frame.t, &keys);
    let clean = simulated(v, frame.t, &keys[..1]);
    assert!(
        gap(&frame.state[..4], &noisy) < 1e-5,
        "{:?} vs {noisy:?}",
        frame.state
    );
    assert!(
        gap(&clean, &noisy) > 1e-3,
        "noise and delay move the run: {clean:?} vs {noisy:?}"
    );
    // A reset starts the controller afresh: the same frames again.
    r.reset();
    r.command(v);
    let mut again = None;
    for _ in 0..(3.0 / FRAME).round() as usize {
        again = Some(r.step(FRAME).expect("steps"));
    }
    assert_eq!(again.expect("stepped").state, frame.state);
}

/// A spatial ride of `scenarios/turn-circle.toml` (its own rider commands are the ride's
/// to give).
fn spatial(sets: &[(&str, &str)]) -> Ride {
    let mut spec = ScenarioSpec::new().file("scenarios/turn-circle.toml");
    for (k, v) in sets {
        spec = spec.set(k, v);
    }
    Ride::new(&spec.resolve().expect("valid")).expect("a spatial ride")
}

/// The table of a command that ramps at `rate` per second from 0 toward each
/// `(t, target)` from its time on and then holds, to `t_end`: the points where its slope
/// changes, as `rider.lean` or `rider.steer` takes it.
fn ramp_table(events: &[(f64, f64)], rate: f64, t_end: f64) -> String {
    let mut points = vec![[0.0, 0.0]];
    let mut value = 0.0f64;
    for (i, &(from, target)) in events.iter().enumerate() {
        let to = events.get(i + 1).map_or(t_end, |e| e.0);
        if from > points[points.len() - 1][0] {
            points.push([from, value]);
        }
        let reach = from + (target - value).abs() / rate;
        if reach < to {
            if reach > from {
                points.push([reach, target]);
            }
            value = target;
        } else {
            value += (target - value).signum() * rate * (to - from);
        }
    }
    if points[points.len() - 1][0] < t_end {
        points.push([t_end, value]);
    }
    let body: Vec<String> = points
        .iter()
        .map(|p| format!("[{:e}, {:e}]", p[0], p[1]))
        .collect();
    format!("{{ kind = \"table\", points = [{}] }}", body.join(", "))
}

/// Frames of 1/60 s with a history of speed and steer commands trace the one run of the
/// same history written as the scenario's `rider.lean` and `rider.steer` tables (ramps at
/// the ride's rates: 0.5 m/s² of speed, `YAW_RATE_RAMP` of yaw rate), all eight states
/// to 1e-5.
#[test]
fn spatial_frames_equal_one_run_of_the_command_history() {
    let (lean_gain, steer_gain) = (30.0, 2.0);
    let mut r = spatial(&[]);
    // (time [s], speed [m/s] or steer −1…1)
    let speeds = [(0.0, 3.0), (5.5, 1.5)];
    let steers = [(2.0, -0.5), (4.0, 0.3), (6.0, 0.0)];
    let (mut lean_events, mut steer_events) = (vec![], vec![]);
    let mut frame = r.now();
    for k in 0..(7.5 / FRAME).round() as usize {
        let t = k as f64 * FRAME;
        for &(at, v) in &speeds {
            if (t - at).abs() < 0.5 * FRAME {
                r.command(v);
                lean_events.push((r.time(), v / lean_gain));
            }
        }
        for &(at, s) in &steers {
            if (t - at).abs() < 0.5 * FRAME {
                r.steer(s);
                steer_events.push((r.time(), -s * MAX_YAW_RATE / steer_gain));
            }
        }
        frame = r.step(FRAME).expect("steps");
        assert_eq!(frame.ended, None, "ended at t = {}", frame.t);
    }
    let t_end = frame.t;
    let spec = ScenarioSpec::new()
        .file("scenarios/turn-circle.toml")
        .set(
            "rider.lean",
            &ramp_table(&lean_events, 0.5 / lean_gain, t_end),
        )
        .set(
            "rider.steer",
            &ramp_table(&steer_events, YAW_RATE_RAMP / steer_gain, t_end),
        )
        .set("stop.t_end", &t_end.to_string());
    let sim = app::simulate(app::Simulate::new(spec.resolve().expect("valid"))).expect("runs");
    let end = sim.run.end;
    assert_eq!(end.reason, EndReason::TEnd);
    assert!(
        frame.pose[2] > 0.3,
        "turned left on the whole: {:?}",
        frame.pose
    );
    for (i, (a, b)) in frame.state.iter().zip(end.state.iter()).enumerate() {
        assert!(
            (a - b).abs() < 1e-5 * b.abs().max(1.0),
            "state {i}: {a} vs {b}"
        );
    }
}

/// Constant steer: the axle midpoint settles on the circle of radius v/ψ̇ (3 m/s at
/// 0.5 rad/s to the left: 6 m), its speed and yaw rate on the commands. The diameter is
/// the distance between the points half a lap (π/ψ̇) apart.
#[test]
fn spatial_constant_steer_rides_the_circle_of_radius_v_over_yaw_rate() {
    let (v, yaw_rate) = (3.0, 0.5);
    let mut r = spatial(&[]);
    r.command(v);
    r.steer(-yaw_rate / MAX_YAW_RATE);
    let mut track = vec![];
    let mut f = r.now();
    while f.t < 45.0 - 1e-9 {
        f = r.step(FRAME).expect("steps");
        assert_eq!(f.ended, None, "ended at t = {}", f.t);
        if f.t > 30.0 {
            track.push((f.t, f.pose));
        }
    }
    let radius = v / yaw_rate;
    let half = (std::f64::consts::PI / yaw_rate / FRAME).round() as usize;
    let mut worst = 0.0f64;
    for (a, b) in track.iter().zip(&track[half..]) {
        let d = ((a.1[0] - b.1[0]).powi(2) + (a.1[1] - b.1[1]).powi(2)).sqrt();
        // The frames half a lap apart, to within the time of a frame's rounding.
        let angle = (b.0 - a.0) * yaw_rate;
        worst = worst.max((d / (2.0 * (0.5 * angle).sin()) - radius).abs());
    }
    assert!(worst < 1e-4 * radius, "radius off by {worst} m");
    assert!((f.speed - v).abs() < 1e-5, "speed {}", f.speed);
    assert!(
        (f.state[7] - yaw_rate).abs() < 1e-5,
        "yaw rate {}",
        f.state[7]
    );
    assert!((f.target_yaw_rate - yaw_rate).abs() < 1e-12);
}

/// Full speed ahead for 14 s, then full steer right for 8 s: the rider stays up, the
/// speed never passes 20 km/h, the turn goes right (ψ falls), and the lateral
/// acceleration stays near the 0.3 g the yaw-rate command is clipped to.
#[test]
fn spatial_full_lean_and_steer_stay_within_the_limits() {
    let mut r = spatial(&[]);
    r.command(SPEED_LIMIT);
    let (mut peak, mut lateral) = (0.0f64, 0.0f64);
    let mut f = r.now();
    for k in 0..(22.0 / FRAME).round() as usize {
        if k == (14.0 / FRAME).round() as usize {
            r.steer(1.0);
        }
        f = r.step(FRAME).expect("steps");
        assert_eq!(f.ended, None, "ended at t = {}", f.t);
        peak = peak.max(f.speed.abs());
        lateral = lateral.max((f.state[1] * f.state[7]).abs());
    }
    assert!(peak <= SPEED_LIMIT * (1.0 + 1e-6), "peak {peak} m/s");
    assert!(f.speed > 0.9 * SPEED_LIMIT, "settled at {} m/s", f.speed);
    assert!(f.state[7] < -0.3, "turning right: yaw rate {}", f.state[7]);
    let limit = r.lateral_limit().expect("a spatial ride");
    assert!(limit <= 0.3 * 9.81 + 1e-9, "clipped to {limit}");
    assert!(lateral <= 0.3 * 9.81 * 1.01, "lateral {lateral} m/s^2");
}

/// The planar models do not turn: steer changes nothing there.
#[test]
fn planar_ride_ignores_steer() {
    let (mut a, mut b) = (ride(&[]), ride(&[]));
    a.command(2.0);
    b.command(2.0);
    b.steer(1.0);
    for _ in 0..30 {
        assert_eq!(a.step(FRAME).expect("steps"), b.step(FRAME).expect("steps"));
    }
}

/// A push forward on the spatial ride at rest: it moves and the controller brings it
/// back to rest at its references (x_ref = 0, ψ_ref = 0); reset starts it again.
#[test]
fn spatial_push_recovers_and_reset_restarts() {
    let mut r = spatial(&[]);
    r.push(100.0, 0.2);
    let (mut moved, mut f) = (0.0f64, r.now());
    for _ in 0..(20.0 / FRAME) as usize {
        f = r.step(FRAME).expect("steps");
        moved = moved.max(f.state[0].abs());
    }
    assert_eq!(f.ended, None);
    assert!(moved > 0.05, "the push moved it {moved} m");
    assert!(f.speed.abs() < 1e-3 && f.state[0].abs() < 1e-2, "{f:?}");
    assert!(f.pose[2].abs() < 1e-9, "no turn: {:?}", f.pose);
    r.reset();
    assert_eq!((r.time(), r.now().state), (0.0, r.setup().y0));
}
