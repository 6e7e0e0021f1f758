//! The use cases: what a front-end (the CLI, the report, later a web server and Python
//! bindings) asks of dicycle, as typed requests in and typed outcomes out. Nothing here
//! prints or writes files; formats and files are [`crate::output`]'s, and progress is a
//! callback of the caller's.
//!
//! (request: scenario or study + options) -> (app::*) -> (outcome: run, summary, optimum,
//! design, limits, ...) -> output
//!
//! ```
//! use dicycle::app::{self, ScenarioSpec};
//!
//! // The seed's default rider with an 82 N step force, until the rider falls.
//! let spec = ScenarioSpec::new().set("input.force", "82");
//! let sim = app::simulate(app::Simulate::new(spec.resolve()?))?;
//! assert_eq!(sim.run.end.reason.name(), "fell_forward");
//! # Ok::<(), dicycle::error::Error>(())
//! ```

mod control;
mod ensemble;
pub mod fmu;
mod linearize;
pub mod ride;
mod shard;
mod simulate;
mod study;

pub use crate::error::{Error, Kind};
pub use crate::sim::Lanes;
pub use control::{
    Design, PUSH_DEFAULTS, RobustnessRequest, climb, control_scenario, design, push_limits, range,
    robustness, size_motor,
};
pub use ensemble::{Ensemble, OnError, ensemble};
pub use linearize::{
    BodeCurve, LoopMargins, MarginsOutcome, NumericLinearized, bode, bode_band, linearize_numeric,
    margins,
};
pub use shard::{Merged, merge, robustness_manifest, robustness_shard};
pub use simulate::{
    Inspect, Inspected, Simulate, Simulated, inspect, linearize, linearize_spatial, simulate,
};
pub use study::{
    Optimize, Optimized, Sweep, Swept, TableColumn, bundled_scenario, bundled_scenario_with,
    bundled_study, load_study, optimize, study_from_text, sweep, sweep_lanes, sweep_until,
    variants_table,
};

use crate::scenario::{Scenario, ValidScenario, split_assignment};
use std::path::PathBuf;

/// Where a scenario comes from: a TOML file (or the defaults) and `key = value`
/// overrides applied on top of it, in order (the keys of docs/scenarios.md).
#[derive(Debug, Clone, Default)]
pub struct ScenarioSpec {
    pub file: Option<PathBuf>,
    /// Scenario TOML text in place of a file (what a Python dict becomes); paths in it
    /// are relative to the working directory.
    pub text: Option<String>,
    pub sets: Vec<(String, String)>,
}

impl ScenarioSpec {
    /// The defaults (the seed's rider and transporter), no overrides.
    pub fn new() -> Self {
        Self::default()
    }

    /// The scenario file `path` instead of the defaults.
    pub fn file(mut self, path: impl Into<PathBuf>) -> Self {
        self.file = Some(path.into());
        self.text = None;
        self
    }

    /// The scenario TOML `text` instead of the defaults (or a file).
    pub fn text(mut self, text: impl Into<String>) -> Self {
        self.text = Some(text.into());
        self.file = None;
        self
    }

    /// Whether a file or a text gives the scenario (else the defaults).
    pub fn has_source(&self) -> bool {
        self.file.is_some() || self.text.is_some()
    }

    /// One more override, `key = value` (a value with a unit: `"5deg"`, `"20 km/h"`).
    pub fn set(mut self, key: &str, value: &str) -> Self {
        self.sets.push((key.into(), value.into()));
        self
    }

    /// One more override written `KEY=VALUE` (as `--set` takes it).
    pub fn assign(mut self, assignment: &str) -> Result<Self, Error> {
        self.sets.push(split_assignment(assignment)?);
        Ok(self)
    }

    /// The scenario, parsed and validated.
    pub fn resolve(&self) -> Result<ValidScenario, Error> {
        self.resolve_with(&self.sets)
    }

    /// The file or text of this request with `sets` in place of its own.
    pub fn resolve_with(&self, sets: &[(String, String)]) -> Result<ValidScenario, Error> {
        match &self.text {
            Some(t) => Scenario::resolve_text(t, "scenario", std::path::Path::new("."), sets),
            None => Scenario::resolve(self.file.as_deref(), sets),
        }
    }
}

/// `KEY=VALUE` overrides as pairs; the first malformed one is bad input.
pub fn assignments(sets: &[String]) -> Result<Vec<(String, String)>, Error> {
    sets.iter().map(|s| split_assignment(s)).collect()
}

/// Errors of the sweep: bad input (exit 2) or a failure writing its files (exit 1).
impl From<crate::study::sweep::SweepError> for Error {
    fn from(e: crate::study::sweep::SweepError) -> Self {
        use crate::study::sweep::SweepError;
        match e {
            SweepError::Input(m) => Error::input(m),
            SweepError::Io(m) => Error::failure(m),
            SweepError::Cancelled => Error::failure("sweep: cancelled"),
        }
    }
}
