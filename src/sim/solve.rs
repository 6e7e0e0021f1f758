//! Solving a [`Setup`]: the plant picked once per solve, then one generic path for any
//! state size. A plant from outside the catalogue comes in type-erased
//! ([`ErasedPlant`]), so a solve costs one dynamic call, never one per evaluation.

use super::events::{Ev, RunEvents};
use super::observe::{ControlStats, DriveWatch, RunObserver, Sampler, SpeedPeak};
use super::ride::{Held, MOTOR_CHANNELS, MOTOR_STATES, Wheeled};
use super::ride_watch::RideWatch;
use super::{ClosedLoop, Driven, End, EndReason, MaxSpeed, Method, Run, Sample, Setup, Start};
use crate::control::sampled::{Handover, Hold, Law};
use crate::drive::Drive;
use crate::model::linear::Linear;
use crate::model::multibody::{self, Reduced};
use crate::model::nonlinear::Nonlinear;
use crate::model::spatial;
use crate::model::{Channel, ModelKind, Plant, Roles, Values};
use crate::ode::{self, SolveError, State, Stop, System};
use std::fmt;
use std::sync::Arc;

/// A plant of any state size behind one dynamic call per solve.
pub trait ErasedPlant: Send + Sync {
    fn channels(&self) -> &'static [Channel];
    fn solve(
        &self,
        setup: &Setup,
        samples: Option<(f64, &mut Vec<Sample>)>,
    ) -> Result<Run, SolveError>;
}

/// A [`Plant`] of `N` states as an [`ErasedPlant`].
pub struct Custom<const N: usize, P>(pub P);

impl<const N: usize, P: Plant<N> + Send + Sync> ErasedPlant for Custom<N, P> {
    fn channels(&self) -> &'static [Channel] {
        P::CHANNELS
    }
    fn solve(
        &self,
        setup: &Setup,
        samples: Option<(f64, &mut Vec<Sample>)>,
    ) -> Result<Run, SolveError> {
        setup.solve_plant::<N, &P>(&self.0, samples)
    }
}

impl<const N: usize, P: Plant<N>> Plant<N> for &P {
    const CHANNELS: &'static [Channel] = P::CHANNELS;
    const ROLES: crate::model::Roles = P::ROLES;
    #[inline]
    fn rates(&self, y: &State<N>, e: &crate::model::Effort) -> State<N> {
        (*self).rates(y, e)
    }
    #[inline]
    fn rates_thrust(&self, y: &State<N>, thrust: f64) -> State<N> {
        (*self).rates_thrust(y, thrust)
    }
}

/// A shared plant in a [`Setup`]; setups compare equal when they share it.
#[derive(Clone)]
pub struct PlantRef(pub Arc<dyn ErasedPlant>);

impl fmt::Debug for PlantRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<&str> = self.0.channels().iter().map(|c| c.name).collect();
        write!(f, "PlantRef({names:?})")
    }
}

impl PartialEq for PlantRef {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

impl Setup {
    /// This setup on another plant of `N` states, started at `y0`.
    pub fn with_plant<const N: usize, P: Plant<N> + Send + Sync + 'static>(
        mut self,
        plant: P,
        y0: State<N>,
    ) -> Self {
        self.plant = Some(PlantRef(Arc::new(Custom::<N, P>(plant))));
        self.y0 = Values::of(&y0);
        self
    }

