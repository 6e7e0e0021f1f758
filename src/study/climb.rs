//! The steepest hill the motors climb at a steady speed (`dicycle control climb`;
//! docs/motor.md, "Climbing").
//!
//! Straight and steady at v on a slope α each wheel carries the torque of
//! [`super::range`]'s balance, `τ(α) = r (C_rr N tanh(v/U) + F_d/2 + M g sin α / 2)`,
//! exactly (Kane's v equation at v̇ = 0: v moves every body along the heading). Four
//! things bound α, each increasing with α, so each is found by bisection:
//! - the driver's current limit, `(τ + f_m ω) / (G k_t) ≤ i_max`;
//! - the bus voltage, which must cover `R i + k_e G ω` after the pack's sag;
//! - the grip: the friction the wheels need at the steady state, `|F| / N ≤ μ`, from
//!   the contact forces ([`Spatial::contact`]);
//! - the lean: a pitch at which the chassis's weight balances the motors' reaction
//!   (θ̈ = 0, found by Newton on Kane's equations), inside the fall at |θ| = π/2.

use super::range::{check_speed, hold, motor_plant, steady_torque};
use crate::drive::MotorDrive;
use crate::model::spatial::{self, Forces, Spatial};
use crate::ode::State;
use crate::scenario::{ScenarioError, ValidScenario};
use serde::Serialize;

/// What stops the climb.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ClimbLimit {
    CurrentLimit,
    BusVoltage,
    Slip,
    Lean,
}

impl ClimbLimit {
    pub fn describe(self) -> &'static str {
        match self {
            ClimbLimit::CurrentLimit => "the motors' current limit",
            ClimbLimit::BusVoltage => "the bus voltage against the back-EMF",
            ClimbLimit::Slip => "the tyres' grip (ground.friction)",
            ClimbLimit::Lean => "the lean that balances the motors' reaction",
        }
    }
}

/// The steady climb at one slope.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Steady {
    /// α \[rad\].
    pub slope: f64,
    /// Each wheel's torque \[N·m\], each motor's current \[A\] and voltage \[V\].
    pub torque: f64,
    pub current: f64,
    pub voltage: f64,
    /// The battery's power \[W\] (both motors).
    pub battery_power: f64,
    /// The driver would need more than its current limit; the motors more than the bus.
    pub current_limited: bool,
    pub voltage_saturated: bool,
    /// The pitch that holds it \[rad\] (none: no pitch does).
    pub pitch: Option<f64>,
    /// The friction coefficient the wheels need there \[1\].
    pub friction_needed: Option<f64>,
}

/// The steepest slope at one speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Climb {
    /// v \[m/s\].
    pub speed: f64,
    /// The steepest slope held \[rad\]; none where the speed is not held on the flat.
    pub steepest: Option<f64>,
    /// Which bound it is.
    pub limit: Option<ClimbLimit>,
    /// Each bound alone \[rad\]; none where it does not bind below 90°.
    pub current_limit: Option<f64>,
    pub bus_voltage: Option<f64>,
    pub slip: Option<f64>,
    pub lean: Option<f64>,
    /// The steady climb at the steepest slope (on the flat when none is held).
    pub at_steepest: Steady,
}

/// Bisection steps on [0, π/2): 2⁻⁶⁰ of the interval, below rounding.
const BISECTIONS: usize = 60;

/// The steepest slope at each of `speeds` \[m/s\].
pub fn climb(scenario: &ValidScenario, speeds: &[f64]) -> Result<Vec<Climb>, ScenarioError> {
    let (plant, m) = motor_plant(scenario, "climb")?;
    let mu = scenario.ground.friction;
    speeds
        .iter()
        .map(|&v| {
            check_speed(v)?;
            Ok(at_speed(plant, &m, mu, scenario.drive.battery, v))
        })
        .collect()
}

