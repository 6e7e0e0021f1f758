//! FMI 2.0 Model Exchange (states, derivatives, event indicators, event mode) and
//! Co-Simulation (fmi2DoStep) functions, over [`crate::ops`].
#![allow(non_snake_case, clippy::missing_safety_doc)]

use crate::fmi2::{fmi2Boolean, fmi2Component, fmi2EventInfo, fmi2Status};
use crate::ops::{self, Vector};
use crate::{Component, Status, slice, slice_mut};

unsafe fn run(c: fmi2Component, work: impl FnOnce(&mut Component) -> ops::Done) -> fmi2Status {
    // SAFETY: `c` is null or ours (the importer's contract).
    unsafe { crate::with(c, work) as fmi2Status }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
    unsafe { run(c, |c| ops::event_mode(c, true)) }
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
            let info = info.as_mut().ok_or("fmi2EventInfo is null")?;
            let status = ops::update(c)?;
            *info = fmi2EventInfo {
                newDiscreteStatesNeeded: 0,
                terminateSimulation: 0,
                nominalsOfContinuousStatesChanged: 0,
                valuesOfContinuousStatesChanged: 0,
                nextEventTimeDefined: 0,
                nextEventTime: 0.0,
            };
            Ok(status)
        })
    }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
    unsafe { run(c, |c| ops::event_mode(c, false)) }
}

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
            let (Some(e), Some(t)) = (enterEventMode.as_mut(), terminateSimulation.as_mut()) else {
                return Err("enterEventMode or terminateSimulation is null".into());
            };
            *e = fmi2Boolean::from(ops::completed_step(c)?);
            *t = 0;
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, time: f64) -> fmi2Status {
    unsafe { run(c, |c| ops::set_time(c, time)) }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetContinuousStates(
    c: fmi2Component,
    x: *const f64,
    n: usize,
) -> fmi2Status {
    unsafe { run(c, |c| ops::set_states(c, slice(x, n), n)) }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDerivatives(c: fmi2Component, d: *mut f64, n: usize) -> fmi2Status {
    unsafe {
        run(c, |c| {
            ops::vector(c, slice_mut(d, n), n, Vector::Derivatives)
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
        run(c, |c| {
            ops::vector(c, slice_mut(z, n), n, Vector::Indicators)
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
    unsafe { run(c, |c| ops::vector(c, slice_mut(x, n), n, Vector::States)) }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
    c: fmi2Component,
    x: *mut f64,
    n: usize,
) -> fmi2Status {
    unsafe { run(c, |c| ops::vector(c, slice_mut(x, n), n, Vector::Nominals)) }
}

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
            ops::do_step(c, currentCommunicationPoint, communicationStepSize)
        })
    }
}
