//! The scenario key registry: every key declared once, with its dotted name, unit,
//! one-line doc, allowed range, group and accessor (after MuJoCo's `mjxmacro.h`: each
//! field listed once, the rest derived). Study axes (`study::param`), the range checks of
//! [`Scenario::validate`], `dicycle keys` and the key table of docs/scenarios.md come
//! from [`KEYS`]. A new numeric key is one entry here plus its serde field.

use super::Scenario;
use crate::control::SPEED_LIMIT;
use crate::input::Force;
use crate::units::{Dim, fmt_num, kind_name};
use std::f64::consts::FRAC_PI_2;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    Model,
    Vehicle,
    Input,
    Initial,
    Stop,
    Solver,
    Output,
    Control,
    Drive,
    Ground,
    Rider,
    Sensor,
}

/// An interval of allowed values; NaN is never inside.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub lo: f64,
    pub lo_closed: bool,
    pub hi: f64,
    pub hi_closed: bool,
}

impl Range {
    pub fn contains(&self, v: f64) -> bool {
        let above = if self.lo_closed {
            v >= self.lo
        } else {
            v > self.lo
        };
        let below = if self.hi_closed {
            v <= self.hi
        } else {
            v < self.hi
        };
        above && below
    }
}

/// What a key accepts: a range checked for every scenario, or none where a pass of
/// `validate` checks it against other keys; the text is what errors and docs say.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allowed {
    pub range: Option<Range>,
    pub text: &'static str,
}

const fn range(lo: f64, lo_closed: bool, hi: f64, hi_closed: bool, text: &'static str) -> Allowed {
    Allowed {
        range: Some(Range {
            lo,
            lo_closed,
            hi,
            hi_closed,
        }),
        text,
    }
}

/// Checked by a pass of `validate` (it depends on other keys) or by serde (names).
const fn pass(text: &'static str) -> Allowed {
    Allowed { range: None, text }
}

const INF: f64 = f64::INFINITY;
const FINITE: Allowed = range(-INF, false, INF, false, "finite");
/// The texts of `Vehicle::validate`, which checks the design vehicle with them too.
const POSITIVE: Allowed = range(
    0.0,
    false,
    INF,
    false,
    "positive and finite (0 < value < inf)",
);
const NON_NEGATIVE: Allowed = range(
    0.0,
    true,
    INF,
    false,
    "non-negative and finite (0 <= value < inf)",
);
const FORCE_FORM: Allowed = pass("by the force's form; see [Force input](#force-input)");

/// How a key is read and written.
#[derive(Debug, Clone, Copy)]
pub enum Access {
    /// A number in SI: read (none where the scenario has no such value) and written.
    Num {
        get: fn(&Scenario) -> Option<f64>,
        set: fn(&mut Scenario, f64) -> Result<(), String>,
    },
    /// `parts.<body>.<field>`: the fields and their units are the component file's
    /// `PART_FIELDS`.
    Part,
    /// A name or a table, read by serde alone.
    Serde,
}

#[derive(Debug, Clone, Copy)]
pub struct Key {
    pub name: &'static str,
    pub group: Group,
    /// The unit of a number; none for names and tables.
    pub dim: Option<Dim>,
    pub doc: &'static str,
    /// The default as the docs show it, where the accessor does not give it.
    pub default: Option<&'static str>,
    pub allowed: Allowed,
    pub access: Access,
}

impl Key {
    pub fn is_number(&self) -> bool {
        matches!(self.access, Access::Num { .. })
    }

    /// The value in `s`, if the key is a number that `s` has.
    pub fn get(&self, s: &Scenario) -> Option<f64> {
        match self.access {
            Access::Num { get, .. } => get(s),
            _ => None,
        }
    }

    /// The default, as text: the number the default scenario holds, or the stated one.
    pub fn default_text(&self) -> String {
        match (self.default, self.get(&Scenario::default())) {
            (Some(d), _) => d.to_string(),
            (None, Some(v)) => fmt_num(v),
            (None, None) => "none".into(),
        }
    }

