//! Event location on dense output, and the driver that ties steps, restarts and events
//! together.

use super::solver::{Dense, Solver};
use super::tableau::Pair;
use super::{Options, SolveError, State, Stats, System};

/// Upper bound on the number of event functions of one solve (fixed-size bookkeeping).
pub const MAX_EVENTS: usize = 8;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// g goes from negative to non-negative.
    Rising,
    /// g goes from positive to non-positive.
    Falling,
    Either,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EventSpec {
    pub direction: Direction,
    /// Stop the integration at the first such root.
    pub terminal: bool,
}

/// Scalar event functions `g_i(t, y, dy/dt)`; roots are located on the dense output.
pub trait Events<const N: usize> {
    fn specs(&self) -> &[EventSpec];
    fn value(&self, i: usize, t: f64, y: &State<N>, dydt: &State<N>) -> f64;
}

/// Receives what the driver sees. All methods default to doing nothing.
pub trait Observer<const N: usize> {
    /// Whether [`Observer::step`] needs the dense output (costs extra stages on DOP853).
    fn wants_dense(&self) -> bool {
        false
    }
    /// An accepted step `[dense.t0, t_until]` (t_until < dense.t1 on a terminal step),
    /// with the state at `t_until`.
    fn step<const S: usize, const D: usize>(
        &mut self,
        _dense: Option<&Dense<'_, N, S, D>>,
        _t_until: f64,
        _y: &State<N>,
    ) {
    }
    /// A located root of event `index` that lies before any terminal root.
    fn event(&mut self, _index: usize, _t: f64, _y: &State<N>, _dydt: &State<N>) {}
}

impl<const N: usize> Observer<N> for () {}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// Terminal event `i` fired.
    Event(usize),
    /// Reached the end of the time span.
    End,
}

#[derive(Debug, Clone, Copy)]
pub struct Outcome<const N: usize> {
    pub t: f64,
    pub y: State<N>,
    /// dy/dt at `t`: exact at the end of the span, from the dense output at an event.
    pub dydt: State<N>,
    /// dy/dt at the start, `f(t0, y0)`.
    pub dydt0: State<N>,
    pub stop: Stop,
    pub stats: Stats,
}

fn crosses(dir: Direction, g0: f64, g1: f64) -> bool {
    let rising = g0 < 0.0 && g1 >= 0.0;
    let falling = g0 > 0.0 && g1 <= 0.0;
    match dir {
        Direction::Rising => rising,
        Direction::Falling => falling,
        Direction::Either => rising || falling,
    }
}

/// Brent's method on a bracket `[a, b]` with `g(a)·g(b) ≤ 0`, to the resolution of
/// f64 in `t` (a few ulp): the root-finding error is below 1e-13 s for t < 100 s.
pub fn find_root(
    mut g: impl FnMut(f64) -> f64,
    mut a: f64,
    mut b: f64,
    mut fa: f64,
    mut fb: f64,
) -> f64 {
    if fa == 0.0 {
        return a;
    }
    if fb == 0.0 {
        return b;
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * f64::EPSILON * b.abs();
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol || fb == 0.0 {
            return b;
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * xm * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol.copysign(xm) };
        fb = g(b);
    }
    b
}

/// Integrates from `(t0, y0)` to `t_end`, restarting at each breakpoint in `(t0, t_end)`
/// (sorted ascending; others are ignored), locating events and feeding `observer`.
#[allow(clippy::too_many_arguments)]
pub fn integrate<Sys, R, Ev, Obs, const N: usize, const S: usize, const D: usize>(
    mut sys: Sys,
    pair: R,
    opts: Options,
    t0: f64,
    y0: State<N>,
    t_end: f64,
    breakpoints: &[f64],
    events: &Ev,
    observer: &mut Obs,
) -> Result<Outcome<N>, SolveError>
where
    Sys: System<N>,
    R: Pair<S, D>,
    Ev: Events<N> + ?Sized,
    Obs: Observer<N>,
{
    let specs = events.specs();
    assert!(specs.len() <= MAX_EVENTS, "at most {MAX_EVENTS} events");
    let ne = specs.len();
    let mut cuts = breakpoints.iter().copied().filter(|&b| b > t0 && b < t_end);
    let mut seg_end = cuts.next().unwrap_or(t_end);
    sys.enter_piece(t0, seg_end);
    let mut solver = Solver::new(sys, pair, opts, t0, y0)?;
    let mut g_old = [0.0; MAX_EVENTS];
    let refresh = |s: &Solver<Sys, R, N, S, D>, g: &mut [f64; MAX_EVENTS]| {
        for (i, gi) in g.iter_mut().enumerate().take(ne) {
            *gi = events.value(i, s.t(), s.y(), s.f());
        }
    };
    refresh(&solver, &mut g_old);
    let dydt0 = *solver.f();
    let wants_dense = observer.wants_dense();
    loop {
        solver.step(seg_end)?;
        let (t1, y1, f1) = (solver.t(), *solver.y(), *solver.f());
        let mut g_new = [0.0; MAX_EVENTS];
        let mut hits = [(f64::INFINITY, 0usize); MAX_EVENTS];
        let mut n_hits = 0;
        for i in 0..ne {
            g_new[i] = events.value(i, t1, &y1, &f1);
            if crosses(specs[i].direction, g_old[i], g_new[i]) {
                hits[n_hits] = (f64::NAN, i);
                n_hits += 1;
            }
        }
        let mut terminal: Option<(f64, usize)> = None;
        if n_hits > 0 || wants_dense {
            let dense = solver.dense();
            for hit in hits.iter_mut().take(n_hits) {
                let i = hit.1;
                let gt = |t: f64| {
                    let (y, dy) = dense.eval(t);
                    events.value(i, t, &y, &dy)
                };
                hit.0 = find_root(gt, dense.t0, dense.t1, g_old[i], g_new[i]);
                if specs[i].terminal && terminal.is_none_or(|(tt, _)| hit.0 < tt) {
                    terminal = Some((hit.0, i));
                }
            }
            let hits = &mut hits[..n_hits];
            hits.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
            let t_until = terminal.map_or(t1, |(tt, _)| tt);
            for &(t, i) in hits.iter() {
                if t <= t_until && !specs[i].terminal {
                    let (y, dy) = dense.eval(t);
                    observer.event(i, t, &y, &dy);
                }
            }
            if let Some((tt, i)) = terminal {
                let (y, dydt) = dense.eval(tt);
                observer.step(wants_dense.then_some(&dense), tt, &y);
                return Ok(Outcome {
                    t: tt,
                    y,
                    dydt,
                    dydt0,
                    stop: Stop::Event(i),
                    stats: solver.stats(),
                });
            }
            observer.step(wants_dense.then_some(&dense), t1, &y1);
        } else {
            observer.step::<S, D>(None, t1, &y1);
        }
        g_old = g_new;
        if t1 >= seg_end {
            if seg_end >= t_end {
                return Ok(Outcome {
                    t: t1,
                    y: y1,
                    dydt: f1,
                    dydt0,
                    stop: Stop::End,
                    stats: solver.stats(),
                });
            }
            let start = seg_end;
            seg_end = cuts.next().unwrap_or(t_end);
            solver.system_mut().enter_piece(start, seg_end);
            solver.restart()?;
            // Event functions may depend on dy/dt, which can jump here.
            refresh(&solver, &mut g_old);
        }
    }
}
