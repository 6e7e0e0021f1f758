//! Right-hand sides of the analytic models, state `y = [x, ẋ, θ, θ̇]`.
//!
//! - [`nonlinear`]: seed eq. (A) and (B), a 2×2 mass-matrix system per evaluation;
//! - [`linear`]: eq. (9) and (10), its state-space form, exact solution, trim.
//!
//! θ and β enter both only through φ = θ + β (see `docs/model.md`).

pub mod linear;
pub mod nonlinear;

use crate::input::{Affine, Force};
use crate::ode::{State, System};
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
}

impl ModelKind {
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Linear => "linear",
            ModelKind::Nonlinear => "nonlinear",
        }
    }
}

/// The planar cart–pendulum description both analytic models share.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Planar {
    pub k: Constants,
    pub g: f64,
    /// User lean relative to the transporter [rad], a constant input (seed Table 2).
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

    /// Total mechanical energy of the nonlinear model [J]; constant when F = 0.
    pub fn energy(&self, y: &State<4>) -> f64 {
        let phi = y[2] + self.beta;
        let (k, xd, td) = (&self.k, y[1], y[3]);
        0.5 * k.a * xd * xd
            + k.b * phi.cos() * xd * td
            + 0.5 * k.c * td * td
            + k.b * self.g * phi.cos()
    }
}

/// A model's right-hand side driven by a force signal; picks the signal's affine piece
/// on each smooth span so that evaluation is branch-free.
pub struct Driven<'f, M> {
    pub model: M,
    force: &'f Force,
    piece: Affine,
}

impl<'f, M> Driven<'f, M> {
    pub fn new(model: M, force: &'f Force) -> Self {
        Driven {
            model,
            force,
            piece: force.piece(0.0),
        }
    }
}

/// The acceleration law of one model: `(y, F, τ) -> (ẍ, θ̈)`, for a generalised force
/// F on x and a torque τ on θ (a push at the rider's centre of mass gives both).
pub trait Accel {
    fn accel_q(&self, y: &State<4>, force: f64, torque: f64) -> (f64, f64);
    #[inline]
    fn accel(&self, y: &State<4>, force: f64) -> (f64, f64) {
        self.accel_q(y, force, 0.0)
    }
}

impl<M: Accel> System<4> for Driven<'_, M> {
    #[inline]
    fn rhs(&self, t: f64, y: &State<4>, dydt: &mut State<4>) {
        let (xdd, thdd) = self.model.accel(y, self.piece.at(t));
        *dydt = State::<4>::new(y[1], xdd, y[3], thdd);
    }

    fn enter_piece(&mut self, t_start: f64, t_end: f64) {
        self.piece = self.force.piece(0.5 * (t_start + t_end));
    }
}
