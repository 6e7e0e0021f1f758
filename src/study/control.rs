//! What a designer asks of a controller: the largest push it survives, and how it fares
//! over a population of riders (a seeded Monte Carlo, run in parallel).

use crate::control::SPEED_LIMIT;
use crate::error::Kind;
use crate::model::Push;
use crate::scenario::{ControlKind, Scenario, ScenarioError};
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

/// Push-limit and robustness study a controller: an open-loop scenario is bad input.
fn require_controller(base: &Scenario, what: &str) -> Result<(), ScenarioError> {
    if base.control.kind != ControlKind::Lqr {
        return Err(ScenarioError::Field {
            key: "control.kind".into(),
            msg: format!(
                "\"none\": {what} needs a controlled scenario (control.kind = \"lqr\"); set it in the scenario file or with --set control.kind=lqr"
            ),
        });
    }
    Ok(())
}

/// The push limit in one direction, counting the speed limit: a ride that stays up but
/// passes 20 km/h after the push has not survived it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DirectedLimit {
    /// +1 pushes forward (+x), −1 backward.
    pub direction: f64,
    /// The largest push magnitude \[N\] survived within the speed limit.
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
    let run = s
        .setup()?
        .run()
        .map_err(|e| ScenarioError::source(Kind::Failure, "simulation", e))?;
    let up = run.closed_loop.is_some_and(|c| c.stayed_up);
    Ok((up, run.max_speed.v))
}

