//! Lane-batched integration: W solves of one right-hand side with different
//! parameters advance together, one per lane of `[f64; W]` arrays, so that the stage
//! evaluations and the error norm run in SIMD registers.
//!
//! ```text
//! queue of jobs ─begin (scalar Solver::new)─▶ lane ─┐
//!        ▲                                          ├─ stages, error norm: all lanes at once
//!        └───── next job ◀── Outcome ◀── lane ended ┘  accept/reject, events: lane by lane
//! ```
//!
//! Each lane has its own t, h, error control, rejections, events and end; a lane whose
//! solve ends takes the next job, so lanes stay busy. The result of each solve is
//! bit-identical to [`super::integrate`]'s on the same system: the same operations in
//! the same order (no fused multiply-add), the step control and the event search are
//! the scalar path's own code, and the first point and first step come from the scalar
//! [`Solver::new`]. Only one smooth piece (no breakpoints) and a tableau without extra
//! dense stages (DP5) are taken here; the caller keeps the rest on the scalar path.

// Index loops mirror the tableau formulas and the lane layout.
#![allow(clippy::needless_range_loop)]

use super::events::{Events, Observer, Outcome, Pace, Stop, Tracker};
use super::solver::{Dense, LOG2_ERR_START, Solver, exp2, log2};
use super::tableau::Pair;
use super::{Options, SolveError, State, Stats, System};

/// One value per lane.
pub type Lane<const W: usize> = [f64; W];

/// A right-hand side evaluated for W lanes at once, each with its own parameters.
pub trait LaneRhs<const N: usize, const W: usize> {
    type Params: Copy;
    /// Gives lane `lane` the parameters of its next solve.
    fn load(&mut self, lane: usize, p: &Self::Params);
    /// `dy/dt` of every lane at its `(t, y)`. Lanes without a solve hold stale,
    /// finite values; their rates are ignored.
    fn rates(&self, t: &Lane<W>, y: &[Lane<W>; N]) -> [Lane<W>; N];
}

/// A solve's start, as its scalar solver made it.
pub struct Begin<const N: usize, P> {
    pub params: P,
    pub opts: Options,
    pub t0: f64,
    pub t_end: f64,
    /// The state and `f(t0, y0)`.
    pub y: State<N>,
    pub f: State<N>,
    /// The first step size and the work done for it (Hairer's `hinit`).
    pub h: f64,
    pub stats: Stats,
}

impl<const N: usize, P> Begin<N, P> {
    /// The start `solver` made (what [`super::integrate`] starts from).
    pub fn of<Sys: System<N>, R: Pair<S, D>, const S: usize, const D: usize>(
        solver: &Solver<Sys, R, N, S, D>,
        params: P,
        opts: Options,
        t_end: f64,
    ) -> Self {
        Begin {
            params,
            opts,
            t0: solver.t(),
            t_end,
            y: *solver.y(),
            f: *solver.f(),
            h: solver.h_next(),
            stats: solver.stats(),
        }
    }
}

/// One solve for the lanes: its start, and its events and observer.
pub trait LaneJob<const N: usize> {
    type Params: Copy;
    type Ev: Events<N>;
    type Obs: Observer<N>;
    /// Everything [`super::integrate`] does before its first step: the system entered
    /// on its one piece from `t0` to `t_end`, and the scalar [`Solver::new`].
    fn begin(&mut self) -> Result<Begin<N, Self::Params>, SolveError>;
    fn parts(&mut self) -> (&Self::Ev, &mut Self::Obs);
}

/// Work of a lane run: lane-steps taken by all lanes together, and those of them that
/// ran on a lane without a solve.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LaneWork {
    pub lane_steps: u64,
    pub idle: u64,
}

/// The scalar state of one lane's solve (the SIMD state is in [`Lanes`]).
struct Slot<'j, Ev: ?Sized, Obs, const N: usize> {
    job: usize,
    track: Tracker<'j, Ev, N>,
    obs: &'j mut Obs,
    pace: Pace,
    opts: Options,
    t_end: f64,
    dydt0: State<N>,
    stats: Stats,
    t: f64,
    h: f64,
    log_err_old: f64,
    last_rejected: bool,
}

/// What every lane holds in SIMD layout: `[component][lane]`.
struct Lanes<const N: usize, const W: usize, const S: usize> {
    y: [Lane<W>; N],
    k: [[Lane<W>; N]; S],
    atol: Lane<W>,
    rtol: Lane<W>,
}

