//! The planar tree's reduced dynamics in closed form, derived once per variant.
//!
//! When every rotation in the tree is about the world y axis (the axle) and every joint
//! is linear in `r = (x, θ)`, each link's angle is `Φ = α·r + γ`. Writing the x–z plane
//! as complex numbers `x + i z` (`R_y(Φ)` is multiplication by `e^{−iΦ}`), every point's
//! Jacobian is a finite sum `Σ_k e^{−iα_k·r} A_k`. Kinetic energy, gravity and the thrust's
//! generalised force are then finite sums over frequencies `w = α_k − α_l`:
//! `M(r) = Σ_w C_w cos(w·r) + S_w sin(w·r)` (likewise `G`, `Q`), and Lagrange's equations
//! give the bias exactly, `h = Σ_w (w·ṙ) D_w ṙ − ½ w (ṙᵀ D_w ṙ)`, `D_w = S_w cos − C_w sin`.
//! Nothing is truncated: the same equations as RNEA and CRBA, to rounding. A prismatic
//! joint in a turning frame (a q² term) or any rotation off the y axis has no such form:
//! [`ClosedForm::derive`] refuses it and the tree algorithms stay in use.

use super::Model;
use super::spatial::V3;
use nalgebra::Complex;

type C = Complex<f64>;

/// How far an axis may lie off ±y and still count as y (unit vectors).
const AXIS_TOL: f64 = 1e-12;
/// Slots of a [`Wave`]: M₀₀, M₀₁, M₁₁; gravity on x, θ (at g = 1); unit thrust on x, θ.
const M: usize = 0;
const G: usize = 3;
const F: usize = 5;
const SLOTS: usize = 7;

/// The coefficients of one frequency `w`: each slot is `cos[k] cos(w·r) + sin[k] sin(w·r)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wave {
    pub w: [f64; 2],
    pub cos: [f64; SLOTS],
    pub sin: [f64; SLOTS],
}

/// `M(r)`, gravity and the thrust's generalised force of a planar tree as trigonometric
/// sums: `constant` is the `w = 0` part (its `sin` unused).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ClosedForm {
    pub constant: Wave,
    pub waves: Vec<Wave>,
}

/// `e^{−iα·r} a`: one term of a Jacobian (`a` per column x, θ) or of a force.
#[derive(Debug, Clone, Copy)]
struct Term<const K: usize> {
    alpha: [f64; 2],
    a: [C; K],
}

/// A link frame in the plane: angle `α·r + γ`, origin Jacobian (x–z and y parts).
#[derive(Debug, Clone)]
struct Frame {
    alpha: [f64; 2],
    gamma: f64,
    jo: Vec<Term<2>>,
    jy: [f64; 2],
}

fn planar(v: &V3) -> C {
    C::new(v.x, v.z)
}

/// `∂/∂r (e^{−i(α·r + γ)} u)`, None when it is zero.
fn turning(alpha: [f64; 2], gamma: f64, u: C) -> Option<Term<2>> {
    let e = C::from_polar(1.0, -gamma) * u;
    let a = [C::new(0.0, -alpha[0]) * e, C::new(0.0, -alpha[1]) * e];
    (a != [C::new(0.0, 0.0); 2]).then_some(Term { alpha, a })
}

fn push(terms: &mut Vec<Term<2>>, t: Term<2>) {
    match terms.iter_mut().find(|k| k.alpha == t.alpha) {
        Some(k) => {
            k.a[0] += t.a[0];
            k.a[1] += t.a[1];
        }
        None => terms.push(t),
    }
}

/// The angle of a rotation about ±y, None if it turns y.
fn y_angle(rot: &super::spatial::M3) -> Option<f64> {
    ((rot * V3::y() - V3::y()).norm() <= AXIS_TOL).then(|| rot[(0, 2)].atan2(rot[(0, 0)]))
}

