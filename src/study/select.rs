//! Outputs by their JSON path, constraints over them (`max_speed.v <= 20 km/h`) and the
//! objective (`maximize end.x`). One name per quantity: the same string is the JSON
//! path, the CSV column, and what constraints and objectives refer to.

use crate::sim::Run;
use crate::sim::channels::{self, CHANNELS, Unit, Value};
use crate::units::{self, Dim};

/// A run output that studies can name: a channel of [`CHANNELS`] marked `study`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Metric(u8);

// The names of the enum this replaced, for the call sites that pick one.
#[allow(non_upper_case_globals)]
impl Metric {
    pub const StartXddot: Metric = Metric::named("start.xddot");
    pub const EndT: Metric = Metric::named("end.t");
    pub const EndX: Metric = Metric::named("end.x");
    pub const MaxSpeedV: Metric = Metric::named("max_speed.v");

    const fn named(path: &str) -> Metric {
        let i = channels::index(path);
        assert!(CHANNELS[i].study);
        Metric(i as u8)
    }

    pub fn from_path(path: &str) -> Option<Metric> {
        Metric::all().find(|m| m.path() == path)
    }

    /// [`Metric::from_path`], with a message naming the outputs there are.
    pub fn parse(path: &str) -> Result<Metric, String> {
        Metric::from_path(path).ok_or_else(|| unknown(path))
    }

    pub fn all() -> impl Iterator<Item = Metric> {
        (0..CHANNELS.len())
            .filter(|&i| CHANNELS[i].study)
            .map(|i| Metric(i as u8))
    }

    pub fn path(self) -> &'static str {
        CHANNELS[self.0 as usize].name
    }

    pub fn dim(self) -> Dim {
        match CHANNELS[self.0 as usize].unit {
            Unit::Dim(d) => d,
            _ => Dim::Plain,
        }
    }

    pub fn of(self, r: &Run) -> f64 {
        match CHANNELS[self.0 as usize].value {
            Value::Real(f) => f(r),
            // A study channel is a Real (a test checks it); NaN never reaches here.
            _ => f64::NAN,
        }
    }
}

fn unknown(path: &str) -> String {
    let known: Vec<&str> = Metric::all().map(Metric::path).collect();
    format!("unknown output {path:?}; outputs are {}", known.join(", "))
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cmp {
    Le,
    Lt,
    Ge,
    Gt,
}

/// `metric op bound`, the bound in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Constraint {
    pub text: String,
    pub metric: Metric,
    pub cmp: Cmp,
    pub bound: f64,
}

impl Constraint {
    pub fn parse(text: &str) -> Result<Constraint, String> {
        let ops = [
            ("<=", Cmp::Le),
            (">=", Cmp::Ge),
            ("<", Cmp::Lt),
            (">", Cmp::Gt),
        ];
        let (i, op, cmp) = ops
            .iter()
            .filter_map(|(op, c)| text.find(op).map(|i| (i, *op, *c)))
            .min_by_key(|(i, op, _)| (*i, usize::MAX - op.len()))
            .ok_or_else(|| {
                format!("{text:?}: expected `output <= value`, such as \"max_speed.v <= 20 km/h\"")
            })?;
        let path = text[..i].trim();
        let metric = Metric::parse(path)?;
        let bound = units::parse(text[i + op.len()..].trim(), metric.dim())
            .map_err(|e| format!("{text:?}: {e}"))?;
        if !bound.is_finite() {
            return Err(format!("{text:?}: the bound must be finite"));
        }
        Ok(Constraint {
            text: text.to_string(),
            metric,
            cmp,
            bound,
        })
    }

    pub fn holds(&self, r: &Run) -> bool {
        let v = self.metric.of(r);
        match self.cmp {
            Cmp::Le => v <= self.bound,
            Cmp::Lt => v < self.bound,
            Cmp::Ge => v >= self.bound,
            Cmp::Gt => v > self.bound,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Objective {
    pub metric: Metric,
    pub maximize: bool,
}

impl Objective {
    pub fn parse(text: &str) -> Result<Objective, String> {
        let (sense, path) = text.trim().split_once(char::is_whitespace).ok_or_else(|| {
            format!("{text:?}: expected \"maximize <output>\" or \"minimize <output>\", such as \"maximize end.x\"")
        })?;
        let maximize = match sense {
            "maximize" | "max" => true,
            "minimize" | "min" => false,
            _ => return Err(format!("{text:?}: the sense must be maximize or minimize")),
        };
        let path = path.trim();
        let metric = Metric::parse(path)?;
        Ok(Objective { metric, maximize })
    }

    /// Larger is better.
    pub fn score(&self, value: f64) -> f64 {
        if self.maximize { value } else { -value }
    }
}
