//! The thrust force F(t): a step F·u(t − t0) (seed Sec. 3.4), a ramp, a pulse, or a
//! piecewise-linear table. Every form is affine between its corners, so a solve is a
//! chain of smooth pieces and the integrator restarts at each corner.

use crate::units;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Force {
    /// `value` for t ≥ t0, 0 before \[N\].
    Step {
        #[serde(deserialize_with = "units::force")]
        value: f64,
        #[serde(default, deserialize_with = "units::time")]
        t0: f64,
    },
    /// `initial` before t0, then `initial + slope·(t − t0)` [N, N/s].
    Ramp {
        #[serde(deserialize_with = "units::force_rate")]
        slope: f64,
        #[serde(default, deserialize_with = "units::time")]
        t0: f64,
        #[serde(default, deserialize_with = "units::force")]
        initial: f64,
    },
    /// `value` on [t0, t0 + duration), 0 elsewhere \[N\].
    Pulse {
        #[serde(deserialize_with = "units::force")]
        value: f64,
        #[serde(deserialize_with = "units::time")]
        t0: f64,
        #[serde(deserialize_with = "units::time")]
        duration: f64,
    },
    /// Linear between `(t, F)` points (t strictly increasing), held flat outside.
    Table { points: Vec<[f64; 2]> },
}

impl Default for Force {
    fn default() -> Self {
        Force::Step {
            value: 0.0,
            t0: 0.0,
        }
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("input.force.{field} = {value}: must be {allowed}")]
pub struct ForceError {
    pub field: String,
    pub value: f64,
    pub allowed: &'static str,
}

/// `F(t) = value + slope·(t − t_ref)` on one smooth piece.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Affine {
    pub value: f64,
    pub slope: f64,
    pub t_ref: f64,
}

impl Affine {
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        self.value + self.slope * (t - self.t_ref)
    }
}

impl Force {
    /// A short human description with units: `step 82 N at 0 s`.
    pub fn describe(&self) -> String {
        let n = crate::units::fmt_num;
        match self {
            Force::Step { value, t0 } => format!("step {} N at {} s", n(*value), n(*t0)),
            Force::Ramp { slope, t0, initial } => {
                format!(
                    "ramp {} N + {} N/s from {} s",
                    n(*initial),
                    n(*slope),
                    n(*t0)
                )
            }
            Force::Pulse {
                value,
                t0,
                duration,
            } => {
                format!(
                    "pulse {} N for {} s at {} s",
                    n(*value),
                    n(*duration),
                    n(*t0)
                )
            }
            Force::Table { points } => format!("table of {} points", points.len()),
        }
    }

    pub fn validate(&self) -> Result<(), ForceError> {
        let err = |field: &str, value: f64, allowed| {
            Err(ForceError {
                field: field.into(),
                value,
                allowed,
            })
        };
        const FIN: &str = "finite";
        const NONNEG: &str = "non-negative and finite (0 <= value < inf)";
        match self {
            Force::Step { value, t0 } => {
                if !value.is_finite() {
                    return err("value", *value, FIN);
                }
                if !(t0.is_finite() && *t0 >= 0.0) {
                    return err("t0", *t0, NONNEG);
                }
            }
            Force::Ramp { slope, t0, initial } => {
                for (f, v) in [("slope", slope), ("initial", initial)] {
                    if !v.is_finite() {
                        return err(f, *v, FIN);
                    }
                }
                if !(t0.is_finite() && *t0 >= 0.0) {
                    return err("t0", *t0, NONNEG);
                }
            }
            Force::Pulse {
                value,
                t0,
                duration,
            } => {
                if !value.is_finite() {
                    return err("value", *value, FIN);
                }
                if !(t0.is_finite() && *t0 >= 0.0) {
                    return err("t0", *t0, NONNEG);
                }
                if !(duration.is_finite() && *duration > 0.0) {
                    return err(
                        "duration",
                        *duration,
                        "positive and finite (0 < value < inf)",
                    );
                }
            }
            Force::Table { points } => {
                if points.is_empty() {
                    return Err(ForceError {
                        field: "points".into(),
                        value: 0.0,
                        allowed: "a list of at least one [t, F] pair",
                    });
                }
                for (i, p) in points.iter().enumerate() {
                    for (j, v) in p.iter().enumerate() {
                        if !v.is_finite() {
                            return err(&format!("points[{i}][{j}]"), *v, FIN);
                        }
                    }
                    if i > 0 && p[0] <= points[i - 1][0] {
                        return err(
                            &format!("points[{i}][0]"),
                            p[0],
                            "greater than the previous point's time (times strictly increasing)",
                        );
                    }
                }
            }
        }
        Ok(())
    }

