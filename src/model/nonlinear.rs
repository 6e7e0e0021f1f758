//! Seed eq. (A) and (B), as the mass-matrix system
//!
//! ```text
//! [ A        B·cos φ ] [ẍ]   [ F + B·sin φ·θ̇² ]
//! [ B·cos φ  C       ] [θ̈] = [ B·g·sin φ      ]      φ = θ + β
//! ```
//! The matrix is symmetric with det = A·C − B²·cos²φ ≥ A·C − B² > 0 for any valid vehicle.

use super::Planar;
use super::plant::{Channel, Effort, PLANAR_CHANNELS, PLANAR_ROLES, Plant, Roles};
use crate::ode::State;

#[derive(Debug, Clone, Copy)]
pub struct Nonlinear {
    a: f64,
    b: f64,
    c: f64,
    bg: f64,
    beta: f64,
}

impl Nonlinear {
    pub fn new(p: &Planar) -> Self {
        Nonlinear {
            a: p.k.a,
            b: p.k.b,
            c: p.k.c,
            bg: p.k.b * p.g,
            beta: p.beta,
        }
    }
}

impl Nonlinear {
    /// (A, B, C, B·g, β): what the lane right-hand side (`model::lanes`) needs.
    pub(crate) fn coefficients(&self) -> [f64; 5] {
        [self.a, self.b, self.c, self.bg, self.beta]
    }

    /// (ẍ, θ̈) under a force on x alone.
    #[inline]
    pub fn accel(&self, y: &State<4>, force: f64) -> (f64, f64) {
        let (s, c) = super::trig::sin_cos(y[2] + self.beta);
        let bc = self.b * c;
        let r1 = force + self.b * s * y[3] * y[3]; // eq. (A): centripetal term moved right
        let r2 = self.bg * s; // eq. (B): gravity moment
        let inv = 1.0 / (self.a * self.c - bc * bc);
        ((self.c * r1 - bc * r2) * inv, (self.a * r2 - bc * r1) * inv)
    }

    /// (ẍ, θ̈) under a force F on x and a torque τ on θ.
    #[inline]
    pub fn accel_q(&self, y: &State<4>, force: f64, torque: f64) -> (f64, f64) {
        let (s, c) = super::trig::sin_cos(y[2] + self.beta);
        let bc = self.b * c;
        let r1 = force + self.b * s * y[3] * y[3]; // eq. (A): centripetal term moved right
        let r2 = self.bg * s + torque; // eq. (B): gravity moment
        let inv = 1.0 / (self.a * self.c - bc * bc);
        ((self.c * r1 - bc * r2) * inv, (self.a * r2 - bc * r1) * inv)
    }
}

impl Plant<4> for Nonlinear {
    const CHANNELS: &'static [Channel] = PLANAR_CHANNELS;
    const ROLES: Roles = PLANAR_ROLES;

    #[inline]
    fn rates(&self, y: &State<4>, e: &Effort) -> State<4> {
        let (xdd, thdd) = self.accel_q(y, e.thrust + e.q[0], e.q[1]);
        State::<4>::new(y[1], xdd, y[3], thdd)
    }

    // Always: it is the whole right-hand side of the seed's runs, and LLVM left it a call.
    #[inline(always)]
    fn rates_thrust(&self, y: &State<4>, thrust: f64) -> State<4> {
        let (xdd, thdd) = self.accel(y, thrust);
        State::<4>::new(y[1], xdd, y[3], thdd)
    }
}