    /// The unit column of the docs: `mass, kg`.
    pub fn unit_text(&self) -> String {
        match (self.dim, self.access) {
            (_, Access::Part) => "mass, length or inertia, by field".into(),
            (Some(Dim::Plain), _) => "plain number".into(),
            (Some(d), _) => format!("{}, {}", kind_name(d), d.si_unit()),
            (None, _) => String::new(),
        }
    }
}

/// A number held in one field of the scenario (`|s| s.vehicle.base_mass`).
macro_rules! num {
    ($name:literal, $group:ident, $dim:ident, $allowed:expr, $doc:literal, |$s:ident| $place:expr) => {
        Key {
            name: $name,
            group: Group::$group,
            dim: Some(Dim::$dim),
            doc: $doc,
            default: None,
            allowed: $allowed,
            access: Access::Num {
                get: |$s| Some($place),
                set: |$s, v| {
                    $place = v;
                    Ok(())
                },
            },
        }
    };
}

/// A number with its own accessors.
const fn num_with(
    name: &'static str,
    group: Group,
    dim: Dim,
    allowed: Allowed,
    doc: &'static str,
    get: fn(&Scenario) -> Option<f64>,
    set: fn(&mut Scenario, f64) -> Result<(), String>,
) -> Key {
    Key {
        name,
        group,
        dim: Some(dim),
        doc,
        default: None,
        allowed,
        access: Access::Num { get, set },
    }
}

/// A name or table read by serde.
const fn named(
    name: &'static str,
    group: Group,
    default: &'static str,
    allowed: &'static str,
    doc: &'static str,
) -> Key {
    Key {
        name,
        group,
        dim: None,
        doc,
        default: Some(default),
        allowed: pass(allowed),
        access: Access::Serde,
    }
}

/// A field of some force forms only (`input.force.value` is the step's and the pulse's).
macro_rules! force_field {
    ($name:literal, $dim:ident, $doc:literal) => {{
        const FIELD: &str = $name.split_at(12).1;
        with_default(
            num_with(
                $name,
                Group::Input,
                Dim::$dim,
                FORCE_FORM,
                $doc,
                |s| force_field(&s.input.force, FIELD).ok().map(|p| p.0),
                |s, v| {
                    force_field(&s.input.force, FIELD)
                        .map(|(_, i)| set_force(&mut s.input.force, i, v))
                },
            ),
            "by form",
        )
    }};
}

const fn with_default(k: Key, default: &'static str) -> Key {
    Key {
        default: Some(default),
        ..k
    }
}

