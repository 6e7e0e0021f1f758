//! Kane's equations of the spatial transporter, assembled numerically body by body
//! (docs/model.md, "The spatial model"). With the independent speeds `u = (v, θ̇, ψ̇)`
//! every body's centre-of-mass velocity and angular velocity are linear in u,
//! `v_c = Σ V_k u_k`, `ω = Σ W_k u_k` (the partial velocities, in the yaw frame), and
//!
//! ```text
//! Σ_j M_kj u̇_j = Σ_b [m (g − a0)·V_k − (I α0 + ω × I ω)·W_k] + F_k
//! M_kj = Σ_b m V_k·V_j + W_k·I W_j
//! ```
//!
//! where `a0`, `α0` are the accelerations at u̇ = 0. Rolling without slip enters only
//! through the partial velocities: the contact forces do no virtual work.

use super::{Forces, ROLLING_FADE, STATES, Spatial, THETA, THETADOT, V, YAW, YAWDOT};
use crate::model::multibody::spatial::{M3, V3};
use crate::ode::State;
use nalgebra::{Matrix3, Vector3};

/// One body's kinematics at a state: its place, partial velocities and the
/// velocity-dependent parts of its accelerations, all in the yaw frame.
#[derive(Debug, Clone, Copy)]
pub(super) struct Moving {
    pub mass: f64,
    /// Central inertia in the yaw frame.
    pub inertia: M3,
    /// Centre of mass from O.
    pub rho: V3,
    /// Partial velocities of the centre of mass, for (v, θ̇, ψ̇).
    pub v: [V3; 3],
    /// Partial angular velocities.
    pub w: [V3; 3],
    pub omega: V3,
    /// Centre-of-mass acceleration at u̇ = 0.
    pub a0: V3,
    /// Angular acceleration at u̇ = 0.
    pub alpha0: V3,
}

impl Moving {
    /// Acceleration and angular acceleration at `udot`.
    #[inline]
    pub fn accelerations(&self, udot: &[f64; 3]) -> (V3, V3) {
        let mut a = self.a0;
        let mut alpha = self.alpha0;
        for ((v, w), u) in self.v.iter().zip(&self.w).zip(udot) {
            a += v * *u;
            alpha += w * *u;
        }
        (a, alpha)
    }
}

/// Rolling resistance and air drag at a state.
pub(super) struct Resisting {
    /// Generalised forces on (v, θ̇, ψ̇).
    pub q: Vector3<f64>,
    /// The ground's couples on both wheels about the axle together \[N·m\].
    pub couple: f64,
    /// The drag along the heading \[N\] and where it acts, from O.
    pub drag: f64,
    pub drag_at: V3,
}

impl Spatial {
    /// Rolling resistance `−C_rr N_i tanh(u_i/U)` at each wheel, with the static share
    /// `N_i = M g cos α / 2` and `u_i = v ∓ d ψ̇` (a couple `r` times it on the wheel,
    /// whose partial angular velocities make it `(1, 0, ∓d)` on u), and the drag
    /// `−½ ρ C_d A |u_c| u_c` along the heading at the chassis's centre of mass, `u_c` its
    /// speed there (docs/model.md, "Rolling resistance and air drag").
    pub(super) fn resisting(&self, y: &State<STATES>, bodies: &Bodies) -> Resisting {
        let p = &self.params;
        let res = &p.resistance;
        let d = p.half_track;
        let mut q = Vector3::zeros();
        let share = self.rolling_force();
        let mut couple = 0.0;
        for side in [1.0, -1.0] {
            let u = y[V] - side * d * y[YAWDOT];
            let f = -share * (u / ROLLING_FADE).tanh();
            q[0] += f;
            q[2] -= side * d * f;
            couple += p.radius * f;
        }
        let c = &bodies.list[0];
        let u = c.v[0].x * y[V] + c.v[1].x * y[THETADOT] + c.v[2].x * y[YAWDOT];
        let drag = -0.5 * res.air_density * res.drag_area * u.abs() * u;
        for k in 0..3 {
            q[k] += drag * c.v[k].x;
        }
        Resisting {
            q,
            couple,
            drag,
            drag_at: c.rho,
        }
    }

