//! Outputs by their JSON path, constraints over them (`max_speed.v <= 20 km/h`) and the
//! objective (`maximize end.x`). One name per quantity: the same string is the JSON
//! path, the CSV column, and what constraints and objectives refer to.

use crate::sim::Run;
use crate::units::{self, Dim};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    StartXddot,
    EndT,
    EndX,
    EndXdot,
    EndTheta,
    EndThetadot,
    MaxSpeedV,
    MaxSpeedT,
}

const METRICS: [(Metric, &str, Dim); 8] = [
    (Metric::StartXddot, "start.xddot", Dim::Acceleration),
    (Metric::EndT, "end.t", Dim::Time),
    (Metric::EndX, "end.x", Dim::Length),
    (Metric::EndXdot, "end.xdot", Dim::Speed),
    (Metric::EndTheta, "end.theta", Dim::Angle),
    (Metric::EndThetadot, "end.thetadot", Dim::AngularSpeed),
    (Metric::MaxSpeedV, "max_speed.v", Dim::Speed),
    (Metric::MaxSpeedT, "max_speed.t", Dim::Time),
];

impl Metric {
    pub fn from_path(path: &str) -> Option<Metric> {
        METRICS
            .iter()
            .find(|(_, p, _)| *p == path)
            .map(|(m, _, _)| *m)
    }
    pub fn all() -> impl Iterator<Item = Metric> {
        METRICS.iter().map(|(m, _, _)| *m)
    }
    pub fn path(self) -> &'static str {
        METRICS
            .iter()
            .find(|(m, _, _)| *m == self)
            .map(|(_, p, _)| *p)
            .expect("listed")
    }
    pub fn dim(self) -> Dim {
        METRICS
            .iter()
            .find(|(m, _, _)| *m == self)
            .map(|(_, _, d)| *d)
            .expect("listed")
    }
    pub fn of(self, r: &Run) -> f64 {
        match self {
            Metric::StartXddot => r.start.xddot,
            Metric::EndT => r.end.t,
            Metric::EndX => r.end.x,
            Metric::EndXdot => r.end.xdot,
            Metric::EndTheta => r.end.theta,
            Metric::EndThetadot => r.end.thetadot,
            Metric::MaxSpeedV => r.max_speed.v,
            Metric::MaxSpeedT => r.max_speed.t,
        }
    }
}

fn unknown(path: &str) -> String {
    let known: Vec<&str> = METRICS.iter().map(|(_, p, _)| *p).collect();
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
        let metric = Metric::from_path(path).ok_or_else(|| unknown(path))?;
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
        let metric = Metric::from_path(path).ok_or_else(|| unknown(path))?;
        Ok(Objective { metric, maximize })
    }

    /// Larger is better.
    pub fn score(&self, value: f64) -> f64 {
        if self.maximize { value } else { -value }
    }
}
