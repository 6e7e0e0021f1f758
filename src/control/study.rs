//! What a designer asks of a controller: the largest push it survives, and how it fares
//! over a population of riders (a seeded Monte Carlo, run in parallel).

use super::SPEED_LIMIT;
use crate::model::Push;
use crate::scenario::{Scenario, ScenarioError};
use rand_pcg::rand_core::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::Serialize;

/// The controlled cruise that push-limit and robustness start from: LQR, 4 m/s, settled
/// (θ0 = −β with the default β), handlebar rule, 30 s. As `--set` pairs, so that a
/// scenario file or further `--set`s can override them.
pub const CRUISE: [(&str, &str); 6] = [
    ("control.kind", "lqr"),
    ("control.target_speed", "4"),
    ("initial.xdot", "4"),
    ("initial.theta", "-5deg"),
    ("stop.rule", "handlebar"),
    ("stop.t_end", "30"),
];

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PushLimit {
    /// The largest push [N] (of the scenario's duration, at its t0) that the rider survives.
    pub force: f64,
    pub t0: f64,
    pub duration: f64,
    /// Whether 10 % more is a fall (it should be).
    pub falls_at_110_percent: bool,
}

fn stays_up(s: &Scenario) -> Result<bool, ScenarioError> {
    let run = s.setup()?.run().map_err(|e| ScenarioError::Field {
        key: "simulation".into(),
        msg: e.to_string(),
    })?;
    Ok(run.closed_loop.is_some_and(|c| c.stayed_up))
}

/// Bisects the push force (in the push's direction) between survival and a fall.
pub fn push_limit(base: &Scenario) -> Result<PushLimit, ScenarioError> {
    let push = base.input.push.unwrap_or(Push {
        force: 200.0,
        t0: 5.0,
        duration: 0.2,
    });
    let sign = if push.force < 0.0 { -1.0 } else { 1.0 };
    let with = |f: f64| {
        let mut s = base.clone();
        s.input.push = Some(Push {
            force: sign * f,
            ..push
        });
        s
    };
    let (mut lo, mut hi) = (0.0, push.force.abs().max(1.0));
    if !stays_up(&with(lo))? {
        return Err(ScenarioError::Field {
            key: "control".into(),
            msg: "the rider falls even without a push".into(),
        });
    }
    while stays_up(&with(hi))? {
        lo = hi;
        hi *= 2.0;
        if hi > 1e7 {
            return Err(ScenarioError::Field {
                key: "input.push".into(),
                msg: "no push up to 1e7 N makes the rider fall".into(),
            });
        }
    }
    while hi - lo > 1e-9 * hi {
        let mid = 0.5 * (lo + hi);
        if stays_up(&with(mid))? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(PushLimit {
        force: lo,
        t0: push.t0,
        duration: push.duration,
        falls_at_110_percent: !stays_up(&with(1.1 * lo))?,
    })
}

/// The push limit in one direction, counting the speed limit: a ride that stays up but
/// passes 20 km/h after the push has not survived it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DirectedLimit {
    /// +1 pushes forward (+x), −1 backward.
    pub direction: f64,
    /// The largest push magnitude [N] survived within the speed limit.
    pub force: f64,
    /// What stops a larger push: "fall" or "speed_limit".
    pub limited_by: &'static str,
    /// The ride's max |ẋ| [m/s] at the limit.
    pub max_speed: f64,
}

/// [`DirectedLimit`] forward and backward, for the push's t0 and duration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PushLimits {
    pub t0: f64,
    pub duration: f64,
    /// The speed limit every ride must keep to [m/s].
    pub speed_limit: f64,
    pub forward: DirectedLimit,
    pub backward: DirectedLimit,
}

/// (stayed up, max |ẋ|) of one controlled ride.
fn ride_outcome(s: &Scenario) -> Result<(bool, f64), ScenarioError> {
    let run = s.setup()?.run().map_err(|e| ScenarioError::Field {
        key: "simulation".into(),
        msg: e.to_string(),
    })?;
    let up = run.closed_loop.is_some_and(|c| c.stayed_up);
    Ok((up, run.max_speed.v))
}

