//! `dicycle optimize`: a bounded, constrained, derivative-free search over a study's
//! numeric ranges, started from the grid's best feasible variant.
//!
//! The distance has a ridge where forward falls meet backward falls (it is not even
//! continuous there), and the best points sit on that ridge or on the speed limit. So
//! this is a generalised pattern search (Torczon; Audet & Dennis) with an *extreme
//! barrier*: an infeasible or failed point is simply rejected, and no gradient or
//! smoothness is assumed. It polls ±each coordinate and ±each diagonal pair
//! (ridges are rarely axis-aligned), moves to the first improvement, and halves the mesh
//! when a poll fails, until the mesh is below `tol` of each variable's range. The result
//! is a point no poll direction improves at the final mesh: a local optimum on the
//! feasible set, located on a ridge or constraint to about `tol` × range.
//!
//! Under the `handlebar` rule θ0 and β enter the analytic models only through θ0 + β
//! (docs/model.md), so when both are varied the objective is flat along θ0 − β. The
//! search then runs over φ0 = θ0 + β and says so.

use super::param::Param;
use super::{Study, StudyError, Target};
use crate::scenario::Scenario;
use crate::sim::{Run, StopRule};
use serde_json::{Map, Value, json};

/// One search variable: a study key, or the sum θ0 + β.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub lower: f64,
    pub upper: f64,
    /// The first mesh size (the grid step where there is one).
    pub step: f64,
    kind: Kind,
}

#[derive(Debug, Clone, PartialEq)]
enum Kind {
    Param(Param),
    /// φ0 = θ0 + β with β kept as close as possible to `beta0`.
    LeanSum {
        beta0: f64,
        theta: (f64, f64),
        beta: (f64, f64),
    },
}

#[derive(Debug, Clone)]
pub struct Point {
    pub x: Vec<f64>,
    pub scenario: Scenario,
    pub run: Run,
    pub score: f64,
}

#[derive(Debug, Clone)]
pub struct Optimum {
    pub variables: Vec<Variable>,
    pub start: Point,
    pub best: Point,
    pub evaluations: u64,
    pub iterations: u64,
    pub converged: bool,
    pub notes: Vec<String>,
    /// The grid's best variant, as the sweep reports it, and its score.
    pub grid_best: Value,
    pub grid_score: f64,
}

pub struct Settings {
    /// Final mesh as a fraction of each variable's range.
    pub tol: f64,
    pub max_evaluations: u64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            tol: 1e-10,
            max_evaluations: 20_000,
        }
    }
}

fn variables(
    study: &Study,
    best_idx: &[usize],
    notes: &mut Vec<String>,
) -> Result<Vec<Variable>, StudyError> {
    let bad = |msg: &str| StudyError::Field {
        key: "vary".into(),
        msg: msg.into(),
    };
    let mut vars = Vec::new();
    let ranged: Vec<(usize, Param)> = study
        .axes
        .iter()
        .enumerate()
        .filter_map(|(i, a)| match (a.target.clone(), &a.range) {
            (Target::Param(p), Some(r)) if r.to > r.from => Some((i, p)),
            _ => None,
        })
        .collect();
    let find = |p: Param| ranged.iter().find(|(_, q)| *q == p).map(|(i, _)| *i);
    let lean = (find(Param::Theta0), find(Param::Beta));
    // Under `handlebar`, θ0 and β enter only as θ0 + β: exactly for the analytic models,
    // and for a tree whose lean-joint masses all hang on the handlebar.
    let multibody = study.base.model == crate::model::ModelKind::Multibody
        || study
            .axes
            .iter()
            .any(|a| a.models.contains(&crate::model::ModelKind::Multibody));
    let symmetric = !multibody || {
        let mut s = study.base.clone();
        s.model = crate::model::ModelKind::Multibody;
        s.multibody_tree()
            .is_ok_and(|(tree, _)| tree.beta_symmetric)
    };
    let fused = study.base.stop.rule == StopRule::Handlebar
        && symmetric
        && lean.0.is_some()
        && lean.1.is_some();
    for &(i, p) in &ranged {
        let r = study.axes[i].range.as_ref().expect("ranged");
        if fused && (p == Param::Theta0 || p == Param::Beta) {
            continue;
        }
        vars.push(Variable {
            name: study.axes[i].key.clone(),
            lower: r.from,
            upper: r.to,
            step: r.step,
            kind: Kind::Param(p),
        });
    }
    if let (true, Some(ti), Some(bi)) = (fused, lean.0, lean.1) {
        let (t, b) = (
            study.axes[ti].range.as_ref().expect("ranged"),
            study.axes[bi].range.as_ref().expect("ranged"),
        );
        let beta0 = study.axes[bi].values[best_idx[bi]];
        vars.push(Variable {
            name: "initial.theta+input.beta".into(),
            lower: t.from + b.from,
            upper: t.to + b.to,
            step: t.step.min(b.step),
            kind: Kind::LeanSum {
                beta0,
                theta: (t.from, t.to),
                beta: (b.from, b.to),
            },
        });
        notes.push(
            "under the handlebar stop rule initial.theta and input.beta enter only through their sum phi0 = theta0 + beta, \
             so the objective is exactly flat along theta0 - beta; the search ran over phi0, keeping beta as close as \
             possible to the grid best's"
                .into(),
        );
    }
    if vars.is_empty() {
        return Err(bad(
            "optimize needs at least one varied key given as a range { from, to, step } with from < to",
        ));
    }
    Ok(vars)
}

