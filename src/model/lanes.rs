//! The analytic nonlinear right-hand side (seed eq. A–B, [`Nonlinear`]) under an affine
//! thrust, for W variants at once in SIMD lanes (`ode::integrate_lanes`). Each lane's
//! arithmetic is [`Nonlinear::accel`]'s and `input::Affine::at`'s, operation for
//! operation, so that a lane's solve is bit-identical to the scalar one.

use super::nonlinear::Nonlinear;
use super::trig::sin_cos_lanes;
use crate::input::Affine;
use crate::ode::{Lane, LaneRhs};

/// One lane's variant: the plant and its thrust on the run's one smooth piece.
#[derive(Debug, Clone, Copy)]
pub struct NonlinearLane {
    pub plant: Nonlinear,
    pub thrust: Affine,
}

/// The parameters of every lane, `[parameter][lane]`.
#[derive(Debug, Clone, Copy)]
pub struct NonlinearLanes<const W: usize> {
    a: Lane<W>,
    b: Lane<W>,
    c: Lane<W>,
    bg: Lane<W>,
    beta: Lane<W>,
    value: Lane<W>,
    slope: Lane<W>,
    t_ref: Lane<W>,
}

impl<const W: usize> Default for NonlinearLanes<W> {
    /// Lanes without a variant: a benign plant (A·C > B²) at rest, so that their
    /// stale stages stay finite.
    fn default() -> Self {
        NonlinearLanes {
            a: [1.0; W],
            b: [0.0; W],
            c: [1.0; W],
            bg: [0.0; W],
            beta: [0.0; W],
            value: [0.0; W],
            slope: [0.0; W],
            t_ref: [0.0; W],
        }
    }
}

impl<const W: usize> LaneRhs<4, W> for NonlinearLanes<W> {
    type Params = NonlinearLane;

    fn load(&mut self, lane: usize, p: &NonlinearLane) {
        let [a, b, c, bg, beta] = p.plant.coefficients();
        (self.a[lane], self.b[lane], self.c[lane]) = (a, b, c);
        (self.bg[lane], self.beta[lane]) = (bg, beta);
        self.value[lane] = p.thrust.value;
        self.slope[lane] = p.thrust.slope;
        self.t_ref[lane] = p.thrust.t_ref;
    }

    #[inline(always)]
    fn rates(&self, t: &Lane<W>, y: &[Lane<W>; 4]) -> [Lane<W>; 4] {
        let phi: Lane<W> = std::array::from_fn(|i| y[2][i] + self.beta[i]);
        let (s, c) = sin_cos_lanes(&phi);
        let mut xdd = [0.0; W];
        let mut thdd = [0.0; W];
        for i in 0..W {
            let force = self.value[i] + self.slope[i] * (t[i] - self.t_ref[i]);
            let bc = self.b[i] * c[i];
            let r1 = force + self.b[i] * s[i] * y[3][i] * y[3][i];
            let r2 = self.bg[i] * s[i];
            let inv = 1.0 / (self.a[i] * self.c[i] - bc * bc);
            xdd[i] = (self.c[i] * r1 - bc * r2) * inv;
            thdd[i] = (self.a[i] * r2 - bc * r1) * inv;
        }
        [y[1], xdd, y[3], thdd]
    }
}
