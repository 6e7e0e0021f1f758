//! One instance of an FMU: its variables' values, the model built from them at the end
//! of initialisation, the state, and what Model Exchange and Co-Simulation ask of it.
//! No C here: `fmu/` maps the FMI calls onto these methods.
//!
//! ```text
//! set(vr) ─initialize─▶ Setup (scenario keys = parameter values)
//!   ME: set_time, set_states ─▶ derivatives, event_indicators ─event_update─▶ fallen
//!   CS: do_step(t, h) ─Setup::advance (falls exact)─▶ state, fallen
//! ```
//! At a fall the state holds where the stop rule's event found it (the run ends there,
//! as `dicycle simulate`'s does) and `fallen` turns true; docs/fmu.md.

use super::vars::{Role, Type, Variability};
use super::{Error, Fmu, SCENARIO_FILE, STOP_RULES};
use crate::input::Force;
use crate::ode::State;
use crate::scenario::Scenario;
use crate::sim::{EndReason, Setup};
use std::path::PathBuf;

/// Where the instance is in its life (the FMI state machine, reduced to what the
/// model needs to tell apart).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Instantiated or in initialisation: parameters and start values may be set.
    Setup,
    /// Initialised: only inputs (and, in Model Exchange, the time and states) change.
    Running,
}

pub struct Instance {
    pub fmu: Fmu,
    /// resources/, which the scenario's component file is relative to.
    dir: PathBuf,
    /// Every variable's value by value reference (Booleans and the enumeration as
    /// numbers); the states' entries hold their start values until initialisation.
    values: Vec<f64>,
    phase: Phase,
    setup: Option<Setup>,
    /// The β the setup was built with.
    built_beta: f64,
    time: f64,
    y: State<4>,
    fallen: Option<EndReason>,
    /// Messages for the importer's logger, taken by [`Instance::take_notes`].
    notes: Vec<String>,
}

impl Instance {
    /// An instance of `fmu`, whose resources/ folder is `dir`.
    pub fn new(fmu: Fmu, dir: PathBuf) -> Instance {
        let values = fmu
            .variables
            .iter()
            .map(|v| v.start.unwrap_or(0.0))
            .collect();
        let mut inst = Instance {
            fmu,
            dir,
            values,
            phase: Phase::Setup,
            setup: None,
            built_beta: f64::NAN,
            time: 0.0,
            y: State::<4>::zeros(),
            fallen: None,
            notes: Vec::new(),
        };
        inst.y = inst.start_state();
        inst
    }

