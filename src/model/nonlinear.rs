//! Seed eq. (A) and (B), as the mass-matrix system
//!
//! ```text
//! [ A        B·cos φ ] [ẍ]   [ F + B·sin φ·θ̇² ]
//! [ B·cos φ  C       ] [θ̈] = [ B·g·sin φ      ]      φ = θ + β
//! ```
//! The matrix is symmetric with det = A·C − B²·cos²φ ≥ A·C − B² > 0 for any valid vehicle.

use super::{Accel, Planar};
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

impl Accel for Nonlinear {
    #[inline]
    fn accel(&self, y: &State<4>, force: f64) -> (f64, f64) {
        let (s, c) = super::trig::sin_cos(y[2] + self.beta);
        let bc = self.b * c;
        let r1 = force + self.b * s * y[3] * y[3]; // eq. (A): centripetal term moved right
        let r2 = self.bg * s; // eq. (B): gravity moment
        let inv = 1.0 / (self.a * self.c - bc * bc);
        ((self.c * r1 - bc * r2) * inv, (self.a * r2 - bc * r1) * inv)
    }

    #[inline]
    fn accel_q(&self, y: &State<4>, force: f64, torque: f64) -> (f64, f64) {
        let (s, c) = super::trig::sin_cos(y[2] + self.beta);
        let bc = self.b * c;
        let r1 = force + self.b * s * y[3] * y[3]; // eq. (A): centripetal term moved right
        let r2 = self.bg * s + torque; // eq. (B): gravity moment
        let inv = 1.0 / (self.a * self.c - bc * bc);
        ((self.c * r1 - bc * r2) * inv, (self.a * r2 - bc * r1) * inv)
    }
}
