//! A run: one setup's plant, drive, controller, stop rules and solver → a [`Run`].
//!
//! ```text
//! Setup ─(plant, thrust, push, controller)─▶ Driven rhs
//!       ─integrate(events: falls, x_max, extrema)─▶ Outcome
//!       └─ RunObserver: max |ẋ|, controller statistics, samples ─▶ Run
//! ```
//! Generic in the plant's state size: the stop rules, the speed search and the
//! controller read the state through the plant's [`Roles`](crate::model::Roles).

pub mod channels;
pub mod driven;
mod events;
pub mod govern;
mod lanes;
pub mod linearize;
mod observe;
mod plan;
mod powered;
pub mod ride;
mod ride_watch;
mod solve;
mod step;

pub use crate::scenario::{Method, StopRule};
pub use driven::Driven;
pub use lanes::{Lanes, WIDTHS, solve_lanes};
pub use solve::{Custom, ErasedPlant, PlantRef};

use crate::control::closed_loop::Controller;
use crate::control::sampled::{Handover, Sampling};
use crate::drive::Drive;
use crate::input::Force;
use crate::model::multibody;
use crate::model::{Channel, ModelKind, Planar, Push, Values};
use crate::ode::{Options, Stats};
use serde::Serialize;
use std::sync::Arc;

/// Everything a solve needs, validated. Building it allocates; solving it does not.
#[derive(Debug, Clone, PartialEq)]
pub struct Setup {
    pub model: ModelKind,
    pub planar: Planar,
    /// The drive's open-loop command: the thrust \[N\] (the seed's `input.force`), or
    /// `input.torque` \[N·m\], or `input.voltage` \[V\].
    pub force: Force,
    /// The actuation stage between the command and the plant (docs/model.md, "Drives").
    pub drive: Drive,
    /// Corners of `force`, sorted: where the integrator restarts.
    pub corners: Vec<f64>,
    /// The initial state, in the plant's channel order.
    pub y0: Values,
    pub stop: StopRule,
    pub t_end: f64,
    pub x_max: Option<f64>,
    pub opts: Options,
    pub method: Method,
    /// L_G, for the push torque.
    pub com_distance: f64,
    pub push: Option<Push>,
    pub control: Option<Controller>,
    /// The digital controller's sample rate, delay and sensors; none: the controller
    /// (planar or spatial) acts continuously.
    pub sampling: Option<Sampling>,
    /// Where a solve with a digital controller starts it from and leaves it: set by the
    /// live ride, whose frames go on from each other; none: each solve starts afresh.
    pub handover: Option<Handover>,
    /// The built tree when `model` is `Multibody` (then `planar` is its lumped equivalent).
    pub multibody: Option<Arc<multibody::Model>>,
    /// A plant from outside the built-in models (`model` then only names the scenario's
    /// kind): see [`Setup::with_plant`].
    pub plant: Option<PlantRef>,
    /// The spatial model's plant and wheel torques (`model = "spatial"`).
    pub spatial: Option<ride::SpatialRun>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    FellForward,
    FellBackward,
    XMax,
    TEnd,
    /// Spatial model: a wheel's normal force reached zero.
    WheelLift,
    /// Spatial model: a wheel needed more friction than the ground has.
    Slip,
}

