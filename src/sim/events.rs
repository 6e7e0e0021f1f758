//! The events of a run: falls (θ or the handlebar at ±π/2), x_max, and the extrema the
//! outputs report exactly (ẍ = 0, θ̇ = 0, the motor force's limit and dF/dt = 0). Each
//! reads the plant's state through its [`Roles`].

use super::powered::command;
use super::ride::SpatialRun;
use super::step::fall_margins;
use super::{Setup, StopRule};
use crate::control::closed_loop::Controller;
use crate::control::sampled::Hold;
use crate::drive::{Drive, MotorDrive};
use crate::input::Force;
use crate::model::Roles;
use crate::model::multibody;
use crate::ode::{Direction, EventSpec, Events, LinearForm, MAX_EVENTS, State};
use std::f64::consts::FRAC_PI_2;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Ev {
    FallForward,
    FallBackward,
    /// ẍ = 0: a speed extremum.
    Peak,
    /// θ̇ = 0: a lean extremum.
    Lean,
    /// The unsaturated motor force crosses ±limit.
    SatHigh,
    SatLow,
    /// dF/dt = 0: a motor-force extremum.
    ForcePeak,
    /// The hub motors' current reaches its limit (a margin crossing 0).
    CurrentLimit,
    XMax,
    /// Spatial model: the smaller normal force (a wheel lifts) or a wheel's friction
    /// margin μN − |F| (it slips) reaches 0, whichever is checked and comes first (one
    /// event for both, which leaves room for the controller's).
    Contact,
    /// Spatial model: d(v·ψ̇)/dt = 0, a lateral-acceleration extremum.
    LateralPeak,
    /// Spatial model: max |u_i| of the unsaturated wheel commands crosses
    /// `control.torque_limit`.
    WheelSat,
}

pub(crate) struct RunEvents<'a, const N: usize> {
    specs: [EventSpec; MAX_EVENTS],
    pub(crate) kinds: [Ev; MAX_EVENTS],
    /// Which contact checks the `Contact` event makes: wheel lift, slip.
    pub(crate) contact: [bool; 2],
    roles: Roles,
    count: usize,
    /// Added to θ before comparing with ±π/2: 0 for `theta`, β for `handlebar`.
    offset: f64,
    x_max: f64,
    control: Option<&'a Controller>,
    /// A digital controller: the command is the held one.
    hold: Option<&'a Hold<'a>>,
    /// A motor drive and its open-loop command, for the current-limit event.
    motor: Option<(MotorDrive, &'a Force)>,
    /// The multibody tree under the `handlebar` rule: the handlebar body's own angle.
    handlebar: Option<&'a multibody::Model>,
    /// The spatial run and its thrust, for the contact events.
    spatial: Option<(&'a SpatialRun, &'a Force)>,
}

