//! A planar open-loop run taken one span at a time, from any state: what a
//! co-simulation master's steps and a model-exchange importer's solver ask of a setup
//! (the FMU front-end, `fmu/`; docs/fmu.md).
//!
//! ```text
//! (setup, y, span) ─integrate(falls exact)─▶ Run      a co-simulation step
//! (setup, y, thrust) ─plant rates─▶ ẏ                 model exchange's derivatives
//! (setup, y) ─stop rule─▶ [forward, backward]         its event indicators
//! ```

use super::{Run, Setup, StopRule};
use crate::drive::Drive;
use crate::model::linear::Linear;
use crate::model::multibody::{self, Reduced};
use crate::model::nonlinear::Nonlinear;
use crate::model::plant::Effort;
use crate::model::{ModelKind, Plant, Values};
use crate::ode::{SolveError, State};
use std::f64::consts::FRAC_PI_2;

/// The two fall margins of a stop rule at `(x, θ)`: (lean − π/2, lean + π/2), where
/// the lean is θ + `offset` (rule `theta`: offset 0; `handlebar`: β) or, on a
/// multibody tree under `handlebar`, the handlebar body's own angle. A fall forward
/// is the first rising through 0, backward the second falling through 0.
#[inline]
pub(crate) fn fall_margins(
    handlebar: Option<&multibody::Model>,
    offset: f64,
    x: f64,
    theta: f64,
) -> [f64; 2] {
    let lean = match handlebar {
        Some(m) => m.handlebar_angle(x, theta),
        None => theta + offset,
    };
    [lean - FRAC_PI_2, lean + FRAC_PI_2]
}

impl Setup {
    /// Whether this setup is the seed's kind of run that [`Setup::advance`] and
    /// [`Setup::rates_under`] take: a planar built-in model (linear, nonlinear or
    /// multibody) under the thrust or an ideal hub torque alone, no controller, push
    /// or motor.
    pub fn is_open_loop_planar(&self) -> bool {
        self.model != ModelKind::Spatial
            && self.plant.is_none()
            && self.spatial.is_none()
            && self.control.is_none()
            && self.push.is_none()
            && matches!(self.drive, Drive::Force(_) | Drive::Torque(_))
    }

    /// One span of the run: from the state `y` for `span` seconds, or to the first
    /// stop rule's event inside it, located exactly on the dense output as in every
    /// run. The setup's `y0` and `t_end` become `y` and `span`; the run's times count
    /// from the span's start. A co-simulation step (the integrator restarts at each).
    pub fn advance(&mut self, y: &State<4>, span: f64) -> Result<Run, SolveError> {
        self.y0 = Values::of(y);
        self.t_end = span;
        self.run()
    }

    /// ẏ of the plant at `y` under the drive's command `command` (the thrust \[N\], or
    /// the hub torque \[N·m\] as generalised forces): model exchange's derivatives.
    /// None unless [`Setup::is_open_loop_planar`].
    pub fn rates_under(&self, y: &State<4>, command: f64) -> Option<State<4>> {
        if !self.is_open_loop_planar() {
            return None;
        }
        let torque = match self.drive {
            Drive::Torque(hub) => Some(hub.q(command)),
            _ => None,
        };
        // The thrust path stays the one the solve takes (Plant::rates_thrust).
        let rates = |p: &dyn Fn(&Effort) -> State<4>, thrust: &dyn Fn() -> State<4>| match torque {
            Some(q) => p(&Effort {
                thrust: 0.0,
                q: [q.x, q.theta],
            }),
            None => thrust(),
        };
        Some(match self.model {
            ModelKind::Linear => {
                let m = Linear::new(&self.planar);
                rates(&|e| m.rates(y, e), &|| m.rates_thrust(y, command))
            }
            ModelKind::Nonlinear => {
                let m = Nonlinear::new(&self.planar);
                rates(&|e| m.rates(y, e), &|| m.rates_thrust(y, command))
            }
            ModelKind::Multibody => {
                let m = Reduced::new(self.multibody.as_deref()?);
                rates(&|e| m.rates(y, e), &|| m.rates_thrust(y, command))
            }
            ModelKind::Spatial => return None,
        })
    }

    /// The stop rule's two fall margins at `y` (forward, backward): the run's own event
    /// functions, zero at a fall. Model exchange's event indicators.
    pub fn fall_margins(&self, y: &State<4>) -> [f64; 2] {
        let (handlebar, offset) = match self.stop {
            StopRule::Theta => (None, 0.0),
            StopRule::Handlebar => (self.multibody.as_deref(), self.planar.beta),
        };
        fall_margins(handlebar, offset, y[0], y[2])
    }
}