// One line per key, as a table reads; rustfmt would spread each over ten.
/// Every scenario key, in the order of the docs' table and of the range checks.
#[rustfmt::skip]
pub const KEYS: &[Key] = &[
    named("model", Group::Model, "`\"nonlinear\"`",
        "`\"linear\"` (seed eq. 9–10), `\"nonlinear\"` (seed eq. A–B), `\"multibody\"` (seed Sec. 3.5) or `\"spatial\"` (3D, turning)",
        "the equations of motion; see [The multibody model](#the-multibody-model)"),
    named("components", Group::Model, "the built-in `models/seed-transporter.toml`",
        "`model = \"multibody\"` or `\"spatial\"` only; relative to the file that names it",
        "the component file of the multibody and spatial models ([components.md](components.md))"),
    Key {
        name: "parts.<body>.<field>", group: Group::Model, dim: None, default: Some("none"),
        doc: "a change to one part of the component file; see [The multibody model](#the-multibody-model)",
        allowed: pass("`model = \"multibody\"` or `\"spatial\"` only; a field of the body's shape"),
        access: Access::Part,
    },
    num!("vehicle.base_mass", Vehicle, Mass, POSITIVE, "M: the base with both wheels (seed Table 1)", |s| s.vehicle.base_mass),
    num!("vehicle.user_mass", Vehicle, Mass, POSITIVE, "M_u: the user", |s| s.vehicle.user_mass),
    num!("vehicle.wheel_radius", Vehicle, Length, POSITIVE, "R: the wheel radius", |s| s.vehicle.wheel_radius),
    num!("vehicle.wheel_inertia", Vehicle, Inertia, NON_NEGATIVE,
        "I_Gw: both wheels about the axle (the seed's 2e-6 is not physical)", |s| s.vehicle.wheel_inertia),
    num!("vehicle.user_inertia", Vehicle, Inertia, NON_NEGATIVE, "I_Gu: the user about the centre of mass",
        |s| s.vehicle.user_inertia),
    num!("vehicle.com_distance", Vehicle, Length, NON_NEGATIVE, "L: axle to the user's centre of mass",
        |s| s.vehicle.com_distance),
    num!("vehicle.gravity", Vehicle, Acceleration, NON_NEGATIVE, "g", |s| s.vehicle.gravity),
    num!("input.beta", Input, Angle, range(-FRAC_PI_2, false, FRAC_PI_2, false, "finite with |value| < pi/2 rad (90deg)"),
        "β: the user's lean relative to the transporter (seed Table 2)", |s| s.input.beta),
    with_default(num_with("input.force", Group::Input, Dim::Force, FORCE_FORM,
        "the thrust F(t): a number is a step at t = 0; a table gives another form",
        |s| match s.input.force { Force::Step { value, t0: 0.0 } => Some(value), _ => None },
        |s, v| { s.input.force = Force::Step { value: v, t0: 0.0 }; Ok(()) }), "a step of 0 N at t = 0"),
    force_field!("input.force.value", Force, "step, pulse: the force"),
    force_field!("input.force.t0", Time, "step, ramp, pulse: when it starts"),
    force_field!("input.force.duration", Time, "pulse: how long it lasts"),
    force_field!("input.force.slope", ForceRate, "ramp: dF/dt"),
    force_field!("input.force.initial", Force, "ramp: F before t0"),
    named("input.push", Group::Input, "none", "`{ force, t0, duration }`; not on `model = \"multibody\"` yet",
        "a push at the rider's centre of mass: horizontal, or on `model = \"spatial\"` along the heading and parallel to the ground, at the centre of mass of everything that pitches"),
    num_with("input.push.force", Group::Input, Dim::Force, FINITE, "the push's force",
        |s| s.input.push.map(|p| p.force), |s, v| push(s).map(|p| p.force = v)),
    num_with("input.push.t0", Group::Input, Dim::Time, range(0.0, true, INF, false, "non-negative and finite, in s"),
        "when the push starts", |s| s.input.push.map(|p| p.t0), |s, v| push(s).map(|p| p.t0 = v)),
    num_with("input.push.duration", Group::Input, Dim::Time, range(0.0, false, INF, false, "positive and finite, in s"),
        "how long the push lasts", |s| s.input.push.map(|p| p.duration), |s, v| push(s).map(|p| p.duration = v)),
    num!("initial.x", Initial, Length, FINITE, "x at t = 0", |s| s.initial.x),
    num!("initial.xdot", Initial, Speed, FINITE, "ẋ at t = 0", |s| s.initial.xdot),
    num!("initial.theta", Initial, Angle,
        pass("rule `theta`: |value| < pi/2; rule `handlebar`: |value + input.beta| < pi/2 (on `multibody`: the handlebar body's angle at the start)"),
        "θ at t = 0, leaning forward > 0", |s| s.initial.theta),
    num!("initial.thetadot", Initial, AngularSpeed, FINITE, "θ̇ at t = 0", |s| s.initial.thetadot),
    num!("initial.yaw", Initial, Angle, FINITE, "`model = \"spatial\"`: the heading at t = 0 from the ground's X axis (uphill), > 0 to the left",
        |s| s.initial.yaw),
    num!("initial.yawdot", Initial, AngularSpeed, FINITE, "`model = \"spatial\"`: the yaw rate at t = 0, > 0 turning left",
        |s| s.initial.yawdot),
    named("stop.rule", Group::Stop, "`\"theta\"`", "`\"theta\"` or `\"handlebar\"`",
        "when the rider has fallen; see [Stop rules](#stop-rules)"),
    num!("stop.t_end", Stop, Time, range(0.0, false, INF, false, "positive and finite (0 < value < inf), in s"),
        "the run ends at this time", |s| s.stop.t_end),
    num_with("stop.x_max", Group::Stop, Dim::Length, pass("finite and greater than `initial.x`"),
        "the run ends when x reaches this, going forward", |s| s.stop.x_max, |s, v| { s.stop.x_max = Some(v); Ok(()) }),
    named("stop.wheel_lift", Group::Stop, "`true`", "`true` or `false`; `model = \"spatial\"` only",
        "end the run (`wheel_lift`) when a wheel's normal force reaches zero"),
    named("stop.slip", Group::Stop, "`true`", "`true` or `false`; `model = \"spatial\"` only",
        "end the run (`slip`) when a wheel needs more friction than `ground.friction`"),
    num!("solver.rtol", Solver, Plain, range(1e-14, true, 0.1, true, "in [1e-14, 0.1]"),
        "relative tolerance per step", |s| s.solver.rtol),
    num!("solver.atol", Solver, Plain, range(0.0, false, 1.0, true, "in (0, 1]"), "absolute tolerance per step",
        |s| s.solver.atol),
    named("solver.method", Group::Solver, "`\"auto\"`", "`\"auto\"`, `\"dp5\"` or `\"dop853\"`",
        "the integrator; see [Solver](#solver)"),
    num!("output.dt", Output, Time, pass("positive, with `stop.t_end / output.dt` ≤ 1e6 samples (`MAX_SAMPLES`)"),
        "trajectory sample interval for `--out`", |s| s.output.dt),
    named("control.kind", Group::Control, "`\"none\"`", "`\"none\"` or `\"lqr\"`",
        "the controller ([control.md](control.md)): none is the seed's open loop"),
    named("control.q", Group::Control, "`[1, 1, 10, 1]`", "non-negative and finite in every entry",
        "diagonal of Q for e = [x, ẋ, θ, θ̇] − reference"),
    num!("control.r", Control, Plain, range(0.0, false, INF, false, "positive and finite (R > 0)"),
        "the LQR weight R of the force", |s| s.control.r),
    num!("control.target_speed", Control, Speed,
        range(-SPEED_LIMIT, true, SPEED_LIMIT, true, "at most 20 km/h (5.5556 m/s) in magnitude"),
        "the rider's command, reached at `control.rate_limit`", |s| s.control.target_speed),
    num!("control.rate_limit", Control, Acceleration, range(0.0, false, INF, false, "positive and finite, in m/s^2"),
        "how fast the reference speed ramps", |s| s.control.rate_limit),
    num!("control.force_limit", Control, Force, range(0.0, false, INF, false, "positive and finite, in N"),
        "the actuator limit on |F|", |s| s.control.force_limit),
    named("control.q_yaw", Group::Control, "`[1, 1]`", "`[q_psi > 0, q_psidot >= 0]`, finite; `model = \"spatial\"` only",
        "diagonal of Q for the yaw error [ψ − ψ_ref, ψ̇ − ψ̇_ref] of the spatial controller"),
    with_default(num!("control.speed_limit", Control, Speed, range(0.0, false, INF, true, "positive, in m/s (inf: none); `model = \"spatial\"` only"),
        "the limit on the actual speed |v|: the speed command is clipped below it by the governor's margin", |s| s.control.speed_limit), "20 km/h (5.5556 m/s)"),
    with_default(num!("control.lateral_limit", Control, Acceleration, range(0.0, false, INF, true, "positive, in m/s^2 (inf: none); `model = \"spatial\"` only"),
        "the limit on the actual lateral acceleration |v·ψ̇|: the yaw-rate command is clipped to it over the speed command", |s| s.control.lateral_limit), "0.3 g (2.943 m/s^2)"),
    with_default(num!("control.torque_limit", Control, Torque, range(0.0, false, INF, true, "positive, in N*m (inf: none); `model = \"spatial\"`, `drive.kind = \"torque\"` only"),
        "each wheel's torque saturates at ±this", |s| s.control.torque_limit), "inf (none)"),
    named("control.pushback", Group::Control, "`false`", "`true` or `false`; `model = \"spatial\"` only",
        "tilt the pitch reference back near a limit, as real transporters do ([control.md](control.md#the-spatial-rides-limits))"),
    num!("control.pushback_start", Control, Plain, range(0.0, true, 1.0, false, "in [0, 1)"),
        "pushback starts at this fraction of a limit", |s| s.control.pushback_start),
    with_default(num!("control.pushback_tilt", Control, Angle, range(0.0, false, FRAC_PI_2, false, "positive with value < pi/2 rad (90deg)"),
        "pushback's tilt of the pitch reference at a limit", |s| s.control.pushback_tilt), "3deg (0.05236 rad)"),
    named("rider.lean", Group::Rider, "none", "an angle in rad (a step at t = 0), such as 0.1 or \"5deg\", or a table as for `input.force` (values in rad); `model = \"spatial\"` with `control.kind = \"lqr\"`",
        "the handlebar pushed forward: the target speed is `rider.lean_gain` times it (not β, the rider's tilt)"),
    named("rider.steer", Group::Rider, "none", "as `rider.lean`",
        "the handlebar turned left: the target yaw rate is `rider.steer_gain` times it"),
    num!("rider.lean_gain", Rider, Plain, FINITE, "target speed per radian of lean, in m/s per rad", |s| s.rider.lean_gain),
    num!("rider.steer_gain", Rider, Plain, FINITE, "target yaw rate per radian of steer, in 1/s", |s| s.rider.steer_gain),
    with_default(num!("control.sample_rate", Control, Frequency, range(0.0, true, INF, true, "0 or inf (continuous), or positive, in Hz"),
        "the digital controller's sample rate f_s ([The digital controller](control.md#the-digital-controller)); 0 or inf: the continuous controller", |s| s.control.sample_rate), "0 (continuous)"),
    num!("control.delay", Control, Time, range(0.0, true, INF, false, "non-negative and finite, in s (at most 100 sample periods)"),
        "from a sample to the time its command takes effect (computation and transport); with `control.sample_rate`", |s| s.control.delay),
    num!("sensor.pitch_bias", Sensor, Angle, FINITE, "added to every pitch reading of the digital controller", |s| s.sensor.pitch_bias),
    num!("sensor.rate_bias", Sensor, AngularSpeed, FINITE, "added to every pitch-rate reading", |s| s.sensor.rate_bias),
    num!("sensor.pitch_noise", Sensor, Angle, NON_NEGATIVE, "standard deviation of the white Gaussian noise on each pitch reading", |s| s.sensor.pitch_noise),
    num!("sensor.rate_noise", Sensor, AngularSpeed, NON_NEGATIVE, "standard deviation of the white Gaussian noise on each pitch-rate reading", |s| s.sensor.rate_noise),
    named("sensor.seed", Group::Sensor, "`0`", "an integer, 0 <= value < 2^63",
        "seeds the sensor noise (PCG64): the same seed gives the same run"),
    named("control.design_vehicle", Group::Control, "none (the simulated vehicle)",
        "a `vehicle` table; missing keys take the defaults",
        "the vehicle the gains are designed for, when it is not the one simulated"),
    named("drive.kind", Group::Drive, "`\"force\"`", "`\"force\"`, `\"torque\"` or `\"motor\"`",
        "the actuation: the seed's thrust `input.force`, a wheel torque `input.torque`, or DC hub motors on a battery (`input.voltage` and/or the controller)"),
    named("drive.stator", Group::Drive, "`\"chassis\"`", "`\"chassis\"` or `\"base\"`",
        "where the hub motors' stators sit, which takes the torque's reaction: the pitching chassis (Q = (τ/r, −τ)) or the seed's level base (Q = (τ/r, 0))"),
    named("input.torque", Group::Input, "none", "a number in N*m (a step at t = 0), such as 10 or \"10N*m\", or a table as for `input.force`; only with `drive.kind = \"torque\"`",
        "the total wheel torque of both hubs (on `model = \"spatial\"`, half on each wheel)"),
    named("input.voltage", Group::Input, "none", "a number in V (a step at t = 0), such as 24 or \"24V\", or a table as for `input.force`; only with `drive.kind = \"motor\"`",
        "the motor voltage command, added to the controller's"),
    named("input.torque_left", Group::Input, "none", "as `input.torque`; `model = \"spatial\"` and `drive.kind = \"torque\"` only",
        "the left wheel's torque, forward rolling positive, added to half of `input.torque`"),
    named("input.torque_right", Group::Input, "none", "as `input.torque`; `model = \"spatial\"` and `drive.kind = \"torque\"` only",
        "the right wheel's torque, added to half of `input.torque`"),
    named("input.voltage_left", Group::Input, "none", "as `input.voltage`; `model = \"spatial\"` and `drive.kind = \"motor\"` only",
        "the left motor's voltage, added to `input.voltage` (which both motors get)"),
    named("input.voltage_right", Group::Input, "none", "as `input.voltage`; `model = \"spatial\"` and `drive.kind = \"motor\"` only",
        "the right motor's voltage, added to `input.voltage`"),
    named("spatial.wheel_diametral", Group::Model, "`true`", "`true` or `false`; `model = \"spatial\"` only",
        "the wheels' diametral inertia from their shapes, or (`false`) left out as the NXTway-GS document does"),
    num!("ground.slope", Ground, Angle, range(-FRAC_PI_2, false, FRAC_PI_2, false, "finite with |value| < pi/2 rad (90deg)"),
        "`model = \"spatial\"`: α, the ground's slope along its X axis (the initial heading at `initial.yaw` = 0), uphill > 0", |s| s.ground.slope),
    num!("ground.friction", Ground, Plain, range(0.0, false, INF, true, "positive (0 < value <= inf)"),
        "`model = \"spatial\"`: μ between tyre and ground; the `slip` stop compares each wheel's |F| / N with it", |s| s.ground.friction),
    num!("ground.rolling_resistance", Ground, Plain, range(0.0, true, INF, false, "non-negative and finite (0 <= value < inf)"),
        "`model = \"spatial\"`: C_rr, each tyre's rolling resistance over its static load (0.005-0.02 for pneumatic tyres on asphalt)", |s| s.ground.rolling_resistance),
    num!("air.drag_area", Ground, Plain, range(0.0, true, INF, false, "non-negative and finite (0 <= value < inf)"),
        "`model = \"spatial\"`: C_d·A of rider and vehicle in m^2, the drag acting at the chassis's centre of mass (about 0.6 for a standing rider)", |s| s.air.drag_area),
    num!("air.density", Ground, Plain, range(0.0, false, INF, false, "positive and finite (0 < value < inf)"),
        "`model = \"spatial\"`: the air's density in kg/m^3 (1.204: dry air at 20 °C)", |s| s.air.density),
    num!("drive.motor.torque_constant", Drive, Plain, range(0.0, false, INF, false, "positive and finite (0 < value < inf)"),
        "k_t of one motor at its shaft, in N*m/A", |s| s.drive.motor.torque_constant),
    num!("drive.motor.back_emf_constant", Drive, Plain, range(0.0, false, INF, false, "positive and finite (0 < value < inf)"),
        "k_e of one motor, in V*s/rad", |s| s.drive.motor.back_emf_constant),
    num!("drive.motor.resistance", Drive, Plain, range(0.0, false, INF, false, "positive and finite (0 < value < inf)"),
        "winding resistance, terminal to terminal, in ohm", |s| s.drive.motor.resistance),
    num!("drive.motor.gear_ratio", Drive, Plain, range(0.0, false, INF, false, "positive and finite (0 < value < inf)"),
        "motor turns per wheel turn (1: direct drive)", |s| s.drive.motor.gear_ratio),
    num!("drive.motor.current_limit", Drive, Plain, range(0.0, false, INF, false, "positive and finite (0 < value < inf)"),
        "the driver's current limit per motor, in A", |s| s.drive.motor.current_limit),
    num!("drive.motor.friction", Drive, Plain, range(0.0, true, INF, false, "non-negative and finite (0 <= value < inf)"),
        "viscous friction between each wheel and its stator, in N*m*s/rad at the wheel (the NXTway-GS document's f_m)", |s| s.drive.motor.friction),
    num!("drive.motor.rotor_inertia", Drive, Plain, range(0.0, true, INF, false, "non-negative and finite (0 <= value < inf)"),
        "J_m, each rotor's inertia about its axis at the motor shaft, in kg*m^2; `model = \"spatial\"` only", |s| s.drive.motor.rotor_inertia),
    named("drive.motor.rotor_energy", Group::Drive, "`\"absolute\"`", "`\"absolute\"` or `\"relative\"`",
        "the rotor's kinetic energy from its true angular velocity, or (`\"relative\"`, the NXTway-GS document's convention) from its rate relative to the stator only"),
    num!("drive.battery.capacity", Drive, Plain, range(0.0, false, INF, false, "positive and finite (0 < value < inf)"),
        "the energy the full pack holds, in Wh (for the state of charge and the range)", |s| s.drive.battery.capacity),
    num!("drive.battery.state_of_charge", Drive, Plain, range(0.0, true, 1.0, true, "from 0 (empty) to 1 (full)"),
        "the state of charge at t = 0", |s| s.drive.battery.state_of_charge),
    num!("drive.battery.open_circuit_voltage", Drive, Plain, range(0.0, false, INF, false, "positive and finite (0 < value < inf)"),
        "the pack's open-circuit voltage, in V", |s| s.drive.battery.open_circuit_voltage),
    num!("drive.battery.internal_resistance", Drive, Plain, range(0.0, true, INF, false, "non-negative and finite (0 <= value < inf)"),
        "the pack's internal resistance, in ohm", |s| s.drive.battery.internal_resistance),
];

