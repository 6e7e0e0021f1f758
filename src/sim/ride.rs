//! A run of the spatial model: the seed's thrust and a torque per wheel, or a DC motor
//! per wheel on one battery, each command an input form, on the plant of
//! `model::spatial`; the contact forces watched for a lifted wheel and for slip
//! (docs/model.md, "The spatial model").
//!
//! ```text
//! (t, y) ─schedules + controller─▶ u_L, u_R ─(motors)─▶ Forces{F, τ_L, τ_R} ─rates_with─▶ ẏ
//!        └─ Spatial::contact(y, ẏ) ─▶ min N, friction margin ─▶ wheel_lift, slip
//! ```
//!
//! With motors the state gains the energy drawn from the battery and the losses, as on
//! the planar hub drive (`sim::powered`).

use super::powered::POWERED_CHANNELS;
use super::{DriveSample, Setup, WheelSample};
use crate::control::ride::RideController;
use crate::control::sampled::Hold;
use crate::drive::{MotorDrive, PairState};
use crate::input::{Affine, Force};
use crate::model::spatial::{self, CHANNELS, Contact, Forces, STATES, Spatial};
use crate::model::{Channel, Push};
use crate::ode::{State, System};

/// The spatial state with a motor drive: the plant's, then the energy drawn and lost.
pub const MOTOR_STATES: usize = STATES + 2;

/// The channels of [`MOTOR_STATES`].
pub const MOTOR_CHANNELS: &[Channel] = &[
    CHANNELS[0],
    CHANNELS[1],
    CHANNELS[2],
    CHANNELS[3],
    CHANNELS[4],
    CHANNELS[5],
    CHANNELS[6],
    CHANNELS[7],
    POWERED_CHANNELS[4],
    POWERED_CHANNELS[5],
];

/// What a spatial run adds to a [`Setup`].
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialRun {
    pub plant: Spatial,
    /// `input.torque`, half on each wheel [N·m], or with motors `input.voltage`, the
    /// whole on each motor \[V\].
    pub shared: Force,
    /// `input.torque_left`, `input.torque_right` [N·m], or `input.voltage_left`,
    /// `input.voltage_right` \[V\].
    pub own: [Force; 2],
    /// A DC motor per wheel (`drive.kind = "motor"`): the commands are its voltages.
    pub motors: Option<MotorDrive>,
    /// μ of `ground.friction`.
    pub friction: f64,
    pub wheel_lift: bool,
    pub slip: bool,
    /// The LQR that balances and steers to the rider's commands (`control.kind = "lqr"`).
    pub control: Option<RideController>,
    /// `input.push`, at the rider's centre of mass.
    pub push: Option<Push>,
}

impl SpatialRun {
    /// Where the torque schedules have corners.
    pub fn open_corners(&self) -> Vec<f64> {
        let mut c = self.shared.corners();
        for f in &self.own {
            c.extend(f.corners());
        }
        c
    }

    /// Where the torque schedules and the controller's references have corners.
    pub fn corners(&self) -> Vec<f64> {
        let mut c = self.open_corners();
        if let Some(ctrl) = &self.control {
            c.extend(ctrl.corners());
        }
        c
    }

    /// The push at `t` \[N\] (its right-hand value at either end).
    #[inline]
    pub fn push_at(&self, t: f64) -> f64 {
        self.push
            .filter(|p| t >= p.t0 && t < p.t0 + p.duration)
            .map_or(0.0, |p| p.force)
    }

    /// The part of `shared` each wheel gets: half a torque, or the whole voltage.
    #[inline]
    fn share(&self) -> f64 {
        if self.motors.is_some() { 1.0 } else { 0.5 }
    }

    /// Each wheel's open-loop command at `t` [N·m or V].
    #[inline]
    fn open(&self, t: f64) -> [f64; 2] {
        let shared = self.share() * self.shared.at(t);
        [shared + self.own[0].at(t), shared + self.own[1].at(t)]
    }

    /// Each wheel's command at `(t, y)`, open loop plus controller, saturated at
    /// `control.torque_limit` [N·m or V], the controller's `held` by a digital
    /// controller where there is one.
    #[inline]
    pub fn commands(&self, t: f64, y: &[f64], held: Held) -> [f64; 2] {
        self.command_from(self.open(t), t, y, held)
    }

    /// [`SpatialRun::commands`] from the open-loop part `open`.
    #[inline]
    fn command_from(&self, open: [f64; 2], t: f64, y: &[f64], held: Held) -> [f64; 2] {
        match &self.control {
            None => open,
            Some(c) => {
                let lim = c.limits.torque;
                self.unsaturated(open, c, t, y, held)
                    .map(|u| u.clamp(-lim, lim))
            }
        }
    }