fn apply(vars: &[Variable], x: &[f64], s: &mut Scenario) -> Result<(), String> {
    for (v, &xi) in vars.iter().zip(x) {
        match &v.kind {
            Kind::Param(p) => p.apply(&v.name, s, xi)?,
            Kind::LeanSum { beta0, theta, beta } => {
                let th = (xi - beta0).clamp(theta.0, theta.1);
                let b = (xi - th).clamp(beta.0, beta.1);
                s.initial.theta = xi - b;
                s.input.beta = b;
            }
        }
    }
    Ok(())
}

/// The best feasible variants to start from, beside the ridge starts.
const TOP_STARTS: usize = 8;
/// Starts next to a fall-direction flip: the distance peaks there, in a sliver that a
/// start elsewhere rarely reaches, so every flip gets a start, up to this many.
const MAX_RIDGE_STARTS: usize = 64;
/// The in-memory grid that picks the starts.
const MAX_GRID: u64 = 2_000_000;

struct Search {
    start: Point,
    best: Point,
    evaluations: u64,
    iterations: u64,
    converged: bool,
}

/// Runs the grid, picks starts (the best feasible variants, and the feasible neighbours
/// of a fall-direction flip, which bracket the ridge), and runs a pattern search from
/// each in parallel. The best result wins; ties go to the earlier start.
pub fn optimize(study: &Study, settings: &Settings) -> Result<Optimum, StudyError> {
    use rayon::prelude::*;
    let bad = |key: &str, msg: &str| StudyError::Field {
        key: key.into(),
        msg: msg.into(),
    };
    let objective = study.objective.ok_or_else(|| {
        bad(
            "objective",
            "optimize needs an objective, such as objective = \"maximize end.x\"",
        )
    })?;
    let count = study.count();
    if count > MAX_GRID {
        return Err(bad(
            "vary",
            &format!("{count} grid variants; optimize starts from a grid of at most {MAX_GRID}"),
        ));
    }
    // (score if feasible, fell backward?) per variant.
    let grid: Vec<(Option<f64>, Option<bool>)> = (0..count)
        .into_par_iter()
        .map(|k| {
            let Ok(s) = study.variant(k) else {
                return (None, None);
            };
            let Ok(run) = s
                .setup()
                .map_err(|e| e.to_string())
                .and_then(|s| s.run().map_err(|e| e.to_string()))
            else {
                return (None, None);
            };
            let feasible = study.constraints.iter().all(|c| c.holds(&run));
            let score = objective.score(objective.metric.of(&run));
            (
                feasible.then_some(score).filter(|v| v.is_finite()),
                Some(run.end.reason == crate::sim::EndReason::FellBackward),
            )
        })
        .collect();
    let mut ranked: Vec<u64> = (0..count)
        .filter(|&k| grid[k as usize].0.is_some())
        .collect();
    ranked.sort_by(|&a, &b| {
        grid[b as usize]
            .0
            .partial_cmp(&grid[a as usize].0)
            .expect("finite")
            .then(a.cmp(&b))
    });
    let Some(&best_k) = ranked.first() else {
        return Err(bad(
            "constraints",
            "no grid variant is feasible, so there is no start for the search; widen the ranges or relax the constraints",
        ));
    };
    let n_axes = study.axes.len();
    let neighbours = |k: u64| -> Vec<u64> {
        let mut idx = vec![0; n_axes];
        study.indices(k, &mut idx);
        let mut out = Vec::new();
        for ax in 0..n_axes {
            for delta in [-1i64, 1] {
                let j = idx[ax] as i64 + delta;
                if j < 0 || j >= study.axes[ax].len() as i64 {
                    continue;
                }
                let mut other = idx.clone();
                other[ax] = j as usize;
                // Invert the mixed-radix index (grid mode; zip has no neighbours).
                if study.mode == super::Mode::Grid {
                    let kk = other
                        .iter()
                        .zip(&study.axes)
                        .fold(0u64, |acc, (&i, a)| acc * a.len() as u64 + i as u64);
                    out.push(kk);
                }
            }
        }
        out
    };
    // Feasible variants with a neighbour that falls the other way, and that neighbour.
    let ridge = ranked.iter().copied().filter_map(|k| {
        neighbours(k)
            .into_iter()
            .find(|&m| grid[m as usize].1.is_some() && grid[m as usize].1 != grid[k as usize].1)
            .map(|m| (k, Some(m)))
    });
    let mut starts: Vec<(u64, Option<u64>)> = vec![(best_k, None)];
    for (k, m) in ranked
        .iter()
        .map(|&k| (k, None))
        .take(TOP_STARTS)
        .chain(ridge.take(MAX_RIDGE_STARTS))
    {
        if !starts.contains(&(k, m)) {
            starts.push((k, m));
        }
    }
    let mut best_idx = vec![0; n_axes];
    study.indices(best_k, &mut best_idx);
    let mut notes = Vec::new();
    let vars = variables(study, &best_idx, &mut notes)?;
    let searches: Vec<Option<Search>> = starts
        .par_iter()
        .map(|&(k, m)| search(study, &vars, k, m, settings))
        .collect();
    let evaluations: u64 = count
        + searches
            .iter()
            .flatten()
            .map(|s| s.evaluations)
            .sum::<u64>();
    let mut found = searches.into_iter().flatten();
    let first = found
        .next()
        .ok_or_else(|| bad("vary", "the grid best does not re-evaluate as feasible"))?;
    let winner = found.fold(
        first,
        |a, b| if b.best.score > a.best.score { b } else { a },
    );
    if starts.len() > 1 {
        notes.push(format!(
            "searched from {} starts (the grid best, the next best variants, and every feasible neighbour of a fall-direction flip, where the distance ridge lies); the best result is reported",
            starts.len()
        ));
    }
    let grid_best = {
        let mut idx = vec![0; n_axes];
        study.indices(best_k, &mut idx);
        let s = study.variant_at(&idx)?;
        let run = s.setup()?.run().map_err(|e| bad("vary", &e.to_string()))?;
        let mut m = Map::new();
        for (a, &i) in study.axes.iter().zip(&idx) {
            m.insert(
                a.key.clone(),
                match a.target {
                    Target::Model => json!(a.models[i].name()),
                    Target::Param(_) => json!(a.values[i]),
                },
            );
        }
        m.insert("end.reason".into(), json!(run.end.reason.name()));
        for metric in study.metric_columns() {
            m.insert(metric.path().into(), json!(metric.of(&run)));
        }
        Value::Object(m)
    };
    Ok(Optimum {
        variables: vars,
        start: winner.start,
        best: winner.best,
        evaluations,
        iterations: winner.iterations,
        converged: winner.converged,
        notes,
        grid_best,
        grid_score: grid[best_k as usize].0.expect("feasible"),
    })
}

