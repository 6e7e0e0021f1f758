//! Planning: a validated scenario → the [`Setup`] of its solve. The drive, the LQR
//! design and the reference governor live here, so that `scenario` (the schema) never
//! runs a solve.

use super::Setup;
use super::ride::{MOTOR_STATES, SpatialRun};
use crate::control::closed_loop::{Controller, Lean, Reference};
use crate::control::limits::{Pushback, RideLimits};
use crate::control::lqr::{self, M4, V4};
use crate::control::ride::{ResistHold, RideController, Weights};
use crate::control::slope::SlopeHold;
use crate::drive::{Drive, Stator, Thrust, linear as drive_linear};
use crate::model::spatial::{self, Spatial};
use crate::model::{ModelKind, Values};
use crate::ode::{Options, State};
use crate::scenario::{ControlKind, Scenario, ScenarioError, ValidScenario};

impl Scenario {
    /// Validates, then plans: [`ValidScenario::setup`]. For one-off runs; a caller that
    /// runs a scenario more than once validates it once and keeps the [`ValidScenario`].
    pub fn setup(&self) -> Result<Setup, ScenarioError> {
        self.clone().validated()?.setup()
    }
}

impl ValidScenario {
    /// The solve this scenario describes. With `control.kind = "lqr"` this designs the
    /// gains (which can fail: an unstabilisable vehicle, an undetectable Q) and runs the
    /// reference governor.
    pub fn setup(&self) -> Result<Setup, ScenarioError> {
        let i = &self.initial;
        let command = self.command();
        let mut corners = command.corners();
        if let Some(p) = self.input.push {
            corners.extend([p.t0, p.t0 + p.duration]);
        }
        let (planar, tree) = (self.planar(), self.tree().cloned());
        let radius = match &tree {
            Some(t) => t.rolling_radius().unwrap_or(self.vehicle.wheel_radius),
            None => self.vehicle.wheel_radius,
        };
        let mut setup = Setup {
            model: self.model,
            planar,
            force: command,
            drive: self.drive_stage(radius)?,
            corners,
            y0: Values::of(&State::<4>::new(i.x, i.xdot, i.theta, i.thetadot)),
            stop: self.stop.rule,
            t_end: self.stop.t_end,
            x_max: self.stop.x_max,
            opts: Options {
                rtol: self.solver.rtol,
                atol: self.solver.atol,
                ..Options::default()
            },
            method: self.solver.method,
            com_distance: self.vehicle.com_distance,
            push: self.input.push,
            control: None,
            sampling: self.sampling(),
            handover: None,
            multibody: tree,
            plant: None,
            spatial: None,
        };
        if let Some(plant) = self.spatial() {
            self.plan_spatial(&mut setup, *plant)?;
        }
        // The spatial model has its own controller (plan_spatial).
        if self.control.kind == ControlKind::Lqr && setup.spatial.is_none() {
            setup.control = Some(self.controller(&setup)?);
            let governed = super::govern::govern(&setup);
            if let Some(ctrl) = setup.control.as_mut() {
                ctrl.reference.v_target = governed;
            }
            setup.corners.push(reference_corner(&setup));
        }
        setup.corners.sort_by(f64::total_cmp);
        // A corner twice (the lean's and the steer's at one time) would be a step of 0.
        setup.corners.dedup();
        Ok(setup)
    }

