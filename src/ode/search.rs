//! The roots of every event function on one accepted step.
//!
//! `(dense output, g at the step ends) ─▶ Hits (every root, and the first terminal one)`
//!
//! A sign test at the step ends misses a g that crosses zero and comes back within the
//! step (x grazing x_max, two ẍ = 0 roots close together). An event with a
//! [`LinearForm`] is a polynomial on the step's dense output, so its roots are isolated
//! there completely; a cheap bound on the polynomial skips the isolation on the steps
//! where g cannot reach zero, which is almost all of them.

use super::State;
use super::events::{Direction, EventSpec, Events, INTERIOR_SAMPLES, LinearForm, MAX_EVENTS};
use super::find_root;
use super::poly::{MAX_DEGREE, Poly};
use super::solver::Dense;

/// Roots an event can contribute per step (every root of a step polynomial).
const MAX_HITS: usize = MAX_EVENTS * MAX_DEGREE;

pub struct Hits {
    at: [(f64, usize); MAX_HITS],
    len: usize,
    /// The earliest root of a terminal event, and which event.
    pub terminal: Option<(f64, usize)>,
}

impl Hits {
    /// One buffer per solve, reused by every step: zeroing 1 KiB and returning it by
    /// value each step cost 7 % of a sweep.
    pub fn new() -> Self {
        Hits {
            at: [(f64::INFINITY, 0); MAX_HITS],
            len: 0,
            terminal: None,
        }
    }

    fn push(&mut self, t: f64, i: usize, spec: &EventSpec) {
        if self.len < MAX_HITS {
            self.at[self.len] = (t, i);
            self.len += 1;
        }
        if spec.terminal && self.terminal.is_none_or(|(tt, _)| t < tt) {
            self.terminal = Some((t, i));
        }
    }

    /// Every root found, in time order.
    pub fn as_slice(&self) -> &[(f64, usize)] {
        &self.at[..self.len]
    }
}

impl Default for Hits {
    fn default() -> Self {
        Self::new()
    }
}

pub struct Search<'e, Ev: ?Sized, const N: usize> {
    events: &'e Ev,
    n: usize,
    forms: [Option<LinearForm<N>>; MAX_EVENTS],
}