/// Bisects the push force in both directions between a ride that stays up within the
/// speed limit and one that falls or speeds, to 1e-9 relative.
pub fn push_limits(base: &Scenario) -> Result<PushLimits, ScenarioError> {
    let push = base.input.push.unwrap_or(Push {
        force: 200.0,
        t0: 5.0,
        duration: 0.2,
    });
    let limit = SPEED_LIMIT * (1.0 + 1e-9);
    let ok = |f: f64| -> Result<(bool, bool, f64), ScenarioError> {
        let mut s = base.clone();
        s.input.push = Some(Push { force: f, ..push });
        let (up, v) = ride_outcome(&s)?;
        Ok((up && v <= limit, up, v))
    };
    if !ok(0.0)?.0 {
        return Err(ScenarioError::Field {
            key: "control".into(),
            msg: "the ride falls or passes 20 km/h even without a push".into(),
        });
    }
    let one = |sign: f64| -> Result<DirectedLimit, ScenarioError> {
        let (mut lo, mut hi) = (0.0, push.force.abs().max(1.0));
        while ok(sign * hi)?.0 {
            lo = hi;
            hi *= 2.0;
            if hi > 1e7 {
                return Err(ScenarioError::Field {
                    key: "input.push".into(),
                    msg: "no push up to 1e7 N makes the rider fall or pass 20 km/h".into(),
                });
            }
        }
        while hi - lo > 1e-9 * hi {
            let mid = 0.5 * (lo + hi);
            if ok(sign * mid)?.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let (_, up_above, _) = ok(sign * hi)?;
        Ok(DirectedLimit {
            direction: sign,
            force: lo,
            limited_by: if up_above { "speed_limit" } else { "fall" },
            max_speed: ok(sign * lo)?.2,
        })
    };
    Ok(PushLimits {
        t0: push.t0,
        duration: push.duration,
        speed_limit: SPEED_LIMIT,
        forward: one(1.0)?,
        backward: one(-1.0)?,
    })
}

/// One sampled rider and how the ride went.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    pub index: u64,
    pub user_mass: f64,
    pub com_distance: f64,
    pub user_inertia: f64,
    /// φ0 = θ0 + β [rad].
    pub lean0: f64,
    pub stayed_up: bool,
    pub max_speed: f64,
    pub max_lean: f64,
    pub max_force: f64,
    pub pass: bool,
    pub error: Option<&'static str>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Robustness {
    pub samples: u64,
    pub seed: u64,
    pub passed: u64,
    pub pass_fraction: f64,
    /// The failed sample with the largest lean, or, if none failed, the passing sample
    /// closest to the speed limit.
    pub worst: Option<Sample>,
}

/// The rider population of the issue: mass U(40, 120) kg, L_G U(0.8, 1.2) m, I_Gu scaled
/// as 20·(m/61)·L_G², initial lean φ0 U(−0.1, 0.1) rad; a 30 s cruise at 4 m/s on gains
/// designed for the nominal rider. Sample i draws from its own PCG stream seeded by
/// (seed, i), so the result does not depend on the thread count.
pub fn robustness(base: &Scenario, n: u64, seed: u64) -> (Robustness, Vec<Sample>) {
    let samples: Vec<Sample> = (0..n)
        .into_par_iter()
        .map(|i| {
            let mut rng =
                rand_pcg::Pcg64Mcg::seed_from_u64(seed ^ i.wrapping_mul(0x9E37_79B9_7F4A_7C15));
            // Uniform on [lo, hi) from the top 53 bits.
            let mut uniform = |lo: f64, hi: f64| {
                lo + (hi - lo) * ((rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
            };
            let m = uniform(40.0, 120.0);
            let l = uniform(0.8, 1.2);
            let lean0 = uniform(-0.1, 0.1);
            let mut s = base.clone();
            s.vehicle.user_mass = m;
            s.vehicle.com_distance = l;
            s.vehicle.user_inertia = 20.0 * (m / 61.0) * l * l;
            s.initial.theta = lean0 - s.input.beta;
            let mut out = Sample {
                index: i,
                user_mass: m,
                com_distance: l,
                user_inertia: s.vehicle.user_inertia,
                lean0,
                stayed_up: false,
                max_speed: f64::NAN,
                max_lean: f64::NAN,
                max_force: f64::NAN,
                pass: false,
                error: None,
            };
            match s.setup().map(|st| st.run()) {
                Ok(Ok(run)) => {
                    let c = run.closed_loop.expect("a controlled run");
                    out.stayed_up = c.stayed_up;
                    out.max_speed = run.max_speed.v;
                    out.max_lean = c.max_lean;
                    out.max_force = c.max_force;
                    out.pass = c.stayed_up && run.max_speed.v <= SPEED_LIMIT;
                }
                Ok(Err(_)) => out.error = Some("simulation failed"),
                Err(_) => out.error = Some("invalid sample"),
            }
            out
        })
        .collect();
    let passed = samples.iter().filter(|s| s.pass).count() as u64;
    let worst = samples
        .iter()
        .filter(|s| !s.pass)
        .max_by(|a, b| a.max_lean.total_cmp(&b.max_lean))
        .or_else(|| {
            samples
                .iter()
                .max_by(|a, b| a.max_speed.total_cmp(&b.max_speed))
        })
        .copied();
    (
        Robustness {
            samples: n,
            seed,
            passed,
            pass_fraction: passed as f64 / n.max(1) as f64,
            worst,
        },
        samples,
    )
}

pub const SAMPLE_CSV_HEADER: &str = "index,user_mass [kg],com_distance [m],user_inertia [kg*m^2],lean0 [rad],stayed_up,max_speed [m/s],max_lean [rad],max_force [N],pass,error";

pub fn sample_csv(samples: &[Sample]) -> String {
    let mut s = String::from(SAMPLE_CSV_HEADER);
    s.push('\n');
    for x in samples {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            x.index,
            x.user_mass,
            x.com_distance,
            x.user_inertia,
            x.lean0,
            x.stayed_up,
            x.max_speed,
            x.max_lean,
            x.max_force,
            x.pass,
            x.error.unwrap_or("")
        ));
    }
    s
}