    /// Back to the state after instantiation (`fmi2Reset`).
    pub fn reset(&mut self) {
        let fresh = Instance::new(self.fmu.clone(), self.dir.clone());
        *self = fresh;
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn set_time(&mut self, t: f64) {
        self.time = t;
    }

    pub fn states(&self) -> [f64; 4] {
        self.y.into()
    }

    /// The fall the stop rule found, if any.
    pub fn fallen(&self) -> Option<EndReason> {
        self.fallen
    }

    /// Model Exchange: the solver's states. Held once fallen.
    pub fn set_states(&mut self, y: &[f64; 4]) -> Result<(), String> {
        if y.iter().any(|v| !v.is_finite()) {
            return Err(format!("the states {y:?} are not all finite"));
        }
        if self.fallen.is_none() {
            self.y = State::<4>::from(*y);
        }
        Ok(())
    }

    /// The messages since the last call.
    pub fn take_notes(&mut self) -> Vec<String> {
        std::mem::take(&mut self.notes)
    }

    fn start_state(&self) -> State<4> {
        let mut y = State::<4>::zeros();
        for v in &self.fmu.variables {
            if let Role::State(i) = v.role {
                y[i] = self.values[v.vr as usize];
            }
        }
        y
    }

    /// Sets variable `vr` to `value` (a Boolean or the enumeration as a number).
    pub fn set(&mut self, vr: u32, ty: Type, value: f64) -> Result<(), String> {
        let v = self.check(vr, ty)?;
        let name = v.name.clone();
        let settable = match v.role {
            Role::Command | Role::Beta => true,
            Role::State(_) | Role::Key(_) | Role::StopRule => self.phase == Phase::Setup,
            _ => false,
        };
        if !settable {
            return Err(match self.phase {
                Phase::Running if v.variability == Variability::Fixed || v.start.is_some() => {
                    format!("{name}: a parameter or start value is set before initialisation ends")
                }
                _ => format!("{name}: is calculated by the model and cannot be set"),
            });
        }
        if !value.is_finite() {
            return Err(format!("{name} = {value}: must be finite"));
        }
        if v.role == Role::StopRule && !STOP_RULES.iter().any(|r| f64::from(r.1) == value) {
            return Err(format!(
                "{name} = {value}: must be 1 (theta) or 2 (handlebar)"
            ));
        }
        if let Role::State(i) = v.role {
            self.y[i] = value;
        }
        self.values[vr as usize] = value;
        Ok(())
    }

    /// The value of variable `vr` now.
    pub fn get(&mut self, vr: u32, ty: Type) -> Result<f64, String> {
        let role = self.check(vr, ty)?.role.clone();
        let beta = self.values[self.vr_of(&Role::Beta)];
        Ok(match role {
            Role::State(i) => self.y[i],
            Role::Derivative(i) => self.derivatives()?[i],
            Role::Lean => self.y[2] + beta,
            Role::Margin(i) => self.event_indicators()?[i],
            Role::Fallen => f64::from(u8::from(self.fallen.is_some())),
            _ => self.values[vr as usize],
        })
    }

    fn check(&self, vr: u32, ty: Type) -> Result<&super::Variable, String> {
        match self.fmu.variable(vr) {
            Some(v) if v.ty == ty => Ok(v),
            Some(v) => Err(format!("value reference {vr} ({}) is not a {ty:?}", v.name)),
            None => Err(format!("no variable has value reference {vr}")),
        }
    }

    fn vr_of(&self, role: &Role) -> usize {
        self.fmu
            .variables
            .iter()
            .position(|v| &v.role == role)
            .expect("every FMU has the drive's command, beta and the states")
    }

    fn value(&self, role: &Role) -> f64 {
        self.values[self.vr_of(role)]
    }

    /// Ends initialisation: builds the model from the parameters, start values and
    /// inputs, validated as any scenario is (bad values are named by their keys).
    pub fn initialize(&mut self) -> Result<(), Error> {
        self.y = self.start_state();
        self.build()?;
        self.phase = Phase::Running;
        Ok(())
    }

    /// The scenario keys of the current values, set on top of resources/scenario.toml.
    fn sets(&self) -> Vec<(String, String)> {
        let num = |v: f64| format!("{v}");
        let mut sets = Vec::new();
        for v in &self.fmu.variables {
            let x = self.values[v.vr as usize];
            let key = match &v.role {
                Role::State(i) => [
                    "initial.x",
                    "initial.xdot",
                    "initial.theta",
                    "initial.thetadot",
                ][*i]
                    .to_string(),
                Role::Command => v.name.clone(),
                Role::Beta => "input.beta".into(),
                Role::Key(k) => k.clone(),
                Role::StopRule => {
                    let rule = STOP_RULES.iter().find(|r| f64::from(r.1) == x);
                    sets.push(("stop.rule".into(), rule.map_or("theta", |r| r.0).into()));
                    continue;
                }
                _ => continue,
            };
            sets.push((key, num(x)));
        }
        sets
    }

    /// (Re)builds the setup from the values; the state stays the instance's.
    fn build(&mut self) -> Result<(), Error> {
        let mut sets = self.sets();
        if self.phase == Phase::Running {
            // The run's state is the instance's; the scenario needs a valid start only.
            sets.retain(|(k, _)| !k.starts_with("initial."));
        }
        let text = &self.fmu.scenario_text;
        let scenario = Scenario::resolve_text(text, SCENARIO_FILE, &self.dir, &sets)?;
        let setup = scenario.setup()?;
        debug_assert!(setup.is_open_loop_planar());
        self.built_beta = self.value(&Role::Beta);
        self.setup = Some(setup);
        Ok(())
    }

    /// The setup under the current inputs: rebuilt when β changed (on the multibody
    /// model β leans the handlebar when the tree is built), the thrust set directly
    /// (a controller outside may change it every step).
    fn current(&mut self) -> Result<&mut Setup, String> {
        if self.value(&Role::Beta).to_bits() != self.built_beta.to_bits() {
            self.build().map_err(|e| e.to_string())?;
        }
        // The drive's command (thrust or torque) as the setup's schedule.
        let command = self.value(&Role::Command);
        let setup = self
            .setup
            .as_mut()
            .ok_or("the model is not initialised yet")?;
        setup.force = Force::Step {
            value: command,
            t0: 0.0,
        };
        Ok(setup)
    }

    /// Model Exchange: ẏ at the instance's state; zero once fallen.
    pub fn derivatives(&mut self) -> Result<[f64; 4], String> {
        if self.fallen.is_some() {
            return Ok([0.0; 4]);
        }
        let (y, command) = (self.y, self.value(&Role::Command));
        let rates = self.current()?.rates_under(&y, command);
        Ok(rates
            .ok_or("the model has no open-loop planar rates")?
            .into())
    }

    /// Model Exchange: the stop rule's fall margins (forward, backward), whose sign
    /// changes are the falls; constant once fallen.
    pub fn event_indicators(&mut self) -> Result<[f64; 2], String> {
        if self.fallen.is_some() {
            return Ok([-1.0, 1.0]);
        }
        let y = self.y;
        Ok(self.current()?.fall_margins(&y))
    }

    /// Model Exchange, at an event: whether the state is past a fall; then `fallen`
    /// turns true (returned: whether it changed).
    pub fn event_update(&mut self) -> Result<bool, String> {
        if self.fallen.is_some() {
            return Ok(false);
        }
        let [forward, backward] = self.event_indicators()?;
        self.fallen = if forward >= 0.0 {
            Some(EndReason::FellForward)
        } else if backward <= 0.0 {
            Some(EndReason::FellBackward)
        } else {
            None
        };
        if let Some(r) = self.fallen {
            self.notes
                .push(format!("{} at t = {} s", r.name(), self.time));
        }
        Ok(self.fallen.is_some())
    }

    /// Co-Simulation: from `t` (the instance's time) over `h` seconds with dicycle's
    /// integrator, stopping exactly at a fall inside the step.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        if !(h > 0.0 && h.is_finite()) {
            return Err(format!(
                "communicationStepSize = {h}: must be positive and finite"
            ));
        }
        if (t - self.time).abs() > 1e-9 * t.abs().max(1.0) {
            return Err(format!(
                "currentCommunicationPoint = {t} s, but the model is at t = {} s",
                self.time
            ));
        }
        if self.fallen.is_none() {
            let y = self.y;
            let run = self.current()?.advance(&y, h).map_err(|e| e.to_string())?;
            // The mechanical state; a hub drive's run carries its energies after it.
            let end = &run.end.state;
            if end.len() < 4 {
                return Err("a planar run ends on at least 4 states".into());
            }
            self.y = State::<4>::from_column_slice(&end[..4]);
            if matches!(
                run.end.reason,
                EndReason::FellForward | EndReason::FellBackward
            ) {
                self.fallen = Some(run.end.reason);
                let at = t + run.end.t;
                self.notes
                    .push(format!("{} at t = {at} s", run.end.reason.name()));
            }
        }
        self.time = t + h;
        Ok(())
    }
}
