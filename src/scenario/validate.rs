//! Validation as passes: the registry's ranges, then the checks that couple keys (the
//! vehicle's derived constants, the force's form, the start against the stop rule, the
//! controller, which keys fit which model, the sampling against the run's length).

use super::keys::{Access, KEYS};
use super::{MAX_SAMPLES, Scenario, ScenarioError, StopRule};
use crate::model::multibody;
use crate::model::{ModelKind, Planar};
use std::f64::consts::FRAC_PI_2;

impl Scenario {
    /// `vehicle.*` describes the analytic models, `parts.*` and `components` the
    /// multibody one: mixing them is a mistake, not something to ignore.
    pub fn check_model_keys(&self, has_vehicle: bool, prefix: &str) -> Result<(), ScenarioError> {
        let key = |k: &str| {
            if prefix.is_empty() {
                k.to_string()
            } else {
                format!("{prefix}.{k}")
            }
        };
        if self.model.uses_tree() && has_vehicle {
            return Err(ScenarioError::Field {
                key: key("vehicle"),
                msg: format!(
                    "vehicle.* keys describe the analytic models; with model = {} the parts come from the component file (change them with parts.<body>.<field>, for example parts.wheel1.mass)",
                    self.model.name()
                ),
            });
        }
        Ok(())
    }

