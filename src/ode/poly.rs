//! Polynomials in the step fraction `s ∈ [0, 1]`, and every real root of one on an
//! interval: the dense output of a step is a polynomial, so an event that is linear in
//! the state can be searched on it completely, not only by the signs at the step ends.

use super::find_root;

/// Highest degree a step polynomial can have (DOP853's dense output is degree 7).
pub const MAX_DEGREE: usize = 8;

/// `c[0] + c[1]·s + … + c[deg]·s^deg`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Poly {
    pub c: [f64; MAX_DEGREE + 1],
    pub deg: usize,
}

/// Up to [`MAX_DEGREE`] roots, ascending.
#[derive(Debug, Clone, Copy)]
pub struct Roots {
    pub at: [f64; MAX_DEGREE],
    pub len: usize,
}

impl Roots {
    fn push(&mut self, s: f64) {
        // A root shared by two monotone pieces (at their common knot) counts once.
        if self.len > 0 && self.at[self.len - 1] == s {
            return;
        }
        if self.len < MAX_DEGREE {
            self.at[self.len] = s;
            self.len += 1;
        }
    }
    pub fn as_slice(&self) -> &[f64] {
        &self.at[..self.len]
    }
}

impl Poly {
    pub fn zero() -> Self {
        Poly {
            c: [0.0; MAX_DEGREE + 1],
            deg: 0,
        }
    }

    #[inline]
    pub fn eval(&self, s: f64) -> f64 {
        let mut v = 0.0;
        for j in (0..=self.deg).rev() {
            v = v * s + self.c[j];
        }
        v
    }

    pub fn derivative(&self) -> Poly {
        let mut d = Poly::zero();
        if self.deg == 0 {
            return d;
        }
        d.deg = self.deg - 1;
        for j in 1..=self.deg {
            d.c[j - 1] = j as f64 * self.c[j];
        }
        d
    }

    /// The degree once trailing zero coefficients are dropped.
    fn trimmed(mut self) -> Poly {
        while self.deg > 0 && self.c[self.deg] == 0.0 {
            self.deg -= 1;
        }
        self
    }

    /// A bound on `|p(s) − p(0)|` for `s ∈ [0, 1]`: Σ_{j≥1} |c_j|.
    #[inline]
    pub fn variation_bound(&self) -> f64 {
        self.c[1..=self.deg].iter().map(|c| c.abs()).sum()
    }

    /// Every real root in `[lo, hi]`, ascending, tangencies included. The critical points
    /// (roots of p′, found the same way) cut `[lo, hi]` into pieces on which p is monotone,
    /// so each piece holds at most one root and its end signs show whether it does.
    pub fn roots(&self, lo: f64, hi: f64) -> Roots {
        let mut out = Roots {
            at: [0.0; MAX_DEGREE],
            len: 0,
        };
        let p = self.trimmed();
        if p.deg == 0 || lo > hi {
            return out;
        }
        if p.deg == 1 {
            let s = -p.c[0] / p.c[1];
            if s >= lo && s <= hi {
                out.push(s);
            }
            return out;
        }
        let crit = p.derivative().roots(lo, hi);
        let mut u = lo;
        let mut pu = p.eval(u);
        for &v in crit.as_slice().iter().chain(std::iter::once(&hi)) {
            let pv = p.eval(v);
            if pu == 0.0 {
                out.push(u);
            } else if pv != 0.0 && (pu < 0.0) != (pv < 0.0) {
                out.push(find_root(|s| p.eval(s), u, v, pu, pv));
            }
            u = v;
            pu = pv;
        }
        if pu == 0.0 {
            out.push(u);
        }
        out
    }

    /// The largest `|p|` on `[lo, hi]` and where: at an end or a critical point.
    pub fn max_abs(&self, lo: f64, hi: f64) -> (f64, f64) {
        let mut best = (self.eval(lo).abs(), lo);
        let mut offer = |s: f64| {
            let v = self.eval(s).abs();
            if v > best.0 {
                best = (v, s);
            }
        };
        offer(hi);
        for &s in self.derivative().roots(lo, hi).as_slice() {
            offer(s);
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn from_roots(rs: &[f64]) -> Poly {
        let mut p = Poly::zero();
        p.c[0] = 1.0;
        for &r in rs {
            // p ← p·(s − r)
            let mut q = Poly::zero();
            q.deg = p.deg + 1;
            for j in 0..=p.deg {
                q.c[j + 1] += p.c[j];
                q.c[j] -= r * p.c[j];
            }
            p = q;
        }
        p
    }

    #[test]
    fn finds_close_pairs_of_roots_that_end_signs_miss() {
        // Both ends positive; two roots 1e-6 apart inside.
        let p = from_roots(&[0.3, 0.3 + 1e-6, 1.7]);
        let r = p.roots(0.0, 1.0);
        assert_eq!(r.len, 2, "{:?}", r.as_slice());
        // A close pair is ill-conditioned: δs ≈ ε/|p′| ≈ 1e-16/1.4e-6.
        assert!((r.at[0] - 0.3).abs() < 1e-9);
        assert!((r.at[1] - 0.3 - 1e-6).abs() < 1e-9);
    }

    #[test]
    fn finds_all_roots_of_a_degree_seven_polynomial() {
        let rs = [0.05, 0.1, 0.2, 0.45, 0.5, 0.8, 0.95];
        let r = from_roots(&rs).roots(0.0, 1.0);
        assert_eq!(r.len, 7);
        for (a, b) in r.as_slice().iter().zip(rs) {
            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        }
    }

    #[test]
    fn reports_a_tangency_and_the_ends() {
        // (s − 0.5)²: touches zero once.
        let r = from_roots(&[0.5, 0.5]).roots(0.0, 1.0);
        assert_eq!(r.as_slice(), &[0.5]);
        let r = from_roots(&[0.0, 1.0]).roots(0.0, 1.0);
        assert_eq!(r.as_slice(), &[0.0, 1.0]);
        assert_eq!(Poly::zero().roots(0.0, 1.0).len, 0);
    }

    #[test]
    fn max_abs_is_at_an_interior_extremum() {
        // 1 − (s − 0.4)²·4: peak 1 at s = 0.4, ends 0.36 and −0.44.
        let mut p = Poly::zero();
        p.deg = 2;
        p.c = [1.0 - 0.64, 3.2, -4.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let (v, s) = p.max_abs(0.0, 1.0);
        assert!(
            (v - 1.0).abs() < 1e-15 && (s - 0.4).abs() < 1e-12,
            "{v} at {s}"
        );
        assert!(p.variation_bound() >= (p.eval(0.4) - p.eval(0.0)).abs());
    }
}
