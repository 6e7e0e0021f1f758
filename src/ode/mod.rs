//! The integrator: adaptive explicit Runge–Kutta pairs (Dormand–Prince 5(4), DOP853)
//! with dense output, event location and restarts at known discontinuities.
//!
//! This room knows nothing about Segways. Data flow of [`integrate`]:
//!
//! ```text
//! (system, y0, breakpoints) ─step─▶ accepted step ─dense─▶ event roots ─▶ observer
//!                                                                    └──▶ Outcome
//! ```
//! Everything is fixed-size (`SVector<f64, N>`, arrays of stages): a solve does not
//! allocate.

mod events;
mod lanes;
mod poly;
mod search;
mod solver;
mod tableau;
mod tableau_data;

pub use events::{
    Direction, EventSpec, Events, INTERIOR_SAMPLES, LinearForm, MAX_EVENTS, Observer, Outcome,
    Stop, find_root, integrate,
};
pub use lanes::{Begin, Lane, LaneJob, LaneRhs, LaneWork, integrate_lanes};
pub use poly::{MAX_DEGREE, Poly, Roots};
pub use solver::{Dense, Solver};
pub use tableau::{Dop853, Dp5, Pair, Tableau};

use nalgebra::SVector;

pub type State<const N: usize> = SVector<f64, N>;

/// A right-hand side `dy/dt = f(t, y)`, smooth on each piece between breakpoints.
pub trait System<const N: usize> {
    fn rhs(&self, t: f64, y: &State<N>, dydt: &mut State<N>);
    /// Called before integrating over `[t_start, t_end]`, a span on which the
    /// right-hand side is smooth. Piecewise inputs pick their piece here.
    fn enter_piece(&mut self, _t_start: f64, _t_end: f64) {}
    /// The first instant after `t` where the system itself switches its right-hand
    /// side (a sampled controller's sample and hold instants): the integrator stops
    /// there as at a breakpoint. Infinite where there is none.
    fn next_break(&self, _t: f64) -> f64 {
        f64::INFINITY
    }
    /// Called at the start and at every breakpoint with the state there, before
    /// [`System::enter_piece`] (a sampled controller reads its sensors here).
    fn at_break(&mut self, _t: f64, _y: &State<N>) {}
}

/// Two breakpoints closer than this, relative to max(1, |t|), are one instant: a
/// sample instant k/f and a hold instant computed as (k − 1)/f + 1/f differ by rounding.
pub const SAME_INSTANT: f64 = 1e-12;

/// Whether `a` is at or before `b` up to [`SAME_INSTANT`].
#[inline]
pub fn due(a: f64, b: f64) -> bool {
    a <= b + SAME_INSTANT * b.abs().max(1.0)
}

/// Step-control settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    pub rtol: f64,
    pub atol: f64,
    pub h_init: Option<f64>,
    pub h_max: f64,
    /// Take every step with this size and accept it unconditionally (order studies).
    pub fixed_step: Option<f64>,
    /// Accepted plus rejected steps before giving up.
    pub max_steps: u64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            rtol: 1e-6,
            atol: 1e-9,
            h_init: None,
            h_max: f64::INFINITY,
            fixed_step: None,
            max_steps: 10_000_000,
        }
    }
}

impl Options {
    pub fn check(&self) -> Result<(), SolveError> {
        let bad = |what: &'static str, value: f64| Err(SolveError::InvalidOption { what, value });
        if !(self.rtol > 0.0 && self.rtol.is_finite()) {
            return bad("rtol", self.rtol);
        }
        if !(self.atol > 0.0 && self.atol.is_finite()) {
            return bad("atol", self.atol);
        }
        if self.h_max.is_nan() || self.h_max <= 0.0 {
            return bad("h_max", self.h_max);
        }
        for h in [self.h_init, self.fixed_step].into_iter().flatten() {
            if !(h > 0.0 && h.is_finite()) {
                return bad("initial or fixed step", h);
            }
        }
        Ok(())
    }
}

/// Work counters, as scipy's `nfev` and friends.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    pub rhs_evals: u64,
    /// Accepted steps.
    pub steps: u64,
    pub rejected: u64,
}

/// A failed integration on valid input (exit 1), kept whole: `simulation failed: {e}`.
impl From<SolveError> for crate::error::Error {
    fn from(e: SolveError) -> Self {
        crate::error::Error::source(crate::error::Kind::Failure, "simulation failed", e)
    }
}

impl std::ops::AddAssign for Stats {
    fn add_assign(&mut self, o: Stats) {
        self.rhs_evals += o.rhs_evals;
        self.steps += o.steps;
        self.rejected += o.rejected;
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    #[error(
        "step size underflow at t = {t} s (h = {h:e} s): the problem is too stiff or singular there"
    )]
    StepSizeUnderflow { t: f64, h: f64 },
    #[error("the state became non-finite (NaN or infinite) near t = {t} s")]
    NonFinite { t: f64 },
    #[error("gave up after {max} steps at t = {t} s")]
    TooManySteps { t: f64, max: u64 },
    #[error(
        "the solver stalled at t = {t} s: it advances about {h:e} s a step, so reaching the end would take about {needed:.1e} more steps (limit {max}); the problem is stiff or singular there, or the tolerance is too tight"
    )]
    Stalled {
        t: f64,
        h: f64,
        needed: f64,
        max: u64,
    },
    #[error("{count} event functions, at most {max} are supported")]
    TooManyEvents { count: usize, max: usize },
    #[error("solver option {what} = {value} is out of range (must be positive and finite)")]
    InvalidOption { what: &'static str, value: f64 },
}