/// Integrates every job, W at a time, and returns each one's outcome in job order,
/// with the lanes' work. Results are bit-identical to [`super::integrate`] of the
/// same system with no breakpoints.
#[inline(always)]
pub fn integrate_lanes<L, R, J, const N: usize, const W: usize, const S: usize, const D: usize>(
    mut rhs: L,
    _pair: R,
    jobs: &mut [J],
) -> (Vec<Result<Outcome<N>, SolveError>>, LaneWork)
where
    L: LaneRhs<N, W, Params = J::Params>,
    R: Pair<S, D>,
    J: LaneJob<N>,
{
    assert!(
        S == R::TABLEAU.n_step + 1,
        "the lane path takes tableaus without extra dense stages"
    );
    let mut out: Vec<Option<Result<Outcome<N>, SolveError>>> =
        (0..jobs.len()).map(|_| None).collect();
    let mut lanes = Lanes::<N, W, S> {
        y: [[0.0; W]; N],
        k: [[[0.0; W]; N]; S],
        atol: [0.0; W],
        rtol: [0.0; W],
    };
    let mut slots: [Option<Slot<'_, J::Ev, J::Obs, N>>; W] = std::array::from_fn(|_| None);
    let mut queue = jobs.iter_mut().enumerate();
    let mut work = LaneWork::default();
    loop {
        // Fill the idle lanes from the queue.
        for i in 0..W {
            while slots[i].is_none() {
                let Some((index, job)) = queue.next() else {
                    break;
                };
                match start(&mut rhs, &mut lanes, i, index, job) {
                    Ok(slot) => slots[i] = Some(slot),
                    Err(e) => out[index] = Some(Err(e)),
                }
            }
        }
        let active = slots.iter().filter(|s| s.is_some()).count();
        if active == 0 {
            break;
        }
        work.lane_steps += W as u64;
        work.idle += (W - active) as u64;
        attempt::<L, R, J, N, W, S, D>(&rhs, &mut lanes, &mut slots, &mut out);
    }
    let outcomes = out.into_iter().map(|o| o.expect("every job ran")).collect();
    (outcomes, work)
}

/// Starts job `index` on lane `i`.
fn start<'j, L, J, const N: usize, const W: usize, const S: usize>(
    rhs: &mut L,
    lanes: &mut Lanes<N, W, S>,
    i: usize,
    index: usize,
    job: &'j mut J,
) -> Result<Slot<'j, J::Ev, J::Obs, N>, SolveError>
where
    L: LaneRhs<N, W, Params = J::Params>,
    J: LaneJob<N>,
{
    let b = job.begin()?;
    let (ev, obs) = job.parts();
    let mut track = Tracker::new(ev, obs.wants_dense())?;
    track.enter_piece(b.t0, b.t_end);
    track.refresh(b.t0, &b.y, &b.f);
    rhs.load(i, &b.params);
    for c in 0..N {
        lanes.y[c][i] = b.y[c];
        lanes.k[S - 1][c][i] = b.f[c];
    }
    lanes.atol[i] = b.opts.atol;
    lanes.rtol[i] = b.opts.rtol;
    Ok(Slot {
        job: index,
        track,
        obs,
        pace: Pace::new(b.t0),
        opts: b.opts,
        t_end: b.t_end,
        dydt0: b.f,
        stats: b.stats,
        t: b.t0,
        h: b.h,
        log_err_old: LOG2_ERR_START,
        last_rejected: false,
    })
}

