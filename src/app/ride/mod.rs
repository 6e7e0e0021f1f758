//! A ride in real time: the controlled transporter stepped one frame at a time with the
//! rider's live commands (the target speed, and on the spatial model the steer) and
//! pushes, for the web lab's Ride page (docs/serve.md, "The ride").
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
//! owed to the next frame), so each run starts at a sample instant, and the controller
//! goes on from where the last frame left it (its held command, the commands still in
//! flight under `control.delay`, the sensors' noise generator): the samples and draws are
//! the ones `simulate` takes in one run. The spatial model's commands ramp and carry
//! on in the same way (`ride/spatial.rs`): see [`MAX_YAW_RATE`] and [`Ride::steer`].

mod spatial;

use super::Error;
use crate::control::SPEED_LIMIT;
use crate::control::closed_loop::Reference;
use crate::control::sampled::{Carry, Handover};
use crate::drive::Drive;
use crate::input::Force;
use crate::model::{Channel, ModelKind, Push, Values, plant};
use crate::scenario::{ControlKind, ValidScenario};
use crate::sim::{EndReason, Sample, Setup};

pub use spatial::{MAX_YAW_RATE, YAW_RATE_RAMP};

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
    /// The references now and what they head for.
    commands: Commands,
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
    /// The digital controller where the last frame left it (its held command, commands
    /// in flight and sensor draws), for the next frame to go on from.
    controller: Option<Carry>,
}

/// The commands of a planar or a spatial ride.
#[derive(Debug, Clone)]
enum Commands {
    /// The reference at the current time (its x0, v0 are the reference now).
    Planar(Reference),
    Spatial(spatial::Live),
}