impl EndReason {
    pub fn name(self) -> &'static str {
        match self {
            EndReason::FellForward => "fell_forward",
            EndReason::FellBackward => "fell_backward",
            EndReason::XMax => "x_max",
            EndReason::TEnd => "t_end",
            EndReason::WheelLift => "wheel_lift",
            EndReason::Slip => "slip",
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
    /// The whole end state, in the order of [`Run::channels`].
    #[serde(skip)]
    pub state: Values,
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

/// What a controlled run adds (docs/control.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ClosedLoop {
    /// max |F| of the motor \[N\], exact: over step ends and located dF/dt = 0 roots.
    /// The planar controller's (a spatial ride has each wheel's in `ride`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_force: Option<f64>,
    /// max |θ + β| \[rad\], exact (located θ̇ = 0 roots); on a spatial ride max |θ − θ*|,
    /// the pitch from the controller's rest trim.
    pub max_lean: f64,
    /// Time the motor force (a spatial ride: a wheel's torque) sat at its limit \[s\],
    /// from located saturation events.
    pub saturated_time: f64,
    /// Reached the end of the run without falling (nor, on a spatial ride, a lifted
    /// wheel or a slip).
    pub stayed_up: bool,
    /// The target the reference governor settled on \[m/s\] (≤ control.target_speed);
    /// on a spatial ride the speed the rider's command is clipped to.
    pub governed_speed: f64,
    /// A spatial ride's own statistics.
    #[serde(flatten)]
    pub ride: Option<RideLoop>,
}

/// What a controlled spatial ride adds to [`ClosedLoop`] (docs/control.md, "The spatial
/// ride's limits").
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RideLoop {
    /// max |τ| of each wheel [N·m] (step ends and located events).
    pub max_torque_left: f64,
    pub max_torque_right: f64,
    /// max |v·ψ̇| \[m/s²\], exact (located extrema).
    pub max_lateral: f64,
    /// The lateral acceleration the yaw-rate command is clipped to \[m/s²\].
    pub governed_lateral: f64,
    /// max |δ| of pushback's pitch-reference offset \[rad\] (step ends and events).
    pub max_pushback: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Run {
    /// The plant's state channels.
    pub channels: &'static [Channel],
    pub start: Start,
    pub end: End,
    pub max_speed: MaxSpeed,
    pub stats: Stats,
    pub closed_loop: Option<ClosedLoop>,
    /// For a hub drive (`drive.kind` torque or motor).
    pub drive: Option<DriveStats>,
}

/// One output sample of the trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t: f64,
    /// The state, in the order of [`Run::channels`].
    pub y: Values,
    /// The drive's command, open loop plus controller: thrust \[N\], or with a hub
    /// drive the torque \[N·m\] or voltage \[V\].
    pub force: f64,
    /// What a hub drive does at this sample.
    pub drive: Option<DriveSample>,
    /// Each wheel of the spatial model.
    pub wheels: Option<WheelSample>,
}

/// The spatial model's wheels at one sample, left then right.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelSample {
    /// Hub torque [N·m].
    pub torque: [f64; 2],
    /// Hub motor current \[A\] (0 for an ideal torque).
    pub current: [f64; 2],
    /// Rate about the axle, relative to the yaw frame \[rad/s\].
    pub speed: [f64; 2],
    /// Normal force of the ground \[N\].
    pub normal: [f64; 2],
    /// Friction coefficient the rolling constraint needs, |F| / N.
    pub friction: [f64; 2],
}

/// A hub drive at one sample (docs/model.md, "Drives").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveSample {
    /// Total wheel torque \[N·m\].
    pub torque: f64,
    /// Current per motor \[A\] (0 for an ideal torque).
    pub current: f64,
    /// Power drawn from the source \[W\].
    pub power: f64,
    /// The battery's state of charge, 0 to 1 (DC motors; 0 for an ideal torque).
    pub state_of_charge: f64,
}

/// What a hub drive did over a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DriveStats {
    /// The `drive.kind`: torque or motor.
    pub kind: &'static str,
    /// The unit of the drive's command: N*m (a torque) or V (a motor voltage).
    pub command_unit: &'static str,
    /// max |τ| over step ends, events and samples \[N·m\].
    pub max_torque: f64,
    /// max |i| per motor, likewise \[A\] (0 for an ideal torque).
    pub max_current: f64,
    /// Energy drawn from the battery (or done by an ideal torque) \[Wh\].
    pub energy: f64,
    /// Energy lost in windings and battery \[Wh\].
    pub losses: f64,
    /// Whether the current limit held the current at any time.
    pub current_limited: bool,
    /// Time at the current limit \[s\], from located limit crossings.
    pub limited_time: f64,
    /// DC motors: the battery's state of charge at the end, 0 (empty) to 1 (full).
    pub state_of_charge: Option<f64>,
    /// The pack's capacity \[Wh\] (DC motors), for the state of charge.
    #[serde(skip)]
    pub capacity: f64,
}

impl DriveStats {
    /// The energies from the end state, where they sit from index `at`, and the state
    /// of charge they leave.
    pub(crate) fn finish_energy(&mut self, end: &Values, at: usize) {
        self.energy = end[at] / crate::drive::J_PER_WH;
        self.losses = end[at + 1] / crate::drive::J_PER_WH;
        if let Some(soc) = self.state_of_charge.as_mut() {
            *soc -= self.energy / self.capacity;
        }
    }
}
