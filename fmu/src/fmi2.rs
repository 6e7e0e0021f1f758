//! The FMI 2.0 C functions (fmi2Functions.h), Model Exchange and Co-Simulation.
//! Types as fmi2TypesPlatform.h defines them for "default": fmi2Boolean is an int.
#![allow(non_snake_case, non_camel_case_types, clippy::missing_safety_doc)]

use crate::ops;
use crate::{Component, Interface, Status, slice, slice_mut, text, with};
use dicycle::app::fmu::Type;
use dicycle::output::fmu::Fmi;
use std::ffi::{c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

pub type fmi2Component = *mut c_void;
pub type fmi2Status = c_int;
pub type fmi2Boolean = c_int;
pub type fmi2ValueReference = u32;

type Logger = unsafe extern "C" fn(
    env: *mut c_void,
    instance: *const c_char,
    status: fmi2Status,
    category: *const c_char,
    message: *const c_char,
    ...
);

#[repr(C)]
pub struct fmi2CallbackFunctions {
    pub logger: Option<Logger>,
    pub allocateMemory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub freeMemory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub stepFinished: Option<unsafe extern "C" fn(*mut c_void, fmi2Status)>,
    pub componentEnvironment: *mut c_void,
}

#[repr(C)]
pub struct fmi2EventInfo {
    pub newDiscreteStatesNeeded: fmi2Boolean,
    pub terminateSimulation: fmi2Boolean,
    pub nominalsOfContinuousStatesChanged: fmi2Boolean,
    pub valuesOfContinuousStatesChanged: fmi2Boolean,
    pub nextEventTimeDefined: fmi2Boolean,
    pub nextEventTime: f64,
}

fn code(s: Status) -> fmi2Status {
    s as fmi2Status
}

/// A C string for the logger: NUL bytes dropped, `%` doubled (the message is a
/// printf format).
fn c_text(s: &str) -> std::ffi::CString {
    let clean: String = s.chars().filter(|c| *c != '\0').collect();
    std::ffi::CString::new(clean.replace('%', "%%")).unwrap_or_default()
}

unsafe fn run(
    c: fmi2Component,
    work: impl FnOnce(&mut Component) -> Result<Status, String>,
) -> fmi2Status {
    // SAFETY: `c` is null or ours (the importer's contract).
    code(unsafe { with(c, work) })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// The arguments as FMI 2.0 defines them.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: *const c_char,
    fmuType: c_int,
    fmuGUID: *const c_char,
    fmuResourceLocation: *const c_char,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let made = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the importer passes a callback struct that outlives the instance.
        let f = unsafe { functions.as_ref() }?;
        let logger = f.logger;
        let env = f.componentEnvironment;
        // SAFETY: NUL-terminated strings or null.
        let name = unsafe { text(instanceName) }
            .unwrap_or("dicycle")
            .to_string();
        let cname = c_text(&name);
        let log: crate::Log = Box::new(move |status, category, msg| {
            if let Some(l) = logger {
                let (cat, m) = (c_text(category), c_text(msg));
                // SAFETY: the importer's logger, with C strings that live for the call.
                unsafe { l(env, cname.as_ptr(), code(status), cat.as_ptr(), m.as_ptr()) };
            }
        });
        let interface = match fmuType {
            0 => Interface::ModelExchange,
            1 => Interface::CoSimulation,
            other => {
                log(
                    Status::Error,
                    "logStatusError",
                    &format!("fmuType {other} is neither 0 (ME) nor 1 (CS)"),
                );
                return None;
            }
        };
        // SAFETY: as above.
        let (token, uri) = unsafe { (text(fmuGUID), text(fmuResourceLocation)) };
        let Some(dir) = uri.and_then(crate::path_of_uri) else {
            log(
                Status::Error,
                "logStatusError",
                &format!("fmuResourceLocation {uri:?} is not a file: URI"),
            );
            return None;
        };
        match Component::new(
            Fmi::Two,
            dir,
            token.unwrap_or(""),
            interface,
            log,
            loggingOn != 0,
        ) {
            Ok(c) => Some(Box::into_raw(Box::new(c)) as fmi2Component),
            Err(e) => {
                // The log moved into the failed component: say it with the logger directly.
                if let Some(l) = logger {
                    let (cat, m, n) = (c_text("logStatusError"), c_text(&e), c_text(&name));
                    // SAFETY: as above.
                    unsafe {
                        l(
                            env,
                            n.as_ptr(),
                            code(Status::Error),
                            cat.as_ptr(),
                            m.as_ptr(),
                        )
                    };
                }
                None
            }
        }
    }));
    made.ok().flatten().unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `c` is null or an instance of ours, not used after this.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    if !c.is_null() {
        // SAFETY: made by Box::into_raw in fmi2Instantiate.
        let _ = catch_unwind(AssertUnwindSafe(|| {
            drop(unsafe { Box::from_raw(c as *mut Component) })
        }));
    }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    _n: usize,
    _categories: *const *const c_char,
) -> fmi2Status {
    unsafe { run(c, |c| ops::set_logging(c, loggingOn != 0)) }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _toleranceDefined: fmi2Boolean,
    _tolerance: f64,
    startTime: f64,
    _stopTimeDefined: fmi2Boolean,
    _stopTime: f64,
) -> fmi2Status {
    unsafe { run(c, |c| ops::set_time(c, startTime)) }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    unsafe { run(c, |_| Ok(Status::Ok)) }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    unsafe { run(c, ops::exit_initialization) }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    unsafe { run(c, |_| Ok(Status::Ok)) }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    unsafe { run(c, ops::reset) }
}