/// Strings equal, in a `const` (for [`index`]).
pub const fn const_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// The index of key `name` in [`KEYS`]; a compile error in a `const` where there is none.
pub const fn index(name: &str) -> usize {
    let mut i = 0;
    while i < KEYS.len() {
        if const_eq(KEYS[i].name, name) {
            return i;
        }
        i += 1;
    }
    panic!("no such scenario key")
}

pub fn find(name: &str) -> Option<&'static Key> {
    KEYS.iter().find(|k| k.name == name)
}

/// The force form's value of `field` and its slot, or why it has none.
fn force_field(f: &Force, field: &str) -> Result<(f64, usize), String> {
    let (kind, fields): (&str, &[(&str, f64)]) = match f {
        Force::Step { value, t0 } => ("step", &[("value", *value), ("t0", *t0)]),
        Force::Ramp { slope, t0, initial } => (
            "ramp",
            &[("slope", *slope), ("t0", *t0), ("initial", *initial)],
        ),
        Force::Pulse {
            value,
            t0,
            duration,
        } => (
            "pulse",
            &[("value", *value), ("t0", *t0), ("duration", *duration)],
        ),
        Force::Table { .. } => ("table", &[]),
    };
    fields
        .iter()
        .position(|(n, _)| *n == field)
        .map(|i| (fields[i].1, i))
        .ok_or_else(|| format!("the scenario's force is a {kind}, which has no field {field}"))
}

/// Writes slot `i` of [`force_field`]'s order.
fn set_force(f: &mut Force, i: usize, v: f64) {
    match f {
        Force::Step { value, t0 } => *[value, t0][i] = v,
        Force::Ramp { slope, t0, initial } => *[slope, t0, initial][i] = v,
        Force::Pulse {
            value,
            t0,
            duration,
        } => *[value, t0, duration][i] = v,
        Force::Table { .. } => {}
    }
}

fn push(s: &mut Scenario) -> Result<&mut crate::model::Push, String> {
    s.input.push.as_mut().ok_or_else(|| {
        "the scenario has no push; give input.push = { force, t0, duration } first".to_string()
    })
}

pub use super::key_docs::{choices, markdown_table, plain, text_table};
