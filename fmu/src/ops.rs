//! What the FMI 2.0 and 3.0 functions share: each operation takes the component and the
//! call's arguments, checks the state machine and does the work; the version's C
//! function only converts types.

use crate::{Component, Interface, Status};
use dicycle::app::fmu::Phase;

/// The number of continuous states and of event indicators.
pub const STATES: usize = 4;
pub const INDICATORS: usize = 2;

pub type Done = Result<Status, String>;

/// Past initialisation: most calls need it.
pub fn running(c: &Component) -> Result<(), String> {
    match c.inst.phase() {
        Phase::Running => Ok(()),
        Phase::Setup => Err("the instance is not initialised yet (ExitInitializationMode)".into()),
    }
}

/// An initialised Model Exchange instance.
pub fn me(c: &Component) -> Result<(), String> {
    running(c)?;
    match c.interface {
        Interface::ModelExchange => Ok(()),
        Interface::CoSimulation => {
            Err("a Model Exchange function on a Co-Simulation instance".into())
        }
    }
}

fn count(n: usize, want: usize, what: &str) -> Result<(), String> {
    match n == want {
        true => Ok(()),
        false => Err(format!("{what}: n = {n}, the FMU has {want}")),
    }
}

/// The start time (SetupExperiment, EnterInitializationMode) or Model Exchange's time.
pub fn set_time(c: &mut Component, t: f64) -> Done {
    if !t.is_finite() {
        return Err(format!("time = {t}: must be finite"));
    }
    c.inst.set_time(t);
    Ok(Status::Ok)
}

/// Ends initialisation; Model Exchange goes on in event mode.
pub fn exit_initialization(c: &mut Component) -> Done {
    c.inst.initialize().map_err(|e| e.to_string())?;
    c.in_event_mode = c.interface == Interface::ModelExchange;
    Ok(Status::Ok)
}

pub fn reset(c: &mut Component) -> Done {
    c.inst.reset();
    c.in_event_mode = false;
    Ok(Status::Ok)
}

pub fn set_logging(c: &mut Component, on: bool) -> Done {
    c.logging = on;
    Ok(Status::Ok)
}

/// EnterEventMode (true), EnterContinuousTimeMode (false).
pub fn event_mode(c: &mut Component, on: bool) -> Done {
    me(c)?;
    c.in_event_mode = on;
    Ok(Status::Ok)
}

/// NewDiscreteStates, UpdateDiscreteStates: the fall is the only event and is settled
/// in one pass; the state holds.
pub fn update(c: &mut Component) -> Done {
    me(c)?;
    c.inst.event_update()?;
    Ok(Status::Ok)
}

/// CompletedIntegratorStep: whether to enter event mode, where a solver without
/// zero-crossing detection stepped past a fall.
pub fn completed_step(c: &mut Component) -> Result<bool, String> {
    me(c)?;
    let [forward, backward] = c.inst.event_indicators()?;
    Ok(c.inst.fallen().is_none() && (forward >= 0.0 || backward <= 0.0))
}

pub fn set_states(c: &mut Component, x: Option<&[f64]>, n: usize) -> Done {
    me(c)?;
    count(n, STATES, "SetContinuousStates")?;
    let x = x.ok_or("x is null")?;
    c.inst.set_states(&[x[0], x[1], x[2], x[3]])?;
    Ok(Status::Ok)
}

/// The vectors Model Exchange reads.
#[derive(Debug, Clone, Copy)]
pub enum Vector {
    Derivatives,
    Indicators,
    States,
    /// Position in m, speed in m/s, pitch in rad, pitch rate in rad/s: all of order one.
    Nominals,
}

pub fn vector(c: &mut Component, out: Option<&mut [f64]>, n: usize, which: Vector) -> Done {
    me(c)?;
    let what = format!("{which:?}");
    let want = match which {
        Vector::Indicators => INDICATORS,
        _ => STATES,
    };
    count(n, want, &what)?;
    let out = out.ok_or_else(|| format!("{what}: the array is null"))?;
    let values = match which {
        Vector::Derivatives => c.inst.derivatives()?.to_vec(),
        Vector::Indicators => c.inst.event_indicators()?.to_vec(),
        Vector::States => c.inst.states().to_vec(),
        Vector::Nominals => vec![1.0; STATES],
    };
    out.copy_from_slice(&values);
    Ok(Status::Ok)
}

/// Co-Simulation: one communication step with dicycle's integrator, exact at a fall.
pub fn do_step(c: &mut Component, t: f64, h: f64) -> Done {
    running(c)?;
    if c.interface != Interface::CoSimulation {
        return Err("DoStep on a Model Exchange instance".into());
    }
    c.inst.do_step(t, h)?;
    Ok(Status::Ok)
}
