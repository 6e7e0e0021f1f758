//! Event location on dense output, and the driver that ties steps, restarts and events
//! together.

use super::search::{Hits, Search};
use super::solver::{Dense, Solver};
use super::tableau::Pair;
use super::{Options, SolveError, State, Stats, System, due};
use std::iter::Peekable;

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

/// An event function that is linear in the state on a smooth piece:
/// `g = a·y + b·ẏ + c₀ + c₁·t + c₂·t²`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearForm<const N: usize> {
    pub a: State<N>,
    pub b: State<N>,
    pub c: [f64; 3],
}

impl<const N: usize> LinearForm<N> {
    /// `g = y[i] + c`.
    pub fn component(i: usize, c: f64) -> Self {
        let mut a = State::<N>::zeros();
        a[i] = 1.0;
        LinearForm {
            a,
            b: State::zeros(),
            c: [c, 0.0, 0.0],
        }
    }
}

/// Scalar event functions `g_i(t, y, dy/dt)`; roots are located on the dense output.
pub trait Events<const N: usize> {
    fn specs(&self) -> &[EventSpec];
    fn value(&self, i: usize, t: f64, y: &State<N>, dydt: &State<N>) -> f64;
    /// `g_i` in linear form on the smooth piece that holds `t`, where it has one. Such an
    /// event is searched on each step's dense polynomial completely, so a g that crosses
    /// zero and comes back within one step is found. Any other event is seen where its
    /// sign differs between the step's ends or [`INTERIOR_SAMPLES`] inside it.
    fn linear(&self, _i: usize, _t: f64) -> Option<LinearForm<N>> {
        None
    }
}

/// Where, as fractions of a step, an event without a linear form is also sampled.
pub const INTERIOR_SAMPLES: [f64; 3] = [0.25, 0.5, 0.75];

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
///
/// Each accepted step: `(step) ─dense─▶ search every event (search.rs) ─▶ observer`.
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
    let mut track = Tracker::new(events, observer.wants_dense())?;
    let mut cuts = breakpoints
        .iter()
        .copied()
        .filter(|&b| b > t0 && b < t_end)
        .peekable();
    sys.at_break(t0, &y0);
    let mut seg_end = next_cut(&mut cuts, &sys, t0, t_end);
    sys.enter_piece(t0, seg_end);
    let mut solver = Solver::new(sys, pair, opts, t0, y0)?;
    track.enter_piece(t0, seg_end);
    track.refresh(solver.t(), solver.y(), solver.f());
    let dydt0 = *solver.f();
    let mut pace = Pace::new(t0);
    loop {
        solver.step(seg_end)?;
        pace.check(solver.t(), solver.stats(), t_end, opts.max_steps)?;
        let (t1, y1, f1) = (solver.t(), *solver.y(), *solver.f());
        let end = if track.needs_dense() {
            let dense = solver.dense();
            track.step(Some(&dense), t1, &y1, &f1, observer)
        } else {
            track.step::<Obs, S, D>(None, t1, &y1, &f1, observer)
        };
        if let Some((t, y, dydt, i)) = end {
            return Ok(Outcome {
                t,
                y,
                dydt,
                dydt0,
                stop: Stop::Event(i),
                stats: solver.stats(),
            });
        }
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
            solver.system_mut().at_break(start, &y1);
            seg_end = next_cut(&mut cuts, solver.system(), start, t_end);
            solver.system_mut().enter_piece(start, seg_end);
            solver.restart()?;
            track.enter_piece(start, seg_end);
            // Event functions may depend on dy/dt, which can jump here.
            track.refresh(solver.t(), solver.y(), solver.f());
        }
    }
}

/// The event bookkeeping of one solve, step by step: g at the last step's end, and the
/// roots on each accepted step. Shared by [`integrate`] and the lane path
/// (`ode::lanes`), so that both see the same events in the same order.
pub(crate) struct Tracker<'e, Ev: ?Sized, const N: usize> {
    events: &'e Ev,
    ne: usize,
    search: Search<'e, Ev, N>,
    hits: Hits,
    g_old: [f64; MAX_EVENTS],
    wants_dense: bool,
}

impl<'e, Ev: Events<N> + ?Sized, const N: usize> Tracker<'e, Ev, N> {
    pub(crate) fn new(events: &'e Ev, wants_dense: bool) -> Result<Self, SolveError> {
        let ne = events.specs().len();
        if ne > MAX_EVENTS {
            return Err(SolveError::TooManyEvents {
                count: ne,
                max: MAX_EVENTS,
            });
        }
        Ok(Tracker {
            events,
            ne,
            search: Search::new(events, ne),
            hits: Hits::new(),
            g_old: [0.0; MAX_EVENTS],
            wants_dense,
        })
    }

