//! FMI 3.0 Model Exchange and Co-Simulation proper, over [`crate::ops`], and the
//! header's functions of capabilities the FMU does not declare.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use crate::fmi3::{fmi3Instance, fmi3Status};
use crate::ops::{self, INDICATORS, STATES, Vector};
use crate::{Component, Status, slice, slice_mut, with};
use std::ffi::c_void;

unsafe fn run(c: fmi3Instance, work: impl FnOnce(&mut Component) -> ops::Done) -> fmi3Status {
    // SAFETY: `c` is null or ours (the importer's contract).
    unsafe { with(c, work) as fmi3Status }
}

/// Writes `v` through `p` where it is not null.
unsafe fn put<T>(p: *mut T, v: T) {
    // SAFETY: the caller's pointer, null or writable.
    if let Some(r) = unsafe { p.as_mut() } {
        *r = v;
    }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    c: fmi3Instance,
    discreteStatesNeedUpdate: *mut bool,
    terminateSimulation: *mut bool,
    nominalsChanged: *mut bool,
    valuesChanged: *mut bool,
    nextEventTimeDefined: *mut bool,
    nextEventTime: *mut f64,
) -> fmi3Status {
    unsafe {
        run(c, |c| {
            let status = ops::update(c)?;
            for p in [
                discreteStatesNeedUpdate,
                terminateSimulation,
                nominalsChanged,
                valuesChanged,
                nextEventTimeDefined,
            ] {
                put(p, false);
            }
            put(nextEventTime, 0.0);
            Ok(status)
        })
    }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: fmi3Instance) -> fmi3Status {
    unsafe { run(c, |c| ops::event_mode(c, false)) }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    c: fmi3Instance,
    _noSet: bool,
    enterEventMode: *mut bool,
    terminateSimulation: *mut bool,
) -> fmi3Status {
    unsafe {
        run(c, |c| {
            put(enterEventMode, ops::completed_step(c)?);
            put(terminateSimulation, false);
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetTime(c: fmi3Instance, time: f64) -> fmi3Status {
    unsafe { run(c, |c| ops::set_time(c, time)) }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetContinuousStates(
    c: fmi3Instance,
    x: *const f64,
    n: usize,
) -> fmi3Status {
    unsafe { run(c, |c| ops::set_states(c, slice(x, n), n)) }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
    c: fmi3Instance,
    d: *mut f64,
    n: usize,
) -> fmi3Status {
    unsafe {
        run(c, |c| {
            ops::vector(c, slice_mut(d, n), n, Vector::Derivatives)
        })
    }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetEventIndicators(
    c: fmi3Instance,
    z: *mut f64,
    n: usize,
) -> fmi3Status {
    unsafe {
        run(c, |c| {
            ops::vector(c, slice_mut(z, n), n, Vector::Indicators)
        })
    }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetContinuousStates(
    c: fmi3Instance,
    x: *mut f64,
    n: usize,
) -> fmi3Status {
    unsafe { run(c, |c| ops::vector(c, slice_mut(x, n), n, Vector::States)) }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
    c: fmi3Instance,
    x: *mut f64,
    n: usize,
) -> fmi3Status {
    unsafe { run(c, |c| ops::vector(c, slice_mut(x, n), n, Vector::Nominals)) }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
    c: fmi3Instance,
    n: *mut usize,
) -> fmi3Status {
    unsafe {
        run(c, |_| {
            put(n, INDICATORS);
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
    c: fmi3Instance,
    n: *mut usize,
) -> fmi3Status {
    unsafe {
        run(c, |_| {
            put(n, STATES);
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterStepMode(c: fmi3Instance) -> fmi3Status {
    unsafe { run(c, |_| Ok(Status::Ok)) }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3DoStep(
    c: fmi3Instance,
    currentCommunicationPoint: f64,
    communicationStepSize: f64,
    _noSet: bool,
    eventHandlingNeeded: *mut bool,
    terminateSimulation: *mut bool,
    earlyReturn: *mut bool,
    lastSuccessfulTime: *mut f64,
) -> fmi3Status {
    unsafe {
        run(c, |c| {
            let status = ops::do_step(c, currentCommunicationPoint, communicationStepSize)?;
            for p in [eventHandlingNeeded, terminateSimulation, earlyReturn] {
                put(p, false);
            }
            put(lastSuccessfulTime, c.inst.time());
            Ok(status)
        })
    }
}

/// The functions of what the FMU does not declare: an error, logged.
macro_rules! unsupported {
    ($($name:ident($($ty:ty),*);)*) => {$(
        /// Not supported (the model description does not declare it).
        ///
        /// # Safety
        /// As FMI 3.0 defines it.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: fmi3Instance, $(_: $ty),*) -> fmi3Status {
            unsafe { run(c, |_| Err(concat!(stringify!($name), " is not supported").into())) }
        }
    )*};
}

type Vr = *const u32;
type P = *mut c_void;

// Getters and setters of the types the FMU has none of: (vr, nvr, values, nValues).
unsupported! {
    fmi3GetFloat32(Vr, usize, P, usize);
    fmi3GetInt8(Vr, usize, P, usize);
    fmi3GetUInt8(Vr, usize, P, usize);
    fmi3GetInt16(Vr, usize, P, usize);
    fmi3GetUInt16(Vr, usize, P, usize);
    fmi3GetInt32(Vr, usize, P, usize);
    fmi3GetUInt32(Vr, usize, P, usize);
    fmi3GetUInt64(Vr, usize, P, usize);
    fmi3GetString(Vr, usize, P, usize);
    fmi3GetBinary(Vr, usize, P, P, usize);
    fmi3GetClock(Vr, usize, P);
    fmi3SetFloat32(Vr, usize, P, usize);
    fmi3SetInt8(Vr, usize, P, usize);
    fmi3SetUInt8(Vr, usize, P, usize);
    fmi3SetInt16(Vr, usize, P, usize);
    fmi3SetUInt16(Vr, usize, P, usize);
    fmi3SetInt32(Vr, usize, P, usize);
    fmi3SetUInt32(Vr, usize, P, usize);
    fmi3SetUInt64(Vr, usize, P, usize);
    fmi3SetString(Vr, usize, P, usize);
    fmi3SetBinary(Vr, usize, P, P, usize);
    fmi3SetClock(Vr, usize, P);
}

// Capabilities the model description does not declare.
unsupported! {
    fmi3GetNumberOfVariableDependencies(u32, P);
    fmi3GetVariableDependencies(u32, P, P, P, P, usize);
    fmi3GetFMUState(P);
    fmi3SetFMUState(P);
    fmi3FreeFMUState(P);
    fmi3SerializedFMUStateSize(P, P);
    fmi3SerializeFMUState(P, P, usize);
    fmi3DeserializeFMUState(P, usize, P);
    fmi3GetDirectionalDerivative(Vr, usize, Vr, usize, P, usize, P, usize);
    fmi3GetAdjointDerivative(Vr, usize, Vr, usize, P, usize, P, usize);
    fmi3EnterConfigurationMode();
    fmi3ExitConfigurationMode();
    fmi3GetIntervalDecimal(Vr, usize, P, P);
    fmi3GetIntervalFraction(Vr, usize, P, P, P);
    fmi3GetShiftDecimal(Vr, usize, P);
    fmi3GetShiftFraction(Vr, usize, P, P);
    fmi3SetIntervalDecimal(Vr, usize, P);
    fmi3SetIntervalFraction(Vr, usize, P, P);
    fmi3SetShiftDecimal(Vr, usize, P);
    fmi3SetShiftFraction(Vr, usize, P, P);
    fmi3EvaluateDiscreteStates();
    fmi3GetOutputDerivatives(Vr, usize, P, P, usize);
    fmi3ActivateModelPartition(u32, f64);
}

#[cfg(test)]
mod tests {
    use crate::fmi3::*;
    use dicycle::app::fmu::describe;
    use dicycle::output::fmu::{Fmi, resources, token};

    #[test]
    fn fmi3_null_pointers_and_wrong_tokens_are_errors_not_crashes() {
        let null = std::ptr::null_mut();
        let dir = std::env::temp_dir().join(format!("dicycle-fmu3-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fmu = describe("linear", None, "force").unwrap();
        for (name, text) in resources(&fmu) {
            std::fs::write(dir.join(name), text).unwrap();
        }
        let tok = std::ffi::CString::new(token(&fmu, Fmi::Three)).unwrap();
        let path = std::ffi::CString::new(dir.display().to_string()).unwrap();
        let none = std::ptr::null();
        unsafe {
            assert_eq!(fmi3GetFloat64(null, none, 1, null.cast(), 1), 3);
            assert_eq!(
                fmi3DoStep(
                    null,
                    0.0,
                    0.1,
                    true,
                    null.cast(),
                    null.cast(),
                    null.cast(),
                    null.cast()
                ),
                3
            );
            let two = std::ffi::CString::new(token(&fmu, Fmi::Two)).unwrap();
            let c = fmi3InstantiateModelExchange(
                c"i".as_ptr(),
                two.as_ptr(),
                path.as_ptr(),
                false,
                false,
                null,
                None,
            );
            assert!(c.is_null(), "FMI 2's token");
            let c = fmi3InstantiateModelExchange(
                c"i".as_ptr(),
                tok.as_ptr(),
                path.as_ptr(),
                false,
                false,
                null,
                None,
            );
            assert!(!c.is_null());
            assert_eq!(
                fmi3GetContinuousStateDerivatives(c, null.cast(), 4),
                3,
                "before initialisation"
            );
            assert_eq!(fmi3ExitInitializationMode(c), 0);
            assert_eq!(
                fmi3GetContinuousStateDerivatives(c, null.cast(), 4),
                3,
                "a null array"
            );
            let mut d = [f64::NAN; 4];
            assert_eq!(
                fmi3GetContinuousStateDerivatives(c, d.as_mut_ptr(), 3),
                3,
                "a wrong count"
            );
            assert_eq!(fmi3GetContinuousStateDerivatives(c, d.as_mut_ptr(), 4), 0);
            // Upright at rest under β = 5° and no force: ẋ = θ̇ = 0, the lean accelerates.
            assert_eq!((d[0], d[2]), (0.0, 0.0));
            assert!(d[3] > 0.0, "{d:?}");
            // The time is the variable after the table's.
            let (vr, mut t) = ([fmu.variables.len() as u32], [f64::NAN]);
            assert_eq!(fmi3SetTime(c, 0.25), 0);
            assert_eq!(fmi3GetFloat64(c, vr.as_ptr(), 1, t.as_mut_ptr(), 1), 0);
            assert_eq!(t[0], 0.25);
            fmi3FreeInstance(c);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
