//! One adaptive explicit Runge–Kutta stepper, generic over the tableau.
//!
//! Protocol (after scipy's `OdeSolver`): `new` → repeated `step` → `dense` for the last
//! step. All state is fixed-size; nothing here touches the heap.

// Index loops mirror the tableau formulas (a[s][j]·k[j]).
#![allow(clippy::needless_range_loop)]

use super::poly::Poly;
use super::tableau::Pair;
use super::{Options, SolveError, State, Stats, System};
use std::marker::PhantomData;

pub struct Solver<Sys, R, const N: usize, const S: usize, const D: usize> {
    sys: Sys,
    pair: PhantomData<R>,
    opts: Options,
    t: f64,
    y: State<N>,
    f: State<N>,
    t_old: f64,
    y_old: State<N>,
    h_done: f64,
    k: [State<N>; S],
    extras_ready: bool,
    /// Proposed size of the next step.
    h: f64,
    /// log2 of the last accepted error, for the PI controller.
    log_err_old: f64,
    last_rejected: bool,
    stats: Stats,
}

impl<Sys: System<N>, R: Pair<S, D>, const N: usize, const S: usize, const D: usize>
    Solver<Sys, R, N, S, D>
{
    /// Starts at `(t0, y0)`; evaluates `f(t0, y0)` and picks the first step (Hairer's
    /// `hinit`) unless the options fix it.
    pub fn new(
        sys: Sys,
        _pair: R,
        opts: Options,
        t0: f64,
        y0: State<N>,
    ) -> Result<Self, SolveError> {
        opts.check()?;
        if !y0.iter().all(|v| v.is_finite()) || !t0.is_finite() {
            return Err(SolveError::NonFinite { t: t0 });
        }
        let mut s = Solver {
            sys,
            pair: PhantomData,
            opts,
            t: t0,
            y: y0,
            f: State::zeros(),
            t_old: t0,
            y_old: y0,
            h_done: 0.0,
            k: [State::zeros(); S],
            extras_ready: false,
            h: 0.0,
            log_err_old: LOG2_ERR_START,
            last_rejected: false,
            stats: Stats::default(),
        };
        s.f = s.eval(t0, &y0);
        if !s.f.iter().all(|v| v.is_finite()) {
            return Err(SolveError::NonFinite { t: t0 });
        }
        s.h = match (s.opts.fixed_step, s.opts.h_init) {
            (Some(h), _) | (None, Some(h)) => h,
            (None, None) => s.initial_step(),
        };
        Ok(s)
    }

    fn eval(&mut self, t: f64, y: &State<N>) -> State<N> {
        let mut dy = State::zeros();
        self.sys.rhs(t, y, &mut dy);
        self.stats.rhs_evals += 1;
        dy
    }

    fn scale(&self, a: &State<N>, b: &State<N>) -> State<N> {
        a.zip_map(b, |u, v| {
            self.opts.atol + self.opts.rtol * u.abs().max(v.abs())
        })
    }

    fn rms(v: &State<N>, sk: &State<N>) -> f64 {
        (v.component_div(sk).norm_squared() / N as f64).sqrt()
    }

    // Hairer & Wanner, Solving ODEs I, Sec. II.4 (DOPRI5's `hinit`), with its cap of
    // 100·h0 on the result revisited. h0 = 0.01·|y0|/|f0| comes from the state's own
    // scale, and a state that starts at rest (x = ẋ = θ̇ = 0) has the scale atol in
    // those components while their derivatives are not small: h0 is then tiny
    // (2.8e-6 s on the seed's optimum at rtol 1e-6) and the cap, not the error, picks
    // the first step. Where the cap binds, the second-derivative estimate is redone from
    // 100·h0 (one evaluation each time, up to [`INITIAL_STEP_PASSES`]), so that the
    // first step is the one the error estimate asks for.
    fn initial_step(&mut self) -> f64 {
        let (t0, y0, f0) = (self.t, self.y, self.f);
        let sk = self.scale(&y0, &y0);
        let d0 = Self::rms(&y0, &sk);
        let d1 = Self::rms(&f0, &sk);
        let mut h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        let mut h = h0;
        for pass in 0..INITIAL_STEP_PASSES {
            let y1 = y0 + f0 * h0;
            let f1 = self.eval(t0 + h0, &y1);
            // A longer probe that leaves the domain keeps the last estimate.
            if pass > 0 && !f1.iter().all(|v| v.is_finite()) {
                break;
            }
            let d2 = Self::rms(&(f1 - f0), &sk) / h0;
            let dm = d1.max(d2);
            let h1 = if dm <= 1e-15 {
                (h0 * 1e-3).max(1e-6)
            } else {
                (0.01 / dm).powf(1.0 / f64::from(R::TABLEAU.order))
            };
            h = (100.0 * h0).min(h1).min(self.opts.h_max);
            if h1 <= 100.0 * h0 || h >= self.opts.h_max {
                break;
            }
            h0 *= 100.0;
        }
        h
    }

    /// Resumes at the current time after a discontinuity of the right-hand side: the
    /// state is kept, `f` is re-evaluated, the step-size history is forgotten.
    pub fn restart(&mut self) -> Result<(), SolveError> {
        self.f = self.eval(self.t, &self.y.clone());
        if !self.f.iter().all(|v| v.is_finite()) {
            return Err(SolveError::NonFinite { t: self.t });
        }
        self.log_err_old = LOG2_ERR_START;
        self.last_rejected = false;
        Ok(())
    }

    /// Takes one accepted step that ends at or before `t_bound` (landing on it exactly
    /// when it is within reach).
    #[inline(always)]
    pub fn step(&mut self, t_bound: f64) -> Result<(), SolveError> {
        let tab = &R::TABLEAU;
        let ns = tab.n_step;
        loop {
            let remaining = t_bound - self.t;
            let mut h = self.h.min(self.opts.h_max);
            // Land on the bound rather than leave a sliver behind it.
            let landing = h >= remaining * (1.0 - 1e-12)
                || remaining - h < 1e-12 * remaining.max(self.t.abs());
            if landing {
                h = remaining;
            }
            let h_min = 16.0 * f64::EPSILON * self.t.abs().max(1.0);
            if h < h_min && !landing {
                return Err(SolveError::StepSizeUnderflow { t: self.t, h });
            }
            if self.stats.steps + self.stats.rejected >= self.opts.max_steps {
                return Err(SolveError::TooManySteps {
                    t: self.t,
                    max: self.opts.max_steps,
                });
            }
            self.k[0] = self.f;
            for s in 1..ns {
                let ys = combine(&self.y, h, &tab.a[s], &self.k, s);
                self.k[s] = self.eval(self.t + tab.c[s] * h, &ys);
            }
            let y_new = combine(&self.y, h, &tab.b, &self.k, ns);
            let t_new = if landing { t_bound } else { self.t + h };
            self.k[ns] = self.eval(t_new, &y_new);

            let finite = y_new.iter().chain(self.k[ns].iter()).all(|v| v.is_finite());
            let err_sq = if !finite {
                f64::INFINITY
            } else if self.opts.fixed_step.is_some() {
                0.0
            } else {
                self.error_norm_sq(h, &y_new)
            };
            if err_sq <= 1.0 {
                self.accept(h, t_new, y_new, err_sq);
                return Ok(());
            }
            self.stats.rejected += 1;
            if !finite && h <= h_min {
                return Err(SolveError::NonFinite { t: self.t });
            }
            // A sliver up to the bound that fails cannot be shortened (landing takes all
            // of it, however small the next h): fail now rather than retry it until
            // max_steps.
            if landing && (h <= h_min || remaining < 1e-12 * self.t.abs()) {
                return Err(SolveError::StepSizeUnderflow { t: self.t, h });
            }
            let fac = if err_sq.is_finite() {
                (0.9 * exp2(-0.5 / f64::from(tab.error_order + 1) * log2(err_sq))).max(tab.fac_min)
            } else {
                0.1
            };
            self.h = h * fac.min(1.0);
            self.last_rejected = true;
        }
    }

    /// The squared scaled RMS error of the step (Hairer's norms), so that no square
    /// root sits on the path from one step to the next.
    fn error_norm_sq(&self, h: f64, y_new: &State<N>) -> f64 {
        let tab = &R::TABLEAU;
        let sk = self.scale(&self.y, y_new);
        let combine = |w: &[f64; S]| {
            let mut e = State::<N>::zeros();
            for j in 0..=tab.n_step {
                if w[j] != 0.0 {
                    e.axpy(w[j], &self.k[j], 1.0);
                }
            }
            e.component_div(&sk).norm_squared()
        };
        let e5 = combine(&tab.e);
        match &tab.e3 {
            None => h * h * e5 / N as f64,
            Some(w3) => {
                let e3 = combine(w3);
                if e5 == 0.0 && e3 == 0.0 {
                    return 0.0;
                }
                h * h * e5 * e5 / ((e5 + 0.01 * e3) * N as f64)
            }
        }
    }

    fn accept(&mut self, h: f64, t_new: f64, y_new: State<N>, err_sq: f64) {
        let tab = &R::TABLEAU;
        self.stats.steps += 1;
        self.t_old = self.t;
        self.y_old = self.y;
        self.h_done = t_new - self.t;
        self.t = t_new;
        self.y = y_new;
        self.f = self.k[tab.n_step];
        self.extras_ready = S == tab.n_step + 1;
        if let Some(hf) = self.opts.fixed_step {
            self.h = hf;
            return;
        }
        // PI step control (Hairer's DOPRI5); with beta = 0 it is the classic I controller.
        let expo = 1.0 / f64::from(tab.error_order + 1) - 0.75 * tab.beta;
        let log_err = 0.5 * log2(err_sq.max(1e-20));
        let mut fac = 0.9 * exp2(-expo * log_err + tab.beta * self.log_err_old);
        fac = fac.clamp(tab.fac_min, tab.fac_max);
        if self.last_rejected {
            fac = fac.min(1.0);
        }
        self.log_err_old = log_err;
        self.last_rejected = false;
        self.h = h * fac;
    }

    /// Dense output over the last accepted step, evaluating the extra stages the
    /// tableau needs for it (DOP853: three) on first use.
    pub fn dense(&mut self) -> Dense<'_, N, S, D> {
        if !self.extras_ready {
            let (tab, h) = (&R::TABLEAU, self.h_done);
            for s in tab.n_step + 1..S {
                let ys = combine(&self.y_old, h, &tab.a[s], &self.k, s);
                self.k[s] = self.eval(self.t_old + tab.c[s] * h, &ys);
            }
            self.extras_ready = true;
        }
        Dense {
            t0: self.t_old,
            t1: self.t,
            h: self.h_done,
            y0: &self.y_old,
            k: &self.k,
            p: &R::TABLEAU.p,
        }
    }

    pub fn t(&self) -> f64 {
        self.t
    }
    /// The size proposed for the next step.
    pub fn h_next(&self) -> f64 {
        self.h
    }
    pub fn y(&self) -> &State<N> {
        &self.y
    }
    /// `f(t, y)` at the current point.
    pub fn f(&self) -> &State<N> {
        &self.f
    }
    pub fn t_old(&self) -> f64 {
        self.t_old
    }
    pub fn stats(&self) -> Stats {
        self.stats
    }
    pub fn system(&self) -> &Sys {
        &self.sys
    }
    pub fn system_mut(&mut self) -> &mut Sys {
        &mut self.sys
    }
    /// Evaluates the right-hand side at an arbitrary point (counted).
    pub fn rhs(&mut self, t: f64, y: &State<N>) -> State<N> {
        self.eval(t, y)
    }
}

