//! The spatial model's live ride: the rider's speed and yaw-rate commands as the
//! spatial LQR takes them (`rider.lean` × `rider.lean_gain`, `rider.steer` ×
//! `rider.steer_gain`; docs/control.md, "Riding the spatial model"), each ramping to the
//! live command and carried from frame to frame with its integral (x_ref, ψ_ref).
//!
//! ```text
//! speed command ─clip to the governed speeds, ÷lean_gain─▶ lean target ─ramp─▶ rider.lean
//! steer −1…1 ─×(−MAX_YAW_RATE), ÷steer_gain─▶ steer target ─ramp─▶ rider.steer
//! frame: RideController{lean, steer from now, x0 = x_ref, yaw0 = ψ_ref}.govern(∞, a_gov)
//! ```
//!
//! Within a frame each command is a ramp to its target, then held: a table of two
//! points, exactly what a scenario's `rider.lean` and `rider.steer` tables give, so the
//! frames of a command history trace the one run of that history as a scenario. The
//! lateral clip is the governor's, pointwise in time, as in `dicycle simulate`.

use super::EPS;
use crate::app::Error;
use crate::control::SPEED_LIMIT;
use crate::control::ride::RideController;
use crate::input::{Force, Integrated};
use crate::model::spatial;
use crate::scenario::{ControlKind, ValidScenario};
use crate::sim::{Sample, Setup};

/// The target yaw rate of full steer \[rad/s\]: twice the 0.5 rad/s of
/// `scenarios/turn-circle.toml`. At the slalom's 3 m/s it asks for 3 m/s² sideways, the
/// default `control.lateral_limit` (0.3 g), so at riding speeds the governor's lateral
/// clip is what binds; at walking pace it turns the transporter round in about 6 s.
pub const MAX_YAW_RATE: f64 = 1.0;

/// How fast the yaw-rate command follows the steer \[rad/s²\]: from straight to full
/// steer in 0.5 s, the time `scenarios/slalom.toml` takes to turn its handlebar in.
pub const YAW_RATE_RAMP: f64 = 2.0;

/// A command ramping from `value` toward `target` at `rate` per second, then held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ramp {
    pub value: f64,
    pub target: f64,
    /// Per second, > 0.
    pub rate: f64,
}

impl Ramp {
    fn at_rest(rate: f64) -> Self {
        Ramp {
            value: 0.0,
            target: 0.0,
            rate,
        }
    }

    /// When the target is reached, from now \[s\].
    pub fn reach(&self) -> f64 {
        (self.target - self.value).abs() / self.rate
    }

    /// The command from now on as an input form: the ramp, then the target held.
    pub fn signal(&self) -> Force {
        let reach = self.reach();
        let points = if reach > EPS {
            vec![[0.0, self.value], [reach, self.target]]
        } else {
            vec![[0.0, self.target]]
        };
        Force::Table { points }
    }

    /// `span` seconds on.
    fn advance(&mut self, span: f64) {
        if self.reach() <= span + EPS {
            self.value = self.target;
        } else {
            self.value += (self.target - self.value).signum() * self.rate * span;
        }
    }
}

/// The spatial ride's commands and references now.
#[derive(Debug, Clone, PartialEq)]
pub struct Live {
    /// The handlebar's lean and turn \[rad\] (`rider.lean`, `rider.steer`).
    pub lean: Ramp,
    pub steer: Ramp,
    /// x_ref \[m\] and ψ_ref \[rad\] now.
    x_ref: f64,
    yaw_ref: f64,
    /// Where they start (`initial.x`, `initial.yaw`).
    start: (f64, f64),
    /// `rider.lean_gain` \[m/s per rad\], `rider.steer_gain` \[1/s\].
    gains: (f64, f64),
    /// The governed lateral acceleration \[m/s²\]: the yaw-rate command is clipped to it
    /// over the speed command.
    pub lateral: f64,
    /// The rider's yaw-rate command \[rad/s\], > 0 to the left.
    pub yaw_rate: f64,
    /// The speed command, clipped to the governed speeds \[m/s\].
    speed: f64,
}

impl Live {
    /// The target speed \[m/s\], already clipped to the governed speeds.
    pub fn command(&mut self, v: f64) {
        self.speed = v;
        self.lean.target = v / self.gains.0;
    }

    /// The target yaw rate \[rad/s\].
    pub fn steer(&mut self, yaw_rate: f64) {
        self.yaw_rate = yaw_rate;
        self.steer.target = yaw_rate / self.gains.1;
    }

    /// The speed the reference is heading for \[m/s\].
    pub fn governed_speed(&self) -> f64 {
        self.speed
    }

    pub fn reset(&mut self) {
        self.lean = Ramp::at_rest(self.lean.rate);
        self.steer = Ramp::at_rest(self.steer.rate);
        (self.x_ref, self.yaw_ref) = self.start;
        self.yaw_rate = 0.0;
        self.speed = 0.0;
    }

    /// The controller of the frame from now: `base`'s gains on the commands from now
    /// and the references from where they are.
    pub fn controller(&self, base: &RideController) -> RideController {
        let mut c = base.clone();
        c.lean = Integrated::new(self.lean.signal());
        c.steer = Integrated::new(self.steer.signal());
        (c.x0, c.yaw0) = (self.x_ref, self.yaw_ref);
        // The speed targets are clipped already, to the two directions' own speeds.
        c.govern(f64::INFINITY, self.lateral);
        c
    }

