//! The steepest hill the motors climb (`dicycle control climb`, src/study/climb.rs):
//! each bound against its closed form, the steady state against Kane's equations, and
//! the steepest slope against the controlled ride on the motors just below and above it.

use dicycle::drive::Drive;
use dicycle::model::spatial::Forces;
use dicycle::sim::EndReason;
use dicycle::study::climb::{ClimbLimit, climb, steady, steady_state};

use crate::common::scenario_with as scenario;

const SEED: &[(&str, &str)] = &[("model", "spatial"), ("drive.kind", "motor")];
const RECOMMENDED: &[(&str, &str)] = &[
    ("model", "spatial"),
    ("drive.kind", "motor"),
    ("components", "models/recommended-transporter.toml"),
];

#[test]
fn each_bound_is_its_closed_form() {
    for sets in [SEED, RECOMMENDED] {
        let s = scenario(None, sets);
        let plant = s.spatial().unwrap();
        let p = &plant.params;
        let Drive::Motor(m) = s.drive_stage(p.radius).unwrap() else {
            panic!("motors")
        };
        let mo = &m.motor;
        let mass = plant.total_mass();
        for v in [0.5, 1.5, 5.0] {
            let c = climb(&s, &[v]).unwrap()[0];
            // No resistance: 2 (G k_t i_max − f ω) / r = M g sin α.
            let omega = v / p.radius;
            let tau = mo.gear_ratio * mo.torque_constant * mo.current_limit - mo.friction * omega;
            let alpha = (2.0 * tau / (p.radius * mass * p.gravity)).asin();
            let got = c.current_limit.unwrap();
            assert!((got - alpha).abs() < 1e-12, "{v}: {got} against {alpha}");
            // The grip: F = M g sin α along the ground on N = M g cos α, shared alike.
            let slip = c.slip.unwrap();
            let mu = s.ground.friction;
            assert!((slip - mu.atan()).abs() < 1e-9, "{v}: {slip}");
            assert_eq!(c.limit, Some(ClimbLimit::CurrentLimit));
            assert_eq!(c.steepest, c.current_limit);
            let at = c.at_steepest;
            assert!((at.current - mo.current_limit).abs() < 1e-9 * mo.current_limit);
        }
    }
}

#[test]
fn the_bus_bound_is_where_the_pack_runs_out_of_voltage() {
    // Fast enough for the back-EMF to matter; the bound is reported with no current
    // limit in front of the bus.
    let s = scenario(None, SEED);
    let c = climb(&s, &[20.0 / 3.6]).unwrap()[0];
    let alpha = c.bus_voltage.unwrap();
    let plant = s.spatial().unwrap().with_slope(alpha);
    let Drive::Motor(mut m) = s.drive_stage(plant.params.radius).unwrap() else {
        panic!("motors")
    };
    m.motor.current_limit = f64::INFINITY;
    let at = steady(&plant, &m, s.drive.battery, 20.0 / 3.6);
    let omega = 20.0 / 3.6 / plant.params.radius;
    let pair = m.eval_pair([at.voltage; 2], [omega; 2]);
    assert!(
        (at.voltage - pair.bus_voltage).abs() < 1e-6,
        "{} V against a bus of {} V",
        at.voltage,
        pair.bus_voltage
    );
}

#[test]
fn the_steady_climb_is_an_equilibrium_of_kanes_equations() {
    // The torque comes from the wheels' balance, the pitch from θ̈ = 0: Kane's v
    // equation must then give v̇ = 0 on its own, with resistance and drag on.
    for sets in [SEED, RECOMMENDED] {
        let mut sets = sets.to_vec();
        sets.extend([
            ("ground.rolling_resistance", "0.012"),
            ("air.drag_area", "0.6"),
        ]);
        let s = scenario(None, &sets);
        let Drive::Motor(m) = s.drive_stage(s.spatial().unwrap().params.radius).unwrap() else {
            panic!("motors")
        };
        for (v, deg) in [(0.5, 2.0), (3.0, 6.0), (5.5, 10.0)] {
            let plant = s.spatial().unwrap().with_slope(f64::to_radians(deg));
            let at = steady(&plant, &m, s.drive.battery, v);
            let y = steady_state(v, at.pitch.unwrap());
            let forces = Forces {
                torque: [at.torque; 2],
                ..Default::default()
            };
            let a = plant.accel(&y, &forces);
            assert!(
                a.iter().all(|x| x.abs() < 1e-10),
                "{v} m/s at {deg} deg: {a:?}"
            );
        }
    }
}

