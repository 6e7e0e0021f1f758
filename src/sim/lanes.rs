//! Many setups of the analytic nonlinear model solved together in SIMD lanes
//! (`ode::integrate_lanes`, `model::lanes`), each run bit-identical to [`Setup::run`].
//!
//! ```text
//! setups ─lane_ready?─▶ jobs ─(width, CPU features)─▶ integrate_lanes ─▶ Outcome ─▶ Run
//! ```
//! The width is chosen at run time: 8 lanes where the CPU has AVX-512F, 4 with AVX2,
//! 2 (SSE2, every x86-64) otherwise; any width can be forced ([`Lanes::Width`]), and a
//! width wider than the registers runs the same array code in several registers.

use super::events::RunEvents;
use super::observe::RunObserver;
use super::{Driven, Method, Run, Setup};
use crate::drive::Drive;
use crate::model::lanes::{NonlinearLane, NonlinearLanes};
use crate::model::nonlinear::Nonlinear;
use crate::model::{ModelKind, Plant};
use crate::ode::{self, Begin, LaneJob, LaneWork, SolveError, Solver, System};

/// How a batch of runs is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Lanes {
    /// One solve at a time ([`Setup::run`]).
    Scalar,
    /// Lanes, as wide as the CPU's vector registers.
    #[default]
    Auto,
    /// Lanes of this width: 1, 2, 4 or 8.
    Width(usize),
}

/// The widths [`Lanes::Width`] takes.
pub const WIDTHS: [usize; 4] = [1, 2, 4, 8];

impl Lanes {
    /// The width this CPU gets for [`Lanes::Auto`].
    pub fn auto_width() -> usize {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return 8;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return 4;
            }
        }
        2
    }

    /// Whether this CPU runs `width` lanes in one vector register (else the lanes are
    /// emulated: the same array code in several registers).
    pub fn native(width: usize) -> bool {
        width <= Self::auto_width()
    }
}

impl Setup {
    /// Whether [`solve_lanes`] takes this setup: the analytic nonlinear model under a
    /// thrust alone (no controller, push, motor or plant of its own), DP5, one smooth
    /// piece (the thrust has no corner inside the span).
    pub fn lane_ready(&self) -> bool {
        self.model == ModelKind::Nonlinear
            && self.plant.is_none()
            && self.spatial.is_none()
            && self.control.is_none()
            && self.push.is_none()
            && matches!(self.drive, Drive::Force(_))
            && matches!(
                self.method.resolve(self.opts.rtol),
                Method::Dp5 | Method::Auto
            )
            && !self.corners.iter().any(|&c| c > 0.0 && c < self.t_end)
            && self.y0.state::<4>().is_some()
    }
}

/// One setup as a lane job.
struct Job<'a> {
    setup: &'a Setup,
    events: RunEvents<'a, 4>,
    observer: RunObserver<'a>,
}

impl<'a> LaneJob<4> for Job<'a> {
    type Params = NonlinearLane;
    type Ev = RunEvents<'a, 4>;
    type Obs = RunObserver<'a>;

    /// What `Setup::solve_plant` and `ode::integrate` do before the first step.
    fn begin(&mut self) -> Result<Begin<4, NonlinearLane>, SolveError> {
        let s = self.setup;
        let y0 =
            s.y0.state::<4>()
                .expect("lane_ready checked the state size");
        let plant = Nonlinear::new(&s.planar);
        let mut sys = Driven::new(plant, &s.force);
        System::<4>::at_break(&mut sys, 0.0, &y0);
        System::<4>::enter_piece(&mut sys, 0.0, s.t_end);
        let thrust = sys.thrust_piece();
        let solver = Solver::new(sys, ode::Dp5, s.opts, 0.0, y0)?;
        let params = NonlinearLane { plant, thrust };
        Ok(Begin::of(&solver, params, s.opts, s.t_end))
    }

    fn parts(&mut self) -> (&Self::Ev, &mut Self::Obs) {
        (&self.events, &mut self.observer)
    }
}

/// Solves every setup (each [`Setup::lane_ready`]) in lanes of `width` (1, 2, 4 or 8;
/// other values take 1), in order; with the lanes' work.
pub fn solve_lanes(setups: &[&Setup], width: usize) -> (Vec<Result<Run, SolveError>>, LaneWork) {
    let roles = Nonlinear::ROLES;
    let mut jobs: Vec<Job<'_>> = setups
        .iter()
        .map(|s| {
            let y0 =
                s.y0.state::<4>()
                    .expect("lane_ready checked the state size");
            let (events, observer) = s.watch(&y0, roles, None, None);
            Job {
                setup: s,
                events,
                observer,
            }
        })
        .collect();
    let (outs, work) = match width {
        8 => dispatch::<8>(&mut jobs),
        4 => dispatch::<4>(&mut jobs),
        2 => dispatch::<2>(&mut jobs),
        _ => dispatch::<1>(&mut jobs),
    };
    let runs = jobs
        .into_iter()
        .zip(outs)
        .map(|(job, out)| {
            let channels = Nonlinear::CHANNELS;
            out.map(|o| (job.setup).finish_run(o, &job.events, job.observer, roles, channels, None))
        })
        .collect();
    (runs, work)
}

type Outs = (Vec<Result<ode::Outcome<4>, SolveError>>, LaneWork);

/// The lane loop compiled for the best vector extension this CPU has (never FMA by
/// choice: Rust does not contract a·b + c, so the results are the baseline's).
fn dispatch<const W: usize>(jobs: &mut [Job<'_>]) -> Outs {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F (checked just above).
            return unsafe { lanes_avx512::<W>(jobs) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { lanes_avx2::<W>(jobs) };
        }
    }
    lanes_base::<W>(jobs)
}

fn lanes_base<const W: usize>(jobs: &mut [Job<'_>]) -> Outs {
    ode::integrate_lanes(NonlinearLanes::<W>::default(), ode::Dp5, jobs)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn lanes_avx2<const W: usize>(jobs: &mut [Job<'_>]) -> Outs {
    ode::integrate_lanes(NonlinearLanes::<W>::default(), ode::Dp5, jobs)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn lanes_avx512<const W: usize>(jobs: &mut [Job<'_>]) -> Outs {
    ode::integrate_lanes(NonlinearLanes::<W>::default(), ode::Dp5, jobs)
}