/// What one frame gives a front-end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Simulated time since the start or the last reset \[s\].
    pub t: f64,
    /// The state, in the plant's channel order.
    pub state: Values,
    /// ẋ \[m/s\] (spatial: the forward speed v).
    pub speed: f64,
    /// The rider's lean from upright, θ + β \[rad\] (spatial: the pitch θ).
    pub lean: f64,
    /// The drive's command: thrust \[N\], torque \[N·m\] or voltage \[V\] (spatial: both
    /// wheels' torque, or the motors' common voltage).
    pub force: f64,
    /// The motor current \[A\], with a hub drive.
    pub current: Option<f64>,
    /// The speed asked for and the one it was clipped to \[m/s\].
    pub target_speed: f64,
    pub governed_speed: f64,
    /// The rider's target yaw rate \[rad/s\], > 0 to the left (0 on the planar models).
    pub target_yaw_rate: f64,
    /// Ground position \[m\], heading \[rad\] and pitch \[rad\]: the planar models run
    /// along x at heading 0.
    pub pose: [f64; 4],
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
        let (base, commands, limits) = if scenario.model == ModelKind::Spatial {
            let (base, live, limits) = spatial::plan(scenario)?;
            (base, Commands::Spatial(live), limits)
        } else {
            plan_planar(scenario)?
        };
        Ok(Ride {
            start: base.y0,
            y: base.y0,
            commands,
            limits,
            command: 0.0,
            push: None,
            t: 0.0,
            last: None,
            ended: None,
            rate: base.sampling.map(|s| s.rate),
            owed: 0.0,
            controller: None,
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
        self.controller = None;
        match &mut self.commands {
            Commands::Planar(reference) => {
                let c = self.base.control.expect("a planar ride has a controller");
                *reference = c.reference;
                reference.v_target = 0.0;
            }
            Commands::Spatial(live) => live.reset(),
        }
    }

    /// The rider's target speed \[m/s\], clipped to the governed speeds. The reference
    /// ramps from where it is now at `control.rate_limit` (spatial: the speed command
    /// does, at the default's 0.5 m/s²).
    pub fn command(&mut self, v: f64) {
        if !v.is_finite() {
            return;
        }
        self.command = v;
        let target = v.clamp(self.limits.1, self.limits.0);
        match &mut self.commands {
            Commands::Planar(reference) => {
                let (x, vr, _) = reference.at(0.0, reference.ramping_at(0.0));
                *reference = Reference {
                    x0: x,
                    v0: vr,
                    v_target: target,
                    ..*reference
                };
            }
            Commands::Spatial(live) => live.command(target),
        }
    }

    /// The rider's steer, −1 (full left) … 1 (full right): on the spatial model the
    /// target yaw rate is −`value` × [`MAX_YAW_RATE`] (ψ > 0 turns left), reached at
    /// [`YAW_RATE_RAMP`]. The planar models do not turn: ignored there.
    pub fn steer(&mut self, value: f64) {
        if let (true, Commands::Spatial(live)) = (value.is_finite(), &mut self.commands) {
            live.steer(-value.clamp(-1.0, 1.0) * MAX_YAW_RATE);
        }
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

    /// The lateral acceleration the spatial ride's yaw-rate command is clipped to
    /// \[m/s²\]; None on the planar models.
    pub fn lateral_limit(&self) -> Option<f64> {
        match &self.commands {
            Commands::Spatial(live) => Some(live.lateral),
            Commands::Planar(_) => None,
        }
    }

    pub fn setup(&self) -> &Setup {
        &self.base
    }

    /// The channels of [`Frame::state`].
    pub fn channels(&self) -> &'static [Channel] {
        match self.base.spatial.as_ref().map(|s| s.motors.is_some()) {
            Some(true) => crate::sim::ride::MOTOR_CHANNELS,
            Some(false) => crate::model::spatial::CHANNELS,
            None => plant::PLANAR_CHANNELS,
        }
    }

    /// The unit of [`Frame::force`].
    pub fn command_unit(&self) -> &'static str {
        match (self.base.spatial.as_ref(), self.base.drive) {
            (Some(s), _) if s.motors.is_some() => "V",
            (Some(_), _) | (None, Drive::Torque(_)) => "N*m",
            (None, Drive::Motor(_)) => "V",
            (None, _) => "N",
        }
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
        let mut corners = self.commands_into(&mut s)?;
        if let Some(p) = self.push {
            corners.extend([p.t0, p.t0 + p.duration]);
        }
        // A corner within rounding of a frame's ends would be a step of nearly 0.
        corners.retain(|c| *c > EPS && *c < dt - EPS);
        corners.sort_by(f64::total_cmp);
        corners.dedup();
        s.corners = corners;
        let handover = Handover::default();
        if let Some(c) = self.controller.take() {
            handover.put(c);
        }
        s.handover = Some(handover.clone());
        let (run, samples) = s.run_sampled(dt).map_err(Error::from)?;
        self.controller = handover.take();
        let span = run.end.t;
        self.y = run.end.state;
        self.t += span;
        self.last = samples.last().copied();
        self.advance_commands(&s, span);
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

    /// Puts the commands from now and the push into the frame's setup `s`; the corners
    /// of the commands.
    fn commands_into(&self, s: &mut Setup) -> Result<Vec<f64>, Error> {
        match &self.commands {
            Commands::Planar(reference) => {
                s.push = self.push;
                let ctrl = s.control.as_mut().expect("a planar ride has a controller");
                ctrl.reference = *reference;
                Ok(vec![reference.ramp_end()])
            }
            Commands::Spatial(live) => {
                let ctrl = live.controller(spatial::controller(&self.base)?);
                let corners = ctrl.corners();
                let run = s.spatial.as_mut().expect("a spatial ride has its run");
                run.push = self.push;
                run.control = Some(ctrl);
                Ok(corners)
            }
        }
    }

    /// The commands `span` seconds on, after the frame `s`.
    fn advance_commands(&mut self, s: &Setup, span: f64) {
        match &mut self.commands {
            Commands::Planar(reference) => {
                let (x, v, _) = reference.at(span, reference.ramping_at(span));
                let ramping = reference.ramp_end() > span + EPS;
                reference.x0 = x;
                reference.v0 = if ramping { v } else { reference.v_target };
            }
            Commands::Spatial(live) => {
                let ctrl = spatial::controller(s).expect("the frame's controller");
                live.advance(ctrl, span);
            }
        }
    }

    /// The planar drive at the last sample: the command, the motor current, and
    /// whether the command sits at `control.force_limit`.
    fn planar_drive(&self) -> (f64, Option<f64>, bool) {
        let limit = self.base.control.map_or(f64::INFINITY, |c| c.force_limit);
        let force = self.last.map_or(0.0, |s| s.force);
        let current = self.last.and_then(|s| s.drive).map(|d| d.current);
        (force, current, force.abs() >= limit * (1.0 - 1e-9))
    }

    fn frame(&self, saturated_in_frame: bool) -> Frame {
        let y = &self.y;
        let (force, current, at_limit) = match &self.commands {
            Commands::Planar(_) => self.planar_drive(),
            Commands::Spatial(_) => spatial::drive(&self.base, self.last.as_ref()),
        };
        let (governed, yaw_rate, pose, beta) = match &self.commands {
            Commands::Planar(r) => {
                let pose = [y[0], 0.0, 0.0, y[2]];
                (r.v_target, 0.0, pose, self.base.planar.beta)
            }
            Commands::Spatial(l) => (l.governed_speed(), l.yaw_rate, spatial::pose(y), 0.0),
        };
        let speed = y[1];
        Frame {
            t: self.t,
            state: self.y,
            speed,
            lean: y[2] + beta,
            force,
            current,
            target_speed: self.command,
            governed_speed: governed,
            target_yaw_rate: yaw_rate,
            pose,
            saturated: saturated_in_frame || at_limit,
            at_speed_limit: speed.abs() >= 0.99 * SPEED_LIMIT || governed != self.command,
            ended: self.ended,
        }
    }
}

/// The planar ride's setup, its reference at rest and its governed speeds: the LQR at
/// target speed 0, the open-loop force off.
fn plan_planar(scenario: &ValidScenario) -> Result<(Setup, Commands, (f64, f64)), Error> {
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
    let reference = base
        .control
        .ok_or_else(|| Error::failure("ride: the planned setup has no controller"))?
        .reference;
    Ok((base, Commands::Planar(reference), limits))
}