/// Whether a root with g of sign `before` just ahead of it counts for `dir`.
fn fires(dir: Direction, before: f64) -> bool {
    match dir {
        Direction::Rising => before < 0.0,
        Direction::Falling => before > 0.0,
        Direction::Either => before != 0.0,
    }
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

/// Per state component, `(Σ_j |Y_j|, Σ_{j≥1} (j+1)·|Y_j|)` over the step's dense
/// coefficients: what [`quick_bound`] weighs with each form's `|a|` and `|b|`.
fn abs_sums<const N: usize, const D: usize>(coef: &[State<N>; D]) -> (State<N>, State<N>) {
    let mut y = coef[0].abs();
    let mut dy = State::<N>::zeros();
    for (j, c) in coef.iter().enumerate().skip(1) {
        let a = c.abs();
        y += a;
        dy.axpy((j + 1) as f64, &a, 1.0);
    }
    (y, dy)
}

/// An upper bound on the step polynomial's [`Poly::variation_bound`] from the
/// triangle inequality, `h·|a|·Σ|Y_j| + |b|·Σ(j+1)|Y_j| + |t-terms|`, two dot products
/// where the polynomial costs 2·D. Widened by 1e-12 so that rounding cannot put it
/// under the exact bound: a step it skips, the exact test skips too, so the roots and
/// the runs are the same as without it.
#[inline]
fn quick_bound<const N: usize, const S: usize, const D: usize>(
    form: &LinearForm<N>,
    sums: &(State<N>, State<N>),
    dense: &Dense<'_, N, S, D>,
) -> f64 {
    let h = dense.h();
    let tp = time_poly(&form.c, dense.t0, h);
    let (a, b) = (form.a.abs(), form.b.abs());
    (h * a.dot(&sums.0) + b.dot(&sums.1) + tp[1].abs() + tp[2].abs()) * (1.0 + 1e-12)
}

/// `c₀ + c₁t + c₂t²` with `t = t0 + h·s`, as coefficients in s.
fn time_poly(c: &[f64; 3], t0: f64, h: f64) -> [f64; 3] {
    [
        c[0] + t0 * (c[1] + c[2] * t0),
        h * (c[1] + 2.0 * c[2] * t0),
        c[2] * h * h,
    ]
}

impl<'e, Ev: Events<N> + ?Sized, const N: usize> Search<'e, Ev, N> {
    pub fn new(events: &'e Ev, n: usize) -> Self {
        Search {
            events,
            n,
            forms: [None; MAX_EVENTS],
        }
    }

    /// The right-hand side is smooth on `[t_start, t_end]`: read each event's form there.
    pub fn enter_piece(&mut self, t_start: f64, t_end: f64) {
        let mid = 0.5 * (t_start + t_end);
        for i in 0..self.n {
            self.forms[i] = self.events.linear(i, mid);
        }
    }

    /// Every root on the step, into `hits` (emptied first).
    pub fn step<const S: usize, const D: usize>(
        &self,
        dense: &Dense<'_, N, S, D>,
        g_old: &[f64; MAX_EVENTS],
        g_new: &[f64; MAX_EVENTS],
        hits: &mut Hits,
    ) {
        hits.len = 0;
        hits.terminal = None;
        let specs = self.events.specs();
        let mut coef = None;
        let mut sums = None;
        for i in 0..self.n {
            let spec = &specs[i];
            let ends_cross = crosses(spec.direction, g_old[i], g_new[i]);
            let found = match &self.forms[i] {
                Some(form) => {
                    let coef = coef.get_or_insert_with(|| dense.coefficients());
                    if !ends_cross {
                        let sums = sums.get_or_insert_with(|| abs_sums(coef));
                        if g_old[i].abs() > quick_bound(form, sums, dense) {
                            continue;
                        }
                    }
                    let p = Self::step_poly(form, dense, coef, g_old[i]);
                    // |p(s) − p(0)| ≤ Σ_{j≥1} |c_j| on [0, 1]: g cannot reach zero.
                    if !ends_cross && g_old[i].abs() > p.variation_bound() {
                        continue;
                    }
                    Self::polynomial(i, spec, &p, dense, hits)
                }
                None => self.sampled(i, spec, dense, g_old[i], g_new[i], hits),
            };
            if !found && ends_cross {
                // Rounding between the polynomial and g at the step end: the end signs win.
                let t = self.root(i, dense, dense.t0, dense.t1, g_old[i], g_new[i]);
                hits.push(t, i, spec);
            }
        }
        let n = hits.len;
        hits.at[..n].sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    }

    /// g on the step as a polynomial in s, starting where the last step left it (so a
    /// root the last step reported at its end is not found again).
    fn step_poly<const S: usize, const D: usize>(
        form: &LinearForm<N>,
        dense: &Dense<'_, N, S, D>,
        coef: &[crate::ode::State<N>; D],
        g0: f64,
    ) -> Poly {
        let tp = time_poly(&form.c, dense.t0, dense.h());
        let mut p = dense.poly(coef, &form.a, &form.b);
        p.deg = p.deg.max(2);
        p.c[0] = g0;
        p.c[1] += tp[1];
        p.c[2] += tp[2];
        p
    }

    fn polynomial<const S: usize, const D: usize>(
        i: usize,
        spec: &EventSpec,
        p: &Poly,
        dense: &Dense<'_, N, S, D>,
        hits: &mut Hits,
    ) -> bool {
        let roots = p.roots(0.0, 1.0);
        let (t0, h) = (dense.t0, dense.h());
        let mut found = false;
        let mut prev = 0.0;
        for &r in roots.as_slice() {
            if r <= 0.0 {
                continue;
            }
            let before = p.eval(0.5 * (prev + r));
            prev = r;
            if fires(spec.direction, before) {
                hits.push((t0 + r * h).min(dense.t1), i, spec);
                found = true;
                if spec.terminal {
                    break;
                }
            }
        }
        found
    }

    /// An event without a linear form: sign changes between the step's ends and
    /// [`INTERIOR_SAMPLES`], each refined on the dense output.
    fn sampled<const S: usize, const D: usize>(
        &self,
        i: usize,
        spec: &EventSpec,
        dense: &Dense<'_, N, S, D>,
        g0: f64,
        g1: f64,
        hits: &mut Hits,
    ) -> bool {
        let (t0, h) = (dense.t0, dense.h());
        let (mut ta, mut ga) = (t0, g0);
        let mut found = false;
        for k in 0..=INTERIOR_SAMPLES.len() {
            let (tb, gb) = match INTERIOR_SAMPLES.get(k) {
                Some(&s) => {
                    let t = t0 + s * h;
                    let (y, dy) = dense.eval(t);
                    (t, self.events.value(i, t, &y, &dy))
                }
                None => (dense.t1, g1),
            };
            if crosses(spec.direction, ga, gb) {
                hits.push(self.root(i, dense, ta, tb, ga, gb), i, spec);
                found = true;
                if spec.terminal {
                    break;
                }
            }
            (ta, ga) = (tb, gb);
        }
        found
    }

    fn root<const S: usize, const D: usize>(
        &self,
        i: usize,
        dense: &Dense<'_, N, S, D>,
        a: f64,
        b: f64,
        ga: f64,
        gb: f64,
    ) -> f64 {
        let g = |t: f64| {
            let (y, dy) = dense.eval(t);
            self.events.value(i, t, &y, &dy)
        };
        find_root(g, a, b, ga, gb)
    }
}

#[cfg(test)]
mod tests {
    use super::super::State;
    use super::super::events::{Events, LinearForm};
    use super::super::solver::Dense;

    /// splitmix64 in [-1, 1): deterministic, no dependency.
    fn uniform(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *seed;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    /// The quick bound is never under the polynomial's own variation bound (so a step it
    /// skips has no root), and equals it where no term cancels (so it is not loose).
    #[test]
    fn quick_bound_covers_the_step_polynomial() {
        const S: usize = 7;
        const D: usize = 4;
        let mut seed = 7u64;
        for trial in 0..2000 {
            let same_sign = trial % 4 == 0;
            let mut r = || {
                let v = uniform(&mut seed) * 10f64.powf(3.0 * uniform(&mut seed));
                if same_sign { v.abs() } else { v }
            };
            let y0 = State::<4>::from_fn(|_, _| r());
            let k: [State<4>; S] = std::array::from_fn(|_| State::from_fn(|_, _| r()));
            let p: [[f64; D]; S] = std::array::from_fn(|_| std::array::from_fn(|_| r()));
            let form = LinearForm {
                a: State::from_fn(|_, _| r()),
                b: State::from_fn(|_, _| r()),
                c: [r(), r(), r()],
            };
            let (t0, h) = (r().abs(), 1e-3 + r().abs());
            let dense = Dense::<4, S, D> {
                t0,
                t1: t0 + h,
                h,
                y0: &y0,
                k: &k,
                p: &p,
            };
            let coef = dense.coefficients();
            let exact = super::Search::<dyn Events<4>, 4>::step_poly(&form, &dense, &coef, 1.0)
                .variation_bound();
            let sums = super::abs_sums(&coef);
            let quick = super::quick_bound(&form, &sums, &dense);
            assert!(quick >= exact, "trial {trial}: {quick} < {exact}");
            if same_sign {
                assert!(
                    quick <= exact * (1.0 + 1e-11),
                    "trial {trial}: {quick} vs {exact}"
                );
            }
        }
    }

    #[test]
    fn time_poly_matches_the_polynomial_in_t() {
        let c = [0.3, -1.2, 0.7];
        let (t0, h) = (2.5, 0.125);
        let tp = super::time_poly(&c, t0, h);
        for s in [0.0, 0.3, 1.0] {
            let t: f64 = t0 + h * s;
            let want = c[0] + c[1] * t + c[2] * t * t;
            let got = tp[0] + tp[1] * s + tp[2] * s * s;
            assert!((got - want).abs() < 1e-14, "{got} vs {want}");
        }
    }
}