/// One step attempt on every lane: `Solver::step`'s loop body, lanes side by side.
#[inline(always)]
fn attempt<L, R, J, const N: usize, const W: usize, const S: usize, const D: usize>(
    rhs: &L,
    lanes: &mut Lanes<N, W, S>,
    slots: &mut [Option<Slot<'_, J::Ev, J::Obs, N>>; W],
    out: &mut [Option<Result<Outcome<N>, SolveError>>],
) where
    L: LaneRhs<N, W>,
    R: Pair<S, D>,
    J: LaneJob<N>,
{
    let tab = &R::TABLEAU;
    let ns = tab.n_step;
    let mut h = [0.0; W];
    let mut t = [0.0; W];
    let mut landing = [false; W];
    let mut h_min = [0.0; W];
    for i in 0..W {
        let Some(s) = slots[i].as_mut() else { continue };
        match propose(s) {
            Ok((hi, li, mi)) => (h[i], landing[i], h_min[i], t[i]) = (hi, li, mi, s.t),
            Err(e) => return_lane(&mut slots[i], out, Err(e)),
        }
    }
    // The step's stages: k[ns] holds f(t, y) from the last accepted step.
    lanes.k[0] = lanes.k[ns];
    for s in 1..ns {
        let ys = combine(&lanes.y, &h, &tab.a[s], &lanes.k, s);
        let ts: Lane<W> = std::array::from_fn(|i| t[i] + tab.c[s] * h[i]);
        lanes.k[s] = rhs.rates(&ts, &ys);
    }
    let y_new = combine(&lanes.y, &h, &tab.b, &lanes.k, ns);
    let t_new: Lane<W> = std::array::from_fn(|i| {
        if landing[i] {
            slots[i].as_ref().map_or(0.0, |s| s.t_end)
        } else {
            t[i] + h[i]
        }
    });
    let k_last = rhs.rates(&t_new, &y_new);
    let err = error_sums(lanes, &y_new, &k_last, &tab.e, ns);
    let err3 = tab
        .e3
        .as_ref()
        .map(|w3| error_sums(lanes, &y_new, &k_last, w3, ns));
    for i in 0..W {
        let Some(s) = slots[i].as_mut() else { continue };
        s.stats.rhs_evals += ns as u64;
        let lane_y = |v: &[Lane<W>; N]| State::<N>::from_fn(|c, _| v[c][i]);
        let (yn, kn) = (lane_y(&y_new), lane_y(&k_last));
        let finite = yn.iter().chain(kn.iter()).all(|v| v.is_finite());
        let err_sq = if !finite {
            f64::INFINITY
        } else if s.opts.fixed_step.is_some() {
            0.0
        } else {
            norm_sq(h[i], lane_y(&err), err3.as_ref().map(lane_y))
        };
        if err_sq <= 1.0 {
            let ended = accept::<R, J, N, W, S, D>(s, lanes, i, (h[i], t_new[i], err_sq), &yn, &kn);
            for c in 0..N {
                lanes.y[c][i] = yn[c];
                lanes.k[ns][c][i] = kn[c];
            }
            if let Some(result) = ended {
                return_lane(&mut slots[i], out, result);
            }
        } else if let Err(e) = reject(s, tab, h[i], h_min[i], landing[i], finite, err_sq) {
            return_lane(&mut slots[i], out, Err(e));
        }
    }
}

/// Ends lane's solve with `result`; the lane is free for the next job.
fn return_lane<Sl: HasJob, T>(slot: &mut Option<Sl>, out: &mut [Option<T>], result: T) {
    if let Some(s) = slot.take() {
        out[s.job()] = Some(result);
    }
}

trait HasJob {
    fn job(&self) -> usize;
}

impl<Ev: ?Sized, Obs, const N: usize> HasJob for Slot<'_, Ev, Obs, N> {
    fn job(&self) -> usize {
        self.job
    }
}

/// `Solver::step`'s choice of h, its landing on the end and its failures.
#[inline(always)]
fn propose<Ev: ?Sized, Obs, const N: usize>(
    s: &Slot<'_, Ev, Obs, N>,
) -> Result<(f64, bool, f64), SolveError> {
    let t_bound = s.t_end;
    let remaining = t_bound - s.t;
    let mut h = s.h.min(s.opts.h_max);
    let landing =
        h >= remaining * (1.0 - 1e-12) || remaining - h < 1e-12 * remaining.max(s.t.abs());
    if landing {
        h = remaining;
    }
    let h_min = 16.0 * f64::EPSILON * s.t.abs().max(1.0);
    if h < h_min && !landing {
        return Err(SolveError::StepSizeUnderflow { t: s.t, h });
    }
    if s.stats.steps + s.stats.rejected >= s.opts.max_steps {
        return Err(SolveError::TooManySteps {
            t: s.t,
            max: s.opts.max_steps,
        });
    }
    Ok((h, landing, h_min))
}

/// `y + h·Σ_{j<upto} w[j]·k[j]` on every lane, as `solver::combine` does it.
#[inline(always)]
fn combine<const N: usize, const W: usize, const S: usize>(
    y: &[Lane<W>; N],
    h: &Lane<W>,
    w: &[f64; S],
    k: &[[Lane<W>; N]; S],
    upto: usize,
) -> [Lane<W>; N] {
    let mut out = *y;
    for j in 0..upto {
        if w[j] != 0.0 {
            let hw: Lane<W> = std::array::from_fn(|i| h[i] * w[j]);
            for c in 0..N {
                for i in 0..W {
                    out[c][i] += hw[i] * k[j][c][i];
                }
            }
        }
    }
    out
}

/// The error estimate `Σ_j w[j]·k[j]` divided by Hairer's scale, on every lane
/// (`Solver::error_norm_sq` before its sum of squares).
#[inline(always)]
fn error_sums<const N: usize, const W: usize, const S: usize>(
    lanes: &Lanes<N, W, S>,
    y_new: &[Lane<W>; N],
    k_last: &[Lane<W>; N],
    w: &[f64; S],
    ns: usize,
) -> [Lane<W>; N] {
    let mut e = [[0.0; W]; N];
    for j in 0..=ns {
        if w[j] != 0.0 {
            let kj = if j == ns { k_last } else { &lanes.k[j] };
            for c in 0..N {
                for i in 0..W {
                    e[c][i] += w[j] * kj[c][i];
                }
            }
        }
    }
    for c in 0..N {
        for i in 0..W {
            let sk = lanes.atol[i] + lanes.rtol[i] * lanes.y[c][i].abs().max(y_new[c][i].abs());
            e[c][i] /= sk;
        }
    }
    e
}

