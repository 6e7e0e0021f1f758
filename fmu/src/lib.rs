//! The binary inside dicycle's FMUs: the FMI 2.0 ([`fmi2`]) and FMI 3.0 ([`fmi3`]) C
//! functions, Model Exchange and Co-Simulation, over `dicycle::app::fmu::Instance`
//! (docs/fmu.md). Nothing of the model is here: an instance reads the FMU's
//! resources/ (the scenario and component file `dicycle export-fmu` put there),
//! checks that the token the importer passes is the one this build computes for them,
//! and forwards every call.
//!
//! It never takes the host down: every entry point checks its pointers, runs its work
//! under `catch_unwind` and answers a panic with an error status (the instance then
//! refuses further work), and reports through the importer's logger.

pub mod fmi2;
mod fmi2me;
pub mod fmi3;
mod fmi3me;
mod ops;

use dicycle::app::fmu::{Fmu, Instance};
use dicycle::output::fmu::{Fmi, token};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

/// What an entry point reports, in the order of FMI's status codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
}

/// The interface an instance was made for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
}

/// Sends a message to the importer: (status, category, message).
pub type Log = Box<dyn Fn(Status, &str, &str)>;

/// One instance as the C side holds it.
pub struct Component {
    pub inst: Instance,
    pub interface: Interface,
    log: Log,
    /// `loggingOn`: whether notes (not errors) go to the logger.
    pub logging: bool,
    /// A panic happened inside: the instance's state is not to be trusted.
    broken: bool,
    /// Model Exchange: in event mode (FMI 3 asks for event updates there too).
    pub in_event_mode: bool,
}

impl Component {
    /// An instance of the FMU whose resources/ folder is `resources`, for the
    /// importer's `token`. Errors say why (they go to the logger).
    pub fn new(
        fmi: Fmi,
        resources: PathBuf,
        given_token: &str,
        interface: Interface,
        log: Log,
        logging: bool,
    ) -> Result<Component, String> {
        let fmu = Fmu::load(&resources).map_err(|e| format!("resources/: {e}"))?;
        let ours = token(&fmu, fmi);
        if given_token != ours {
            return Err(format!(
                "the token {given_token:?} is not this build's {ours:?} for resources/ \
                 (the FMU was exported with another version of dicycle: export it again)"
            ));
        }
        Ok(Component {
            inst: Instance::new(fmu, resources),
            interface,
            log,
            logging,
            broken: false,
            in_event_mode: false,
        })
    }

    /// Sends the instance's notes to the logger, if logging is on.
    fn flush_notes(&mut self) {
        for n in self.inst.take_notes() {
            if self.logging {
                (self.log)(Status::Ok, "logEvents", &n);
            }
        }
    }

    pub fn error(&self, msg: &str) {
        (self.log)(Status::Error, "logStatusError", msg);
    }
}

/// Runs `work` on the component behind `ptr`: null pointers, a broken instance, an
/// error (logged) and a panic (logged, the instance marked broken) become `Error`.
///
/// # Safety
/// `ptr` is null or a pointer that this library's instantiate function returned and
/// that has not been freed.
pub unsafe fn with(
    ptr: *mut std::ffi::c_void,
    work: impl FnOnce(&mut Component) -> Result<Status, String>,
) -> Status {
    if ptr.is_null() {
        return Status::Error;
    }
    // SAFETY: the caller's contract: a live component of ours.
    let c = unsafe { &mut *(ptr as *mut Component) };
    if c.broken {
        c.error("the instance failed earlier; free it and instantiate again");
        return Status::Error;
    }
    let out = catch_unwind(AssertUnwindSafe(|| work(c)));
    let status = match out {
        Ok(Ok(s)) => s,
        Ok(Err(msg)) => {
            c.error(&msg);
            Status::Error
        }
        Err(panic) => {
            c.broken = true;
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic".into());
            c.error(&format!("internal error (please report it): {what}"));
            Status::Error
        }
    };
    // A panic while logging is the host's callback's; catch it too.
    let _ = catch_unwind(AssertUnwindSafe(|| c.flush_notes()));
    status
}

/// Reads `n` entries from a C array, or None for a null pointer with n > 0.
///
/// # Safety
/// `ptr` points to `n` values where it is not null.
pub unsafe fn slice<'a, T>(ptr: *const T, n: usize) -> Option<&'a [T]> {
    match (ptr.is_null(), n) {
        (_, 0) => Some(&[]),
        (true, _) => None,
        // SAFETY: the caller's contract.
        (false, _) => Some(unsafe { std::slice::from_raw_parts(ptr, n) }),
    }
}

/// A writable C array of `n` entries, or None for a null pointer with n > 0.
///
/// # Safety
/// `ptr` points to `n` writable values where it is not null.
pub unsafe fn slice_mut<'a, T>(ptr: *mut T, n: usize) -> Option<&'a mut [T]> {
    match (ptr.is_null(), n) {
        (_, 0) => Some(&mut []),
        (true, _) => None,
        // SAFETY: the caller's contract.
        (false, _) => Some(unsafe { std::slice::from_raw_parts_mut(ptr, n) }),
    }
}

/// A C string, or None for null or bytes that are not UTF-8.
///
/// # Safety
/// `ptr` is null or a NUL-terminated string.
pub unsafe fn text<'a>(ptr: *const std::ffi::c_char) -> Option<&'a str> {
    if ptr.is_null() {
        return None;
    }
    // SAFETY: the caller's contract.
    unsafe { std::ffi::CStr::from_ptr(ptr) }.to_str().ok()
}

/// The folder of a `file:` URI (FMI 2's fmuResourceLocation): `file:///a/b`,
/// `file://localhost/a/b`, `file:/a/b`, with %XX escapes; a plain path as it is.
pub fn path_of_uri(uri: &str) -> Option<PathBuf> {
    let rest = match uri.strip_prefix("file:") {
        None => return Some(PathBuf::from(uri)),
        Some(r) => r,
    };
    let path = if let Some(r) = rest.strip_prefix("//") {
        let slash = r.find('/')?;
        let host = &r[..slash];
        if !(host.is_empty() || host == "localhost") {
            return None;
        }
        &r[slash..]
    } else {
        rest
    };
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes.get(i + 1..i + 3)?;
            if !hex.iter().all(u8::is_ascii_hexdigit) {
                return None;
            }
            out.push(u8::from_str_radix(std::str::from_utf8(hex).ok()?, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Some(PathBuf::from(String::from_utf8(out).ok()?))
}

#[cfg(test)]
mod tests {
    use super::path_of_uri;

    #[test]
    fn resource_uris_become_paths() {
        let p = |s: &str| path_of_uri(s).map(|p| p.display().to_string());
        assert_eq!(
            p("file:///tmp/a%20b/resources").as_deref(),
            Some("/tmp/a b/resources")
        );
        assert_eq!(p("file://localhost/tmp/r/").as_deref(), Some("/tmp/r/"));
        assert_eq!(p("file:/tmp/r").as_deref(), Some("/tmp/r"));
        assert_eq!(p("/tmp/r"), Some("/tmp/r".into()));
        assert_eq!(path_of_uri("file://server/share"), None);
        assert_eq!(path_of_uri("file:///bad%zz"), None);
        assert_eq!(path_of_uri("file:///cut%2"), None);
    }
}
