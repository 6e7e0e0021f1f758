//! Glue: one scenario's model, force, stop rules and solver settings → a [`Run`].
//!
//! ```text
//! Setup ─(model, force)─▶ Driven rhs ─integrate(events: falls, x_max, ẍ = 0)─▶ Outcome
//!       └─ MaxSpeed observer: |ẋ| at step ends, restarts and ẍ = 0 roots ─▶ Run
//! ```

use crate::input::Force;
use crate::model::linear::Linear;
use crate::model::nonlinear::Nonlinear;
use crate::model::{Accel, Driven, ModelKind, Planar};
use crate::ode::{
    self, Dense, Direction, EventSpec, Events, Observer, Options, SolveError, State, Stats, Stop,
};
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// When the rider counts as fallen. Both are two-sided (the seed states them forward only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum StopRule {
    /// |θ| ≥ π/2: the seed's Simulink rule (Sec. 3.4).
    #[default]
    Theta,
    /// |θ + β| ≥ π/2: the handlebar reaches the ground, the seed's SimulationX rule (Sec. 4.2.2).
    Handlebar,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// DP5 for loose tolerances, DOP853 for tight ones.
    #[default]
    Auto,
    Dp5,
    Dop853,
}

impl StopRule {
    pub fn name(self) -> &'static str {
        match self {
            StopRule::Theta => "theta",
            StopRule::Handlebar => "handlebar",
        }
    }
}

impl Method {
    /// The crossover where DOP853 starts to need fewer right-hand-side evaluations.
    pub const AUTO_RTOL: f64 = 1e-7;
    pub fn name(self) -> &'static str {
        match self {
            Method::Auto => "auto",
            Method::Dp5 => "dp5",
            Method::Dop853 => "dop853",
        }
    }

    pub fn resolve(self, rtol: f64) -> Method {
        match self {
            Method::Auto if rtol >= Self::AUTO_RTOL => Method::Dp5,
            Method::Auto => Method::Dop853,
            m => m,
        }
    }
}

/// Everything a solve needs, validated. Building it allocates; solving it does not.
#[derive(Debug, Clone, PartialEq)]
pub struct Setup {
    pub model: ModelKind,
    pub planar: Planar,
    pub force: Force,
    /// Corners of `force`, sorted: where the integrator restarts.
    pub corners: Vec<f64>,
    pub y0: State<4>,
    pub stop: StopRule,
    pub t_end: f64,
    pub x_max: Option<f64>,
    pub opts: Options,
    pub method: Method,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    FellForward,
    FellBackward,
    XMax,
    TEnd,
}

impl EndReason {
    pub fn name(self) -> &'static str {
        match self {
            EndReason::FellForward => "fell_forward",
            EndReason::FellBackward => "fell_backward",
            EndReason::XMax => "x_max",
            EndReason::TEnd => "t_end",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct End {
    pub reason: EndReason,
    pub t: f64,
    pub x: f64,
    pub xdot: f64,
    pub theta: f64,
    pub thetadot: f64,
}

/// max |ẋ| over the whole run, and when.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MaxSpeed {
    pub v: f64,
    pub t: f64,
}

/// The accelerations at t = 0+ (the force's first piece).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Start {
    pub xddot: f64,
    pub thetaddot: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Run {
    pub start: Start,
    pub end: End,
    pub max_speed: MaxSpeed,
    pub stats: Stats,
}

/// One output sample of the trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t: f64,
    pub y: State<4>,
    pub force: f64,
}

const FALL_FORWARD: usize = 0;
const FALL_BACKWARD: usize = 1;
const PEAK: usize = 2;
const X_MAX: usize = 3;

struct RunEvents {
    specs: [EventSpec; 4],
    count: usize,
    /// Added to θ before comparing with ±π/2: 0 for `theta`, β for `handlebar`.
    offset: f64,
    x_max: f64,
}

impl RunEvents {
    fn new(setup: &Setup) -> Self {
        let term = |direction| EventSpec {
            direction,
            terminal: true,
        };
        RunEvents {
            specs: [
                term(Direction::Rising),
                term(Direction::Falling),
                EventSpec {
                    direction: Direction::Either,
                    terminal: false,
                },
                term(Direction::Rising),
            ],
            count: if setup.x_max.is_some() {
                X_MAX + 1
            } else {
                X_MAX
            },
            offset: match setup.stop {
                StopRule::Theta => 0.0,
                StopRule::Handlebar => setup.planar.beta,
            },
            x_max: setup.x_max.unwrap_or(f64::INFINITY),
        }
    }
}