    /// Every check, without keeping what it built ([`Scenario::validated`] keeps it).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.checks().map(|_| ())
    }

    /// Every check, in order; returns the multibody tree the start check built.
    pub(super) fn checks(&self) -> Result<Option<(multibody::Model, Planar)>, ScenarioError> {
        self.check_ranges()?;
        self.check_inputs()?;
        // Built once here: it checks the component file and gives the handlebar angle.
        let tree = match self.model.uses_tree() {
            true => Some(self.multibody_tree()?),
            false => None,
        };
        self.check_start(tree.as_ref().map(|t| &t.0))?;
        self.check_control()?;
        self.check_model_fit()?;
        self.check_sampling()?;
        self.check_digital()?;
        Ok(tree)
    }

    /// Every key with a range of its own, in registry order.
    fn check_ranges(&self) -> Result<(), ScenarioError> {
        for k in KEYS {
            if let (Access::Num { get, .. }, Some(r)) = (k.access, k.allowed.range)
                && let Some(v) = get(self)
                && !r.contains(v)
            {
                return Err(ScenarioError::range(k.name, v, k.allowed.text));
            }
        }
        Ok(())
    }

    /// The vehicle's derived constants and the force's form.
    fn check_inputs(&self) -> Result<(), ScenarioError> {
        self.validate_drive()?;
        self.vehicle.validate().map_err(|e| {
            ScenarioError::range(&format!("vehicle.{}", e.field), e.value, e.allowed)
        })?;
        for (key, signal) in [
            ("rider.lean", &self.rider.lean),
            ("rider.steer", &self.rider.steer),
        ] {
            if let Some(f) = signal {
                f.validate().map_err(|e| {
                    ScenarioError::range(&format!("{key}.{}", e.field), e.value, e.allowed)
                })?;
            }
        }
        self.input.force.validate().map_err(|e| {
            ScenarioError::range(&format!("input.force.{}", e.field), e.value, e.allowed)
        })
    }

    /// The start must lie inside the stop rule's limit, and x_max ahead of it.
    fn check_start(&self, tree: Option<&multibody::Model>) -> Result<(), ScenarioError> {
        let i = &self.initial;
        let (lean, what) = match (self.stop.rule, tree) {
            (StopRule::Theta, _) => (
                i.theta,
                "|value| < pi/2 rad (the theta stop rule would end the run at once)",
            ),
            (StopRule::Handlebar, Some(tree)) => (
                // The handlebar body's own angle (θ + β for the seed's tree).
                tree.handlebar_angle(i.x, i.theta),
                "a handlebar angle |theta + beta| < pi/2 rad (the handlebar stop rule would end the run at once)",
            ),
            (StopRule::Handlebar, None) => (
                i.theta + self.input.beta,
                "|value + input.beta| < pi/2 rad (the handlebar stop rule would end the run at once)",
            ),
        };
        if !(i.theta.is_finite() && lean.abs() < FRAC_PI_2) {
            return Err(ScenarioError::range("initial.theta", i.theta, what));
        }
        if let Some(x_max) = self.stop.x_max
            && !(x_max.is_finite() && x_max > i.x)
        {
            return Err(ScenarioError::range(
                "stop.x_max",
                x_max,
                format!("finite and greater than initial.x = {} m", i.x),
            ));
        }
        Ok(())
    }

    /// The design vehicle and Q; the scalar weights and limits are registry ranges.
    fn check_control(&self) -> Result<(), ScenarioError> {
        let c = &self.control;
        if let Some(v) = &c.design_vehicle {
            v.validate().map_err(|e| {
                ScenarioError::range(
                    &format!("control.design_vehicle.{}", e.field),
                    e.value,
                    e.allowed,
                )
            })?;
        }
        let [qa, qb] = c.q_yaw;
        if !(qa.is_finite() && qa > 0.0 && qb.is_finite() && qb >= 0.0) {
            return Err(ScenarioError::range(
                "control.q_yaw",
                if qa.is_finite() && qa > 0.0 { qb } else { qa },
                "[q_psi > 0, q_psidot >= 0], both finite (the heading must be weighted, or nothing holds it)",
            ));
        }
        if let Some(q) = c.q.iter().find(|q| !(q.is_finite() && **q >= 0.0)) {
            return Err(ScenarioError::range(
                "control.q",
                *q,
                "non-negative and finite in every entry (Q = diag(q) positive semi-definite)",
            ));
        }
        Ok(())
    }

    /// Keys that belong to one model only.
    fn check_model_fit(&self) -> Result<(), ScenarioError> {
        self.check_spatial_fit()?;
        if self.model.uses_tree() {
            if self.input.push.is_some() && self.model != ModelKind::Spatial {
                return Err(ScenarioError::Field {
                    key: "input.push".into(),
                    msg: format!(
                        "a push is not supported on model = {} yet (use nonlinear)",
                        self.model.name()
                    ),
                });
            }
        } else if let Some(body) = self.parts.keys().next() {
            return Err(ScenarioError::Field {
                key: format!("parts.{body}"),
                msg: format!(
                    "parts.* change the component file of model = multibody or spatial; this scenario has model = {}",
                    self.model.name()
                ),
            });
        } else if self.components.is_some() {
            return Err(ScenarioError::Field {
                key: "components".into(),
                msg: format!(
                    "a component file is for model = multibody or spatial; this scenario has model = {}",
                    self.model.name()
                ),
            });
        }
        Ok(())
    }

    /// The keys of the spatial model on the others, and what the spatial model does
    /// not have yet.
    fn check_spatial_fit(&self) -> Result<(), ScenarioError> {
        let field = |key: &str, msg: String| {
            Err(ScenarioError::Field {
                key: key.into(),
                msg,
            })
        };
        if self.model != ModelKind::Spatial {
            return self.refuse_spatial_keys();
        }
        let c = &self.control;
        let lqr = c.kind == super::ControlKind::Lqr;
        if !lqr && !self.rider.is_default() {
            return field(
                "rider",
                "the rider's commands steer the controller: set control.kind = \"lqr\"".into(),
            );
        }
        if lqr && self.drive.kind == super::DriveKind::Force {
            return field(
                "drive.kind",
                "the spatial controller commands each wheel: set drive.kind = \"torque\" (a torque per wheel) or \"motor\" (a voltage per motor)"
                    .into(),
            );
        }
        let planar = super::ControlCfg::default();
        for (key, set, instead) in [
            (
                "control.force_limit",
                c.force_limit != planar.force_limit,
                "control.torque_limit (N*m per wheel)",
            ),
            (
                "control.rate_limit",
                c.rate_limit != planar.rate_limit,
                "the rider's commands (rider.lean) shaped as a ramp",
            ),
        ] {
            if set {
                return field(
                    key,
                    format!("a planar controller's key; on model = \"spatial\" use {instead}"),
                );
            }
        }
        if let Some((key, _)) = self.ride_limit_keys().into_iter().find(|(_, on)| *on)
            && !lqr
        {
            return field(
                key,
                "the ride's limits are the spatial controller's: set control.kind = \"lqr\"".into(),
            );
        }
        if c.torque_limit.is_finite() && self.drive.kind == super::DriveKind::Motor {
            return field(
                "control.torque_limit",
                format!(
                    "{} N*m: DC motors are limited by their driver; use drive.motor.current_limit (A) and the battery's voltage",
                    c.torque_limit
                ),
            );
        }
        if lqr && c.target_speed != 0.0 {
            return field(
                "control.target_speed",
                "on model = \"spatial\" the rider sets the speed: rider.lean (rad) times rider.lean_gain".into(),
            );
        }
        if c.design_vehicle.is_some() {
            return field(
                "control.design_vehicle",
                "a vehicle.* table describes the planar models; the spatial controller is designed on the component file's vehicle".into(),
            );
        }
        Ok(())
    }

    /// The spatial model's keys on a planar model, by name.
    fn refuse_spatial_keys(&self) -> Result<(), ScenarioError> {
        let field = |key: &str, msg: String| {
            Err(ScenarioError::Field {
                key: key.into(),
                msg,
            })
        };
        let (i, s) = (&self.input, &self.stop);
        let used = [
            ("input.torque_left", i.torque_left.is_some()),
            ("input.torque_right", i.torque_right.is_some()),
            ("input.voltage_left", i.voltage_left.is_some()),
            ("input.voltage_right", i.voltage_right.is_some()),
            ("spatial.wheel_diametral", !self.spatial.is_default()),
            (
                "ground.rolling_resistance",
                self.ground.rolling_resistance != 0.0,
            ),
            ("air.drag_area", self.air.drag_area != 0.0),
            (
                "air.density",
                self.air.density != super::AirCfg::default().density,
            ),
            (
                "drive.motor.rotor_inertia",
                self.drive.motor.rotor_inertia != 0.0,
            ),
            (
                "drive.motor.rotor_energy",
                self.drive.motor.rotor_energy != crate::drive::RotorEnergy::Absolute,
            ),
            ("initial.yaw", self.initial.yaw != 0.0),
            ("initial.yawdot", self.initial.yawdot != 0.0),
            ("ground.slope", self.ground.slope != 0.0),
            (
                "ground.friction",
                self.ground.friction != super::GroundCfg::default().friction,
            ),
            ("stop.wheel_lift", !s.wheel_lift),
            ("stop.slip", !s.slip),
            ("rider", !self.rider.is_default()),
            (
                "control.q_yaw",
                self.control.q_yaw != super::ControlCfg::default().q_yaw,
            ),
        ];
        let limit = self.ride_limit_keys().into_iter().find(|(_, on)| *on);
        if let Some((key, _)) = limit {
            return field(
                key,
                format!(
                    "only with model = \"spatial\": on the {} model the controller holds 20 km/h with its reference governor and limits its force with control.force_limit",
                    self.model.name()
                ),
            );
        }
        if let Some((key, _)) = used.iter().find(|(_, on)| *on) {
            return field(
                key,
                format!(
                    "only with model = \"spatial\" (the {} model moves in the plane of the seed, on flat ground)",
                    self.model.name()
                ),
            );
        }
        Ok(())
    }

    /// The spatial ride's limit keys, each with whether it differs from its default.
    fn ride_limit_keys(&self) -> [(&'static str, bool); 6] {
        let (c, d) = (&self.control, super::ControlCfg::default());
        [
            ("control.speed_limit", c.speed_limit != d.speed_limit),
            ("control.lateral_limit", c.lateral_limit != d.lateral_limit),
            ("control.torque_limit", c.torque_limit != d.torque_limit),
            ("control.pushback", c.pushback != d.pushback),
            (
                "control.pushback_start",
                c.pushback_start != d.pushback_start,
            ),
            ("control.pushback_tilt", c.pushback_tilt != d.pushback_tilt),
        ]
    }

    /// The samples of `--out` are held in memory: at most [`MAX_SAMPLES`].
    fn check_sampling(&self) -> Result<(), ScenarioError> {
        let (dt, t_end) = (self.output.dt, self.stop.t_end);
        // A hair over the cap for the rounding of t_end / dt (0.8 / 8e-7).
        if !(dt.is_finite() && dt > 0.0 && t_end / dt <= MAX_SAMPLES * (1.0 + 1e-12)) {
            return Err(ScenarioError::range(
                "output.dt",
                dt,
                format!(
                    "positive with at most {MAX_SAMPLES:e} samples over stop.t_end = {t_end} s (output.dt >= {:.4e} s)",
                    t_end / MAX_SAMPLES
                ),
            ));
        }
        Ok(())
    }
}