    /// The LQR controller for `setup`'s drive: the gains from the design vehicle's linear
    /// model with the drive's command as its input, and the drive's trim (docs/control.md).
    fn controller(&self, setup: &Setup) -> Result<Controller, ScenarioError> {
        let c = &self.control;
        let i = &self.initial;
        let reference = Reference {
            x0: i.x,
            v0: i.xdot,
            v_target: c.target_speed,
            rate: c.rate_limit,
        };
        let small = self.model == ModelKind::Linear;
        let mut ctrl = Controller {
            k: V4::zeros(),
            reference,
            force_limit: c.force_limit,
            mass: 0.0,
            speed_gain: 0.0,
            g: setup.planar.g,
            beta: setup.planar.beta,
            lean: if small { Lean::Small } else { Lean::Atan },
        };
        if let Drive::Force(_) = setup.drive {
            let (design_planar, _, design) = self.lqr_design()?;
            ctrl.k = design.k;
            ctrl.mass = design_planar.k.a;
            return Ok(ctrl);
        }
        let planar = self.lqr_design_planar();
        let r = match (&c.design_vehicle, setup.drive) {
            (Some(v), _) => v.wheel_radius,
            (None, Drive::Torque(h)) => h.radius,
            (None, Drive::Motor(m)) => m.hub.radius,
            (None, Drive::Force(_)) => self.vehicle.wheel_radius,
        };
        let drive = self.drive_stage(r)?;
        let (a, b) = drive_linear::state_space(&planar, &drive);
        let q = M4::from_diagonal(&V4::from_column_slice(&c.q));
        ctrl.k = lqr::design(&a, &b, &q, c.r)?.k;
        // Trim: τ = r·A·a from eq. (A) with θ̇ = θ̈ = 0; the lean from eq. (B).
        let (k, hub) = match drive {
            Drive::Torque(h) => (1.0, h),
            Drive::Motor(m) => (1.0 / m.torque_law().0, m.hub),
            Drive::Force(_) => unreachable!("handled above"),
        };
        ctrl.mass = k * r * planar.k.a;
        if let Drive::Motor(m) = drive {
            // V = (τ + c·ω)/g, ω = v/r at trim.
            let (g, damping) = m.torque_law();
            ctrl.speed_gain = damping / (g * r);
            // The driver itself limits the voltage and the current.
            ctrl.force_limit = f64::INFINITY;
        } else {
            // The torque that gives control.force_limit at the ground.
            ctrl.force_limit = c.force_limit * r;
        }
        if hub.stator == Stator::Chassis {
            let kappa = r * planar.k.a / planar.k.b;
            ctrl.lean = if small {
                Lean::ReactingSmall { kappa }
            } else {
                Lean::Reacting { kappa }
            };
        }
        Ok(ctrl)
    }
}

impl ValidScenario {
    /// The spatial run: the thrust stays `input.force`, the torques go to the wheels,
    /// and the state gains the ground position and the yaw. A start at which a checked
    /// wheel already lifts or slips is refused: the run would end before it began.
    fn plan_spatial(&self, setup: &mut Setup, plant: Spatial) -> Result<(), ScenarioError> {
        let (i, input) = (&self.initial, &self.input);
        let motors = match self.drive_stage(plant.params.radius)? {
            Drive::Motor(m) => Some(m),
            _ => None,
        };
        let (shared, own) = if motors.is_some() {
            (&input.voltage, [&input.voltage_left, &input.voltage_right])
        } else {
            (&input.torque, [&input.torque_left, &input.torque_right])
        };
        let run = SpatialRun {
            plant,
            shared: shared.clone().unwrap_or_default(),
            own: own.map(|f| f.clone().unwrap_or_default()),
            motors,
            friction: self.ground.friction,
            wheel_lift: self.stop.wheel_lift,
            slip: self.stop.slip,
            control: None,
            push: self.input.push,
        };
        let mut y = State::<{ spatial::STATES }>::zeros();
        let (s, c) = i.yaw.sin_cos();
        y[spatial::X] = i.x;
        y[spatial::V] = i.xdot;
        y[spatial::THETA] = i.theta;
        y[spatial::THETADOT] = i.thetadot;
        // As if it had rolled straight from the origin along its heading.
        y[spatial::PX] = i.x * c;
        y[spatial::PY] = i.x * s;
        y[spatial::YAW] = i.yaw;
        y[spatial::YAWDOT] = i.yawdot;
        setup.force = input.force.clone();
        // The planar drive stage stays out: the wheels' drive is the run's own.
        setup.drive = Drive::Force(Thrust);
        setup.y0 = if motors.is_some() {
            let mut powered = State::<MOTOR_STATES>::zeros();
            powered
                .fixed_rows_mut::<{ spatial::STATES }>(0)
                .copy_from(&y);
            Values::of(&powered)
        } else {
            Values::of(&y)
        };
        let mut run = run;
        if self.control.kind == ControlKind::Lqr {
            run.control = Some(self.ride_controller(&plant, (i.x, i.yaw))?);
        }
        // The controller's corners come with the governor's clips (govern_ride).
        setup.corners.extend(run.open_corners());
        setup.corners.extend(input.force.corners());
        let forces = run.forces(&setup.force, 0.0, y.as_slice(), None);
        let contact = plant.contact_at(&y, &forces);
        for k in 0..2 {
            let side = ["left", "right"][k];
            if run.wheel_lift && contact.normal[k] <= 0.0 {
                return Err(ScenarioError::Field {
                    key: "initial.theta".into(),
                    msg: format!(
                        "the {side} wheel is off the ground at t = 0 (normal force {:.6} N): start closer to upright or slower in the turn, or set stop.wheel_lift = false",
                        contact.normal[k]
                    ),
                });
            }
            let need = contact.friction_needed(k);
            if run.slip && need > run.friction && contact.normal[k] > 0.0 {
                return Err(ScenarioError::Field {
                    key: "ground.friction".into(),
                    msg: format!(
                        "{}: the {side} wheel needs {need:.6} at t = 0 (|F| / N), so it slips at once; raise ground.friction, lower the torques or the slope, or set stop.slip = false",
                        run.friction
                    ),
                });
            }
        }
        setup.spatial = Some(run);
        super::govern::govern_ride(setup);
        Ok(())
    }

