//! The range on one charge at a steady speed (`dicycle control range`): the spatial
//! model's resistance at that speed, the motors that hold it and the battery's power
//! (docs/motor.md, "Range").
//!
//! Straight and steady at speed v on the scenario's ground, θ̇ = 0 and ω = v/r at each
//! motor, each wheel carries `τ = r (C_rr N tanh(v/U) + F_d/2 + M g sin α / 2)` with
//! `F_d = ½ ρ C_d A v²` (Kane's v equation at v̇ = 0, docs/model.md). The motor law gives
//! the voltage for τ at ω, `MotorDrive::eval_pair` the battery's power P, and
//! `range = SoC · capacity / (P / v)`.

use crate::drive::{Drive, MotorDrive};
use crate::model::spatial::Spatial;
use crate::scenario::{ScenarioError, ValidScenario};
use serde::Serialize;

/// One steady speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Cruise {
    /// v \[m/s\].
    pub speed: f64,
    /// Each wheel's torque \[N·m\].
    pub torque: f64,
    /// Each motor's current \[A\] and terminal voltage \[V\] it takes.
    pub current: f64,
    pub voltage: f64,
    /// The motors cannot give that: beyond a current limit or the bus voltage. The rest
    /// is then none.
    pub beyond_motors: bool,
    /// The battery's chemical power \[W\].
    pub battery_power: Option<f64>,
    /// Energy per km \[Wh/km\].
    pub energy_per_km: Option<f64>,
    /// From the scenario's state of charge to empty, and from full \[km\].
    pub range: Option<f64>,
    pub range_full: Option<f64>,
}

/// The range at each of `speeds`.
pub fn cruise(scenario: &ValidScenario, speeds: &[f64]) -> Result<Vec<Cruise>, ScenarioError> {
    let (plant, m) = motor_plant(scenario, "range")?;
    let p = &plant.params;
    let r = &p.resistance;
    if r.rolling == 0.0 && r.drag_area == 0.0 && p.slope == 0.0 {
        return Err(ScenarioError::Field {
            key: "ground.rolling_resistance".into(),
            msg: "with no rolling resistance, drag or slope a steady ride takes no energy and the range is unbounded: set ground.rolling_resistance and/or air.drag_area".into(),
        });
    }
    speeds
        .iter()
        .map(|&v| {
            check_speed(v)?;
            let torque = steady_torque(plant, v);
            Ok(hold(&m, v, p.radius, torque, scenario.drive.battery))
        })
        .collect()
}

/// The spatial plant and its motors, or an error naming what `what` needs.
pub(super) fn motor_plant<'a>(
    scenario: &'a ValidScenario,
    what: &str,
) -> Result<(&'a Spatial, MotorDrive), ScenarioError> {
    let plant = scenario.spatial().ok_or_else(|| ScenarioError::Field {
        key: "model".into(),
        msg: format!(
            "the {what} is computed on model = \"spatial\" (its rolling resistance, drag and slope); this scenario has {}",
            scenario.model.name()
        ),
    })?;
    let Drive::Motor(m) = scenario.drive_stage(plant.params.radius)? else {
        return Err(ScenarioError::Field {
            key: "drive.kind".into(),
            msg: format!("the {what} needs motors and a battery: set drive.kind = \"motor\""),
        });
    };
    Ok((plant, m))
}

pub(super) fn check_speed(v: f64) -> Result<(), ScenarioError> {
    if v > 0.0 && v.is_finite() {
        return Ok(());
    }
    Err(ScenarioError::range(
        "--speed",
        v,
        "positive and finite (0 < value < inf), in m/s or with a unit (15km/h)",
    ))
}

/// Each wheel's torque straight and steady at `v` on `plant`'s ground \[N·m\].
pub(super) fn steady_torque(plant: &Spatial, v: f64) -> f64 {
    let p = &plant.params;
    let r = &p.resistance;
    let rolling = plant.rolling_force() * (v / crate::model::spatial::ROLLING_FADE).tanh();
    let drag = 0.5 * r.air_density * r.drag_area * v * v;
    let climb = 0.5 * plant.total_mass() * p.gravity * p.slope.sin();
    p.radius * (rolling + 0.5 * drag + climb)
}

/// The motors holding `torque` per wheel at `v`.
pub(super) fn hold(
    m: &MotorDrive,
    v: f64,
    radius: f64,
    torque: f64,
    b: crate::drive::Battery,
) -> Cruise {
    let mo = &m.motor;
    let omega = v / radius;
    let current = (torque + mo.friction * omega) / (mo.gear_ratio * mo.torque_constant);
    let voltage = mo.resistance * current + mo.back_emf_constant * mo.gear_ratio * omega;
    let pair = m.eval_pair([voltage; 2], [omega; 2]);
    let h = pair.hubs[0];
    let beyond = h.limited || h.saturated;
    let per_km = pair.battery_power / v * 1000.0 / crate::drive::J_PER_WH;
    let within = |x: f64| (!beyond).then_some(x);
    Cruise {
        speed: v,
        torque,
        current,
        voltage,
        beyond_motors: beyond,
        battery_power: within(pair.battery_power),
        energy_per_km: within(per_km),
        range: within(b.state_of_charge * b.capacity / per_km),
        range_full: within(b.capacity / per_km),
    }
}