/// `Solver::error_norm_sq` from the scaled estimates of one lane (nalgebra's own sum
/// of squares, so that its order is the scalar path's).
fn norm_sq<const N: usize>(h: f64, e: State<N>, e3: Option<State<N>>) -> f64 {
    let e5 = e.norm_squared();
    match e3 {
        None => h * h * e5 / N as f64,
        Some(e3) => {
            let e3 = e3.norm_squared();
            if e5 == 0.0 && e3 == 0.0 {
                return 0.0;
            }
            h * h * e5 * e5 / ((e5 + 0.01 * e3) * N as f64)
        }
    }
}

/// `Solver::accept` and `integrate`'s work after an accepted step, for lane `i`: the
/// outcome where the solve ends on this step.
#[allow(clippy::type_complexity)]
fn accept<R, J, const N: usize, const W: usize, const S: usize, const D: usize>(
    s: &mut Slot<'_, J::Ev, J::Obs, N>,
    lanes: &Lanes<N, W, S>,
    i: usize,
    (h, t_new, err_sq): (f64, f64, f64),
    y_new: &State<N>,
    k_last: &State<N>,
) -> Option<Result<Outcome<N>, SolveError>>
where
    R: Pair<S, D>,
    J: LaneJob<N>,
{
    let tab = &R::TABLEAU;
    s.stats.steps += 1;
    let (t_old, y_old) = (s.t, State::<N>::from_fn(|c, _| lanes.y[c][i]));
    let h_done = t_new - s.t;
    s.t = t_new;
    if let Some(hf) = s.opts.fixed_step {
        s.h = hf;
    } else {
        let expo = 1.0 / f64::from(tab.error_order + 1) - 0.75 * tab.beta;
        let log_err = 0.5 * log2(err_sq.max(1e-20));
        let mut fac = 0.9 * exp2(-expo * log_err + tab.beta * s.log_err_old);
        fac = fac.clamp(tab.fac_min, tab.fac_max);
        if s.last_rejected {
            fac = fac.min(1.0);
        }
        s.log_err_old = log_err;
        s.last_rejected = false;
        s.h = h * fac;
    }
    if let Err(e) = s.pace.check(s.t, s.stats, s.t_end, s.opts.max_steps) {
        return Some(Err(e));
    }
    let end = if s.track.needs_dense() {
        let k: [State<N>; S] = std::array::from_fn(|j| {
            if j == S - 1 {
                *k_last
            } else {
                State::<N>::from_fn(|c, _| lanes.k[j][c][i])
            }
        });
        let dense = Dense {
            t0: t_old,
            t1: t_new,
            h: h_done,
            y0: &y_old,
            k: &k,
            p: &tab.p,
        };
        s.track
            .step(Some(&dense), t_new, y_new, k_last, &mut *s.obs)
    } else {
        s.track
            .step::<J::Obs, S, D>(None, t_new, y_new, k_last, &mut *s.obs)
    };
    let outcome = |t, y, dydt, stop| Outcome {
        t,
        y,
        dydt,
        dydt0: s.dydt0,
        stop,
        stats: s.stats,
    };
    match end {
        Some((t, y, dydt, ev)) => Some(Ok(outcome(t, y, dydt, Stop::Event(ev)))),
        None if t_new >= s.t_end => Some(Ok(outcome(t_new, *y_new, *k_last, Stop::End))),
        None => None,
    }
}

/// `Solver::step`'s handling of a rejected step.
fn reject<Ev: ?Sized, Obs, const N: usize, const S: usize, const D: usize>(
    s: &mut Slot<'_, Ev, Obs, N>,
    tab: &super::Tableau<S, D>,
    h: f64,
    h_min: f64,
    landing: bool,
    finite: bool,
    err_sq: f64,
) -> Result<(), SolveError> {
    s.stats.rejected += 1;
    if !finite && h <= h_min {
        return Err(SolveError::NonFinite { t: s.t });
    }
    let remaining = s.t_end - s.t;
    if landing && (h <= h_min || remaining < 1e-12 * s.t.abs()) {
        return Err(SolveError::StepSizeUnderflow { t: s.t, h });
    }
    let fac = if err_sq.is_finite() {
        (0.9 * exp2(-0.5 / f64::from(tab.error_order + 1) * log2(err_sq))).max(tab.fac_min)
    } else {
        0.1
    };
    s.h = h * fac.min(1.0);
    s.last_rejected = true;
    Ok(())
}