    /// `span` seconds on under `ctrl` (the frame's [`Live::controller`]).
    pub fn advance(&mut self, ctrl: &RideController, span: f64) {
        let [x, _, yaw, _] = ctrl.reference(span);
        (self.x_ref, self.yaw_ref) = (x, yaw);
        self.lean.advance(span);
        self.steer.advance(span);
    }
}

/// The scenario of a spatial ride with the commands `lean` and `steer` (handlebar, rad)
/// to `t_end`, the LQR on and no open-loop input or push.
fn planned(
    scenario: &ValidScenario,
    lean: Force,
    steer: Force,
    t_end: f64,
) -> Result<Setup, Error> {
    let mut s = scenario.clone().into_scenario();
    s.control.kind = ControlKind::Lqr;
    let i = &mut s.input;
    i.push = None;
    for f in [
        &mut i.torque,
        &mut i.torque_left,
        &mut i.torque_right,
        &mut i.voltage,
        &mut i.voltage_left,
        &mut i.voltage_right,
    ] {
        *f = None;
    }
    i.force = Force::Step {
        value: 0.0,
        t0: 0.0,
    };
    s.rider.lean = Some(lean);
    // Set, so that a ride on a slope tracks its heading's trim (it may turn).
    s.rider.steer = Some(steer);
    s.stop.t_end = t_end;
    s.validated()?.setup()
}

/// The controller of a planned spatial setup.
pub fn controller(setup: &Setup) -> Result<&RideController, Error> {
    setup
        .spatial
        .as_ref()
        .and_then(|s| s.control.as_ref())
        .ok_or_else(|| Error::failure("ride: the planned spatial setup has no controller"))
}

/// The setup the frames step (the commands set per frame), the commands at rest, and
/// the governed speeds (forward, backward) \[m/s\].
pub fn plan(scenario: &ValidScenario) -> Result<(Setup, Live, (f64, f64)), Error> {
    let r = &scenario.rider;
    for (key, gain) in [
        ("rider.lean_gain", r.lean_gain),
        ("rider.steer_gain", r.steer_gain),
    ] {
        if gain == 0.0 {
            return Err(Error::input(format!(
                "{key} = 0: the ride's commands go through it; give a non-zero gain"
            )));
        }
    }
    let speed_rate = scenario.control.rate_limit;
    let (lean_rate, steer_rate) = (
        speed_rate / r.lean_gain.abs(),
        YAW_RATE_RAMP / r.steer_gain.abs(),
    );
    let zero = Force::Step {
        value: 0.0,
        t0: 0.0,
    };
    let base = planned(scenario, zero.clone(), zero, scenario.stop.t_end)?;
    // The governor, from rest: full speed each way at the ride's ramp, then full steer
    // held, as `ride` plans the planar governor's speeds (docs/serve.md, "The ride").
    let ramp = SPEED_LIMIT / speed_rate;
    let turn = ramp + 2.0;
    let full = MAX_YAW_RATE / r.steer_gain;
    let governed = |sign: f64| -> Result<[f64; 2], Error> {
        let lean = Force::Table {
            points: vec![[0.0, 0.0], [ramp, sign * SPEED_LIMIT / r.lean_gain]],
        };
        let steer = Force::Table {
            points: vec![
                [0.0, 0.0],
                [turn, 0.0],
                [turn + full.abs() / steer_rate, full],
            ],
        };
        Ok(controller(&planned(scenario, lean, steer, turn + 10.0)?)?.governed)
    };
    let (fwd, back) = (governed(1.0)?, governed(-1.0)?);
    let start = (scenario.initial.x, scenario.initial.yaw);
    let live = Live {
        lean: Ramp::at_rest(lean_rate),
        steer: Ramp::at_rest(steer_rate),
        x_ref: start.0,
        yaw_ref: start.1,
        start,
        gains: (r.lean_gain, r.steer_gain),
        lateral: fwd[1].min(back[1]),
        yaw_rate: 0.0,
        speed: 0.0,
    };
    let limits = (fwd[0].min(SPEED_LIMIT), -back[0].min(SPEED_LIMIT));
    Ok((base, live, limits))
}

/// What a frame shows of the drive at `last`: the command (both wheels' torque \[N·m\],
/// or the motors' common voltage \[V\]), the larger motor current \[A\], and whether a
/// wheel's torque sits at `control.torque_limit`.
pub fn drive(setup: &Setup, last: Option<&Sample>) -> (f64, Option<f64>, bool) {
    let Some(s) = last else {
        return (0.0, None, false);
    };
    let motors = setup.spatial.as_ref().is_some_and(|r| r.motors.is_some());
    let torque = s.wheels.map_or([0.0; 2], |w| w.torque);
    let limit = controller(setup).map_or(f64::INFINITY, |c| c.limits.torque);
    let force = if motors {
        s.force
    } else {
        torque[0] + torque[1]
    };
    let at_limit = torque.iter().any(|t| t.abs() >= limit * (1.0 - 1e-9));
    (force, s.drive.map(|d| d.current), at_limit)
}

/// The pose of the frame's state: ground position, heading and pitch.
pub fn pose(y: &[f64]) -> [f64; 4] {
    [
        y[spatial::PX],
        y[spatial::PY],
        y[spatial::YAW],
        y[spatial::THETA],
    ]
}