impl ClosedForm {
    /// The closed form of `model`'s reduced dynamics, or None where the topology has
    /// none (a rotation off the y axis, a prismatic joint in a turning frame) or a
    /// coefficient is not finite.
    pub fn derive(model: &Model) -> Option<ClosedForm> {
        let frames = frames(model)?;
        let mut out = ClosedForm::default();
        let up = [Term {
            alpha: [0.0; 2],
            a: [C::new(0.0, 1.0)],
        }];
        for (link, fr) in model.links.iter().zip(&frames) {
            let i = &link.inertia;
            let jh: Vec<Term<2>> = turning(fr.alpha, fr.gamma, planar(&i.h))
                .into_iter()
                .collect();
            // T = ½ m |v_O|² + v_O·(ω × R h) + ½ I_O,yy Φ̇² (ω = Φ̇ y; R h stays in x–z).
            out.mass(i.mass, &fr.jo, &fr.jo);
            out.mass(1.0, &fr.jo, &jh);
            out.mass(1.0, &jh, &fr.jo);
            let (a, iyy, jy) = (fr.alpha, i.i_o[(1, 1)], fr.jy);
            let c = &mut out.constant.cos;
            c[M] += iyy * a[0] * a[0] + i.mass * jy[0] * jy[0];
            c[M + 1] += iyy * a[0] * a[1] + i.mass * jy[0] * jy[1];
            c[M + 2] += iyy * a[1] * a[1] + i.mass * jy[1] * jy[1];
            // V = g (m z_O + z(R h)): ∂V/∂r = g Im(m J_O + J_H) = g Re(conj(J)·i).
            out.force(i.mass, &fr.jo, &up, G);
            out.force(1.0, &jh, &up, G);
        }
        for bf in &model.forces {
            let fr = &frames[bf.link];
            let mut jp = fr.jo.clone();
            if let Some(t) = turning(fr.alpha, fr.gamma, planar(&bf.point)) {
                push(&mut jp, t);
            }
            let dir = if bf.world {
                Term {
                    alpha: [0.0; 2],
                    a: [planar(&bf.direction)],
                }
            } else {
                Term {
                    alpha: fr.alpha,
                    a: [C::from_polar(1.0, -fr.gamma) * planar(&bf.direction)],
                }
            };
            out.force(1.0, &jp, &[dir], F);
            // The y part: R_y keeps a direction's y component in either frame.
            out.constant.cos[F] += bf.direction.y * fr.jy[0];
            out.constant.cos[F + 1] += bf.direction.y * fr.jy[1];
        }
        let finite = |w: &Wave| {
            w.w.iter()
                .chain(&w.cos)
                .chain(&w.sin)
                .all(|v| v.is_finite())
        };
        (finite(&out.constant) && out.waves.iter().all(finite)).then_some(out)
    }

    /// Adds `scale · Re(z e^{i w·r})` to `slot`.
    fn add(&mut self, w: [f64; 2], z: C, scale: f64, slot: usize) {
        if w == [0.0; 2] {
            self.constant.cos[slot] += scale * z.re;
            return;
        }
        // One sign per frequency: cos is even, sin odd.
        let (w, s) = if w[0] < 0.0 || (w[0] == 0.0 && w[1] < 0.0) {
            ([-w[0], -w[1]], 1.0)
        } else {
            (w, -1.0)
        };
        let k = match self.waves.iter().position(|v| v.w == w) {
            Some(k) => k,
            None => {
                self.waves.push(Wave {
                    w,
                    ..Wave::default()
                });
                self.waves.len() - 1
            }
        };
        self.waves[k].cos[slot] += scale * z.re;
        self.waves[k].sin[slot] += scale * s * z.im;
    }

    /// `M += scale · Re(Xᴴ Y)` (entries 00, 01, 11).
    fn mass(&mut self, scale: f64, x: &[Term<2>], y: &[Term<2>]) {
        if scale == 0.0 {
            return;
        }
        for p in x {
            for q in y {
                let w = [p.alpha[0] - q.alpha[0], p.alpha[1] - q.alpha[1]];
                for (k, (a, b)) in [(0, 0), (0, 1), (1, 1)].into_iter().enumerate() {
                    self.add(w, p.a[a].conj() * q.a[b], scale, M + k);
                }
            }
        }
    }