impl<'a, const N: usize> RunEvents<'a, N> {
    pub(crate) fn new(setup: &'a Setup, roles: Roles, hold: Option<&'a Hold<'a>>) -> Self {
        let spec = |direction, terminal| EventSpec {
            direction,
            terminal,
        };
        // Filled in place: building a solve allocates nothing.
        let mut specs = [spec(Direction::Either, false); MAX_EVENTS];
        let mut kinds = [Ev::Peak; MAX_EVENTS];
        let mut count = 0;
        let mut add = |k: Ev, sp: EventSpec| {
            specs[count] = sp;
            kinds[count] = k;
            count += 1;
        };
        add(Ev::FallForward, spec(Direction::Rising, true));
        add(Ev::FallBackward, spec(Direction::Falling, true));
        add(Ev::Peak, spec(Direction::Either, false));
        if let Some(c) = &setup.control {
            add(Ev::Lean, spec(Direction::Either, false));
            // A held command changes only at the breakpoints, where the stats read it:
            // there is no crossing or extremum of the force to locate.
            let continuous = hold.is_none();
            // A motor's controller is limited by the drive itself (an infinite limit).
            if c.force_limit.is_finite() && continuous {
                add(Ev::SatHigh, spec(Direction::Either, false));
                add(Ev::SatLow, spec(Direction::Either, false));
            }
            if continuous {
                add(Ev::ForcePeak, spec(Direction::Either, false));
            }
        }
        let motor = match setup.drive {
            Drive::Motor(m) => Some((m, &setup.force)),
            _ => None,
        };
        let wheel_motors = setup.spatial.as_ref().is_some_and(|s| s.motors.is_some());
        if let Some(c) = setup.spatial.as_ref().and_then(|s| s.control.as_ref()) {
            add(Ev::Lean, spec(Direction::Either, false));
            add(Ev::LateralPeak, spec(Direction::Either, false));
            if c.limits.torque.is_finite() {
                add(Ev::WheelSat, spec(Direction::Either, false));
            }
        }
        if motor.is_some() || wheel_motors {
            add(Ev::CurrentLimit, spec(Direction::Either, false));
        }
        if setup.x_max.is_some() {
            add(Ev::XMax, spec(Direction::Rising, true));
        }
        // An infinite μ never slips (and ∞·N has no sign change to find at N = 0).
        let contact = setup.spatial.as_ref().map_or([false; 2], |s| {
            [s.wheel_lift, s.slip && s.friction.is_finite()]
        });
        if contact.contains(&true) {
            add(Ev::Contact, spec(Direction::Falling, true));
        }
        RunEvents {
            specs,
            kinds,
            roles,
            count,
            offset: match setup.stop {
                StopRule::Theta => 0.0,
                StopRule::Handlebar => setup.planar.beta,
            },
            x_max: setup.x_max.unwrap_or(f64::INFINITY),
            control: setup.control.as_ref(),
            hold,
            motor,
            handlebar: match setup.stop {
                StopRule::Handlebar => setup.multibody.as_deref(),
                StopRule::Theta => None,
            },
            spatial: setup.spatial.as_ref().map(|s| (s, &setup.force)),
            contact,
        }
    }
}

impl<const N: usize> Events<N> for RunEvents<'_, N> {
    fn specs(&self) -> &[EventSpec] {
        &self.specs[..self.count]
    }
    #[inline]
    fn value(&self, i: usize, t: f64, y: &State<N>, dydt: &State<N>) -> f64 {
        // The three every run has sit at fixed indices, so the hot path needs no lookup.
        match i {
            0 | 1 => {
                let (x, theta) = (y[self.roles.x], y[self.roles.theta]);
                fall_margins(self.handlebar, self.offset, x, theta)[i]
            }
            2 => dydt[self.roles.xdot],
            _ => self.extra(i, t, y, dydt),
        }
    }

    fn linear(&self, i: usize, t: f64) -> Option<LinearForm<N>> {
        // The 3D handlebar angle has no linear form: it is sampled (ode::INTERIOR_SAMPLES).
        let fall = |c: f64| match self.handlebar {
            Some(m) => m.handlebar_planar.map(|(offset, k)| LinearForm {
                a: self.roles.scatter(&State::<4>::new(k[0], 0.0, k[1], 0.0)),
                b: State::zeros(),
                c: [offset + c, 0.0, 0.0],
            }),
            None => Some(LinearForm::component(self.roles.theta, self.offset + c)),
        };
        let law = || {
            let c = self
                .control
                .expect("controller events come with a controller");
            let (a, k) = c.raw_linear(c.reference.ramping_at(t));
            (self.roles.scatter::<N>(&a), k)
        };
        match self.kinds[i] {
            Ev::FallForward => fall(-FRAC_PI_2),
            Ev::FallBackward => fall(FRAC_PI_2),
            Ev::Peak => Some(LinearForm {
                a: State::zeros(),
                b: self.roles.scatter(&State::<4>::new(0.0, 1.0, 0.0, 0.0)),
                c: [0.0; 3],
            }),
            Ev::Lean => Some(LinearForm::component(self.roles.thetadot, 0.0)),
            Ev::SatHigh | Ev::SatLow => {
                let (a, mut c) = law();
                let limit = self.control.map_or(0.0, |c| c.force_limit);
                c[0] += if self.kinds[i] == Ev::SatHigh {
                    -limit
                } else {
                    limit
                };
                Some(LinearForm {
                    a,
                    b: State::zeros(),
                    c,
                })
            }
            Ev::ForcePeak => {
                let (a, c) = law();
                Some(LinearForm {
                    a: State::zeros(),
                    b: a,
                    c: [c[1], 2.0 * c[2], 0.0],
                })
            }
            Ev::XMax => Some(LinearForm::component(self.roles.x, -self.x_max)),
            // Not linear in the state (the battery's bus voltage, the contact forces):
            // sampled.
            Ev::CurrentLimit | Ev::Contact | Ev::LateralPeak | Ev::WheelSat => None,
        }
    }
}

