//! The seed's Table 4 classes, and their boundaries located exactly by bisection.
//!
//! Three indicators change sign along the force axis, in this order for the seed's
//! vehicle: the initial acceleration ẍ(0+), x at the fall, and the fall direction
//! (at the trim force). They split the axis into four classes.

use super::Study;
use super::param::Param;
use crate::sim::{EndReason, Run};
use serde::Serialize;

/// The class of one run (seed Table 4, made precise).
pub fn class_of(r: &Run) -> &'static str {
    if r.end.reason == EndReason::FellBackward {
        "backward_fall" // seed "> 83 N": x grows, θ immediately negative
    } else if r.start.xddot <= 0.0 {
        "reverse_start" // seed "< 65 N": x negative from the start
    } else if r.end.x < 0.0 {
        "forward_then_reverse" // seed "65–83 N": an initial positive region, then negative
    } else {
        "forward_fall_ahead" // moves forward and is ahead of the start when the rider falls forward
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Indicator {
    /// sign of ẍ(0+)
    StartXddot,
    /// sign of x at the end of the run
    EndX,
    /// fell forward or backward
    FallDirection,
}

impl Indicator {
    pub const ALL: [Indicator; 3] = [
        Indicator::StartXddot,
        Indicator::EndX,
        Indicator::FallDirection,
    ];

    pub fn of(self, r: &Run) -> bool {
        match self {
            Indicator::StartXddot => r.start.xddot > 0.0,
            Indicator::EndX => r.end.x >= 0.0,
            Indicator::FallDirection => r.end.reason == EndReason::FellBackward,
        }
    }

    /// The seed's number for this boundary, if it gives one (Table 4 and the abstract:
    /// "positive forward displacement … between 65 N and 82 N", backward above ~83 N).
    pub fn seed(self) -> Option<f64> {
        match self {
            Indicator::StartXddot => None,
            Indicator::EndX => Some(65.0),
            Indicator::FallDirection => Some(83.0),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Boundary {
    pub key: String,
    pub indicator: Indicator,
    /// The located value (SI), good to a few ulp of the key.
    pub at: f64,
    /// The grid neighbours that bracketed it.
    pub between: [f64; 2],
    pub seed: Option<f64>,
}

/// Bisects on `indicator` between grid values `a < b` of the study's single axis.
pub fn bisect(
    study: &Study,
    param: Param,
    indicator: Indicator,
    a: f64,
    b: f64,
) -> Result<Boundary, String> {
    let eval = |v: f64| -> Result<bool, String> {
        let mut s = study.base.clone();
        param.apply(&study.axes[0].key, &mut s, v)?;
        s.validate().map_err(|e| e.to_string())?;
        let run = s
            .setup()
            .map_err(|e| e.to_string())?
            .run()
            .map_err(|e| e.to_string())?;
        Ok(indicator.of(&run))
    };
    let (mut lo, mut hi) = (a, b);
    let at_lo = eval(lo)?;
    if eval(hi)? == at_lo {
        return Err(format!("{indicator:?} does not change between {a} and {b}"));
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if eval(mid)? == at_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(Boundary {
        key: param.key().to_string(),
        indicator,
        at: 0.5 * (lo + hi),
        between: [a, b],
        seed: indicator.seed(),
    })
}
