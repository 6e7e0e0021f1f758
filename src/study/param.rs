//! The numeric scenario keys a study can vary, with their dimension (for units) and a
//! typed setter, so that a variant is a few field writes, not a TOML round trip.

use crate::input::Force;
use crate::model::multibody::file::PART_FIELDS;
use crate::scenario::Scenario;
use crate::units::Dim;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Param {
    BaseMass,
    UserMass,
    WheelRadius,
    WheelInertia,
    UserInertia,
    ComDistance,
    Gravity,
    Beta,
    /// `input.force`: a step at t = 0 of this value, replacing any other form, as `--set`.
    Force,
    ForceValue,
    ForceT0,
    ForceDuration,
    ForceSlope,
    ForceInitial,
    X0,
    Xdot0,
    Theta0,
    Thetadot0,
    TEnd,
    XMax,
    Rtol,
    Atol,
    Dt,
    /// `parts.<body>.<field>` of the multibody model: the field, by its index in
    /// [`PART_FIELDS`]; the body is the rest of the key.
    Part(u8),
}

const ALL: [(Param, &str, Dim); 23] = [
    (Param::BaseMass, "vehicle.base_mass", Dim::Mass),
    (Param::UserMass, "vehicle.user_mass", Dim::Mass),
    (Param::WheelRadius, "vehicle.wheel_radius", Dim::Length),
    (Param::WheelInertia, "vehicle.wheel_inertia", Dim::Inertia),
    (Param::UserInertia, "vehicle.user_inertia", Dim::Inertia),
    (Param::ComDistance, "vehicle.com_distance", Dim::Length),
    (Param::Gravity, "vehicle.gravity", Dim::Acceleration),
    (Param::Beta, "input.beta", Dim::Angle),
    (Param::Force, "input.force", Dim::Force),
    (Param::ForceValue, "input.force.value", Dim::Force),
    (Param::ForceT0, "input.force.t0", Dim::Time),
    (Param::ForceDuration, "input.force.duration", Dim::Time),
    (Param::ForceSlope, "input.force.slope", Dim::ForceRate),
    (Param::ForceInitial, "input.force.initial", Dim::Force),
    (Param::X0, "initial.x", Dim::Length),
    (Param::Xdot0, "initial.xdot", Dim::Speed),
    (Param::Theta0, "initial.theta", Dim::Angle),
    (Param::Thetadot0, "initial.thetadot", Dim::AngularSpeed),
    (Param::TEnd, "stop.t_end", Dim::Time),
    (Param::XMax, "stop.x_max", Dim::Length),
    (Param::Rtol, "solver.rtol", Dim::Plain),
    (Param::Atol, "solver.atol", Dim::Plain),
    (Param::Dt, "output.dt", Dim::Time),
];

/// `parts.<body>.<field>` → (body, field index).
fn part_key(key: &str) -> Option<(&str, u8)> {
    let rest = key.strip_prefix("parts.")?;
    let (body, field) = rest.rsplit_once('.')?;
    let i = PART_FIELDS.iter().position(|(n, _)| *n == field)?;
    (!body.is_empty()).then_some((body, i as u8))
}

impl Param {
    pub fn from_key(key: &str) -> Option<Param> {
        if let Some((_, i)) = part_key(key) {
            return Some(Param::Part(i));
        }
        ALL.iter().find(|(_, k, _)| *k == key).map(|(p, _, _)| *p)
    }

    pub fn keys() -> impl Iterator<Item = &'static str> {
        ALL.iter()
            .map(|(_, k, _)| *k)
            .chain(std::iter::once("parts.<body>.<field>"))
    }

    /// The key; for a part, without its body (`parts.<body>.mass`).
    pub fn key(self) -> &'static str {
        if let Param::Part(i) = self {
            return match PART_FIELDS[i as usize].0 {
                "mass" => "parts.<body>.mass",
                "radius" => "parts.<body>.radius",
                "height" => "parts.<body>.height",
                "lx" => "parts.<body>.lx",
                "ly" => "parts.<body>.ly",
                "lz" => "parts.<body>.lz",
                "ixx" => "parts.<body>.ixx",
                "iyy" => "parts.<body>.iyy",
                _ => "parts.<body>.izz",
            };
        }
        ALL.iter()
            .find(|(p, _, _)| *p == self)
            .map(|(_, k, _)| *k)
            .expect("every Param is listed")
    }

    pub fn dim(self) -> Dim {
        if let Param::Part(i) = self {
            return PART_FIELDS[i as usize].1;
        }
        ALL.iter()
            .find(|(p, _, _)| *p == self)
            .map(|(_, _, d)| *d)
            .expect("every Param is listed")
    }

    pub fn is_vehicle(self) -> bool {
        self.key().starts_with("vehicle.")
    }

    /// Writes `v` (SI) into the scenario under its full `key` (which names the body of a
    /// part). Validation happens afterwards, as for files.
    pub fn apply(self, key: &str, s: &mut Scenario, v: f64) -> Result<(), String> {
        let f = &mut s.input.force;
        let missing = |what: &str, f: &Force| {
            let kind = match f {
                Force::Step { .. } => "step",
                Force::Ramp { .. } => "ramp",
                Force::Pulse { .. } => "pulse",
                Force::Table { .. } => "table",
            };
            Err(format!(
                "the scenario's force is a {kind}, which has no field {what}"
            ))
        };
        match self {
            Param::BaseMass => s.vehicle.base_mass = v,
            Param::UserMass => s.vehicle.user_mass = v,
            Param::WheelRadius => s.vehicle.wheel_radius = v,
            Param::WheelInertia => s.vehicle.wheel_inertia = v,
            Param::UserInertia => s.vehicle.user_inertia = v,
            Param::ComDistance => s.vehicle.com_distance = v,
            Param::Gravity => s.vehicle.gravity = v,
            Param::Beta => s.input.beta = v,
            Param::Force => *f = Force::Step { value: v, t0: 0.0 },
            Param::ForceValue => match f {
                Force::Step { value, .. } | Force::Pulse { value, .. } => *value = v,
                _ => return missing("value", f),
            },
            Param::ForceT0 => match f {
                Force::Step { t0, .. } | Force::Pulse { t0, .. } | Force::Ramp { t0, .. } => {
                    *t0 = v
                }
                _ => return missing("t0", f),
            },
            Param::ForceDuration => match f {
                Force::Pulse { duration, .. } => *duration = v,
                _ => return missing("duration", f),
            },
            Param::ForceSlope => match f {
                Force::Ramp { slope, .. } => *slope = v,
                _ => return missing("slope", f),
            },
            Param::ForceInitial => match f {
                Force::Ramp { initial, .. } => *initial = v,
                _ => return missing("initial", f),
            },
            Param::X0 => s.initial.x = v,
            Param::Xdot0 => s.initial.xdot = v,
            Param::Theta0 => s.initial.theta = v,
            Param::Thetadot0 => s.initial.thetadot = v,
            Param::TEnd => s.stop.t_end = v,
            Param::XMax => s.stop.x_max = Some(v),
            Param::Rtol => s.solver.rtol = v,
            Param::Atol => s.solver.atol = v,
            Param::Dt => s.output.dt = v,
            Param::Part(_) => {
                let (body, i) = part_key(key).ok_or("expected parts.<body>.<field>")?;
                s.parts
                    .entry(body.to_string())
                    .or_default()
                    .set(PART_FIELDS[i as usize].0, v)?;
            }
        }
        Ok(())
    }
}