    /// `slot + j += scale · Re(conj(X_j) Y)` for the columns j = x, θ.
    fn force(&mut self, scale: f64, x: &[Term<2>], y: &[Term<1>], slot: usize) {
        if scale == 0.0 {
            return;
        }
        for p in x {
            for q in y {
                let w = [p.alpha[0] - q.alpha[0], p.alpha[1] - q.alpha[1]];
                for j in 0..2 {
                    self.add(w, p.a[j].conj() * q.a[0], scale, slot + j);
                }
            }
        }
    }

    /// The reduced mass matrix and `h − Q` at `y = (x, ẋ, θ, θ̇)` under gravity `g` and
    /// thrust `force`, as [`super::Reduced::reduced_terms`] gives them from the tree.
    #[inline]
    pub fn terms(&self, g: f64, y: &[f64; 4], force: f64) -> ([[f64; 2]; 2], [f64; 2]) {
        let (r, v) = ([y[0], y[2]], [y[1], y[3]]);
        let c = &self.constant.cos;
        let mut m = [c[M], c[M + 1], c[M + 2]];
        let mut h = [g * c[G] - force * c[F], g * c[G + 1] - force * c[F + 1]];
        for wave in &self.waves {
            let (w, cs, sn) = (wave.w, &wave.cos, &wave.sin);
            // The analytic model's inlined sin/cos (libm beyond 3π/4): a call saved.
            let (s, co) = crate::model::trig::sin_cos(w[0] * r[0] + w[1] * r[1]);
            let val = |k: usize| cs[k] * co + sn[k] * s;
            // ∂M/∂r_j = w_j D.
            let d = |k: usize| sn[k] * co - cs[k] * s;
            let (d0, d1, d2) = (d(M), d(M + 1), d(M + 2));
            let dv = [d0 * v[0] + d1 * v[1], d1 * v[0] + d2 * v[1]];
            let wv = w[0] * v[0] + w[1] * v[1];
            let vdv = 0.5 * (v[0] * dv[0] + v[1] * dv[1]);
            for j in 0..2 {
                m[j] += val(M + j);
                h[j] += wv * dv[j] - w[j] * vdv + g * val(G + j) - force * val(F + j);
            }
            m[2] += val(M + 2);
        }
        ([[m[0], m[1]], [m[1], m[2]]], h)
    }
}

/// Every link's frame, None if the tree is not planar about y.
fn frames(model: &Model) -> Option<Vec<Frame>> {
    let world = Frame {
        alpha: [0.0; 2],
        gamma: 0.0,
        jo: vec![],
        jy: [0.0; 2],
    };
    let mut out: Vec<Frame> = Vec::with_capacity(model.links.len());
    for link in &model.links {
        let p = link.parent.map_or(&world, |p| &out[p]);
        let gamma = p.gamma + y_angle(&link.placement.rot)?;
        let mut jo = p.jo.clone();
        let mut jy = p.jy;
        if let Some(t) = turning(p.alpha, p.gamma, planar(&link.placement.pos)) {
            push(&mut jo, t);
        }
        let (k, ratio) = (link.coupling.reduced, link.coupling.ratio);
        let mut alpha = p.alpha;
        if link.revolute {
            let s = link.axis.y.signum();
            if (link.axis - V3::y() * s).norm() > AXIS_TOL {
                return None;
            }
            alpha[k] += s * ratio;
        } else if ratio != 0.0 {
            if p.alpha != [0.0; 2] {
                return None;
            }
            let mut a = [C::new(0.0, 0.0); 2];
            a[k] = C::from_polar(1.0, -gamma) * planar(&link.axis) * ratio;
            push(&mut jo, Term { alpha: [0.0; 2], a });
            jy[k] += link.axis.y * ratio;
        }
        out.push(Frame {
            alpha,
            gamma,
            jo,
            jy,
        });
    }
    Some(out)
}
