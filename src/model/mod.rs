//! Right-hand sides of the analytic models, state `y = [x, ẋ, θ, θ̇]`.
//!
//! - [`nonlinear`]: seed eq. (A) and (B), a 2×2 mass-matrix system per evaluation;
//! - [`linear`]: eq. (9) and (10), its state-space form, exact solution, trim;
//! - [`multibody`]: the SimulationX vehicle from parts and joints (seed Sec. 3.5).
//!
//! θ and β enter both only through φ = θ + β (see `docs/model.md`).

pub mod linear;
pub mod multibody;
pub mod nonlinear;
pub mod trig;

use crate::control::closed_loop::Controller;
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
    /// The SimulationX model of seed Sec. 3.5, built from a component file.
    Multibody,
}

impl ModelKind {
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Linear => "linear",
            ModelKind::Nonlinear => "nonlinear",
            ModelKind::Multibody => "multibody",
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

/// A model's right-hand side driven by the thrust signal, an optional push and an
/// optional controller. It picks each signal's piece on each smooth span, so that
/// evaluation is branch-light.
///
/// `EXTRAS = false` (what [`Driven::new`] gives) compiles the push and controller away:
/// a branch for them in every stage costs the seed's open-loop runs about 10 %.
pub struct Driven<'f, M, const EXTRAS: bool = false> {
    pub model: M,
    force: &'f Force,
    piece: Affine,
    push: Option<(Push, f64)>,
    push_on: bool,
    control: Option<&'f Controller>,
    ramping: bool,
    nonlinear: bool,
    beta: f64,
}

impl<'f, M> Driven<'f, M, false> {
    pub fn new(model: M, force: &'f Force) -> Self {
        Driven {
            model,
            force,
            piece: force.piece(0.0),
            push: None,
            push_on: false,
            control: None,
            ramping: false,
            nonlinear: true,
            beta: 0.0,
        }
    }

    /// Adds a push at the rider's centre of mass, `l_g` from the pivot. It acts as a
    /// force on x and a torque F·L_G·cos φ on θ (cos φ ≈ 1 on the linear model).
    pub fn with_push(self, push: Option<Push>, l_g: f64, nonlinear: bool) -> Driven<'f, M, true> {
        Driven {
            model: self.model,
            force: self.force,
            piece: self.piece,
            push: push.map(|p| (p, l_g)),
            push_on: false,
            control: self.control,
            ramping: false,
            nonlinear,
            beta: self.beta,
        }
    }
}

impl<'f, M, const EXTRAS: bool> Driven<'f, M, EXTRAS> {
    /// β, for the push torque (cos(θ + β)).
    pub fn with_beta(mut self, beta: f64) -> Self {
        self.beta = beta;
        self
    }

    /// Adds the motor force of a controller to the thrust.
    pub fn with_control(mut self, control: Option<&'f Controller>) -> Self {
        self.control = control;
        self
    }
}

/// The acceleration law of one model: `(y, F, τ) -> (ẍ, θ̈)`, for a generalised force
/// F on x and a torque τ on θ (a push at the rider's centre of mass gives both).
pub trait Accel {
    fn accel_q(&self, y: &State<4>, force: f64, torque: f64) -> (f64, f64);
    /// `accel_q` with τ = 0, written out: adding 0.0 is not free on the critical path.
    fn accel(&self, y: &State<4>, force: f64) -> (f64, f64);
}

impl<M: Accel, const EXTRAS: bool> System<4> for Driven<'_, M, EXTRAS> {
    // Inlined into the stage loop: the call itself would cost as much as the physics.
    #[inline]
    fn rhs(&self, t: f64, y: &State<4>, dydt: &mut State<4>) {
        let f = self.piece.at(t);
        // Open-loop runs without a push, the seed's, take the short path.
        let (xdd, thdd) = if !EXTRAS || (self.control.is_none() && !self.push_on) {
            self.model.accel(y, f)
        } else {
            self.driven_accel(t, y, f)
        };
        *dydt = State::<4>::new(y[1], xdd, y[3], thdd);
    }

    fn enter_piece(&mut self, t_start: f64, t_end: f64) {
        let mid = 0.5 * (t_start + t_end);
        self.piece = self.force.piece(mid);
        self.push_on = self
            .push
            .is_some_and(|(p, _)| mid >= p.t0 && mid < p.t0 + p.duration);
        self.ramping = self.control.is_some_and(|c| c.reference.ramping_at(mid));
    }
}

impl<M: Accel, const EXTRAS: bool> Driven<'_, M, EXTRAS> {
    /// Controller force and push torque on top of the thrust `f`.
    #[inline(never)]
    fn driven_accel(&self, t: f64, y: &State<4>, mut f: f64) -> (f64, f64) {
        let mut torque = 0.0;
        if let Some(c) = self.control {
            f += c.force(t, y, self.ramping);
        }
        if self.push_on
            && let Some((p, l)) = &self.push
        {
            let lever = if self.nonlinear {
                (y[2] + self.beta_hint()).cos()
            } else {
                1.0
            };
            f += p.force;
            torque = p.force * l * lever;
        }
        self.model.accel_q(y, f, torque)
    }
}

impl<M, const EXTRAS: bool> Driven<'_, M, EXTRAS> {
    /// β for the push torque's cos φ: the controller knows it; a push without one uses
    /// the value given to [`Driven::with_beta`].
    fn beta_hint(&self) -> f64 {
        self.control.map_or(self.beta, |c| c.beta)
    }
}