    /// Times where F or dF/dt jumps.
    pub fn corners(&self) -> Vec<f64> {
        match self {
            Force::Step { t0, .. } | Force::Ramp { t0, .. } => vec![*t0],
            Force::Pulse { t0, duration, .. } => vec![*t0, t0 + duration],
            Force::Table { points } => points.iter().map(|p| p[0]).collect(),
        }
    }

    /// F(t), taking the right-hand limit at a corner.
    pub fn at(&self, t: f64) -> f64 {
        self.piece(t).at(t)
    }

    /// The affine piece that holds on the open interval containing `t` (or starting at
    /// `t` when `t` is a corner).
    pub fn piece(&self, t: f64) -> Affine {
        let flat = |value| Affine {
            value,
            slope: 0.0,
            t_ref: 0.0,
        };
        match self {
            Force::Step { value, t0 } => flat(if t >= *t0 { *value } else { 0.0 }),
            Force::Ramp { slope, t0, initial } => {
                if t >= *t0 {
                    Affine {
                        value: *initial,
                        slope: *slope,
                        t_ref: *t0,
                    }
                } else {
                    flat(*initial)
                }
            }
            Force::Pulse {
                value,
                t0,
                duration,
            } => flat(if t >= *t0 && t < t0 + duration {
                *value
            } else {
                0.0
            }),
            Force::Table { points } => {
                let first = points[0];
                let last = points[points.len() - 1];
                if t < first[0] {
                    return flat(first[1]);
                }
                if t >= last[0] {
                    return flat(last[1]);
                }
                let i = points.partition_point(|p| p[0] <= t);
                let (p0, p1) = (points[i - 1], points[i]);
                Affine {
                    value: p0[1],
                    slope: (p1[1] - p0[1]) / (p1[0] - p0[0]),
                    t_ref: p0[0],
                }
            }
        }
    }
}

/// A signal with its running integral `∫₀ᵗ F dt'`, exact and allocation-free after
/// [`Integrated::new`]: the integral at each corner is kept, and each affine piece's
/// integral is added from there (what a commanded speed integrates to as a reference
/// position, or a commanded yaw rate as a reference heading). For t ≥ 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Integrated {
    pub signal: Force,
    /// 0 and the corners after it, ascending.
    knots: Vec<f64>,
    /// The integral at each knot.
    cumulative: Vec<f64>,
}

impl Integrated {
    pub fn new(signal: Force) -> Self {
        let mut knots: Vec<f64> = signal.corners().into_iter().filter(|c| *c > 0.0).collect();
        knots.push(0.0);
        knots.sort_by(f64::total_cmp);
        knots.dedup();
        let mut cumulative = vec![0.0; knots.len()];
        for k in 1..knots.len() {
            cumulative[k] = cumulative[k - 1] + piece_integral(&signal, knots[k - 1], knots[k]);
        }
        Integrated {
            signal,
            knots,
            cumulative,
        }
    }

    /// `∫₀ᵗ F dt'`.
    #[inline]
    pub fn integral(&self, t: f64) -> f64 {
        let i = self.knots.partition_point(|k| *k <= t).max(1) - 1;
        self.cumulative[i] + piece_integral(&self.signal, self.knots[i], t)
    }
}

/// The integral of `signal` over `[a, b]`, one affine piece (no corner inside).
#[inline]
fn piece_integral(signal: &Force, a: f64, b: f64) -> f64 {
    if b <= a {
        return 0.0;
    }
    let p = signal.piece(0.5 * (a + b));
    let (ua, ub) = (a - p.t_ref, b - p.t_ref);
    p.value * (b - a) + 0.5 * p.slope * (ub * ub - ua * ua)
}