/// Bisects the push force in both directions between a ride that stays up within the
/// speed limit and one that falls or speeds, to 1e-9 relative.
pub fn push_limits(base: &Scenario) -> Result<PushLimits, ScenarioError> {
    require_controller(base, "push-limit")?;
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

/// The most samples `robustness` takes: about an hour on 16 cores.
pub const MAX_SAMPLES: u64 = 1_000_000;
/// Samples run in parallel per block; results stream out block by block, so memory
/// does not grow with the sample count.
const BLOCK: u64 = 4096;

/// One sampled rider and how the ride went. The ride's numbers are None when the run
/// failed (`error` says why).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Sample {
    pub index: u64,
    pub user_mass: f64,
    pub com_distance: f64,
    pub user_inertia: f64,
    /// φ0 = θ0 + β \[rad\].
    pub lean0: f64,
    pub stayed_up: bool,
    pub max_speed: Option<f64>,
    pub max_lean: Option<f64>,
    pub max_force: Option<f64>,
    pub pass: bool,
    pub error: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Robustness {
    pub samples: u64,
    pub seed: u64,
    pub passed: u64,
    pub pass_fraction: f64,
    /// Samples whose run failed (a result, counted apart from the riders who fell).
    pub failed: u64,
    /// The lowest-numbered failed run, with its reason.
    pub first_failure: Option<Sample>,
    /// Of the runs that completed: the failed sample with the largest lean, or, if none
    /// failed, the passing sample closest to the speed limit.
    pub worst: Option<Sample>,
}

/// Bad input (or a design failure) in the base scenario, or the sink's error.
#[derive(Debug)]
pub enum RobustnessError<E> {
    Scenario(ScenarioError),
    Sink(E),
}

/// [`robustness_each`] collecting every sample (for small `n`).
pub fn robustness(
    base: &Scenario,
    n: u64,
    seed: u64,
) -> Result<(Robustness, Vec<Sample>), ScenarioError> {
    let mut all = vec![];
    let summary = robustness_each(base, n, seed, |block| {
        all.extend_from_slice(block);
        Ok::<(), std::convert::Infallible>(())
    })
    .map_err(|e| match e {
        RobustnessError::Scenario(e) => e,
        RobustnessError::Sink(never) => match never {},
    })?;
    Ok((summary, all))
}

/// The rider population of the issue: mass U(40, 120) kg, L_G U(0.8, 1.2) m, I_Gu scaled
/// as 20·(m/61)·L_G², initial lean φ0 U(−0.1, 0.1) rad; a 30 s cruise at 4 m/s on gains
/// designed for the nominal rider (the scenario's vehicle unless it names a
/// `control.design_vehicle`). Sample i draws from its own PCG stream seeded by
/// (seed, i), so the result does not depend on the thread count. `sink` gets the
/// samples in index order, a block at a time.
pub fn robustness_each<E>(
    base: &Scenario,
    n: u64,
    seed: u64,
    sink: impl FnMut(&[Sample]) -> Result<(), E>,
) -> Result<Robustness, RobustnessError<E>> {
    Ok(robustness_slice(base, n, seed, 0..n, sink)?.finish(n, seed))
}

/// Samples `span` of the `n` of [`robustness_each`] (a shard's slice), and their tally.
/// Each sample's stream depends on (seed, index) alone, so that slices put together
/// give what one run gives.
pub fn robustness_slice<E>(
    base: &Scenario,
    n: u64,
    seed: u64,
    span: std::ops::Range<u64>,
    mut sink: impl FnMut(&[Sample]) -> Result<(), E>,
) -> Result<Tally, RobustnessError<E>> {
    let base = robustness_check(base, n).map_err(RobustnessError::Scenario)?;
    let mut tally = Tally::default();
    let mut start = span.start;
    while start < span.end {
        let end = span.end.min(start + BLOCK);
        let block: Vec<Sample> = (start..end)
            .into_par_iter()
            .map(|i| sample(&base, seed, i))
            .collect();
        block.iter().for_each(|s| tally.add(s));
        sink(&block).map_err(RobustnessError::Sink)?;
        start = end;
    }
    Ok(tally)
}

/// The checked base: a controller, an analytic model, the sample count in range, and
/// gains that can be designed (once, here, rather than failing in every sample).
pub fn robustness_check(base: &Scenario, n: u64) -> Result<Scenario, ScenarioError> {
    if !(1..=MAX_SAMPLES).contains(&n) {
        return Err(ScenarioError::Range {
            key: "--samples".into(),
            value: n as f64,
            allowed: format!("in [1, {MAX_SAMPLES}]"),
        });
    }
    require_controller(base, "robustness")?;
    if base.model.uses_tree() {
        return Err(ScenarioError::Field {
            key: "model".into(),
            msg: format!(
                "\"{}\": robustness samples vehicle.user_mass, com_distance and user_inertia, which the {} model does not use (use nonlinear or linear)",
                base.model.name(),
                base.model.name()
            ),
        });
    }
    let mut base = base.clone();
    base.control.design_vehicle.get_or_insert(base.vehicle);
    base.clone().validated()?.lqr_design()?;
    Ok(base)
}

fn sample(base: &Scenario, seed: u64, i: u64) -> Sample {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed ^ i.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    // Uniform on [lo, hi) from the top 53 bits.
    let mut uniform =
        |lo: f64, hi: f64| lo + (hi - lo) * ((rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64);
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
        max_speed: None,
        max_lean: None,
        max_force: None,
        pass: false,
        error: None,
    };
    let run = s
        .setup()
        .map_err(|e| format!("invalid sample: {e}"))
        .and_then(|st| st.run().map_err(|e| format!("simulation failed: {e}")));
    let c = match run {
        Ok(run) => match run.closed_loop {
            Some(c) => (c, run.max_speed.v),
            None => {
                out.error = Some("the run has no controller".into());
                return out;
            }
        },
        Err(e) => {
            out.error = Some(e);
            return out;
        }
    };
    let (c, v) = c;
    if let Some((what, x)) = [
        ("max_speed", v),
        ("max_lean", c.max_lean),
        // Robustness rides the planar controller, which always has one.
        ("max_force", c.max_force.unwrap_or(f64::NAN)),
    ]
    .into_iter()
    .find(|(_, x)| !x.is_finite())
    {
        out.error = Some(format!("the run's {what} is {x}"));
        return out;
    }
    out.stayed_up = c.stayed_up;
    out.max_speed = Some(v);
    out.max_lean = Some(c.max_lean);
    out.max_force = c.max_force;
    out.pass = c.stayed_up && v <= SPEED_LIMIT;
    out
}

/// The summary, built one sample at a time in index order; slices' tallies
/// [`Tally::then`] in order give the tally of the whole.
#[derive(Debug, Clone, Default, PartialEq, Serialize, serde::Deserialize)]
pub struct Tally {
    pub passed: u64,
    pub failed: u64,
    pub first_failure: Option<Sample>,
    pub worst_fail: Option<Sample>,
    pub closest_pass: Option<Sample>,
}

/// Whether `new` replaces `old` as the extreme of `key`: ties keep the earlier sample.
fn beats(new: Option<f64>, old: &Option<Sample>, key: fn(&Sample) -> Option<f64>) -> bool {
    old.as_ref()
        .and_then(key)
        .is_none_or(|o| new.is_some_and(|n| n > o))
}

impl Tally {
    /// This tally followed by `later`'s samples (all of higher index).
    pub fn then(mut self, later: Tally) -> Tally {
        self.passed += later.passed;
        self.failed += later.failed;
        self.first_failure = self.first_failure.or(later.first_failure);
        for (mine, theirs, key) in [
            (
                &mut self.worst_fail,
                later.worst_fail,
                (|x: &Sample| x.max_lean) as fn(&Sample) -> Option<f64>,
            ),
            (&mut self.closest_pass, later.closest_pass, |x| x.max_speed),
        ] {
            if let Some(t) = theirs
                && beats(key(&t), mine, key)
            {
                *mine = Some(t);
            }
        }
        self
    }

    /// The summary of `n` samples drawn with `seed`.
    pub fn finish(self, n: u64, seed: u64) -> Robustness {
        Robustness {
            samples: n,
            seed,
            passed: self.passed,
            pass_fraction: self.passed as f64 / n.max(1) as f64,
            failed: self.failed,
            first_failure: self.first_failure,
            worst: self.worst_fail.or(self.closest_pass),
        }
    }

    fn add(&mut self, s: &Sample) {
        if s.error.is_some() {
            self.failed += 1;
            if self.first_failure.is_none() {
                self.first_failure = Some(s.clone());
            }
        } else if s.pass {
            self.passed += 1;
            if beats(s.max_speed, &self.closest_pass, |x| x.max_speed) {
                self.closest_pass = Some(s.clone());
            }
        } else if beats(s.max_lean, &self.worst_fail, |x| x.max_lean) {
            self.worst_fail = Some(s.clone());
        }
    }
}

pub const SAMPLE_CSV_HEADER: &str = "index,user_mass [kg],com_distance [m],user_inertia [kg*m^2],lean0 [rad],stayed_up,max_speed [m/s],max_lean [rad],max_force [N],pass,error";

/// CSV rows for `samples` (no header); a failed run leaves its ride's cells empty and
/// names the error, quoted.
pub fn sample_csv_rows(samples: &[Sample]) -> String {
    let opt = |x: Option<f64>| x.map_or(String::new(), |v| v.to_string());
    let mut s = String::new();
    for x in samples {
        let error = x.error.as_deref().map_or(String::new(), |e| {
            format!("\"{}\"", e.replace('"', "\"\"").replace(['\n', '\r'], " "))
        });
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            x.index,
            x.user_mass,
            x.com_distance,
            x.user_inertia,
            x.lean0,
            x.stayed_up,
            opt(x.max_speed),
            opt(x.max_lean),
            opt(x.max_force),
            x.pass,
            error
        ));
    }
    s
}

/// The whole CSV: header and every row.
pub fn sample_csv(samples: &[Sample]) -> String {
    format!("{SAMPLE_CSV_HEADER}\n{}", sample_csv_rows(samples))
}
