//! FMI 2.0 Model Exchange (states, derivatives, event indicators, event mode) and
//! Co-Simulation (fmi2DoStep) functions.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use crate::fmi2::{fmi2Boolean, fmi2Component, fmi2EventInfo, fmi2Status, running};
use crate::{Component, Interface, Status, slice, slice_mut};

/// The number of continuous states and of event indicators.
pub const STATES: usize = 4;
pub const INDICATORS: usize = 2;

unsafe fn run(
    c: fmi2Component,
    work: impl FnOnce(&mut Component) -> Result<Status, String>,
) -> fmi2Status {
    // SAFETY: `c` is null or ours (the importer's contract).
    unsafe { crate::with(c, work) as fmi2Status }
}

fn me(c: &Component) -> Result<(), String> {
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

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
    unsafe {
        run(c, |c| {
            me(c)?;
            c.in_event_mode = true;
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2NewDiscreteStates(
    c: fmi2Component,
    info: *mut fmi2EventInfo,
) -> fmi2Status {
    unsafe {
        run(c, |c| {
            me(c)?;
            let info = info.as_mut().ok_or("fmi2EventInfo is null")?;
            c.inst.event_update()?;
            // The fall is the only event and is settled in one pass; the state holds.
            info.newDiscreteStatesNeeded = 0;
            info.terminateSimulation = 0;
            info.nominalsOfContinuousStatesChanged = 0;
            info.valuesOfContinuousStatesChanged = 0;
            info.nextEventTimeDefined = 0;
            info.nextEventTime = 0.0;
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
    unsafe {
        run(c, |c| {
            me(c)?;
            c.in_event_mode = false;
            Ok(Status::Ok)
        })
    }
}

/// Asks for event mode where the step went past a fall that the importer's solver
/// did not locate (a solver without zero-crossing detection).
///
/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: fmi2Component,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
    enterEventMode: *mut fmi2Boolean,
    terminateSimulation: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        run(c, |c| {
            me(c)?;
            let (Some(e), Some(t)) = (enterEventMode.as_mut(), terminateSimulation.as_mut()) else {
                return Err("enterEventMode or terminateSimulation is null".into());
            };
            let [forward, backward] = c.inst.event_indicators()?;
            *e =
                fmi2Boolean::from(c.inst.fallen().is_none() && (forward >= 0.0 || backward <= 0.0));
            *t = 0;
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, time: f64) -> fmi2Status {
    unsafe {
        run(c, |c| {
            if !time.is_finite() {
                return Err(format!("time = {time}: must be finite"));
            }
            c.inst.set_time(time);
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetContinuousStates(
    c: fmi2Component,
    x: *const f64,
    n: usize,
) -> fmi2Status {
    unsafe {
        run(c, |c| {
            me(c)?;
            count(n, STATES, "fmi2SetContinuousStates")?;
            let x = slice(x, n).ok_or("x is null")?;
            c.inst.set_states(&[x[0], x[1], x[2], x[3]])?;
            Ok(Status::Ok)
        })
    }
}

/// Fills `out` (n of `want`) with `values`.
unsafe fn fill(
    c: fmi2Component,
    out: *mut f64,
    n: usize,
    want: usize,
    what: &'static str,
    values: impl FnOnce(&mut Component) -> Result<Vec<f64>, String>,
) -> fmi2Status {
    unsafe {
        run(c, |c| {
            me(c)?;
            count(n, want, what)?;
            let out = slice_mut(out, n).ok_or_else(|| format!("{what}: the array is null"))?;
            out.copy_from_slice(&values(c)?);
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDerivatives(c: fmi2Component, d: *mut f64, n: usize) -> fmi2Status {
    unsafe {
        fill(c, d, n, STATES, "fmi2GetDerivatives", |c| {
            Ok(c.inst.derivatives()?.to_vec())
        })
    }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetEventIndicators(
    c: fmi2Component,
    z: *mut f64,
    n: usize,
) -> fmi2Status {
    unsafe {
        fill(c, z, n, INDICATORS, "fmi2GetEventIndicators", |c| {
            Ok(c.inst.event_indicators()?.to_vec())
        })
    }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetContinuousStates(
    c: fmi2Component,
    x: *mut f64,
    n: usize,
) -> fmi2Status {
    unsafe {
        fill(c, x, n, STATES, "fmi2GetContinuousStates", |c| {
            Ok(c.inst.states().to_vec())
        })
    }
}

/// Position in m, speed in m/s, pitch in rad, pitch rate in rad/s: all of order one.
///
/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
    c: fmi2Component,
    x: *mut f64,
    n: usize,
) -> fmi2Status {
    unsafe {
        fill(c, x, n, STATES, "fmi2GetNominalsOfContinuousStates", |_| {
            Ok(vec![1.0; STATES])
        })
    }
}

/// Co-Simulation: one communication step with dicycle's integrator, exact at a fall.
///
/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: f64,
    communicationStepSize: f64,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    unsafe {
        run(c, |c| {
            running(c)?;
            if c.interface != Interface::CoSimulation {
                return Err("fmi2DoStep on a Model Exchange instance".into());
            }
            c.inst
                .do_step(currentCommunicationPoint, communicationStepSize)?;
            Ok(Status::Ok)
        })
    }
}