    /// C_rr times each wheel's static load, `C_rr M g cos α / 2` \[N\]: the rolling
    /// resistance of a wheel in motion.
    pub fn rolling_force(&self) -> f64 {
        let p = &self.params;
        0.5 * p.resistance.rolling * self.total_mass * p.gravity * self.cos_slope
    }

    /// M, everything together \[kg\].
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }
}

/// The moving bodies at a state; the rotors count only with inertia.
pub(super) struct Bodies {
    pub list: [Moving; 6],
    pub n: usize,
}

impl Bodies {
    #[inline]
    pub fn iter(&self) -> std::slice::Iter<'_, Moving> {
        self.list[..self.n].iter()
    }
}

/// Rotation about +ŷ by θ: takes ẑ to (sin θ, 0, cos θ).
#[inline]
fn pitch(theta: f64) -> M3 {
    let (s, c) = theta.sin_cos();
    M3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

impl Spatial {
    /// The bodies' kinematics at `y`: chassis, base, left wheel, right wheel, and the
    /// hub motors' rotors where they have inertia.
    pub(super) fn bodies(&self, y: &State<STATES>) -> Bodies {
        let (x, yv, z) = (V3::x(), V3::y(), V3::z());
        let (v, td, pd) = (y[V], y[THETADOT], y[YAWDOT]);
        let frame = V3::new(0.0, v * pd, 0.0); // a_O at v̇ = 0: v ψ̇ ŷ
        let r = pitch(y[THETA]);
        let rho = r * self.chassis_com;
        let omega = V3::new(0.0, td, pd);
        let alpha0 = V3::new(-pd * td, 0.0, 0.0); // ω_yaw × θ̇ ŷ
        let chassis = Moving {
            mass: self.params.chassis.mass,
            inertia: r * self.chassis_inertia * r.transpose(),
            rho,
            v: [x, yv.cross(&rho), z.cross(&rho)],
            w: [V3::zeros(), yv, z],
            omega,
            a0: frame + alpha0.cross(&rho) + omega.cross(&omega.cross(&rho)),
            alpha0,
        };
        let b = self.base_com;
        let omega_b = V3::new(0.0, 0.0, pd);
        let base = Moving {
            mass: self.params.base.mass,
            inertia: self.base_inertia,
            rho: b,
            v: [x, V3::zeros(), z.cross(&b)],
            w: [V3::zeros(), V3::zeros(), z],
            omega: omega_b,
            a0: frame + omega_b.cross(&omega_b.cross(&b)),
            alpha0: V3::zeros(),
        };
        let (rr, d) = (self.params.radius, self.params.half_track);
        let spin = self.wheel_rates(y);
        let wheel = |i: usize, side: f64| {
            let w = &self.params.wheels[i];
            Moving {
                mass: w.mass,
                inertia: M3::from_diagonal(&V3::new(w.diametral, w.spin, w.diametral)),
                rho: yv * (side * d),
                v: [x, V3::zeros(), x * (-side * d)],
                w: [yv / rr, V3::zeros(), z - yv * (side * d / rr)],
                omega: V3::new(0.0, spin[i], pd),
                a0: frame - yv * (pd * pd * side * d),
                alpha0: V3::new(-pd * spin[i], 0.0, 0.0),
            }
        };
        let (left, right) = (wheel(0, 1.0), wheel(1, -1.0));
        let rotor = &self.params.rotor;
        if rotor.inertia == 0.0 {
            return Bodies {
                list: [chassis, base, left, right, left, right],
                n: 4,
            };
        }
        // An axisymmetric rotor of spin inertia J_m only (docs/model.md, "Rotor
        // inertia"): its spin s = c·u, its axis the axle.
        let n = rotor.gear_ratio;
        let relative = rotor.relative;
        let rotor_body = |i: usize, side: f64| {
            let s = if relative {
                n * (spin[i] - self.sigma * td)
            } else {
                self.sigma * td + n * (spin[i] - self.sigma * td)
            };
            let (pitch_part, yaw_axis) = if relative {
                (-n * self.sigma, V3::zeros())
            } else {
                (self.sigma * (1.0 - n), z)
            };
            Moving {
                mass: 0.0,
                inertia: M3::from_diagonal(&V3::new(0.0, rotor.inertia, 0.0)),
                rho: yv * (side * d),
                v: [V3::zeros(); 3],
                w: [
                    yv * (n / rr),
                    yv * pitch_part,
                    yaw_axis - yv * (side * n * d / rr),
                ],
                omega: V3::new(0.0, s, if relative { 0.0 } else { pd }),
                a0: V3::zeros(),
                alpha0: V3::new(-pd * s, 0.0, 0.0),
            }
        };
        Bodies {
            list: [
                chassis,
                base,
                left,
                right,
                rotor_body(0, 1.0),
                rotor_body(1, -1.0),
            ],
            n: 6,
        }
    }

    /// The mass matrix M(θ) and the right-hand side `Σ ... + F` of Kane's equations,
    /// for u = (v, θ̇, ψ̇).
    #[inline]
    pub(super) fn kane(
        &self,
        y: &State<STATES>,
        bodies: &Bodies,
        forces: &Forces,
    ) -> (Matrix3<f64>, Vector3<f64>) {
        let g = self.gravity(y[YAW]);
        let mut m = Matrix3::zeros();
        let mut f = Vector3::zeros();
        for b in bodies.iter() {
            let iw = [b.inertia * b.w[0], b.inertia * b.w[1], b.inertia * b.w[2]];
            let inertial = (g - b.a0) * b.mass;
            let moment = b.inertia * b.alpha0 + b.omega.cross(&(b.inertia * b.omega));
            for k in 0..3 {
                for j in k..3 {
                    m[(k, j)] += b.mass * b.v[k].dot(&b.v[j]) + b.w[k].dot(&iw[j]);
                }
                f[k] += inertial.dot(&b.v[k]) - moment.dot(&b.w[k]);
            }
        }
        m[(1, 0)] = m[(0, 1)];
        m[(2, 0)] = m[(0, 2)];
        m[(2, 1)] = m[(1, 2)];
        let (r, d) = (self.params.radius, self.params.half_track);
        let [tl, tr] = forces.torque;
        if self.resists {
            f += self.resisting(y, bodies).q;
        }
        if forces.push != 0.0 {
            let c = &bodies.list[0];
            for k in 0..3 {
                f[k] += forces.push * c.v[k].x;
            }
        }
        f[0] += forces.thrust + (tl + tr) / r + forces.q[0];
        f[1] += -self.sigma * (tl + tr) + forces.q[1];
        f[2] += d / r * (tr - tl) + forces.q[2];
        (m, f)
    }

    /// (v̇, θ̈, ψ̈) under `forces`.
    #[inline]
    pub fn accel(&self, y: &State<STATES>, forces: &Forces) -> [f64; 3] {
        let bodies = self.bodies(y);
        let (m, f) = self.kane(y, &bodies, forces);
        solve3(&m, &f)
    }

    /// The mass matrix of Kane's equations at `y`, for u = (v, θ̇, ψ̇): symmetric and
    /// positive definite.
    pub fn mass_matrix(&self, y: &State<STATES>) -> [[f64; 3]; 3] {
        let (m, _) = self.kane(y, &self.bodies(y), &Forces::default());
        std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
    }
}

/// `m⁻¹ f` for a symmetric positive definite 3×3 `m` (Cholesky, written out: no
/// allocation, no failure path for a mass matrix).
#[inline]
fn solve3(m: &Matrix3<f64>, f: &Vector3<f64>) -> [f64; 3] {
    let l00 = m[(0, 0)].sqrt();
    let l10 = m[(1, 0)] / l00;
    let l20 = m[(2, 0)] / l00;
    let l11 = (m[(1, 1)] - l10 * l10).sqrt();
    let l21 = (m[(2, 1)] - l20 * l10) / l11;
    let l22 = (m[(2, 2)] - l20 * l20 - l21 * l21).sqrt();
    let z0 = f[0] / l00;
    let z1 = (f[1] - l10 * z0) / l11;
    let z2 = (f[2] - l20 * z0 - l21 * z1) / l22;
    let x2 = z2 / l22;
    let x1 = (z1 - l21 * x2) / l11;
    let x0 = (z0 - l10 * x1 - l20 * x2) / l00;
    [x0, x1, x2]
}

/// The linearisation about resting upright on the heading ψ = 0: states
/// (x, v, θ, θ̇, ψ, ψ̇), inputs (τ_L, τ_R), or the motor voltages with `voltage`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Linearised {
    /// The pitch at which the vehicle rests \[rad\].
    pub trim_theta: f64,
    /// The inputs that hold it there [N·m, or V with `voltage`].
    pub trim_input: [f64; 2],
    /// The inputs are the hub motors' voltages \[V\], not wheel torques.
    pub voltage: bool,
    pub a: [[f64; 6]; 6],
    pub b: [[f64; 2]; 6],
}