/// One pattern search from grid variant `k`; None when that variant is not feasible.
/// One pattern search from grid variant `k`; None when that variant is not feasible.
/// With `toward`, a neighbour that falls the other way, the search first walks from `k`
/// to the ridge between them (bisecting on the fall direction), then back to the last
/// feasible point (bisecting on feasibility), and starts there: on the speed limit,
/// next to the ridge, where the best points lie.
fn search(
    study: &Study,
    template: &[Variable],
    k: u64,
    toward: Option<u64>,
    settings: &Settings,
) -> Option<Search> {
    let objective = study.objective?;
    let mut idx = vec![0; study.axes.len()];
    study.indices(k, &mut idx);
    // Everything not searched stays at this variant's values.
    let base = study.variant_at(&idx).ok()?;
    let vars: Vec<Variable> = template
        .iter()
        .map(|v| match &v.kind {
            Kind::LeanSum { theta, beta, .. } => Variable {
                kind: Kind::LeanSum {
                    beta0: base.input.beta,
                    theta: *theta,
                    beta: *beta,
                },
                ..v.clone()
            },
            Kind::Param(_) => v.clone(),
        })
        .collect();
    let x0: Vec<f64> = vars
        .iter()
        .map(|v| match &v.kind {
            Kind::Param(_) => study
                .axes
                .iter()
                .zip(&idx)
                .find(|(a, _)| a.key == v.name)
                .map(|(a, &i)| a.values[i])
                .unwrap_or(0.0),
            Kind::LeanSum { .. } => base.initial.theta + base.input.beta,
        })
        .collect();
    let evaluations = std::cell::Cell::new(0u64);
    let eval = |x: &[f64]| -> Option<Point> {
        evaluations.set(evaluations.get() + 1);
        let mut s = base.clone();
        apply(&vars, x, &mut s).ok()?;
        s.validate().ok()?;
        let run = s.setup().ok()?.run().ok()?;
        if !study.constraints.iter().all(|c| c.holds(&run)) {
            return None;
        }
        let score = objective.score(objective.metric.of(&run));
        score.is_finite().then(|| Point {
            x: x.to_vec(),
            scenario: s,
            run,
            score,
        })
    };
    let x_of = |idx: &[usize]| -> Vec<f64> {
        vars.iter()
            .map(|v| match &v.kind {
                Kind::Param(_) => study
                    .axes
                    .iter()
                    .zip(idx)
                    .find(|(a, _)| a.key == v.name)
                    .map(|(a, &i)| a.values[i])
                    .unwrap_or(0.0),
                Kind::LeanSum { .. } => {
                    let s = study.variant_at(idx).unwrap_or_else(|_| base.clone());
                    s.initial.theta + s.input.beta
                }
            })
            .collect()
    };
    let mut start = eval(&x0)?;
    if let Some(m) = toward {
        let mut midx = vec![0; study.axes.len()];
        study.indices(m, &mut midx);
        let xm = x_of(&midx);
        let at =
            |t: f64| -> Vec<f64> { x0.iter().zip(&xm).map(|(a, b)| a + t * (b - a)).collect() };
        let backward = |t: f64| -> Option<bool> {
            evaluations.set(evaluations.get() + 1);
            let mut s = base.clone();
            apply(&vars, &at(t), &mut s).ok()?;
            s.validate().ok()?;
            Some(s.setup().ok()?.run().ok()?.end.reason == crate::sim::EndReason::FellBackward)
        };
        // The last t in [lo, hi) for which `holds` (true at lo, false at hi).
        let bisect = |holds: &dyn Fn(f64) -> bool, mut lo: f64, mut hi: f64| {
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if holds(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            lo
        };
        let side = backward(0.0)?;
        if xm != x0 && backward(1.0).is_some_and(|b| b != side) {
            let ridge = bisect(&|t| backward(t) == Some(side), 0.0, 1.0);
            let edge = if eval(&at(ridge)).is_some() {
                ridge
            } else {
                bisect(&|t| eval(&at(t)).is_some(), 0.0, ridge)
            };
            if let Some(p) = eval(&at(edge))
                && p.score > start.score
            {
                start = p;
            }
        }
    }
    let n = vars.len();
    let mut dirs: Vec<Vec<f64>> = Vec::new();
    for i in 0..n {
        for s in [1.0, -1.0] {
            let mut d = vec![0.0; n];
            d[i] = s;
            dirs.push(d);
        }
    }
    for i in 0..n {
        for j in i + 1..n {
            for (si, sj) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                let mut d = vec![0.0; n];
                d[i] = si;
                d[j] = sj;
                dirs.push(d);
            }
        }
    }
    let mut mesh: Vec<f64> = vars.iter().map(|v| v.step).collect();
    let floor: Vec<f64> = vars
        .iter()
        .map(|v| settings.tol * (v.upper - v.lower))
        .collect();
    let mut cur = start.clone();
    let (mut iterations, mut converged, mut first) = (0u64, false, 0usize);
    while evaluations.get() < settings.max_evaluations {
        iterations += 1;
        let mut moved = false;
        // Fixed polls, then ± the columns of a Householder basis that turns each
        // iteration (OrthoMADS): the directions become dense, so the search does not
        // stall where the feasible set's edge is oblique to the fixed ones.
        let polls: Vec<Vec<f64>> = dirs
            .iter()
            .cloned()
            .chain(householder(n, iterations))
            .collect();
        for kk in 0..polls.len() {
            let d = &polls[(first + kk) % polls.len()];
            let y: Vec<f64> = (0..n)
                .map(|i| (cur.x[i] + mesh[i] * d[i]).clamp(vars[i].lower, vars[i].upper))
                .collect();
            if y == cur.x {
                continue;
            }
            if let Some(p) = eval(&y)
                && p.score > cur.score
            {
                cur = p;
                first = ((first + kk) % polls.len()).min(dirs.len() - 1);
                moved = true;
                break;
            }
        }
        if moved {
            // A successful direction is tried again with a longer step.
            for (m, v) in mesh.iter_mut().zip(&vars) {
                *m = (*m * 2.0).min(v.upper - v.lower);
            }
        } else {
            for m in &mut mesh {
                *m *= 0.5;
            }
            if mesh.iter().zip(&floor).all(|(m, f)| m <= f) {
                converged = true;
                break;
            }
        }
    }
    Some(Search {
        start,
        best: cur,
        evaluations: evaluations.get(),
        iterations,
        converged,
    })
}

