//! Right-hand sides of the analytic models, state `y = [x, ẋ, θ, θ̇]`.
//!
//! - [`nonlinear`]: seed eq. (A) and (B), a 2×2 mass-matrix system per evaluation;
//! - [`linear`]: eq. (9) and (10), its state-space form, exact solution, trim;
//! - [`multibody`]: the SimulationX vehicle from parts and joints (seed Sec. 3.5).
//!
//! θ and β enter both only through φ = θ + β (see `docs/model.md`).

pub mod lanes;
pub mod linear;
pub mod multibody;
pub mod nonlinear;
pub mod plant;
pub mod spatial;
pub mod trig;

pub use plant::{Channel, Effort, Plant, Roles, Values};

use crate::ode::State;
use crate::vehicle::{Constants, Vehicle};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// Seed eq. (9)–(10), what the seed's Simulink solved.
    Linear,
    /// Seed eq. (A)–(B).
    #[default]
    Nonlinear,
    /// The SimulationX model of seed Sec. 3.5, built from a component file.
    Multibody,
    /// The real transporter in 3D: it turns, a torque per wheel, from the same file.
    Spatial,
}

impl ModelKind {
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Linear => "linear",
            ModelKind::Nonlinear => "nonlinear",
            ModelKind::Multibody => "multibody",
            ModelKind::Spatial => "spatial",
        }
    }

    /// Built from a component file (the multibody tree), not from `vehicle.*`.
    pub fn uses_tree(self) -> bool {
        matches!(self, ModelKind::Multibody | ModelKind::Spatial)
    }
}

/// The planar cart–pendulum description both analytic models share.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Planar {
    pub k: Constants,
    pub g: f64,
    /// User lean relative to the transporter \[rad\], a constant input (seed Table 2).
    pub beta: f64,
}

impl Planar {
    pub fn new(vehicle: &Vehicle, beta: f64) -> Self {
        Planar {
            k: vehicle.constants(),
            g: vehicle.gravity,
            beta,
        }
    }

    /// Total mechanical energy of the nonlinear model \[J\]; constant when F = 0.
    pub fn energy(&self, y: &State<4>) -> f64 {
        let phi = y[2] + self.beta;
        let (k, xd, td) = (&self.k, y[1], y[3]);
        0.5 * k.a * xd * xd
            + k.b * phi.cos() * xd * td
            + 0.5 * k.c * td * td
            + k.b * self.g * phi.cos()
    }
}

/// A horizontal push at the rider's centre of mass: `force` on [t0, t0 + duration).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    #[serde(deserialize_with = "crate::units::force")]
    pub force: f64,
    #[serde(deserialize_with = "crate::units::time")]
    pub t0: f64,
    #[serde(deserialize_with = "crate::units::time")]
    pub duration: f64,
}