impl Spatial {
    /// The pitch at rest, held by equal torques on a slope: the chassis's centre of mass
    /// straight above O (flat ground, or a reaction on the base), else where the
    /// motors' reaction balances its weight. None where no pitch balances it.
    pub fn trim(&self) -> Option<(f64, [f64; 2])> {
        let p = &self.params;
        let total = self.total_mass;
        // v̇ = 0: the torques carry the downhill weight, τ_L + τ_R = r M g sin α.
        let tau = p.radius * total * p.gravity * self.sin_slope;
        // Pitch balance: m_p g·(ŷ × ρ(θ)) = σ τ, with g along (−sin α, ·, −cos α) at ψ = 0.
        let (c, mp) = (self.chassis_com, p.chassis.mass);
        // ŷ×ρ·g = g (ρ_x cos α − ρ_z sin α) with ρ = R(θ) c:
        // ρ_x = cx cos θ + cz sin θ, ρ_z = cz cos θ − cx sin θ, so the moment is
        // m g |c| sin(θ − α + atan2(cx, cz)).
        let lever = mp * p.gravity * c.x.hypot(c.z);
        let need = self.sigma * tau;
        if lever == 0.0 {
            return (need == 0.0).then_some((0.0, [0.5 * tau; 2]));
        }
        let s = need / lever;
        if s.abs() > 1.0 {
            return None;
        }
        let theta = s.asin() + p.slope - c.x.atan2(c.z);
        Some((theta, [0.5 * tau; 2]))
    }

