//! Typed sweep rows and the sinks they stream into. One [`Columns`] layout per study
//! turns a row into its `variants.csv` record and back (the resume codec), and into the
//! flat JSON object of `summary.json`.
//!
//! ```text
//! variant k ─run─▶ Row { values, outcome } ─▶ RowSink: CsvSink (resume.rs) | MemorySink
//!                                                      | ProgressSink | the sweep's tally
//! ```

use super::axis::AxisValue;
use super::classify::Class;
use super::select::Metric;
use super::sweep::SweepError;
use super::{Axis, Study};
use crate::model::ModelKind;
use crate::sim::{EndReason, Run};
use crate::units::fmt_num;
use serde_json::{Map, Value};

/// One variant of a round: its axis values and what its run gave.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The variant's index in its round.
    pub index: u64,
    /// One value per axis, in study order.
    pub values: Vec<AxisValue>,
    pub outcome: Outcome,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Ran(Ran),
    /// The variant was not a valid scenario, or its run failed: the message, on one line.
    Failed(String),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Ran {
    pub reason: EndReason,
    /// SI, in the order of [`Study::metric_columns`].
    pub metrics: Vec<f64>,
    /// Every constraint holds.
    pub feasible: bool,
    /// The Table 4 class, where the study classifies.
    pub class: Option<Class>,
}

impl Row {
    /// The row of a finished run.
    pub fn of_run(
        study: &Study,
        metrics: &[Metric],
        index: u64,
        values: Vec<AxisValue>,
        run: &Run,
    ) -> Row {
        let ran = Ran {
            reason: run.end.reason,
            metrics: metrics.iter().map(|m| m.of(run)).collect(),
            feasible: study.constraints.iter().all(|c| c.holds(run)),
            class: study.classify.map(|_| Class::of(run)),
        };
        Row {
            index,
            values,
            outcome: Outcome::Ran(ran),
        }
    }

    /// The row of a variant that did not run.
    pub fn failed(index: u64, values: Vec<AxisValue>, error: &str) -> Row {
        Row {
            index,
            values,
            outcome: Outcome::Failed(error.replace('\n', " ")),
        }
    }

    pub fn ran(&self) -> Option<&Ran> {
        match &self.outcome {
            Outcome::Ran(r) => Some(r),
            Outcome::Failed(_) => None,
        }
    }

    pub fn feasible(&self) -> bool {
        self.ran().is_some_and(|r| r.feasible)
    }
}

/// Where rows go, a block of consecutive rows at a time, in variant order.
pub trait RowSink {
    fn put(&mut self, rows: &[Row]) -> Result<(), SweepError>;
    /// The round is complete.
    fn finish(&mut self) -> Result<(), SweepError> {
        Ok(())
    }
}

/// Every row, in memory.
#[derive(Debug, Default)]
pub struct MemorySink(pub Vec<Row>);

impl RowSink for MemorySink {
    fn put(&mut self, rows: &[Row]) -> Result<(), SweepError> {
        self.0.extend_from_slice(rows);
        Ok(())
    }
}

/// How far a round is.
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    /// "grid", "refine 1", ...
    pub label: &'a str,
    pub done: u64,
    pub total: u64,
    pub finished: bool,
}

/// Counts rows and tells a callback after each block (a front-end draws a bar with it).
pub struct ProgressSink<'a> {
    pub label: String,
    pub done: u64,
    pub total: u64,
    pub on: &'a dyn Fn(Progress<'_>),
}

impl ProgressSink<'_> {
    fn tell(&self, finished: bool) {
        (self.on)(Progress {
            label: &self.label,
            done: self.done,
            total: self.total,
            finished,
        });
    }
}

impl<'a> ProgressSink<'a> {
    /// Starts at `done` rows (those resumed) of `total`.
    pub fn new(label: &str, done: u64, total: u64, on: &'a dyn Fn(Progress<'_>)) -> Self {
        let s = ProgressSink {
            label: label.into(),
            done,
            total,
            on,
        };
        s.tell(false);
        s
    }
}

impl RowSink for ProgressSink<'_> {
    fn put(&mut self, rows: &[Row]) -> Result<(), SweepError> {
        self.done += rows.len() as u64;
        self.tell(false);
        Ok(())
    }
    fn finish(&mut self) -> Result<(), SweepError> {
        self.tell(true);
        Ok(())
    }
}

/// The columns of a study's rows: varied keys, `end.reason`, the metrics, `feasible`,
/// `class` (when classifying) and `error`.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns {
    /// Each axis's key and whether it varies the model.
    pub axes: Vec<(String, bool)>,
    pub metrics: Vec<Metric>,
    pub classify: bool,
}

/// Every end reason, by name (the match keeps it complete).
fn reason_named(name: &str) -> Option<EndReason> {
    let all = [
        EndReason::FellForward,
        EndReason::FellBackward,
        EndReason::XMax,
        EndReason::TEnd,
        EndReason::WheelLift,
        EndReason::Slip,
    ];
    let _complete = |r: EndReason| match r {
        EndReason::FellForward
        | EndReason::FellBackward
        | EndReason::XMax
        | EndReason::TEnd
        | EndReason::WheelLift
        | EndReason::Slip => {}
    };
    all.into_iter().find(|r| r.name() == name)
}