/// The controlled ride on the motors, started steady at 1.5 m/s on `slope`.
fn ride(slope: f64) -> (EndReason, f64) {
    let s = scenario(
        Some("scenarios/slope-climb.toml"),
        &[("drive.kind", "motor")],
    );
    let plant = s.spatial().unwrap().with_slope(slope);
    let Drive::Motor(m) = s.drive_stage(plant.params.radius).unwrap() else {
        panic!("motors")
    };
    let v = 1.5;
    let pitch = steady(&plant, &m, s.drive.battery, v).pitch.unwrap();
    let lean = v / s.rider.lean_gain;
    let (slope, pitch, lean) = (slope.to_string(), pitch.to_string(), lean.to_string());
    let sets = [
        ("drive.kind", "motor"),
        ("ground.slope", slope.as_str()),
        ("initial.theta", pitch.as_str()),
        ("initial.xdot", "1.5"),
        ("rider.lean", lean.as_str()),
        ("stop.t_end", "8"),
    ];
    let run = scenario(Some("scenarios/slope-climb.toml"), &sets)
        .setup()
        .unwrap()
        .run()
        .unwrap();
    (run.end.reason, run.end.xdot)
}

#[test]
fn the_ride_climbs_just_below_the_steepest_slope_and_not_just_above() {
    let s = scenario(
        Some("scenarios/slope-climb.toml"),
        &[("drive.kind", "motor")],
    );
    let steepest = climb(&s, &[1.5]).unwrap()[0].steepest.unwrap();
    let (below, v_below) = ride(0.98 * steepest);
    assert_eq!(below, EndReason::TEnd);
    assert!((v_below - 1.5).abs() < 1e-3, "{v_below}");
    let (above, _) = ride(1.02 * steepest);
    assert!(
        matches!(above, EndReason::FellForward | EndReason::FellBackward),
        "{above:?}"
    );
}

#[test]
fn climb_needs_the_spatial_model_with_motors() {
    let flat = scenario(None, &[]);
    let e = climb(&flat, &[1.0]).unwrap_err().to_string();
    assert!(e.contains("model") && e.contains("spatial"), "{e}");
    let torque = scenario(None, &[("model", "spatial")]);
    let e = climb(&torque, &[1.0]).unwrap_err().to_string();
    assert!(e.contains("drive.kind"), "{e}");
    let e = climb(&scenario(None, SEED), &[-1.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("--speed") && e.contains("-1"), "{e}");
}

#[test]
fn the_command_prints_the_bounds_with_units_and_refuses_bad_speeds() {
    let base = [
        "control",
        "climb",
        "--scenario",
        "scenarios/slope-climb.toml",
        "--set",
        "drive.kind=motor",
    ];
    let (code, out, err) = crate::common::dicycle(&[&base[..], &["--speed", "1.5"]].concat());
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("steepest 8.476 deg") && out.contains("current limit"),
        "{out}"
    );
    let (code, out, _) =
        crate::common::dicycle(&[&base[..], &["--speed", "5km/h", "--format", "json"]].concat());
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["units"]["steepest"], "rad");
    assert_eq!(v["climb"][0]["limit"], "current_limit");
    let want = climb(
        &scenario(
            Some("scenarios/slope-climb.toml"),
            &[("drive.kind", "motor")],
        ),
        &[5.0 / 3.6],
    )
    .unwrap()[0]
        .steepest
        .unwrap();
    assert_eq!(v["climb"][0]["steepest"].as_f64().unwrap(), want);
    let (code, _, err) = crate::common::dicycle(&[&base[..], &["--speed", "0"]].concat());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--speed") && err.contains("positive"), "{err}");
    let (code, _, err) = crate::common::dicycle(&["control", "climb", "--speed", "1"]);
    assert_eq!(code, 2);
    assert!(err.contains("model"), "{err}");
}