impl Events<4> for RunEvents {
    fn specs(&self) -> &[EventSpec] {
        &self.specs[..self.count]
    }
    #[inline]
    fn value(&self, i: usize, _t: f64, y: &State<4>, dydt: &State<4>) -> f64 {
        match i {
            FALL_FORWARD => y[2] + self.offset - FRAC_PI_2,
            FALL_BACKWARD => y[2] + self.offset + FRAC_PI_2,
            PEAK => dydt[1],
            _ => y[0] - self.x_max,
        }
    }
}

/// Tracks max |ẋ|: between step ends ẋ is monotone unless ẍ = 0 inside, and those
/// roots arrive as `PEAK` events, so the candidates cover the whole trajectory.
struct Peak<'a> {
    best: MaxSpeed,
    samples: Option<SampleSink<'a>>,
}

struct SampleSink<'a> {
    out: &'a mut Vec<Sample>,
    dt: f64,
    next: u64,
    force: &'a Force,
}

impl Peak<'_> {
    fn offer(&mut self, t: f64, xdot: f64) {
        if xdot.abs() > self.best.v {
            self.best = MaxSpeed { v: xdot.abs(), t };
        }
    }
}

impl Observer<4> for Peak<'_> {
    fn wants_dense(&self) -> bool {
        self.samples.is_some()
    }
    fn step<const S: usize, const D: usize>(
        &mut self,
        dense: Option<&Dense<'_, 4, S, D>>,
        t_until: f64,
        y: &State<4>,
    ) {
        self.offer(t_until, y[1]);
        if let (Some(sink), Some(dense)) = (self.samples.as_mut(), dense) {
            loop {
                let t = sink.next as f64 * sink.dt;
                if t > t_until {
                    break;
                }
                if t > dense.t0 {
                    let (ys, _) = dense.eval(t);
                    sink.out.push(Sample {
                        t,
                        y: ys,
                        force: sink.force.at(t),
                    });
                }
                sink.next += 1;
            }
        }
    }
    fn event(&mut self, index: usize, t: f64, y: &State<4>, _dydt: &State<4>) {
        if index == PEAK {
            self.offer(t, y[1]);
        }
    }
}

impl Setup {
    /// Solves without recording a trajectory. Does not allocate.
    pub fn run(&self) -> Result<Run, SolveError> {
        self.solve(None)
    }

    /// Solves and records the trajectory every `dt` seconds from 0, plus the end point.
    pub fn run_sampled(&self, dt: f64) -> Result<(Run, Vec<Sample>), SolveError> {
        let mut out = vec![Sample {
            t: 0.0,
            y: self.y0,
            force: self.force.at(0.0),
        }];
        let run = self.solve(Some(SampleSink {
            out: &mut out,
            dt,
            next: 1,
            force: &self.force,
        }))?;
        let last = State::<4>::new(run.end.x, run.end.xdot, run.end.theta, run.end.thetadot);
        if out.last().is_none_or(|s| s.t < run.end.t) {
            out.push(Sample {
                t: run.end.t,
                y: last,
                force: self.force.at(run.end.t),
            });
        }
        Ok((run, out))
    }

    fn solve(&self, samples: Option<SampleSink<'_>>) -> Result<Run, SolveError> {
        match self.model {
            ModelKind::Linear => self.solve_with(Linear::new(&self.planar), samples),
            ModelKind::Nonlinear => self.solve_with(Nonlinear::new(&self.planar), samples),
        }
    }

    fn solve_with<M: Accel>(
        &self,
        model: M,
        samples: Option<SampleSink<'_>>,
    ) -> Result<Run, SolveError> {
        let sys = Driven::new(model, &self.force);
        let events = RunEvents::new(self);
        let mut peak = Peak {
            best: MaxSpeed {
                v: self.y0[1].abs(),
                t: 0.0,
            },
            samples,
        };
        let out = match self.method.resolve(self.opts.rtol) {
            Method::Dp5 | Method::Auto => ode::integrate(
                sys,
                ode::Dp5,
                self.opts,
                0.0,
                self.y0,
                self.t_end,
                &self.corners,
                &events,
                &mut peak,
            )?,
            Method::Dop853 => ode::integrate(
                sys,
                ode::Dop853,
                self.opts,
                0.0,
                self.y0,
                self.t_end,
                &self.corners,
                &events,
                &mut peak,
            )?,
        };
        let reason = match out.stop {
            Stop::End => EndReason::TEnd,
            Stop::Event(FALL_FORWARD) => EndReason::FellForward,
            Stop::Event(FALL_BACKWARD) => EndReason::FellBackward,
            Stop::Event(_) => EndReason::XMax,
        };
        let y = out.y;
        Ok(Run {
            start: Start {
                xddot: out.dydt0[1],
                thetaddot: out.dydt0[3],
            },
            end: End {
                reason,
                t: out.t,
                x: y[0],
                xdot: y[1],
                theta: y[2],
                thetadot: y[3],
            },
            max_speed: peak.best,
            stats: out.stats,
        })
    }
}