    /// The state channels of this setup's plant.
    pub fn channels(&self) -> &'static [Channel] {
        match &self.plant {
            Some(p) => p.0.channels(),
            None => crate::model::plant::PLANAR_CHANNELS,
        }
    }

    /// Solves without recording a trajectory. Does not allocate.
    pub fn run(&self) -> Result<Run, SolveError> {
        self.solve(None)
    }

    /// Solves and records the trajectory every `dt` seconds from 0, plus the end point.
    pub fn run_sampled(&self, dt: f64) -> Result<(Run, Vec<Sample>), SolveError> {
        let mut out = Vec::new();
        let run = self.solve(Some((dt, &mut out)))?;
        Ok((run, out))
    }

    /// Every body's world pose (position, unit quaternion w, x, y, z) at each sample;
    /// None unless the model is multibody.
    pub fn poses(&self, samples: &[Sample]) -> Option<Vec<multibody::PoseRow>> {
        if self.spatial.is_some() {
            let tree = self.multibody.as_deref()?;
            let yaw0 = self.y0[spatial::YAW];
            let rows = samples.iter().map(|s| {
                let mut out = Vec::with_capacity(tree.bodies.len());
                spatial::poses(tree, &s.y, yaw0, &mut out);
                (s.t, out)
            });
            return Some(rows.collect());
        }
        let tree = self.planar_tree()?;
        let reduced = Reduced::new(tree);
        Some(
            samples
                .iter()
                .filter_map(|s| {
                    let y = s.y.state::<4>()?;
                    let mut out = Vec::with_capacity(tree.bodies.len());
                    reduced.poses(&y, &mut out);
                    Some((s.t, out))
                })
                .collect(),
        )
    }

    /// The tree of a planar multibody run (a spatial run's bodies turn off its plane;
    /// their poses are [`Setup::poses`]).
    pub fn planar_tree(&self) -> Option<&multibody::Model> {
        self.multibody.as_deref().filter(|_| self.spatial.is_none())
    }

    fn solve(&self, samples: Option<(f64, &mut Vec<Sample>)>) -> Result<Run, SolveError> {
        if let Some(p) = &self.plant {
            return p.0.solve(self, samples);
        }
        if let Some(s) = &self.spatial {
            if s.motors.is_some() {
                let y0 = self
                    .y0
                    .state::<MOTOR_STATES>()
                    .expect("a spatial motor setup starts with its energies");
                let hold = self.hold(s.control.as_ref().map(Law::Ride), spatial::ROLES);
                let sys = Wheeled::<MOTOR_STATES>::new(s, &self.force).with_hold(hold.as_ref());
                let (roles, channels) = (spatial::ROLES, MOTOR_CHANNELS);
                let mut run =
                    self.solve_system(sys, y0, roles, channels, hold.as_ref(), samples)?;
                if let Some(d) = run.drive.as_mut() {
                    d.finish_energy(&run.end.state, spatial::STATES);
                }
                return Ok(run);
            }
            let y0 = self
                .y0
                .state::<{ spatial::STATES }>()
                .expect("a spatial setup starts from a spatial state");
            let hold = self.hold(s.control.as_ref().map(Law::Ride), spatial::ROLES);
            let sys = Wheeled::<{ spatial::STATES }>::new(s, &self.force).with_hold(hold.as_ref());
            let (roles, channels) = (spatial::ROLES, spatial::CHANNELS);
            return self.solve_system(sys, y0, roles, channels, hold.as_ref(), samples);
        }
        match self.model {
            ModelKind::Linear => self.solve_built(Linear::new(&self.planar), samples),
            ModelKind::Nonlinear => self.solve_built(Nonlinear::new(&self.planar), samples),
            ModelKind::Multibody => {
                let tree = self
                    .multibody
                    .as_deref()
                    .expect("a multibody setup carries its tree (ValidScenario::setup)");
                self.solve_built(Reduced::new(tree), samples)
            }
            ModelKind::Spatial => unreachable!("a spatial setup carries its plant"),
        }
    }

    /// A built-in planar plant under this setup's drive.
    fn solve_built<P: Plant<4>>(
        &self,
        plant: P,
        samples: Option<(f64, &mut Vec<Sample>)>,
    ) -> Result<Run, SolveError> {
        match self.drive {
            Drive::Force(_) => self.solve_plant(plant, samples),
            Drive::Torque(_) | Drive::Motor(_) => self.solve_powered(plant, samples),
        }
    }

    /// The one solve path, for a plant of `N` states.
    pub(crate) fn solve_plant<const N: usize, P: Plant<N>>(
        &self,
        plant: P,
        samples: Option<(f64, &mut Vec<Sample>)>,
    ) -> Result<Run, SolveError> {
        let y0 = self
            .y0
            .state::<N>()
            .expect("y0 has the plant's size: Setup::with_plant sets both");
        let sys = Driven::new(plant, &self.force);
        let (roles, channels) = (P::ROLES, P::CHANNELS);
        if self.control.is_none() && self.push.is_none() {
            return self.solve_system(sys, y0, roles, channels, None, samples);
        }
        let nonlinear = self.model != ModelKind::Linear;
        let hold = self.hold(self.control.as_ref().map(Law::Balance), roles);
        let sys = sys
            .with_push(self.push, self.com_distance, nonlinear)
            .with_beta(self.planar.beta)
            .with_control(self.control.as_ref())
            .with_hold(hold.as_ref());
        self.solve_system(sys, y0, roles, channels, hold.as_ref(), samples)
    }

    /// The digital controller of one solve of `law`, where the setup samples it.
    pub(crate) fn hold<'a>(&self, law: Option<Law<'a>>, roles: Roles) -> Option<Hold<'a>> {
        let (law, sampling) = (law?, self.sampling?);
        Some(match self.handover.as_ref().and_then(Handover::take) {
            Some(carry) => Hold::resume(law, roles, sampling, carry),
            None => Hold::new(law, roles, sampling),
        })
    }

    /// Integrates `sys` from `y0` with the run's events and observers; `hold` is the
    /// digital controller `sys` reads, if any.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn solve_system<const N: usize, Sys: System<N>>(
        &self,
        sys: Sys,
        y0: State<N>,
        roles: Roles,
        channels: &'static [Channel],
        hold: Option<&Hold>,
        samples: Option<(f64, &mut Vec<Sample>)>,
    ) -> Result<Run, SolveError> {
        let mut samples = samples;
        let sample = |t: f64, y: &State<N>| self.sample_at(t, y, roles, hold);
        if let Some(h) = hold {
            // The first sample (integrate's own call at t = 0 then finds nothing due), so
            // that the outputs at t = 0 show its command.
            h.at_break(0.0, &y0);
        }
        if let Some((_, out)) = samples.as_mut() {
            out.push(sample(0.0, &y0));
        }
        let sampler = samples.as_mut().map(|(dt, out)| Sampler {
            out,
            dt: *dt,
            next: 1,
            setup: self,
            hold,
        });
        let (events, mut observer) = self.watch(&y0, roles, hold, sampler);
        let out = self.integrate(sys, y0, &events, &mut observer)?;
        let (t_end, y_end) = (out.t, out.y);
        if let (Some(h), Some(cell)) = (hold, &self.handover) {
            cell.put(h.carry(t_end));
        }
        let run = self.finish_run(out, &events, observer, roles, channels, hold);
        if let Some((_, out_samples)) = samples
            && out_samples.last().is_none_or(|s| s.t < t_end)
        {
            out_samples.push(sample(t_end, &y_end));
        }
        Ok(run)
    }

    /// The events and observers of a solve from `y0`.
    pub(crate) fn watch<'a, const N: usize>(
        &'a self,
        y0: &State<N>,
        roles: Roles,
        hold: Option<&'a Hold<'a>>,
        samples: Option<Sampler<'a>>,
    ) -> (RunEvents<'a, N>, RunObserver<'a>) {
        let events = RunEvents::<N>::new(self, roles, hold);
        let mut observer = RunObserver {
            roles,
            kinds: events.kinds,
            speed: SpeedPeak {
                best: MaxSpeed {
                    v: y0[roles.xdot].abs(),
                    t: 0.0,
                },
            },
            control: self
                .control
                .as_ref()
                .map(|c| ControlStats::new(c, self.planar.beta, &roles.planar(y0), hold)),
            samples,
            drive: DriveWatch::new(self, hold),
            ride: RideWatch::new(self, y0.as_slice(), hold),
        };
        // The start counts for the drive's maxima as every later sample does.
        if let Some(d) = observer.drive.as_mut() {
            d.offer(0.0, &roles.planar(y0), y0.as_slice());
        }
        (events, observer)
    }

    /// The run from a solve's outcome and what its observers saw.
    pub(crate) fn finish_run<const N: usize>(
        &self,
        out: ode::Outcome<N>,
        events: &RunEvents<'_, N>,
        observer: RunObserver<'_>,
        roles: Roles,
        channels: &'static [Channel],
        hold: Option<&Hold>,
    ) -> Run {
        let reason = match out.stop {
            Stop::End => EndReason::TEnd,
            Stop::Event(i) => match events.kinds[i] {
                Ev::FallForward => EndReason::FellForward,
                Ev::FallBackward => EndReason::FellBackward,
                Ev::Contact => {
                    let held = hold.map(|h| h.held().u);
                    self.contact_reason(out.t, &out.y, &out.dydt, held, events.contact)
                }
                _ => EndReason::XMax,
            },
        };
        let RunObserver {
            speed,
            control: stats,
            drive,
            ride,
            ..
        } = observer;
        let drive = drive.map(|d| d.finish(out.t));
        let closed_loop = stats.map(|mut s| {
            s.finish(out.t);
            ClosedLoop {
                max_force: Some(s.max_force),
                max_lean: s.max_lean,
                saturated_time: s.sat_time,
                stayed_up: !matches!(reason, EndReason::FellForward | EndReason::FellBackward),
                governed_speed: s.control.reference.v_target,
                ride: None,
            }
        });
        let closed_loop = closed_loop.or_else(|| ride.map(|r| r.finish(out.t, reason)));
        let y = out.y;
        Run {
            channels,
            start: Start {
                xddot: out.dydt0[roles.xdot],
                thetaddot: out.dydt0[roles.thetadot],
            },
            end: End {
                reason,
                t: out.t,
                x: y[roles.x],
                xdot: y[roles.xdot],
                theta: y[roles.theta],
                thetadot: y[roles.thetadot],
                state: Values::of(&y),
            },
            max_speed: speed.best,
            stats: out.stats,
            closed_loop,
            drive,
        }
    }

    /// Which check a spatial run's `Contact` event ended it on, at its end `(t, y, ẏ)`.
    fn contact_reason<const N: usize>(
        &self,
        t: f64,
        y: &State<N>,
        dydt: &State<N>,
        held: Held,
        checked: [bool; 2],
    ) -> EndReason {
        let run = self
            .spatial
            .as_ref()
            .expect("contact events come with a spatial run");
        let m = run.contact_margins(&self.force, t, y.as_slice(), dydt.as_slice(), held);
        super::events::contact_reason(m, checked)
    }

    /// `ode::integrate` with this setup's method, tolerances, span and corners.
    fn integrate<const N: usize, Sys: System<N>>(
        &self,
        sys: Sys,
        y0: State<N>,
        events: &RunEvents<'_, N>,
        observer: &mut RunObserver<'_>,
    ) -> Result<ode::Outcome<N>, SolveError> {
        let (opts, t_end, corners) = (self.opts, self.t_end, &self.corners[..]);
        match self.method.resolve(self.opts.rtol) {
            Method::Dp5 | Method::Auto => ode::integrate(
                sys,
                ode::Dp5,
                opts,
                0.0,
                y0,
                t_end,
                corners,
                events,
                observer,
            ),
            Method::Dop853 => ode::integrate(
                sys,
                ode::Dop853,
                opts,
                0.0,
                y0,
                t_end,
                corners,
                events,
                observer,
            ),
        }
    }
}