/// `y + h·Σ_{j<upto} w[j]·k[j]`; zero weights fold away (the tableau is a constant).
#[inline(always)]
fn combine<const N: usize, const S: usize>(
    y: &State<N>,
    h: f64,
    w: &[f64; S],
    k: &[State<N>; S],
    upto: usize,
) -> State<N> {
    let mut out = *y;
    for j in 0..upto {
        if w[j] != 0.0 {
            out.axpy(h * w[j], &k[j], 1.0);
        }
    }
    out
}

/// Estimates of the first step at most (each one right-hand side); see `initial_step`.
const INITIAL_STEP_PASSES: usize = 3;

/// Hairer's starting value of the PI controller's memory, err_old = 1e-4.
pub(super) const LOG2_ERR_START: f64 = -13.287_712_379_549_449;

// Step-size factors need a few digits, not 16. These cubic log2/exp2 on reduced ranges
// (errors 7e-4 and 1e-4, least-squares fits on Chebyshev nodes, evaluated by Estrin's
// scheme) replace two libm pow calls that sat on the critical path of every step.
// They take positive normal arguments, and they are pure arithmetic, so the step
// sequence is the same on every platform.
#[inline(always)]
pub(super) fn log2(x: f64) -> f64 {
    let bits = x.to_bits();
    let mut e = ((bits >> 52) & 0x7ff) as f64 - 1023.0;
    let mut m = f64::from_bits((bits & 0x000F_FFFF_FFFF_FFFF) | 0x3FF0_0000_0000_0000);
    if m > std::f64::consts::SQRT_2 {
        m *= 0.5;
        e += 1.0;
    }
    let u = m - 1.0;
    let (c0, c1, c2, c3) = (
        0.0005394920249573734,
        1.4462983444747157,
        -0.7595145055376992,
        0.43966727293611746,
    );
    e + ((c0 + c1 * u) + (u * u) * (c2 + c3 * u))
}