    /// Open loop plus controller (its law, or the digital controller's `held`), with
    /// pushback, before the torque limit.
    #[inline]
    fn unsaturated(
        &self,
        open: [f64; 2],
        c: &RideController,
        t: f64,
        y: &[f64],
        held: Held,
    ) -> [f64; 2] {
        let raw = held.unwrap_or_else(|| c.torques(t, y));
        let mut u = [open[0] + raw[0], open[1] + raw[1]];
        if let Some(p) = c.limits.pushback {
            let half = 0.5 * c.pitch_offset(p.offset(self.utilisation(c, u, y)));
            u = [u[0] + half, u[1] + half];
        }
        u
    }

    /// The largest fraction of a limit in use at `y` with the commands `u`: the speed,
    /// each wheel's torque, and with motors each one's current and voltage.
    fn utilisation(&self, c: &RideController, u: [f64; 2], y: &[f64]) -> f64 {
        let lim = &c.limits;
        let mut s = y[spatial::V].abs() / lim.speed;
        if lim.torque.is_finite() {
            s = s.max(u[0].abs().max(u[1].abs()) / lim.torque);
        }
        if let Some(m) = &self.motors {
            let p = m.eval_pair(u, self.plant.motor_rates(&state(y)));
            for (h, ui) in p.hubs.iter().zip(u) {
                let current = 1.0 - h.current_margin / m.motor.current_limit;
                s = s.max(current).max(ui.abs() / p.bus_voltage);
            }
        }
        s
    }

    /// The pushback's pitch-reference offset at `(t, y)` \[rad\]; 0 without it.
    pub fn pushback_at(&self, t: f64, y: &[f64], held: Held) -> f64 {
        let Some((c, p)) = self
            .control
            .as_ref()
            .and_then(|c| Some((c, c.limits.pushback?)))
        else {
            return 0.0;
        };
        let raw = held.unwrap_or_else(|| c.torques(t, y));
        let open = self.open(t);
        p.offset(self.utilisation(c, [open[0] + raw[0], open[1] + raw[1]], y))
    }

    /// max |u_i| − limit before the torque limit: ≥ 0 where a wheel saturates.
    pub fn saturation_margin(&self, t: f64, y: &[f64], held: Held) -> f64 {
        self.control.as_ref().map_or(-1.0, |c| {
            let u = self.unsaturated(self.open(t), c, t, y, held);
            u[0].abs().max(u[1].abs()) - c.limits.torque
        })
    }

    /// The wheel torques for `commands` at `y`, and the motors' state if there are any.
    #[inline]
    fn torques(&self, commands: [f64; 2], y: &State<STATES>) -> ([f64; 2], Option<PairState>) {
        match &self.motors {
            None => (commands, None),
            Some(m) => {
                let p = m.eval_pair(commands, self.plant.motor_rates(y));
                ([p.hubs[0].torque, p.hubs[1].torque], Some(p))
            }
        }
    }

    /// The motors at `(t, y)`; none for ideal torques.
    pub fn motors_at(&self, t: f64, y: &[f64], held: Held) -> Option<PairState> {
        self.torques(self.commands(t, y, held), &state(y)).1
    }

    /// i_max − |i| of the motor with less to spare \[A\]: ≤ 0 where a limit holds.
    pub fn current_margin(&self, t: f64, y: &[f64], held: Held) -> f64 {
        self.motors_at(t, y, held).map_or(1.0, |p| {
            p.hubs[0].current_margin.min(p.hubs[1].current_margin)
        })
    }

    /// What the motors do at `(t, y)`: both wheels' torque, the larger current, the
    /// battery's power.
    pub fn drive_sample(&self, t: f64, y: &[f64], held: Held) -> Option<DriveSample> {
        self.motors_at(t, y, held).map(|p| {
            let [l, r] = p.hubs;
            DriveSample {
                torque: l.torque + r.torque,
                current: if l.current.abs() >= r.current.abs() {
                    l.current
                } else {
                    r.current
                },
                power: p.battery_power,
                state_of_charge: 0.0,
            }
        })
    }

    /// The forces at `(t, y)` (right-hand values at a corner).
    #[inline]
    pub fn forces(&self, thrust: &Force, t: f64, y: &[f64], held: Held) -> Forces {
        let (torque, _) = self.torques(self.commands(t, y, held), &state(y));
        Forces {
            thrust: thrust.at(t),
            torque,
            q: [0.0; 3],
            push: self.push_at(t),
        }
    }

    /// The contact forces at `(t, y)` with the rates `dydt` the motion has there.
    pub fn contact(&self, thrust: &Force, t: f64, y: &[f64], dydt: &[f64], held: Held) -> Contact {
        let (y, d) = (state(y), state(dydt));
        let udot = [d[spatial::V], d[spatial::THETADOT], d[spatial::YAWDOT]];
        self.plant
            .contact(&y, &udot, &self.forces(thrust, t, y.as_slice(), held))
    }

