//! A ride in real time: the controlled transporter stepped one frame at a time with the
//! rider's live command (the target speed) and pushes, for the web lab's Ride page
//! (docs/serve.md, "The ride").
//!
//! ```text
//! (scenario) ─plan: LQR, governor at ±20 km/h─▶ Setup
//! (Setup, y, reference, push, dt) ─Setup::run from y for dt─▶ y', frame   each frame
//! ```
//!
//! Each frame is one run of the planned setup from the last frame's state, with the
//! reference carried on exactly (its position, speed and ramp continue from where the
//! previous frame left them) and the push shifted into the frame's time, so frames in a
//! row trace the same trajectory as one run of the same command history, to the solver's
//! tolerance. A digital controller (`control.sample_rate`) samples and holds as in
//! `dicycle simulate`: frames are stepped in whole sample periods (the time left over is
//! owed to the next frame), so each run starts at a sample instant and the hold's first
//! sample is the one `simulate` takes there. The planar models only; the spatial model's
//! ride is not stepped here yet.

use super::Error;
use crate::control::SPEED_LIMIT;
use crate::control::closed_loop::Reference;
use crate::input::Force;
use crate::model::{ModelKind, Push, Values};
use crate::scenario::{ControlKind, ValidScenario};
use crate::sim::{EndReason, Sample, Setup};

/// The longest frame stepped at once \[s\]: a stalled client does not jump ahead.
pub const MAX_FRAME: f64 = 0.1;

/// Times closer than this \[s\] are one: what frames of 1/60 s leave of a push or a
/// ramp after rounding.
const EPS: f64 = 1e-9;

/// A ride session: the planned setup, the state now, and the rider's command.
#[derive(Debug, Clone)]
pub struct Ride {
    base: Setup,
    start: Values,
    /// The reference at the current time (its x0, v0 are the reference now).
    reference: Reference,
    /// The governed speeds forward and backward \[m/s\]: commands are clipped to them.
    limits: (f64, f64),
    command: f64,
    push: Option<Push>,
    t: f64,
    y: Values,
    last: Option<Sample>,
    ended: Option<EndReason>,
    /// The digital controller's rate \[Hz\], if it samples.
    rate: Option<f64>,
    /// Simulated time asked for but not stepped yet: less than one sample period \[s\].
    owed: f64,
}

/// What one frame gives a front-end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Simulated time since the start or the last reset \[s\].
    pub t: f64,
    /// The state, in the plant's channel order.
    pub state: Values,
    /// ẋ \[m/s\].
    pub speed: f64,
    /// The rider's lean from upright, θ + β \[rad\].
    pub lean: f64,
    /// The drive's command: thrust \[N\], torque \[N·m\] or voltage \[V\].
    pub force: f64,
    /// The motor current \[A\], with a hub drive.
    pub current: Option<f64>,
    /// The speed asked for and the one it was clipped to \[m/s\].
    pub target_speed: f64,
    pub governed_speed: f64,
    /// The controller's command sat at its limit during the frame.
    pub saturated: bool,
    /// |speed| at 99 % of 20 km/h or more, or the command clipped by the governor.
    pub at_speed_limit: bool,
    /// Why the ride ended, if it did in this frame or before.
    pub ended: Option<EndReason>,
}

impl Ride {
    /// A ride of `scenario` with the LQR controller on (set where the scenario has
    /// none), at rest in its initial state with a zero command.
    pub fn new(scenario: &ValidScenario) -> Result<Ride, Error> {
        if scenario.model == ModelKind::Spatial {
            return Err(Error::input(
                "model: the ride steps the planar models (linear, nonlinear, multibody); \
                 the spatial model's ride is not available yet",
            ));
        }
        let plan = |v: f64| -> Result<Setup, Error> {
            let mut s = scenario.clone().into_scenario();
            s.control.kind = ControlKind::Lqr;
            s.control.target_speed = v;
            s.input.push = None;
            s.input.force = Force::Step {
                value: 0.0,
                t0: 0.0,
            };
            s.validated()?.setup()
        };
        let governed = |v: f64| -> Result<f64, Error> {
            Ok(plan(v)?.control.map_or(0.0, |c| c.reference.v_target))
        };
        let limits = (governed(SPEED_LIMIT)?, governed(-SPEED_LIMIT)?);
        let base = plan(0.0)?;
        if let Some(s) = base.sampling {
            // Frames start at sample instants with nothing in flight and the noise drawn
            // afresh: a delayed command or noise would not carry across them.
            let sensor = s.sensor;
            for (key, on) in [
                ("control.delay", s.delay != 0.0),
                ("sensor.pitch_noise", sensor.pitch_noise != 0.0),
                ("sensor.rate_noise", sensor.rate_noise != 0.0),
            ] {
                if on {
                    return Err(Error::input(format!(
                        "{key}: the ride's digital controller has no delay or sensor noise yet; set {key} = 0"
                    )));
                }
            }
        }
        let reference = base
            .control
            .ok_or_else(|| Error::failure("ride: the planned setup has no controller"))?
            .reference;
        Ok(Ride {
            start: base.y0,
            y: base.y0,
            reference,
            limits,
            command: 0.0,
            push: None,
            t: 0.0,
            last: None,
            ended: None,
            rate: base.sampling.map(|s| s.rate),
            owed: 0.0,
            base,
        })
    }