fn at_speed(
    plant: &Spatial,
    m: &MotorDrive,
    mu: f64,
    battery: crate::drive::Battery,
    v: f64,
) -> Climb {
    let steady_with = |m: &MotorDrive, alpha: f64| steady(&plant.with_slope(alpha), m, battery, v);
    let steady = |alpha: f64| steady_with(m, alpha);
    // The bus alone: the same motors with no current limit in front of it.
    let mut unlimited = *m;
    unlimited.motor.current_limit = f64::INFINITY;
    let bounds = [
        (
            ClimbLimit::CurrentLimit,
            first(|a| steady(a).current_limited),
        ),
        (
            ClimbLimit::BusVoltage,
            first(|a| steady_with(&unlimited, a).voltage_saturated),
        ),
        (
            ClimbLimit::Slip,
            first(|a| steady(a).friction_needed.is_none_or(|f| f > mu)),
        ),
        (ClimbLimit::Lean, first(|a| steady(a).pitch.is_none())),
    ];
    let binding = bounds
        .iter()
        .filter_map(|(l, a)| a.map(|a| (*l, a)))
        .min_by(|x, y| x.1.total_cmp(&y.1));
    let steepest = binding.map(|b| b.1).filter(|a| *a > 0.0);
    Climb {
        speed: v,
        steepest,
        limit: binding.map(|b| b.0),
        current_limit: bounds[0].1,
        bus_voltage: bounds[1].1,
        slip: bounds[2].1,
        lean: bounds[3].1,
        at_steepest: steady(steepest.unwrap_or(0.0)),
    }
}

/// The least α in [0, π/2) at which `fails`, by bisection (`fails` grows with α); none
/// where it holds up to 90°, Some(0) where it fails on the flat.
fn first(fails: impl Fn(f64) -> bool) -> Option<f64> {
    if fails(0.0) {
        return Some(0.0);
    }
    let top = std::f64::consts::FRAC_PI_2 * (1.0 - 1e-9);
    if !fails(top) {
        return None;
    }
    let (mut lo, mut hi) = (0.0, top);
    for _ in 0..BISECTIONS {
        let mid = 0.5 * (lo + hi);
        if fails(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(lo)
}

/// The steady climb at `v` on `plant`'s slope.
pub fn steady(plant: &Spatial, m: &MotorDrive, battery: crate::drive::Battery, v: f64) -> Steady {
    let p = &plant.params;
    let torque = steady_torque(plant, v);
    let c = hold(m, v, p.radius, torque, battery);
    let omega = v / p.radius;
    let pair = m.eval_pair([c.voltage; 2], [omega; 2]);
    let forces = Forces {
        torque: [torque; 2],
        ..Default::default()
    };
    let pitch = balancing_pitch(plant, v, &forces);
    let friction_needed = pitch.map(|theta| {
        let y = steady_state(v, theta);
        let contact = plant.contact_at(&y, &forces);
        contact.friction_needed(0).max(contact.friction_needed(1))
    });
    Steady {
        slope: p.slope,
        torque,
        current: c.current,
        voltage: c.voltage,
        battery_power: pair.battery_power,
        current_limited: pair.hubs[0].limited,
        voltage_saturated: pair.hubs[0].saturated,
        pitch,
        friction_needed,
    }
}

/// Rolling straight at `v`, pitched at `theta`, nothing turning.
pub fn steady_state(v: f64, theta: f64) -> State<{ spatial::STATES }> {
    let mut y = State::zeros();
    y[spatial::V] = v;
    y[spatial::THETA] = theta;
    y
}

/// The pitch with θ̈ = 0 at `v` under `forces`, by Newton from the pitch at rest; none
/// where no pitch inside the fall balances them.
fn balancing_pitch(plant: &Spatial, v: f64, forces: &Forces) -> Option<f64> {
    let theta_ddot = |theta: f64| plant.accel(&steady_state(v, theta), forces)[1];
    let mut theta = plant.trim().map_or(0.0, |t| t.0);
    let h = 1e-6;
    for _ in 0..50 {
        let f = theta_ddot(theta);
        let slope = (theta_ddot(theta + h) - theta_ddot(theta - h)) / (2.0 * h);
        if !(slope.is_finite() && slope != 0.0) {
            return None;
        }
        let step = f / slope;
        theta -= step.clamp(-0.2, 0.2);
        if !theta.is_finite() || theta.abs() >= std::f64::consts::FRAC_PI_2 {
            return None;
        }
        if step.abs() <= 1e-14 * theta.abs().max(1.0) {
            return (theta_ddot(theta).abs() <= 1e-9 * (1.0 + f.abs())).then_some(theta);
        }
    }
    None
}