fn model_named(name: &str) -> Option<ModelKind> {
    [
        ModelKind::Linear,
        ModelKind::Nonlinear,
        ModelKind::Multibody,
        ModelKind::Spatial,
    ]
    .into_iter()
    .find(|m| m.name() == name)
}

impl Columns {
    pub fn of(study: &Study) -> Columns {
        Columns {
            axes: (study.axes.iter())
                .map(|a| (a.key().to_string(), matches!(a, Axis::Model(_))))
                .collect(),
            metrics: study.metric_columns(),
            classify: study.classify.is_some(),
        }
    }

    /// The CSV header.
    pub fn names(&self) -> Vec<String> {
        let mut c: Vec<String> = self.axes.iter().map(|(k, _)| k.clone()).collect();
        c.push("end.reason".into());
        c.extend(self.metrics.iter().map(|m| m.path().to_string()));
        c.push("feasible".into());
        if self.classify {
            c.push("class".into());
        }
        c.push("error".into());
        c
    }

    /// Where metric `m` sits in a row's metrics.
    pub fn metric(&self, m: Metric) -> Option<usize> {
        self.metrics.iter().position(|&x| x == m)
    }

    /// The CSV record of a row.
    pub fn record(&self, row: &Row) -> Vec<String> {
        let mut rec: Vec<String> = row.values.iter().map(|v| v.text()).collect();
        match &row.outcome {
            Outcome::Ran(r) => {
                rec.push(r.reason.name().into());
                rec.extend(r.metrics.iter().map(|&v| fmt_num(v)));
                rec.push(r.feasible.to_string());
                if self.classify {
                    rec.push(r.class.map_or("", Class::name).into());
                }
                rec.push(String::new());
            }
            Outcome::Failed(e) => {
                rec.push(String::new());
                rec.extend(self.metrics.iter().map(|_| String::new()));
                rec.push("false".into());
                if self.classify {
                    rec.push(String::new());
                }
                rec.push(e.clone());
            }
        }
        rec
    }

    /// A CSV record back as the row it was written from.
    pub fn parse(&self, index: u64, rec: &[String]) -> Result<Row, String> {
        let want = self.axes.len() + self.metrics.len() + 3 + usize::from(self.classify);
        if rec.len() != want {
            return Err(format!("{} fields, expected {want}", rec.len()));
        }
        let bad = |what: &str, t: &str| format!("{what} = {t:?}");
        let num = |t: &str, what: &str| t.parse::<f64>().map_err(|_| bad(what, t));
        let values = (self.axes.iter().zip(rec))
            .map(|((k, model), t)| match model {
                true => model_named(t)
                    .map(AxisValue::Model)
                    .ok_or_else(|| bad(k, t)),
                false => num(t, k).map(AxisValue::Num),
            })
            .collect::<Result<Vec<_>, _>>()?;
        let rest = &rec[self.axes.len()..];
        let outcome = if rest[0].is_empty() {
            Outcome::Failed(rest[rest.len() - 1].clone())
        } else {
            let metrics = (self.metrics.iter().zip(&rest[1..]))
                .map(|(m, t)| num(t, m.path()))
                .collect::<Result<Vec<_>, _>>()?;
            let f = &rest[1 + self.metrics.len()];
            let class = match self.classify {
                true => {
                    let t = &rest[2 + self.metrics.len()];
                    Some(Class::named(t).ok_or_else(|| bad("class", t))?)
                }
                false => None,
            };
            Outcome::Ran(Ran {
                reason: reason_named(&rest[0]).ok_or_else(|| bad("end.reason", &rest[0]))?,
                metrics,
                feasible: match f.as_str() {
                    "true" => true,
                    "false" => false,
                    _ => return Err(bad("feasible", f)),
                },
                class,
            })
        };
        Ok(Row {
            index,
            values,
            outcome,
        })
    }

    /// A row as a flat JSON object with typed values, keyed by column.
    pub fn json(&self, row: &Row) -> Value {
        let mut m = Map::new();
        for ((k, _), v) in self.axes.iter().zip(&row.values) {
            let v = match v {
                AxisValue::Num(x) => Value::from(*x),
                AxisValue::Model(model) => Value::String(model.name().into()),
            };
            m.insert(k.clone(), v);
        }
        let ran = row.ran();
        let reason = ran.map_or("", |r| r.reason.name());
        m.insert("end.reason".into(), reason.into());
        for (i, metric) in self.metrics.iter().enumerate() {
            let v = ran.map_or(Value::Null, |r| Value::from(r.metrics[i]));
            m.insert(metric.path().into(), v);
        }
        m.insert("feasible".into(), row.feasible().into());
        if self.classify {
            let class = ran.and_then(|r| r.class).map_or("", Class::name);
            m.insert("class".into(), class.into());
        }
        let error = match &row.outcome {
            Outcome::Failed(e) => e.as_str(),
            Outcome::Ran(_) => "",
        };
        m.insert("error".into(), error.into());
        Value::Object(m)
    }
}