/// Gets `n` values of type `ty` into `out` through `conv`.
unsafe fn get<T>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    out: *mut T,
    ty: Type,
    conv: impl Fn(f64) -> T,
) -> fmi2Status {
    unsafe {
        run(c, |c| {
            let (Some(vr), Some(out)) = (slice(vr, n), slice_mut(out, n)) else {
                return Err("a null array with nvr > 0".into());
            };
            for (r, o) in vr.iter().zip(out.iter_mut()) {
                *o = conv(c.inst.get(*r, ty)?);
            }
            Ok(Status::Ok)
        })
    }
}

/// Sets `n` values of type `ty` from `values` through `conv`.
unsafe fn set<T: Copy>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    values: *const T,
    ty: Type,
    conv: impl Fn(T) -> f64,
) -> fmi2Status {
    unsafe {
        run(c, |c| {
            let (Some(vr), Some(values)) = (slice(vr, n), slice(values, n)) else {
                return Err("a null array with nvr > 0".into());
            };
            for (r, v) in vr.iter().zip(values) {
                c.inst.set(*r, ty, conv(*v))?;
            }
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    v: *mut f64,
) -> fmi2Status {
    unsafe { get(c, vr, n, v, Type::Real, |x| x) }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    v: *mut c_int,
) -> fmi2Status {
    unsafe { get(c, vr, n, v, Type::Enumeration, |x| x as c_int) }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    v: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe { get(c, vr, n, v, Type::Boolean, |x| fmi2Boolean::from(x != 0.0)) }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    _vr: *const u32,
    n: usize,
    _v: *mut *const c_char,
) -> fmi2Status {
    unsafe {
        run(c, |_| {
            if n == 0 {
                Ok(Status::Ok)
            } else {
                Err("the FMU has no String variables".into())
            }
        })
    }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    v: *const f64,
) -> fmi2Status {
    unsafe { set(c, vr, n, v, Type::Real, |x| x) }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    v: *const c_int,
) -> fmi2Status {
    unsafe { set(c, vr, n, v, Type::Enumeration, f64::from) }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    v: *const fmi2Boolean,
) -> fmi2Status {
    unsafe { set(c, vr, n, v, Type::Boolean, |b| f64::from(u8::from(b != 0))) }
}

/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    _vr: *const u32,
    n: usize,
    _v: *const *const c_char,
) -> fmi2Status {
    unsafe {
        run(c, |_| {
            if n == 0 {
                Ok(Status::Ok)
            } else {
                Err("the FMU has no String variables".into())
            }
        })
    }
}

/// The functions of capabilities the FMU does not declare: an error, logged.
macro_rules! unsupported {
    ($($name:ident($($arg:ident: $ty:ty),*);)*) => {$(
        /// Not supported (the model description does not declare it).
        ///
        /// # Safety
        /// As FMI 2.0 defines it.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: fmi2Component, $(_: $ty),*) -> fmi2Status {
            unsafe { run(c, |_| Err(concat!(stringify!($name), " is not supported").into())) }
        }
    )*};
}

unsupported! {
    fmi2GetFMUstate(s: *mut *mut c_void);
    fmi2SetFMUstate(s: *mut c_void);
    fmi2FreeFMUstate(s: *mut *mut c_void);
    fmi2SerializedFMUstateSize(s: *mut c_void, n: *mut usize);
    fmi2SerializeFMUstate(s: *mut c_void, b: *mut c_char, n: usize);
    fmi2DeSerializeFMUstate(b: *const c_char, n: usize, s: *mut *mut c_void);
    fmi2GetDirectionalDerivative(a: *const u32, na: usize, b: *const u32, nb: usize, dv: *const f64, dz: *mut f64);
    fmi2SetRealInputDerivatives(vr: *const u32, n: usize, order: *const c_int, v: *const f64);
    fmi2GetRealOutputDerivatives(vr: *const u32, n: usize, order: *const c_int, v: *mut f64);
    fmi2CancelStep();
    fmi2GetStatus(k: c_int, v: *mut c_int);
    fmi2GetRealStatus(k: c_int, v: *mut f64);
    fmi2GetIntegerStatus(k: c_int, v: *mut c_int);
    fmi2GetStringStatus(k: c_int, v: *mut *const c_char);
}

/// `fmi2Terminated` (2) is true once the rider has fallen: the run has ended (the
/// state holds). Other kinds: an error.
///
/// # Safety
/// As FMI 2.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        run(c, |c| {
            let Some(v) = value.as_mut() else {
                return Err("value is null".into());
            };
            match kind {
                2 => {
                    *v = fmi2Boolean::from(c.inst.fallen().is_some());
                    Ok(Status::Ok)
                }
                _ => Err(format!(
                    "fmi2GetBooleanStatus: status kind {kind} is not supported"
                )),
            }
        })
    }
}