    pub(crate) fn enter_piece(&mut self, t_start: f64, t_end: f64) {
        self.search.enter_piece(t_start, t_end);
    }

    /// Reads every g at `(t, y, f)`, the start of the next step.
    pub(crate) fn refresh(&mut self, t: f64, y: &State<N>, f: &State<N>) {
        for (i, gi) in self.g_old.iter_mut().enumerate().take(self.ne) {
            *gi = self.events.value(i, t, y, f);
        }
    }

    /// Whether [`Tracker::step`] needs the step's dense output.
    pub(crate) fn needs_dense(&self) -> bool {
        self.ne > 0 || self.wants_dense
    }

    /// An accepted step that ends at `(t1, y1, f1)`: its roots, reported to `observer`.
    /// On a terminal root, that root's `(t, y, ẏ, event)`.
    #[inline]
    pub(crate) fn step<Obs: Observer<N>, const S: usize, const D: usize>(
        &mut self,
        dense: Option<&Dense<'_, N, S, D>>,
        t1: f64,
        y1: &State<N>,
        f1: &State<N>,
        observer: &mut Obs,
    ) -> Option<(f64, State<N>, State<N>, usize)> {
        let mut g_new = [0.0; MAX_EVENTS];
        for (i, g) in g_new.iter_mut().enumerate().take(self.ne) {
            *g = self.events.value(i, t1, y1, f1);
        }
        let Some(dense) = dense else {
            observer.step::<S, D>(None, t1, y1);
            self.g_old = g_new;
            return None;
        };
        let (hits, specs) = (&mut self.hits, self.events.specs());
        self.search.step(dense, &self.g_old, &g_new, hits);
        let t_until = hits.terminal.map_or(t1, |(tt, _)| tt);
        for &(t, i) in hits.as_slice() {
            if t <= t_until && !specs[i].terminal {
                let (y, dy) = dense.eval(t);
                observer.event(i, t, &y, &dy);
            }
        }
        let dense_out = self.wants_dense.then_some(dense);
        if let Some((tt, i)) = hits.terminal {
            let (y, dydt) = dense.eval(tt);
            observer.step(dense_out, tt, &y);
            return Some((tt, y, dydt, i));
        }
        observer.step(dense_out, t1, y1);
        self.g_old = g_new;
        None
    }
}

/// The end of the piece that starts at `t`: the next of the fixed breakpoints and the
/// system's own ([`System::next_break`]), one instant where they agree to
/// [`super::SAME_INSTANT`], or `t_end`.
fn next_cut<const N: usize>(
    cuts: &mut Peekable<impl Iterator<Item = f64>>,
    sys: &impl System<N>,
    t: f64,
    t_end: f64,
) -> f64 {
    let mut own = sys.next_break(t);
    // No sliver of a piece before the end.
    if own.is_finite() && due(t_end, own) {
        own = t_end;
    }
    match cuts.peek().copied() {
        Some(c) if due(c, own) => {
            cuts.next();
            c
        }
        _ => own.min(t_end),
    }
}

/// Watches the pace of a solve, so that one whose step size has collapsed fails within
/// a fraction of a second instead of grinding on to `max_steps`.
pub(crate) struct Pace {
    t: f64,
    steps: u64,
}

impl Pace {
    /// Steps between checks.
    const WINDOW: u64 = 100_000;

    pub(crate) fn new(t0: f64) -> Self {
        Pace { t: t0, steps: 0 }
    }

    pub(crate) fn check(
        &mut self,
        t: f64,
        st: Stats,
        t_end: f64,
        max_steps: u64,
    ) -> Result<(), SolveError> {
        let done = st.steps + st.rejected;
        if done < self.steps + Self::WINDOW {
            return Ok(());
        }
        let window = (done - self.steps) as f64;
        let pace = (t - self.t) / window;
        let left = (max_steps.saturating_sub(done)) as f64;
        // At this pace the cap comes long before t_end (with a margin of 4 for a pace
        // that picks up again).
        let needed = (t_end - t) / pace;
        if needed.is_nan() || needed > 4.0 * left {
            return Err(SolveError::Stalled {
                t,
                h: pace,
                needed: if needed.is_finite() { needed } else { f64::MAX },
                max: max_steps,
            });
        }
        self.t = t;
        self.steps = done;
        Ok(())
    }
}