    /// Back to the initial state, no command, no push.
    pub fn reset(&mut self) {
        self.y = self.start;
        self.t = 0.0;
        self.command = 0.0;
        self.push = None;
        self.last = None;
        self.ended = None;
        self.owed = 0.0;
        let c = self.base.control.expect("a ride has a controller");
        self.reference = c.reference;
        self.reference.v_target = 0.0;
    }

    /// The rider's target speed \[m/s\], clipped to the governed speeds. The reference
    /// ramps from where it is now at `control.rate_limit`.
    pub fn command(&mut self, v: f64) {
        if !v.is_finite() {
            return;
        }
        self.command = v;
        let target = v.clamp(self.limits.1, self.limits.0);
        let (x, vr, _) = self.reference_now(0.0);
        self.reference = Reference {
            x0: x,
            v0: vr,
            v_target: target,
            ..self.reference
        };
    }

    /// A push of `force` \[N\] at the rider's centre of mass for `duration` \[s\], from now.
    pub fn push(&mut self, force: f64, duration: f64) {
        if force.is_finite() && duration.is_finite() && duration > 0.0 {
            self.push = Some(Push {
                force,
                t0: 0.0,
                duration,
            });
        }
    }

    pub fn time(&self) -> f64 {
        self.t
    }

    pub fn ended(&self) -> Option<EndReason> {
        self.ended
    }

    /// The frame now, without stepping.
    pub fn now(&self) -> Frame {
        self.frame(false)
    }

    /// The governed speeds (forward, backward) \[m/s\].
    pub fn limits(&self) -> (f64, f64) {
        self.limits
    }

    pub fn setup(&self) -> &Setup {
        &self.base
    }

    /// (x_ref, v_ref, a_ref) `dt` after now.
    fn reference_now(&self, dt: f64) -> (f64, f64, f64) {
        let r = &self.reference;
        r.at(dt, r.ramping_at(dt))
    }

    /// Steps the ride by `dt` seconds (at most [`MAX_FRAME`]) of simulated time, or to a
    /// fall inside it; with a digital controller, by the whole sample periods owed. An
    /// ended ride stays where it ended.
    pub fn step(&mut self, dt: f64) -> Result<Frame, Error> {
        let mut dt = dt.clamp(0.0, MAX_FRAME);
        if let (Some(rate), None) = (self.rate, self.ended) {
            self.owed += dt;
            // Periods within rounding of a whole one count as whole.
            let periods = (self.owed * rate + 1e-6).floor();
            dt = periods / rate;
            self.owed = (self.owed - dt).max(0.0);
        }
        if self.ended.is_some() || dt == 0.0 {
            return Ok(self.frame(false));
        }
        let mut s = self.base.clone();
        s.y0 = self.y;
        s.t_end = dt;
        s.push = self.push;
        let ctrl = s.control.as_mut().expect("a ride has a controller");
        ctrl.reference = self.reference;
        let mut corners = vec![self.reference.ramp_end()];
        if let Some(p) = self.push {
            corners.extend([p.t0, p.t0 + p.duration]);
        }
        // A corner within rounding of a frame's ends would be a step of nearly 0.
        corners.retain(|c| *c > EPS && *c < dt - EPS);
        corners.sort_by(f64::total_cmp);
        corners.dedup();
        s.corners = corners;
        let (run, samples) = s.run_sampled(dt).map_err(Error::from)?;
        let span = run.end.t;
        self.y = run.end.state;
        self.t += span;
        self.last = samples.last().copied();
        let (x, v, _) = self.reference_now(span);
        let ramping = self.reference.ramp_end() > span + EPS;
        self.reference.x0 = x;
        self.reference.v0 = if ramping { v } else { self.reference.v_target };
        self.push = self.push.and_then(|p| {
            let end = p.t0 + p.duration - span;
            (end > EPS).then(|| Push {
                t0: (p.t0 - span).max(0.0),
                duration: end - (p.t0 - span).max(0.0),
                ..p
            })
        });
        if run.end.reason != EndReason::TEnd {
            self.ended = Some(run.end.reason);
        }
        let saturated = run.closed_loop.is_some_and(|c| c.saturated_time > 0.0);
        Ok(self.frame(saturated))
    }

    fn frame(&self, saturated_in_frame: bool) -> Frame {
        let (limit, beta) = (
            self.base.control.map_or(f64::INFINITY, |c| c.force_limit),
            self.base.planar.beta,
        );
        let force = self.last.map_or(0.0, |s| s.force);
        let governed = self.reference.v_target;
        let speed = self.y[1];
        Frame {
            t: self.t,
            state: self.y,
            speed,
            lean: self.y[2] + beta,
            force,
            current: self.last.and_then(|s| s.drive).map(|d| d.current),
            target_speed: self.command,
            governed_speed: governed,
            saturated: saturated_in_frame || force.abs() >= limit * (1.0 - 1e-9),
            at_speed_limit: speed.abs() >= 0.99 * SPEED_LIMIT || governed != self.command,
            ended: self.ended,
        }
    }
}