    /// The spatial LQR, designed on this vehicle's own linearisation about rest.
    fn ride_controller(
        &self,
        plant: &Spatial,
        start: (f64, f64),
    ) -> Result<RideController, ScenarioError> {
        let lin = plant.linearise().ok_or_else(|| ScenarioError::Field {
            key: "ground.slope".into(),
            msg: format!(
                "{} rad: no pitch holds the vehicle at rest there, so the controller has no trim",
                self.ground.slope
            ),
        })?;
        // The block split is exact only for a vehicle symmetric about its x–z plane.
        let scale = lin
            .a
            .iter()
            .flatten()
            .chain(lin.b.iter().flatten())
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        let coupled = (0..6).any(|i| {
            (0..6).any(|j| (i < 4) != (j < 4) && lin.a[i][j].abs() > 1e-9 * scale)
                || (i < 4 && (lin.b[i][0] - lin.b[i][1]).abs() > 1e-9 * scale)
                || (i >= 4 && (lin.b[i][0] + lin.b[i][1]).abs() > 1e-9 * scale)
        });
        let mut rest = State::<{ spatial::STATES }>::zeros();
        rest[spatial::THETA] = lin.trim_theta;
        let forces = spatial::Forces {
            torque: lin.trim_input,
            ..Default::default()
        };
        let drift = plant
            .accel(&rest, &forces)
            .iter()
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        if coupled || drift > 1e-9 {
            return Err(ScenarioError::Field {
                key: "components".into(),
                msg: "the spatial controller needs a vehicle symmetric about its x-z plane (equal wheels, centre of mass and products of inertia in that plane): this one couples pitch and yaw at rest".into(),
            });
        }
        let (c, rider) = (&self.control, &self.rider);
        let w = Weights {
            q: c.q,
            q_yaw: c.q_yaw,
            r: c.r,
        };
        let commands = [
            (rider.lean.clone().unwrap_or_default(), rider.lean_gain),
            (rider.steer.clone().unwrap_or_default(), rider.steer_gain),
        ];
        // Designed on the inputs the drive takes: torques, or the motors' voltages.
        let lin = self
            .spatial_linearisation()
            .expect("a spatial scenario has a plant")?;
        let mut ctrl = RideController::design(&lin, w, commands, start)?;
        ctrl.limits = RideLimits {
            speed: c.speed_limit,
            lateral: c.lateral_limit,
            torque: c.torque_limit,
            pushback: c.pushback.then_some(Pushback {
                start: c.pushback_start,
                tilt: c.pushback_tilt,
            }),
        };
        // At the limits until the governor (govern_ride) finds their margins.
        ctrl.govern(c.speed_limit, c.lateral_limit);
        let p = &plant.params;
        let r = &p.resistance;
        let per = match self.drive_stage(p.radius)? {
            Drive::Motor(m) => 1.0 / m.hub_law().0,
            _ => 1.0,
        };
        // A ride that may turn on a slope tracks the trim of its heading.
        let i = &self.initial;
        let turning = self.rider.steer.is_some() || i.yaw != 0.0 || i.yawdot != 0.0;
        if p.slope != 0.0 && turning {
            ctrl.slope = Some(SlopeHold::new(plant, per));
        }
        if r.rolling != 0.0 || r.drag_area * r.air_density != 0.0 {
            ctrl.resist = Some(ResistHold {
                rolling: plant.rolling_force(),
                drag: 0.5 * r.air_density * r.drag_area,
                com_y: p.chassis.com[1],
                radius: p.radius,
                half_track: p.half_track,
                per,
            });
        }
        Ok(ctrl)
    }
}

fn reference_corner(setup: &Setup) -> f64 {
    setup
        .control
        .as_ref()
        .map_or(0.0, |c| c.reference.ramp_end())
}