impl<const N: usize> RunEvents<'_, N> {
    #[inline(never)]
    fn extra(&self, i: usize, t: f64, y: &State<N>, dydt: &State<N>) -> f64 {
        match self.kinds[i] {
            Ev::Lean => y[self.roles.thetadot],
            Ev::ForcePeak => {
                let c = self.control.expect("force extrema come with a controller");
                let (a, k) = c.raw_linear(c.reference.ramping_at(t));
                a.dot(&self.roles.planar(dydt)) + k[1] + 2.0 * k[2] * t
            }
            Ev::SatHigh | Ev::SatLow => {
                let c = self
                    .control
                    .expect("saturation events come with a controller");
                let raw = c.raw(t, &self.roles.planar(y), c.reference.ramping_at(t));
                if self.kinds[i] == Ev::SatHigh {
                    raw - c.force_limit
                } else {
                    raw + c.force_limit
                }
            }
            Ev::XMax => y[self.roles.x] - self.x_max,
            Ev::CurrentLimit => self.current_margin(t, y),
            Ev::Contact => {
                let (run, thrust) = self
                    .spatial
                    .expect("contact events come with a spatial run");
                let (y, d) = (y.as_slice(), dydt.as_slice());
                let held = self.hold.map(|h| h.held().u);
                contact_margin(run.contact_margins(thrust, t, y, d, held), self.contact)
            }
            Ev::LateralPeak => {
                use crate::model::spatial::{V, YAWDOT};
                dydt[V] * y[YAWDOT] + y[V] * dydt[YAWDOT]
            }
            Ev::WheelSat => self.spatial.map_or(-1.0, |(run, _)| {
                run.saturation_margin(t, y.as_slice(), self.hold.map(|h| h.held().u))
            }),
            // Fixed indices 0-2 never reach here.
            Ev::FallForward | Ev::FallBackward | Ev::Peak => 0.0,
        }
    }
}

impl<const N: usize> RunEvents<'_, N> {
    /// i_max − |i| of the motors at `(t, y)`, ≤ 0 where the limit holds.
    fn current_margin(&self, t: f64, y: &State<N>) -> f64 {
        if let Some((s, _)) = self.spatial {
            return s.current_margin(t, y.as_slice(), self.hold.map(|h| h.held().u));
        }
        let Some((m, schedule)) = &self.motor else {
            return 1.0;
        };
        let planar = self.roles.planar(y);
        let u = command(schedule.at(t), self.control, self.hold, t, &planar);
        m.eval(u, m.hub.relative_rate(&planar)).current_margin
    }
}

/// Which check a `Contact` event at `margins` ended the run on: the one with less to
/// spare.
pub(crate) fn contact_reason(margins: [f64; 2], checked: [bool; 2]) -> super::EndReason {
    let pick = |k: usize| {
        if checked[k] {
            margins[k]
        } else {
            f64::INFINITY
        }
    };
    if pick(0) <= pick(1) {
        super::EndReason::WheelLift
    } else {
        super::EndReason::Slip
    }
}

/// The `Contact` event's value: the smaller of the margins (wheel lift, slip) it checks.
#[inline]
pub(crate) fn contact_margin(margins: [f64; 2], checked: [bool; 2]) -> f64 {
    let pick = |k: usize| {
        if checked[k] {
            margins[k]
        } else {
            f64::INFINITY
        }
    };
    pick(0).min(pick(1))
}