// Model Exchange and Co-Simulation proper: fmi2me.rs.
pub use crate::fmi2me::*;

#[cfg(test)]
mod tests {
    use super::*;
    use dicycle::app::fmu::describe;
    use dicycle::output::fmu::{resources, token};

    /// A resources/ folder of the nonlinear FMU and its token.
    fn unpacked(tag: &str) -> (std::path::PathBuf, std::ffi::CString) {
        let dir = std::env::temp_dir().join(format!("dicycle-fmu-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fmu = describe("nonlinear", None, "force").unwrap();
        for (name, text) in resources(&fmu) {
            std::fs::write(dir.join(name), text).unwrap();
        }
        (dir, std::ffi::CString::new(token(&fmu, Fmi::Two)).unwrap())
    }

    fn callbacks() -> fmi2CallbackFunctions {
        fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        }
    }

    #[test]
    fn null_pointers_and_wrong_tokens_are_errors_not_crashes() {
        let null = std::ptr::null_mut();
        unsafe {
            assert_eq!(
                fmi2GetReal(null, std::ptr::null(), 1, std::ptr::null_mut()),
                3
            );
            assert_eq!(fmi2DoStep(null, 0.0, 0.1, 1), 3);
            fmi2FreeInstance(null);
            let (dir, guid) = unpacked("null");
            let uri = std::ffi::CString::new(format!("file://{}", dir.display())).unwrap();
            let f = callbacks();
            let c = fmi2Instantiate(
                c"i".as_ptr(),
                1,
                guid.as_ptr(),
                uri.as_ptr(),
                std::ptr::null(),
                0,
                0,
            );
            assert!(c.is_null(), "no callbacks");
            let c = fmi2Instantiate(c"i".as_ptr(), 1, c"{0}".as_ptr(), uri.as_ptr(), &f, 0, 0);
            assert!(c.is_null(), "a wrong token");
            let c = fmi2Instantiate(c"i".as_ptr(), 7, guid.as_ptr(), uri.as_ptr(), &f, 0, 0);
            assert!(c.is_null(), "an unknown fmuType");
            let c = fmi2Instantiate(c"i".as_ptr(), 1, guid.as_ptr(), uri.as_ptr(), &f, 0, 1);
            assert!(!c.is_null());
            // A null array, a step before initialisation, an unknown value reference.
            assert_eq!(fmi2SetReal(c, std::ptr::null(), 1, std::ptr::null()), 3);
            assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), 3);
            let (vr, v) = ([10_000u32], [1.0]);
            assert_eq!(fmi2SetReal(c, vr.as_ptr(), 1, v.as_ptr()), 3);
            assert_eq!(fmi2ExitInitializationMode(c), 0);
            // A Model Exchange call on a Co-Simulation instance.
            let mut d = [0.0; 4];
            assert_eq!(fmi2GetDerivatives(c, d.as_mut_ptr(), 4), 3);
            assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), 0);
            // Still usable after the errors: the default β = 5° tips the upright rider.
            let (vr, mut out) = ([2u32], [f64::NAN]);
            assert_eq!(fmi2GetReal(c, vr.as_ptr(), 1, out.as_mut_ptr()), 0);
            assert!(out[0].is_finite() && out[0] != 0.0, "theta = {}", out[0]);
            fmi2FreeInstance(c);
            let _ = std::fs::remove_dir_all(&dir);
        }
    }
}
