//! The FMI 3.0 C functions (fmi3Functions.h): Model Exchange and Co-Simulation; the
//! getters and setters of the types the FMU has (Float64, Boolean, the enumeration as
//! Int64), and the rest of the header answering `fmi3Error` with a logged reason
//! (Scheduled Execution's instantiation returns null).
#![allow(non_snake_case, non_camel_case_types, clippy::missing_safety_doc)]

use crate::ops;
use crate::{Component, Interface, Status, slice, slice_mut, text, with};
use dicycle::app::fmu::Type;
use dicycle::output::fmu::Fmi;
use std::ffi::{c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

pub type fmi3Instance = *mut c_void;
pub type fmi3Status = c_int;
type LogMessage = unsafe extern "C" fn(*mut c_void, fmi3Status, *const c_char, *const c_char);

unsafe fn run(
    c: fmi3Instance,
    work: impl FnOnce(&mut Component) -> Result<Status, String>,
) -> fmi3Status {
    // SAFETY: `c` is null or ours (the importer's contract).
    unsafe { with(c, work) as fmi3Status }
}

fn c_text(s: &str) -> std::ffi::CString {
    std::ffi::CString::new(s.replace('\0', "")).unwrap_or_default()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

unsafe fn instantiate(
    name: *const c_char,
    token: *const c_char,
    resources: *const c_char,
    logging: bool,
    env: *mut c_void,
    logger: Option<LogMessage>,
    interface: Interface,
) -> fmi3Instance {
    let made = catch_unwind(AssertUnwindSafe(|| {
        let env = env as usize;
        let log: crate::Log = Box::new(move |status, category, msg| {
            if let Some(l) = logger {
                let (cat, m) = (c_text(category), c_text(msg));
                // SAFETY: the importer's logger, with C strings that live for the call.
                unsafe {
                    l(
                        env as *mut c_void,
                        status as fmi3Status,
                        cat.as_ptr(),
                        m.as_ptr(),
                    )
                };
            }
        });
        // SAFETY: NUL-terminated strings or null.
        let (_, token, dir) = unsafe { (text(name), text(token), text(resources)) };
        let Some(dir) = dir else {
            log(
                Status::Error,
                "logStatusError",
                "resourcePath is null: the FMU needs its resources/",
            );
            return None;
        };
        let say = |e: &str| {
            if let Some(l) = logger {
                let (cat, m) = (c_text("logStatusError"), c_text(e));
                // SAFETY: as above.
                unsafe {
                    l(
                        env as *mut c_void,
                        Status::Error as fmi3Status,
                        cat.as_ptr(),
                        m.as_ptr(),
                    )
                };
            }
        };
        let dir = crate::path_of_uri(dir)?;
        match Component::new(
            Fmi::Three,
            dir,
            token.unwrap_or(""),
            interface,
            log,
            logging,
        ) {
            Ok(c) => Some(Box::into_raw(Box::new(c)) as fmi3Instance),
            Err(e) => {
                say(&e);
                None
            }
        }
    }));
    made.ok().flatten().unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instanceName: *const c_char,
    instantiationToken: *const c_char,
    resourcePath: *const c_char,
    _visible: bool,
    loggingOn: bool,
    instanceEnvironment: *mut c_void,
    logMessage: Option<LogMessage>,
) -> fmi3Instance {
    let i = Interface::ModelExchange;
    unsafe {
        instantiate(
            instanceName,
            instantiationToken,
            resourcePath,
            loggingOn,
            instanceEnvironment,
            logMessage,
            i,
        )
    }
}

/// Event mode and early return are not offered (the model description does not
/// declare them): asked for, the instance is still made, without them.
///
/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instanceName: *const c_char,
    instantiationToken: *const c_char,
    resourcePath: *const c_char,
    _visible: bool,
    loggingOn: bool,
    _eventModeUsed: bool,
    _earlyReturnAllowed: bool,
    _requiredIntermediateVariables: *const u32,
    _nRequiredIntermediateVariables: usize,
    instanceEnvironment: *mut c_void,
    logMessage: Option<LogMessage>,
    _intermediateUpdate: *const c_void,
) -> fmi3Instance {
    let i = Interface::CoSimulation;
    unsafe {
        instantiate(
            instanceName,
            instantiationToken,
            resourcePath,
            loggingOn,
            instanceEnvironment,
            logMessage,
            i,
        )
    }
}

/// Scheduled Execution is not offered.
#[unsafe(no_mangle)]
pub extern "C" fn fmi3InstantiateScheduledExecution(
    _: *const c_char,
    _: *const c_char,
    _: *const c_char,
    _: bool,
    _: bool,
    _: *mut c_void,
    _: *const c_void,
    _: *const c_void,
    _: *const c_void,
    _: *const c_void,
) -> fmi3Instance {
    std::ptr::null_mut()
}

/// # Safety
/// `c` is null or an instance of ours, not used after this.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) {
    if !c.is_null() {
        // SAFETY: made by Box::into_raw in instantiate.
        let _ = catch_unwind(AssertUnwindSafe(|| {
            drop(unsafe { Box::from_raw(c as *mut Component) })
        }));
    }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    c: fmi3Instance,
    loggingOn: bool,
    _n: usize,
    _cats: *const *const c_char,
) -> fmi3Status {
    unsafe { run(c, |c| ops::set_logging(c, loggingOn)) }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    c: fmi3Instance,
    _toleranceDefined: bool,
    _tolerance: f64,
    startTime: f64,
    _stopTimeDefined: bool,
    _stopTime: f64,
) -> fmi3Status {
    unsafe { run(c, |c| ops::set_time(c, startTime)) }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status {
    unsafe { run(c, ops::exit_initialization) }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterEventMode(c: fmi3Instance) -> fmi3Status {
    unsafe { run(c, |c| ops::event_mode(c, true)) }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Terminate(c: fmi3Instance) -> fmi3Status {
    unsafe { run(c, |_| Ok(Status::Ok)) }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Reset(c: fmi3Instance) -> fmi3Status {
    unsafe { run(c, ops::reset) }
}

/// FMI 3's `time`: the value reference after the table's.
fn time_vr(c: &Component) -> u32 {
    c.inst.fmu.variables.len() as u32
}

/// Gets (`out`) or sets (`values`) `n` values of `ty` through the conversions.
unsafe fn access<T: Copy>(
    c: fmi3Instance,
    vr: *const u32,
    n: usize,
    nv: usize,
    ty: Type,
    out: Option<(*mut T, &dyn Fn(f64) -> T)>,
    values: Option<(*const T, &dyn Fn(T) -> f64)>,
) -> fmi3Status {
    unsafe {
        run(c, |c| {
            if nv != n {
                return Err(format!("nValues = {nv} for {n} scalar value references"));
            }
            let vr = slice(vr, n).ok_or("valueReferences is null")?;
            if let Some((p, conv)) = out {
                let out = slice_mut(p, n).ok_or("values is null")?;
                for (r, o) in vr.iter().zip(out.iter_mut()) {
                    *o = conv(match *r == time_vr(c) && ty == Type::Real {
                        true => c.inst.time(),
                        false => c.inst.get(*r, ty)?,
                    });
                }
            }
            if let Some((p, conv)) = values {
                let values = slice(p, n).ok_or("values is null")?;
                for (r, v) in vr.iter().zip(values) {
                    if *r == time_vr(c) {
                        return Err(
                            "time is the independent variable: set it with fmi3SetTime".into()
                        );
                    }
                    c.inst.set(*r, ty, conv(*v))?;
                }
            }
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFloat64(
    c: fmi3Instance,
    vr: *const u32,
    n: usize,
    v: *mut f64,
    nv: usize,
) -> fmi3Status {
    unsafe { access(c, vr, n, nv, Type::Real, Some((v, &|x| x)), None) }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFloat64(
    c: fmi3Instance,
    vr: *const u32,
    n: usize,
    v: *const f64,
    nv: usize,
) -> fmi3Status {
    unsafe { access(c, vr, n, nv, Type::Real, None, Some((v, &|x| x))) }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetBoolean(
    c: fmi3Instance,
    vr: *const u32,
    n: usize,
    v: *mut bool,
    nv: usize,
) -> fmi3Status {
    unsafe { access(c, vr, n, nv, Type::Boolean, Some((v, &|x| x != 0.0)), None) }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetBoolean(
    c: fmi3Instance,
    vr: *const u32,
    n: usize,
    v: *const bool,
    nv: usize,
) -> fmi3Status {
    unsafe {
        access(
            c,
            vr,
            n,
            nv,
            Type::Boolean,
            None,
            Some((v, &|b| f64::from(u8::from(b)))),
        )
    }
}

/// The enumeration (`stop.rule`) is read as an Int64.
///
/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetInt64(
    c: fmi3Instance,
    vr: *const u32,
    n: usize,
    v: *mut i64,
    nv: usize,
) -> fmi3Status {
    unsafe {
        access(
            c,
            vr,
            n,
            nv,
            Type::Enumeration,
            Some((v, &|x| x as i64)),
            None,
        )
    }
}

/// # Safety
/// As FMI 3.0 defines it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetInt64(
    c: fmi3Instance,
    vr: *const u32,
    n: usize,
    v: *const i64,
    nv: usize,
) -> fmi3Status {
    unsafe {
        access(
            c,
            vr,
            n,
            nv,
            Type::Enumeration,
            None,
            Some((v, &|x| x as f64)),
        )
    }
}

pub use crate::fmi3me::*;
