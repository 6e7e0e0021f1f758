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
/// Ridge starts that go on to an edge search.
const EDGE_STARTS: usize = 3;
/// The in-memory grid that picks the starts.
const MAX_GRID: u64 = 2_000_000;

struct Search {
    start: Point,
    best: Point,
    evaluations: u64,
    iterations: u64,
    converged: bool,
    /// For an edge search, the variable it bisected along.
    ridge: Option<String>,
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
    let mut searches: Vec<Option<Search>> = starts
        .par_iter()
        .map(|&(k, m)| search(study, &vars, k, m, settings))
        .collect();
    // The ridge starts that did best go on along the ridge or speed limit (edge_search).
    let mut ridge_starts: Vec<(f64, u64, u64)> = starts
        .iter()
        .zip(&searches)
        .filter_map(|(&(k, m), s)| Some((s.as_ref()?.best.score, k, m?)))
        .collect();
    ridge_starts.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    ridge_starts.truncate(EDGE_STARTS);
    let edges: Vec<Option<Search>> = ridge_starts
        .par_iter()
        .map(|&(_, k, m)| edge_search(study, &vars, k, m, settings))
        .collect();
    if edges.iter().any(Option::is_some) {
        notes.push(format!(
            "then followed the ridge or speed limit from the {} best ridge starts: each point bisected to the fall-direction flip (and back to the feasible edge) along one variable, the pattern search over the others",
            ridge_starts.len()
        ));
    }
    searches.extend(edges);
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
    if let Some(name) = &winner.ridge {
        notes.push(format!(
            "the best point came from an edge search, bisected along {name}"
        ));
    }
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

/// The search around one grid variant: its scenario, the variables, and a counter of
/// the simulations run.
struct Problem<'a> {
    study: &'a Study,
    objective: super::select::Objective,
    base: Scenario,
    vars: Vec<Variable>,
    evaluations: std::cell::Cell<u64>,
}