/// ± the columns of I − 2vvᵀ for a unit v from the Halton sequence (index `k`).
fn householder(n: usize, k: u64) -> Vec<Vec<f64>> {
    const PRIMES: [u64; 8] = [2, 3, 5, 7, 11, 13, 17, 19];
    let halton = |mut i: u64, b: u64| {
        let (mut f, mut r) = (1.0, 0.0);
        while i > 0 {
            f /= b as f64;
            r += f * (i % b) as f64;
            i /= b;
        }
        r
    };
    let mut v: Vec<f64> = (0..n)
        .map(|j| 2.0 * halton(k + 1, PRIMES[j % 8]) - 1.0)
        .collect();
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm == 0.0 {
        return vec![];
    }
    v.iter_mut().for_each(|x| *x /= norm);
    let mut out = Vec::with_capacity(2 * n);
    for c in 0..n {
        let col: Vec<f64> = (0..n)
            .map(|r| f64::from(u8::from(r == c)) - 2.0 * v[r] * v[c])
            .collect();
        out.push(col.iter().map(|x| -x).collect());
        out.push(col);
    }
    out
}

fn point_json(study: &Study, opt: &Optimum, p: &Point) -> Value {
    let mut m = Map::new();
    for (v, x) in opt.variables.iter().zip(&p.x) {
        m.insert(v.name.clone(), json!(x));
    }
    for a in &study.axes {
        let value = match a.target {
            Target::Param(Param::Theta0) => json!(p.scenario.initial.theta),
            Target::Param(Param::Beta) => json!(p.scenario.input.beta),
            // Searched keys are in `x`; the rest stay at the grid best.
            _ => opt.grid_best[&a.key].clone(),
        };
        m.entry(a.key.clone()).or_insert(value);
    }
    let r = &p.run;
    m.insert("end.reason".into(), json!(r.end.reason.name()));
    for metric in study.metric_columns() {
        m.insert(metric.path().into(), json!(metric.of(r)));
    }
    m.insert("feasible".into(), json!(true));
    Value::Object(m)
}

impl Optimum {
    pub fn to_json(&self, study: &Study) -> Value {
        let active: Vec<&str> = study
            .constraints
            .iter()
            .filter(|c| {
                let v = c.metric.of(&self.best.run);
                (v - c.bound).abs() <= 1e-7 * c.bound.abs().max(1.0)
            })
            .map(|c| c.text.as_str())
            .collect();
        json!({
            "variables": self.variables.iter().map(|v| json!({"name": v.name, "lower": v.lower, "upper": v.upper})).collect::<Vec<_>>(),
            "grid_best": self.grid_best,
            "best": point_json(study, self, &self.best),
            "improvement": self.best.score - self.grid_score,
            "active_constraints": active,
            "evaluations": self.evaluations,
            "iterations": self.iterations,
            "starts_from": point_json(study, self, &self.start),
            "converged": self.converged,
            "method": "pattern search with extreme barrier (coordinate and diagonal polls, mesh halving)",
            "notes": self.notes,
            "version": crate::VERSION,
        })
    }
}