    /// The exact linearisation about [`Spatial::trim`] on the heading ψ = 0. At rest
    /// every velocity term is quadratic in u, so `∂u̇/∂u = 0` and
    /// `∂u̇/∂(θ, ψ, τ) = M⁻¹ ∂F/∂(θ, ψ, τ)`, with `∂ρ/∂θ = ŷ × ρ` and
    /// `∂g/∂ψ = (0, g sin α, 0)` at ψ = 0.
    pub fn linearise(&self) -> Option<Linearised> {
        let (theta, torque) = self.trim()?;
        let mut y = State::<STATES>::zeros();
        y[THETA] = theta;
        let bodies = self.bodies(&y);
        let (m, _) = self.kane(&y, &bodies, &Forces::default());
        let g = self.gravity(0.0);
        let dg = V3::new(0.0, self.params.gravity * self.sin_slope, 0.0);
        let (yv, z) = (V3::y(), V3::z());
        // ∂F/∂θ: only the chassis's partial velocities turn with θ.
        let ch = &bodies.list[0];
        let drho = yv.cross(&ch.rho);
        let dv = [V3::zeros(), yv.cross(&drho), z.cross(&drho)];
        let df_theta = Vector3::from_fn(|k, _| ch.mass * g.dot(&dv[k]));
        let df_yaw = Vector3::from_fn(|k, _| bodies.iter().map(|b| b.mass * dg.dot(&b.v[k])).sum());
        let (r, d) = (self.params.radius, self.params.half_track);
        let df_tau = [
            Vector3::new(1.0 / r, -self.sigma, -d / r),
            Vector3::new(1.0 / r, -self.sigma, d / r),
        ];
        let col = |f: &Vector3<f64>| solve3(&m, f);
        let (at, ay) = (col(&df_theta), col(&df_yaw));
        let (bl, br) = (col(&df_tau[0]), col(&df_tau[1]));
        // States (x, v, θ, θ̇, ψ, ψ̇); u̇ = (v̇, θ̈, ψ̈) sit in rows 1, 3, 5.
        let mut a = [[0.0; 6]; 6];
        let mut b = [[0.0; 2]; 6];
        a[0][1] = 1.0;
        a[2][3] = 1.0;
        a[4][5] = 1.0;
        for (row, k) in [(1, 0), (3, 1), (5, 2)] {
            a[row][2] = at[k];
            a[row][4] = ay[k];
            b[row] = [bl[k], br[k]];
        }
        Some(Linearised {
            trim_theta: theta,
            trim_input: torque,
            voltage: false,
            a,
            b,
        })
    }
}