impl<'a> Problem<'a> {
    /// Around grid variant `k`: everything not searched stays at its values.
    fn new(study: &'a Study, template: &[Variable], k: u64) -> Option<Problem<'a>> {
        let mut idx = vec![0; study.axes.len()];
        study.indices(k, &mut idx);
        let base = study.variant_at(&idx).ok()?;
        let vars = template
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
        Some(Problem {
            study,
            objective: study.objective?,
            base,
            vars,
            evaluations: std::cell::Cell::new(0),
        })
    }

    fn run(&self, x: &[f64]) -> Option<(Scenario, Run)> {
        self.evaluations.set(self.evaluations.get() + 1);
        let mut s = self.base.clone();
        apply(&self.vars, x, &mut s).ok()?;
        s.validate().ok()?;
        let run = s.setup().ok()?.run().ok()?;
        Some((s, run))
    }

    /// The point at `x` if it is feasible (the extreme barrier).
    fn eval(&self, x: &[f64]) -> Option<Point> {
        let (scenario, run) = self.run(x)?;
        self.point(x, scenario, run)
    }

    /// A finished run at `x` as a point, if it is feasible.
    fn point(&self, x: &[f64], scenario: Scenario, run: Run) -> Option<Point> {
        if !self.study.constraints.iter().all(|c| c.holds(&run)) {
            return None;
        }
        let score = self.objective.score(self.objective.metric.of(&run));
        score.is_finite().then(|| Point {
            x: x.to_vec(),
            scenario,
            run,
            score,
        })
    }

    fn backward(&self, x: &[f64]) -> Option<bool> {
        Some(self.run(x)?.1.end.reason == crate::sim::EndReason::FellBackward)
    }

    /// The search variables at grid indices `idx`.
    fn x_of(&self, idx: &[usize]) -> Vec<f64> {
        self.vars
            .iter()
            .map(|v| match &v.kind {
                Kind::Param(_) => self
                    .study
                    .axes
                    .iter()
                    .zip(idx)
                    .find(|(a, _)| a.key == v.name)
                    .map(|(a, &i)| a.values[i])
                    .unwrap_or(0.0),
                Kind::LeanSum { .. } => {
                    let s = self
                        .study
                        .variant_at(idx)
                        .unwrap_or_else(|_| self.base.clone());
                    s.initial.theta + s.input.beta
                }
            })
            .collect()
    }

    fn grid_x(&self, k: u64) -> Vec<f64> {
        let mut idx = vec![0; self.study.axes.len()];
        self.study.indices(k, &mut idx);
        self.x_of(&idx)
    }

    /// On the segment x(t) = a + t·(b − a), where a falls one way and b the other: the
    /// best feasible point on a's side next to the flip. Bisects the flip to adjacent
    /// doubles; if the point there breaks a constraint, bisects back to the feasible
    /// edge. This is where the best points lie: on the ridge, or on the speed limit
    /// next to it.
    fn edge(&self, a: &[f64], b: &[f64]) -> Option<Point> {
        let at = |t: f64| -> Vec<f64> {
            a.iter()
                .zip(b)
                .zip(&self.vars)
                .map(|((p, q), v)| (p + t * (q - p)).clamp(v.lower, v.upper))
                .collect()
        };
        let side = self.backward(a)?;
        if a == b || self.backward(b).is_none_or(|s| s == side) {
            return None;
        }
        // 2⁻⁴⁶ of the segment: below an ulp of the variables it spans.
        let bisect = |holds: &dyn Fn(f64) -> bool, mut lo: f64, mut hi: f64| {
            for _ in 0..46 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if holds(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            lo
        };
        let ridge = bisect(&|t| self.backward(&at(t)) == Some(side), 0.0, 1.0);
        if let Some(p) = self.eval(&at(ridge)) {
            return Some(p);
        }
        // A feasible point on a's side to bisect from: a itself, or further back.
        let back = [0.0, -1.0, -2.0, -4.0].into_iter().find(|&t| {
            let x = at(t);
            self.run(&x).is_some_and(|(s, run)| {
                (run.end.reason == crate::sim::EndReason::FellBackward) == side
                    && self.point(&x, s, run).is_some()
            })
        })?;
        let edge = bisect(&|t| self.eval(&at(t)).is_some(), back, ridge);
        self.eval(&at(edge))
    }

    /// Generalised pattern search from `start` over `pos`, the values of the variables
    /// `dims` (in whatever coordinates `f` takes), within their bounds, until the mesh is
    /// below `tol` of each range.
    fn pattern(
        &self,
        dims: &[usize],
        pos: Vec<f64>,
        start: Point,
        f: &dyn Fn(&[f64]) -> Option<Point>,
        settings: &Settings,
        ridge: Option<String>,
    ) -> Search {
        let pick = |g: fn(&Variable) -> f64| -> Vec<f64> {
            dims.iter().map(|&i| g(&self.vars[i])).collect()
        };
        let (lower, upper) = (pick(|v| v.lower), pick(|v| v.upper));
        let floor: Vec<f64> = dims
            .iter()
            .map(|&i| settings.tol * (self.vars[i].upper - self.vars[i].lower))
            .collect();
        let max_evaluations = settings.max_evaluations;
        let n = pos.len();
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
        let mut mesh = pick(|v| v.step);
        let (mut pos, mut cur) = (pos, start.clone());
        let (mut iterations, mut converged, mut first) = (0u64, false, 0usize);
        while self.evaluations.get() < max_evaluations {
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
            let mut tried: Vec<Vec<f64>> = Vec::with_capacity(polls.len());
            for kk in 0..polls.len() {
                let d = &polls[(first + kk) % polls.len()];
                let y: Vec<f64> = (0..n)
                    .map(|i| (pos[i] + mesh[i] * d[i]).clamp(lower[i], upper[i]))
                    .collect();
                // In one dimension the turning basis repeats ±1, and clamping can map
                // two polls to one point: each point is run once.
                if y == pos || tried.contains(&y) {
                    continue;
                }
                tried.push(y.clone());
                if let Some(p) = f(&y)
                    && p.score > cur.score
                {
                    (pos, cur) = (y, p);
                    first = ((first + kk) % polls.len()).min(dirs.len() - 1);
                    moved = true;
                    break;
                }
            }
            if moved {
                // A successful direction is tried again with a longer step.
                for (m, (lo, hi)) in mesh.iter_mut().zip(lower.iter().zip(&upper)) {
                    *m = (*m * 2.0).min(hi - lo);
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
        Search {
            start,
            best: cur,
            evaluations: self.evaluations.get(),
            iterations,
            converged,
            ridge,
        }
    }
}

/// One pattern search from grid variant `k`; None when that variant is not feasible.
/// With `toward`, a neighbour that falls the other way, the search starts from
/// [`Problem::edge`] between them: on the ridge or the speed limit next to it.
fn search(
    study: &Study,
    template: &[Variable],
    k: u64,
    toward: Option<u64>,
    settings: &Settings,
) -> Option<Search> {
    let pb = Problem::new(study, template, k)?;
    let x0 = pb.grid_x(k);
    let mut start = pb.eval(&x0)?;
    if let Some(m) = toward
        && let Some(p) = pb.edge(&x0, &pb.grid_x(m))
        && p.score > start.score
    {
        start = p;
    }
    let dims: Vec<usize> = (0..pb.vars.len()).collect();
    Some(pb.pattern(
        &dims,
        start.x.clone(),
        start,
        &|x| pb.eval(x),
        settings,
        None,
    ))
}

/// The edge search from a ridge start: grid variant `k` and its neighbour `m` fall
/// opposite ways and differ in one variable `j`. For the other variables z, the point
/// is [`Problem::edge`] along j (between k's and m's values, widened once each way if
/// the flip has moved out), so the pattern search runs over z along the ridge or the
/// speed limit, where a search in all variables stalls: both are oblique and one of
/// them is a discontinuity.
fn edge_search(
    study: &Study,
    template: &[Variable],
    k: u64,
    m: u64,
    settings: &Settings,
) -> Option<Search> {
    let pb = Problem::new(study, template, k)?;
    let (xk, xm) = (pb.grid_x(k), pb.grid_x(m));
    let j = (0..xk.len()).find(|&i| xk[i] != xm[i])?;
    let others: Vec<usize> = (0..xk.len()).filter(|&i| i != j).collect();
    if others.is_empty() {
        return None;
    }
    let (lo_j, hi_j) = (pb.vars[j].lower, pb.vars[j].upper);
    let d = xm[j] - xk[j];
    let on_ridge = |z: &[f64]| -> Option<Point> {
        let with = |v: f64| -> Vec<f64> {
            let mut x = xk.clone();
            for (&i, &zi) in others.iter().zip(z) {
                x[i] = zi;
            }
            x[j] = v.clamp(lo_j, hi_j);
            x
        };
        [(0.0, 1.0), (-1.0, 0.0), (1.0, 2.0)]
            .iter()
            .find_map(|&(a, b)| pb.edge(&with(xk[j] + a * d), &with(xk[j] + b * d)))
    };
    let z0: Vec<f64> = others.iter().map(|&i| xk[i]).collect();
    let start = on_ridge(&z0)?;
    let ridge = Some(pb.vars[j].name.clone());
    Some(pb.pattern(&others, z0, start, &on_ridge, settings, ridge))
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
            "method": "pattern search with extreme barrier (coordinate, diagonal and turning polls, mesh halving), then edge searches along the fall-direction ridge or the constraint edge",
            "notes": self.notes,
            "version": crate::VERSION,
        })
    }
}
