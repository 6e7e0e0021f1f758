//! Studies: many scenarios from one file. The seed's SimulationX "Variants Wizard"
//! (Sec. 4.2.2, Table 5), done exactly and at scale.
//!
//! ```text
//! study.toml ─parse─▶ Study { base Scenario, axes, constraints, objective }
//!            ─variant(k)─▶ Scenario ─run─▶ Row ─stream (rayon, in order)─▶ variants.csv
//!                                              └─▶ Summary { counts, best, boundaries }
//! ```
//! The schema is in `docs/studies.md`.

pub mod axis;
pub mod classify;
pub mod climb;
pub mod control;
pub mod file;
pub mod grid;
pub mod lanes;
pub mod merge;
pub mod motor;
pub mod optimize;
pub mod param;
#[cfg(feature = "parquet")]
pub mod parquet;
pub mod range;
pub mod resume;
pub mod row;
pub mod search;
pub mod select;
pub mod shard;
mod sinks;
pub mod sweep;
mod tally;

pub use axis::{Axis, AxisValue, ParamAxis, RangeSpec, zoom_axis};
pub use row::{Columns, MemorySink, Outcome, Progress, ProgressSink, Ran, Row, RowSink};

use crate::scenario::{Scenario, ScenarioError, ValidScenario};
use select::{Constraint, Metric, Objective};
use serde::{Deserialize, Serialize};

/// What a bad study file gets: the key and what is wrong with it.
pub type StudyError = ScenarioError;

fn bad(key: &str, msg: impl Into<String>) -> StudyError {
    ScenarioError::Field {
        key: key.into(),
        msg: msg.into(),
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", try_from = "String")]
pub enum Mode {
    /// Every combination; the last axis varies fastest.
    #[default]
    Grid,
    /// The i-th value of every axis together; all axes the same length.
    Zip,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Refine {
    /// Zoom rounds after the main grid.
    pub rounds: u32,
    /// Each round divides the step by this.
    pub zoom: u32,
    /// Each round spans ± this many of the previous steps around the best point.
    pub span: u32,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Classify {
    /// Locate the class boundaries by bisection (needs exactly one numeric axis).
    pub boundaries: bool,
}

pub const DEFAULT_MAX_VARIANTS: u64 = 2_000_000;

#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    pub name: String,
    pub base: Scenario,
    pub mode: Mode,
    pub axes: Vec<Axis>,
    pub constraints: Vec<Constraint>,
    pub objective: Option<Objective>,
    pub refine: Option<Refine>,
    pub classify: Option<Classify>,
    pub max_variants: u64,
}

impl Study {
    fn check(&self) -> Result<(), StudyError> {
        let count = self.count_checked()?;
        if count > self.max_variants {
            return Err(bad(
                "vary",
                format!(
                    "{count} variants exceed max_variants = {}; raise it or coarsen the grid",
                    self.max_variants
                ),
            ));
        }
        if self.refine.is_some() && self.objective.is_none() {
            return Err(bad(
                "refine",
                "needs an objective to know which point to zoom around",
            ));
        }
        if let Some(c) = self.classify
            && c.boundaries
        {
            let numeric = self.axes.iter().filter(|a| a.param().is_some()).count();
            if numeric != 1 || self.axes.len() != 1 {
                return Err(bad(
                    "classify.boundaries",
                    "locating boundaries needs exactly one varied numeric key",
                ));
            }
        }
        // Every variant must be a valid scenario: check the corners of the grid up front.
        for k in [0, count.saturating_sub(1)] {
            self.variant(k).map_err(|e| match e {
                ScenarioError::Range {
                    key,
                    value,
                    allowed,
                } => bad(
                    "vary",
                    format!("variant {k} sets {key} = {value}, which must be {allowed}"),
                ),
                other => other,
            })?;
        }
        Ok(())
    }

    fn count_checked(&self) -> Result<u64, StudyError> {
        match self.mode {
            Mode::Grid => self
                .axes
                .iter()
                .try_fold(1u64, |acc, a| acc.checked_mul(a.len() as u64))
                .ok_or_else(|| bad("vary", "the grid is too large to count")),
            Mode::Zip => {
                let n = self.axes[0].len();
                if let Some(a) = self.axes.iter().find(|a| a.len() != n) {
                    return Err(bad(
                        a.key(),
                        format!(
                            "zip mode needs equal lengths: {} has {} values, {} has {n}",
                            a.key(),
                            a.len(),
                            self.axes[0].key()
                        ),
                    ));
                }
                Ok(n as u64)
            }
        }
    }

    pub fn count(&self) -> u64 {
        self.count_checked().unwrap_or(0)
    }

    /// Value index per axis of variant `k`.
    pub fn indices(&self, k: u64, out: &mut [usize]) {
        match self.mode {
            Mode::Zip => out.iter_mut().for_each(|i| *i = k as usize),
            Mode::Grid => {
                let mut rest = k;
                for (slot, a) in out.iter_mut().zip(&self.axes).rev() {
                    let n = a.len() as u64;
                    *slot = (rest % n) as usize;
                    rest /= n;
                }
            }
        }
    }

    /// The scenario of variant `k`, validated.
    pub fn variant(&self, k: u64) -> Result<ValidScenario, StudyError> {
        let mut idx = vec![0; self.axes.len()];
        self.indices(k, &mut idx);
        self.variant_at(&idx)
    }

    pub fn variant_at(&self, idx: &[usize]) -> Result<ValidScenario, StudyError> {
        let mut s = self.base.clone();
        for (a, &i) in self.axes.iter().zip(idx) {
            a.apply(i, &mut s)?;
        }
        s.validated()
    }

    /// The resolved study as JSON (what `study.json` stores and the hash covers).
    pub fn to_json(&self) -> serde_json::Value {
        let axes: Vec<_> = self.axes.iter().map(Axis::to_json).collect();
        serde_json::json!({
            "name": self.name,
            "mode": self.mode,
            "max_variants": self.max_variants,
            "variants": self.count(),
            "scenario": self.base.to_json(),
            "vary": axes,
            "constraints": self.constraints.iter().map(|c| c.text.clone()).collect::<Vec<_>>(),
            "objective": self.objective.map(|o| format!("{} {}", if o.maximize { "maximize" } else { "minimize" }, o.metric.path())),
            "refine": self.refine,
            "classify": self.classify,
        })
    }

    /// Outputs written as CSV columns: the default four plus any that a constraint,
    /// the objective or the classification reads.
    pub fn metric_columns(&self) -> Vec<Metric> {
        let mut used: Vec<Metric> = vec![Metric::EndT, Metric::EndX, Metric::MaxSpeedV];
        let extra = self
            .constraints
            .iter()
            .map(|c| c.metric)
            .chain(self.objective.map(|o| o.metric));
        let extra = extra.chain(self.classify.map(|_| Metric::StartXddot));
        for m in extra {
            if !used.contains(&m) {
                used.push(m);
            }
        }
        Metric::all().filter(|m| used.contains(m)).collect()
    }
}
