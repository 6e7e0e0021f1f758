//! The one error type: every failure names its key (or file); its [`Kind`] gives the exit
//! status (2 for bad input, 1 for a failure while running on valid input) and, for a web
//! front-end, the HTTP status class (4xx, 5xx).
//!
//! This room is the lowest, so it names no other: the errors of higher rooms
//! (`ode::SolveError`, `control::LqrError`, the study's) convert into it with `From`
//! impls kept next to them, and a computation's own error travels whole as the
//! [`Error::Source`] of the message ([`std::error::Error::source`] gives it back).

use std::sync::Arc;

/// What went wrong, for a front-end to answer with: an exit status or an HTTP status.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Bad input: exit status 2, HTTP 4xx.
    Input,
    /// Valid input on which a computation (or writing its result) failed: exit status 1,
    /// HTTP 5xx.
    Failure,
}

impl Kind {
    /// The process exit status of this kind.
    pub fn exit_code(self) -> u8 {
        match self {
            Kind::Input => 2,
            Kind::Failure => 1,
        }
    }
}

/// A shareable error from a higher room, kept whole rather than flattened into text.
pub type Cause = Arc<dyn std::error::Error + Send + Sync + 'static>;

/// Bad input, or a computation that failed on valid input.
#[derive(Debug, Clone)]
pub enum Error {
    /// `{path}: {msg}`: a file that cannot be read.
    Io { path: String, msg: String },
    /// `{path}: TOML parse error at line {line}, column {col}: {msg}`.
    Parse {
        path: String,
        line: usize,
        col: usize,
        msg: String,
    },
    /// `{key}: {msg}`: a bad value.
    Field { key: String, msg: String },
    /// `{key}: {msg}`: valid input on which a computation failed (exit 1, not 2).
    Failed { key: String, msg: String },
    /// `{key} = {value}: must be {allowed}`.
    Range {
        key: String,
        value: f64,
        allowed: String,
    },
    /// A message that names its own subject (a file that cannot be written, a
    /// command-line flag out of range).
    Message { kind: Kind, msg: String },
    /// `{context}: {source}`: a higher room's error, whole, after what was being done
    /// (`simulation failed`).
    Source {
        kind: Kind,
        context: String,
        source: Cause,
    },
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Io { path, msg } => write!(f, "{path}: {msg}"),
            Error::Parse {
                path,
                line,
                col,
                msg,
            } => write!(
                f,
                "{path}: TOML parse error at line {line}, column {col}: {msg}"
            ),
            Error::Field { key, msg } | Error::Failed { key, msg } => write!(f, "{key}: {msg}"),
            Error::Range {
                key,
                value,
                allowed,
            } => write!(f, "{key} = {}: must be {allowed}", short_number(*value)),
            Error::Message { msg, .. } => f.write_str(msg),
            Error::Source {
                context, source, ..
            } => write!(f, "{context}: {source}"),
        }
    }
}

impl std::error::Error for Error {
    /// The higher room's error itself (downcast it to `ode::SolveError`, ...).
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Source { source, .. } => Some(&**source),
            _ => None,
        }
    }
}

impl Error {
    /// Bad input or a failure while running: the exit status and the HTTP class.
    pub fn kind(&self) -> Kind {
        match self {
            Error::Failed { .. } => Kind::Failure,
            Error::Message { kind, .. } | Error::Source { kind, .. } => *kind,
            Error::Io { .. } | Error::Parse { .. } | Error::Field { .. } | Error::Range { .. } => {
                Kind::Input
            }
        }
    }

    /// Bad input (exit 2), or a failure while running on valid input (exit 1).
    pub fn is_input(&self) -> bool {
        self.kind() == Kind::Input
    }

    pub fn range(key: &str, value: f64, allowed: impl Into<String>) -> Self {
        Error::Range {
            key: key.into(),
            value,
            allowed: allowed.into(),
        }
    }

    /// Bad input described by a message that names its subject.
    pub fn input(msg: impl Into<String>) -> Self {
        Error::Message {
            kind: Kind::Input,
            msg: msg.into(),
        }
    }

    /// A failure while running, described by a message that names its subject.
    pub fn failure(msg: impl Into<String>) -> Self {
        Error::Message {
            kind: Kind::Failure,
            msg: msg.into(),
        }
    }

    /// A higher room's error `source`, of `kind`, while doing `context`.
    pub fn source(
        kind: Kind,
        context: impl Into<String>,
        source: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        Error::Source {
            kind,
            context: context.into(),
            source: Arc::new(source),
        }
    }

    /// The message as every front-end shows it (`error: ` and this, in the CLI): on
    /// one line, at most 1,000 characters ([`one_line`]).
    pub fn one_line(&self) -> String {
        one_line(&self.to_string())
    }

    /// The same error with `prefix: ` before what was being done (the file a run came
    /// from); errors without a context are returned unchanged.
    pub fn within(self, prefix: &str) -> Self {
        match self {
            Error::Source {
                kind,
                context,
                source,
            } => Error::Source {
                kind,
                context: format!("{prefix}: {context}"),
                source,
            },
            e => e,
        }
    }
}

impl PartialEq for Error {
    /// Equal variants with equal fields; sources compare by their messages.
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (
                Error::Source {
                    kind: k1,
                    context: c1,
                    source: s1,
                },
                Error::Source {
                    kind: k2,
                    context: c2,
                    source: s2,
                },
            ) => k1 == k2 && c1 == c2 && s1.to_string() == s2.to_string(),
            (Error::Source { .. }, _) | (_, Error::Source { .. }) => false,
            (a, b) => a.to_string() == b.to_string() && a.kind() == b.kind() && same_variant(a, b),
        }
    }
}

fn same_variant(a: &Error, b: &Error) -> bool {
    std::mem::discriminant(a) == std::mem::discriminant(b)
}

/// A number for a message: plain where that is short, else in exponent form
/// (1e300, not 301 digits).
fn short_number(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && a.is_finite() && !(1e-4..1e7).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Messages are one line of at most 1,000 characters: control characters that a value
/// brought in are shown escaped, and a huge echoed value is cut.
pub fn one_line(msg: &str) -> String {
    let mut s = String::with_capacity(msg.len().min(1100));
    for c in msg.chars() {
        if s.len() >= 1000 {
            s.push_str("...");
            break;
        }
        match c {
            '\n' => s.push_str("\\n"),
            '\r' => s.push_str("\\r"),
            c if c.is_control() && c != '\t' => s.extend(c.escape_unicode()),
            c => s.push(c),
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_give_the_exit_status() {
        assert_eq!(Error::range("k", 1.0, "in [2, 3]").kind().exit_code(), 2);
        let failed = Error::Failed {
            key: "k".into(),
            msg: "m".into(),
        };
        assert_eq!(failed.kind().exit_code(), 1);
        assert_eq!(Error::failure("disk full").kind(), Kind::Failure);
        assert_eq!(Error::input("--tol = 2").kind(), Kind::Input);
    }

    #[test]
    fn a_source_is_kept_whole_and_prefixed() {
        let io = std::io::Error::other("no space");
        let e = Error::source(Kind::Failure, "simulation failed", io).within("a.toml");
        assert_eq!(e.to_string(), "a.toml: simulation failed: no space");
        let inner = std::error::Error::source(&e).expect("kept");
        assert!(inner.downcast_ref::<std::io::Error>().is_some());
        assert_eq!(e.kind(), Kind::Failure);
    }
}