    /// The margins of the contact at `(t, y)` \[N\], each ≤ 0 where its check fails: the
    /// smaller normal force (a wheel lifts), and `μ N − |F|` at the wheel with least to
    /// spare (a wheel slips).
    pub fn contact_margins(
        &self,
        thrust: &Force,
        t: f64,
        y: &[f64],
        dydt: &[f64],
        held: Held,
    ) -> [f64; 2] {
        let c = self.contact(thrust, t, y, dydt, held);
        [
            c.normal[0].min(c.normal[1]),
            c.friction_margin(self.friction),
        ]
    }

    /// Each wheel's torque, rate and load at `(t, y)`.
    pub fn sample(&self, thrust: &Force, t: f64, y: &[f64], held: Held) -> WheelSample {
        let ys = state(y);
        let forces = self.forces(thrust, t, y, held);
        let c = self.plant.contact_at(&ys, &forces);
        let current = self
            .motors_at(t, y, held)
            .map_or([0.0; 2], |p| [p.hubs[0].current, p.hubs[1].current]);
        WheelSample {
            torque: forces.torque,
            current,
            speed: self.plant.wheel_rates(&ys),
            normal: c.normal,
            friction: [c.friction_needed(0), c.friction_needed(1)],
        }
    }
}

/// A state slice of a spatial run as its fixed-size state.
#[inline]
fn state(y: &[f64]) -> State<STATES> {
    State::<STATES>::from_column_slice(&y[..STATES])
}

/// The right-hand side: the plant under the thrust and the wheel commands, each on its
/// current affine piece; `N` is [`STATES`], or [`MOTOR_STATES`] with motors.
pub(super) struct Wheeled<'a, const N: usize> {
    run: &'a SpatialRun,
    thrust: &'a Force,
    /// Thrust, shared command, left, right.
    pieces: [Affine; 4],
    /// A digital controller's held commands.
    hold: Option<&'a Hold<'a>>,
    /// The push on this piece \[N\].
    push: f64,
}

impl<'a, const N: usize> Wheeled<'a, N> {
    pub fn new(run: &'a SpatialRun, thrust: &'a Force) -> Self {
        let mut w = Wheeled {
            run,
            thrust,
            pieces: [Affine::default(); 4],
            hold: None,
            push: 0.0,
        };
        w.enter_piece(0.0, 0.0);
        w
    }

    /// The controller's commands from a digital controller (docs/control.md).
    pub fn with_hold(mut self, hold: Option<&'a Hold<'a>>) -> Self {
        self.hold = hold;
        self
    }
}

impl<const N: usize> System<N> for Wheeled<'_, N> {
    #[inline]
    fn rhs(&self, t: f64, y: &State<N>, dydt: &mut State<N>) {
        let (p, run) = (&self.pieces, self.run);
        let shared = run.share() * p[1].at(t);
        let open = [shared + p[2].at(t), shared + p[3].at(t)];
        let held = self.hold.map(|h| h.held().u);
        let commands = run.command_from(open, t, y.as_slice(), held);
        let ys = state(y.as_slice());
        let (torque, motors) = run.torques(commands, &ys);
        let forces = Forces {
            thrust: p[0].at(t),
            torque,
            q: [0.0; 3],
            push: self.push,
        };
        let d = run.plant.rates_with(&ys, &forces);
        dydt.fixed_rows_mut::<STATES>(0).copy_from(&d);
        if let (true, Some(m)) = (N == MOTOR_STATES, motors) {
            dydt[STATES] = m.battery_power;
            dydt[STATES + 1] = m.loss_power;
        }
    }

    fn enter_piece(&mut self, t_start: f64, t_end: f64) {
        let mid = 0.5 * (t_start + t_end);
        let r = self.run;
        self.push = r.push_at(mid);
        self.pieces = [
            self.thrust.piece(mid),
            r.shared.piece(mid),
            r.own[0].piece(mid),
            r.own[1].piece(mid),
        ];
    }

    fn next_break(&self, _t: f64) -> f64 {
        self.hold.map_or(f64::INFINITY, Hold::next_break)
    }

    fn at_break(&mut self, t: f64, y: &State<N>) {
        if let Some(h) = self.hold {
            h.at_break(t, y);
        }
    }
}

/// The controller's commands as a digital controller holds them, if it does.
pub type Held = Option<[f64; 2]>;

impl Setup {
    /// The spatial run's wheels at a sample; none for the planar models.
    pub(crate) fn wheels_at(&self, t: f64, y: &[f64], held: Held) -> Option<WheelSample> {
        self.spatial
            .as_ref()
            .map(|s| s.sample(&self.force, t, y, held))
    }
}