#[inline(always)]
pub(super) fn exp2(y: f64) -> f64 {
    const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5·2^52: adding it rounds to an integer
    let y = y.clamp(-1000.0, 1000.0);
    let k = (y + ROUND) - ROUND;
    let f = y - k;
    let (c0, c1, c2, c3) = (
        0.9999244814555218,
        0.6931210339915415,
        0.2426400828327737,
        0.05592203564728275,
    );
    let p = (c0 + c1 * f) + (f * f) * (c2 + c3 * f);
    p * f64::from_bits(((k as i64 + 1023) as u64) << 52)
}

/// The continuous extension of one step, valid on `[t0, t1]`.
pub struct Dense<'a, const N: usize, const S: usize, const D: usize> {
    pub t0: f64,
    pub t1: f64,
    pub(super) h: f64,
    pub(super) y0: &'a State<N>,
    pub(super) k: &'a [State<N>; S],
    pub(super) p: &'a [[f64; D]; S],
}

impl<const N: usize, const S: usize, const D: usize> Dense<'_, N, S, D> {
    pub fn h(&self) -> f64 {
        self.h
    }

    /// The step's dense output in monomial form: `y(s) = y0 + h·Σ_j Y_j·s^(j+1)`, so
    /// `ẏ(s) = Σ_j (j+1)·Y_j·s^j`. Computed once a step for every linear event.
    pub fn coefficients(&self) -> [State<N>; D] {
        let mut y = [State::<N>::zeros(); D];
        for (ki, pi) in self.k.iter().zip(self.p.iter()) {
            for (yj, &pij) in y.iter_mut().zip(pi.iter()) {
                if pij != 0.0 {
                    yj.axpy(pij, ki, 1.0);
                }
            }
        }
        y
    }

    /// `a·y(s) + b·ẏ(s)` over the step as a polynomial in `s = (t − t0)/h`, from
    /// [`Dense::coefficients`].
    pub fn poly(&self, coef: &[State<N>; D], a: &State<N>, b: &State<N>) -> Poly {
        let mut p = Poly::zero();
        p.deg = D;
        p.c[0] = a.dot(self.y0);
        for (j, yj) in coef.iter().enumerate() {
            p.c[j + 1] += self.h * a.dot(yj);
            p.c[j] += (j + 1) as f64 * b.dot(yj);
        }
        p
    }

    /// State and its time derivative at `t`.
    pub fn eval(&self, t: f64) -> (State<N>, State<N>) {
        let s = (t - self.t0) / self.h;
        let mut y = *self.y0;
        let mut dy = State::<N>::zeros();
        for (ki, pi) in self.k.iter().zip(self.p.iter()) {
            // Horner in s for the polynomial and its derivative.
            let (mut w, mut dw) = (0.0, 0.0);
            for j in (0..D).rev() {
                dw = dw * s + w;
                w = w * s + pi[j];
            }
            let (w, dw) = (w * s, dw * s + w);
            if w != 0.0 || dw != 0.0 {
                y.axpy(self.h * w, ki, 1.0);
                dy.axpy(dw, ki, 1.0);
            }
        }
        (y, dy)
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Dp5, Options, State, System};
    use super::Solver;

    struct Oscillator;
    impl System<2> for Oscillator {
        fn rhs(&self, _t: f64, y: &State<2>, d: &mut State<2>) {
            *d = State::<2>::new(y[1], -y[0]);
        }
    }

    /// From (x, v) = (0, 1) the state's scale in x is atol while ẋ = 1, so h0 = 1e-5 and
    /// Hairer's cap 100·h0 = 1e-3 would pick the step; redone from 1e-3, the step is the
    /// second-derivative one, (0.01/d1)^(1/5) with d1 = ‖f0/sk‖ = 1e9/√2.
    #[test]
    fn the_first_step_is_not_held_by_the_cap_on_a_state_at_rest() {
        let opts = Options::default();
        let s = Solver::new(Oscillator, Dp5, opts, 0.0, State::<2>::new(0.0, 1.0)).unwrap();
        let sk = [opts.atol, opts.atol + opts.rtol];
        let d1 = (((1.0 / sk[0]).powi(2) + 0.0) / 2.0).sqrt();
        let want = (0.01 / d1).powf(0.2);
        assert!((s.h / want - 1.0).abs() < 1e-12, "{} vs {want}", s.h);
        assert!(s.h > 6.0 * 1e-3);
        // f(t0, y0), then two probes of the initial estimate.
        assert_eq!(s.stats().rhs_evals, 3);
    }

    #[test]
    fn log2_and_exp2_are_good_to_a_step_factor() {
        for i in 0..2000 {
            let x = 10f64.powf(-20.0 + 40.0 * i as f64 / 2000.0);
            assert!((super::log2(x) - x.log2()).abs() < 8e-4, "log2({x})");
            let y = -60.0 + 120.0 * i as f64 / 2000.0;
            assert!(
                (super::exp2(y) / y.exp2() - 1.0).abs() < 1.1e-4,
                "exp2({y})"
            );
        }
    }
}
