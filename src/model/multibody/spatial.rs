//! 3D spatial algebra in body coordinates (Featherstone's, in Pinocchio's layout).
//!
//! - [`Placement`] `(R, p)`: a frame in its parent, `x_parent = R x_child + p`;
//! - [`Motion`] `(v, ω)`: a twist at the frame origin, in frame axes;
//! - [`Wrench`] `(f, n)`: a force and its moment about the frame origin;
//! - [`Inertia`] `(m, h = m c, I_O)`: rigid-body inertia about the frame origin.
//!
//! Inertia is kept about the frame origin, not the centre of mass, so that adding two
//! bodies is exact addition (no division by a total mass that may be zero).

use nalgebra::{Matrix3, Vector3};

pub type V3 = Vector3<f64>;
pub type M3 = Matrix3<f64>;

/// `[a]×`, the matrix of `a × ·`.
pub fn skew(a: &V3) -> M3 {
    M3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// `m v`, written out: nalgebra's generic product does not unroll to this on the hot
/// path (measured: a fifth of the multibody right-hand side).
#[inline(always)]
pub fn mv(m: &M3, v: &V3) -> V3 {
    V3::new(
        m[(0, 0)] * v.x + m[(0, 1)] * v.y + m[(0, 2)] * v.z,
        m[(1, 0)] * v.x + m[(1, 1)] * v.y + m[(1, 2)] * v.z,
        m[(2, 0)] * v.x + m[(2, 1)] * v.y + m[(2, 2)] * v.z,
    )
}

/// `mᵀ v`, written out.
#[inline(always)]
pub fn mtv(m: &M3, v: &V3) -> V3 {
    V3::new(
        m[(0, 0)] * v.x + m[(1, 0)] * v.y + m[(2, 0)] * v.z,
        m[(0, 1)] * v.x + m[(1, 1)] * v.y + m[(2, 1)] * v.z,
        m[(0, 2)] * v.x + m[(1, 2)] * v.y + m[(2, 2)] * v.z,
    )
}

/// `a b`, written out column by column.
#[inline(always)]
pub fn mm(a: &M3, b: &M3) -> M3 {
    let c0 = mv(a, &V3::new(b[(0, 0)], b[(1, 0)], b[(2, 0)]));
    let c1 = mv(a, &V3::new(b[(0, 1)], b[(1, 1)], b[(2, 1)]));
    let c2 = mv(a, &V3::new(b[(0, 2)], b[(1, 2)], b[(2, 2)]));
    M3::from_columns(&[c0, c1, c2])
}

/// `R S Rᵀ` for a symmetric `S`: the upper triangle, mirrored.
#[inline(always)]
pub fn congruence(r: &M3, s: &M3) -> M3 {
    let t = mm(r, s);
    let e =
        |i: usize, j: usize| t[(i, 0)] * r[(j, 0)] + t[(i, 1)] * r[(j, 1)] + t[(i, 2)] * r[(j, 2)];
    let (a00, a01, a02, a11, a12, a22) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
    M3::new(a00, a01, a02, a01, a11, a12, a02, a12, a22)
}

/// `a bᵀ`, written out.
#[inline(always)]
pub fn outer(a: &V3, b: &V3) -> M3 {
    M3::new(
        a.x * b.x,
        a.x * b.y,
        a.x * b.z,
        a.y * b.x,
        a.y * b.y,
        a.y * b.z,
        a.z * b.x,
        a.z * b.y,
        a.z * b.z,
    )
}

/// Rotation by `angle` about the unit vector `axis` (Rodrigues).
pub fn rotation(axis: &V3, angle: f64) -> M3 {
    let (s, c) = angle.sin_cos();
    // c·E + s·[a]× + (1 − c)·a aᵀ, the same as E + s[a]× + (1 − c)[a]×² for a unit a.
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    M3::new(
        c + t * x * x,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        c + t * y * y,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        c + t * z * z,
    )
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    pub rot: M3,
    pub pos: V3,
}

impl Placement {
    pub fn identity() -> Self {
        Placement {
            rot: M3::identity(),
            pos: V3::zeros(),
        }
    }

    pub fn translation(pos: V3) -> Self {
        Placement {
            rot: M3::identity(),
            pos,
        }
    }

    pub fn rotation(rot: M3) -> Self {
        Placement {
            rot,
            pos: V3::zeros(),
        }
    }

    /// `self ∘ child`: the child's frame in this frame's parent.
    #[inline]
    pub fn then(&self, child: &Placement) -> Placement {
        Placement {
            rot: mm(&self.rot, &child.rot),
            pos: mv(&self.rot, &child.pos) + self.pos,
        }
    }

    pub fn inverse(&self) -> Placement {
        let rt = self.rot.transpose();
        Placement {
            rot: rt,
            pos: -(rt * self.pos),
        }
    }

    #[inline]
    pub fn point(&self, x: &V3) -> V3 {
        mv(&self.rot, x) + self.pos
    }

    /// A twist in child coordinates, expressed in the parent.
    #[inline]
    pub fn motion(&self, m: &Motion) -> Motion {
        let w = mv(&self.rot, &m.w);
        Motion {
            v: mv(&self.rot, &m.v) + self.pos.cross(&w),
            w,
        }
    }

    /// [`Placement::motion_inv`], [`Placement::wrench`] and [`Placement::inertia`] for
    /// a placement known to be a pure translation (`rot = E`): no matrix products.
    #[inline]
    pub fn motion_inv_translation(&self, m: &Motion) -> Motion {
        Motion {
            v: m.v - self.pos.cross(&m.w),
            w: m.w,
        }
    }

    #[inline]
    pub fn wrench_translation(&self, f: &Wrench) -> Wrench {
        Wrench {
            f: f.f,
            n: f.n + self.pos.cross(&f.f),
        }
    }

    #[inline]
    pub fn inertia_translation(&self, i: &Inertia) -> Inertia {
        let p = self.pos;
        let shift = M3::identity() * (2.0 * p.dot(&i.h) + i.mass * p.norm_squared())
            - outer(&i.h, &p)
            - outer(&p, &i.h)
            - outer(&p, &p) * i.mass;
        Inertia {
            mass: i.mass,
            h: i.h + p * i.mass,
            i_o: i.i_o + shift,
        }
    }

    /// A twist in parent coordinates, expressed in the child.
    #[inline]
    pub fn motion_inv(&self, m: &Motion) -> Motion {
        Motion {
            v: mtv(&self.rot, &(m.v - self.pos.cross(&m.w))),
            w: mtv(&self.rot, &m.w),
        }
    }

    /// A wrench in child coordinates, expressed in the parent.
    #[inline]
    pub fn wrench(&self, f: &Wrench) -> Wrench {
        let force = mv(&self.rot, &f.f);
        Wrench {
            f: force,
            n: mv(&self.rot, &f.n) + self.pos.cross(&force),
        }
    }

    /// A body's inertia in child coordinates, expressed about the parent origin:
    /// `I_O' = R I_O Rᵀ − [p]×[Rh]× − [Rh]×[p]× − m [p]×²`, with
    /// `[a]×[b]× = b aᵀ − (a·b) E` written out.
    #[inline]
    pub fn inertia(&self, i: &Inertia) -> Inertia {
        let rh = mv(&self.rot, &i.h);
        let p = self.pos;
        let shift = M3::identity() * (2.0 * p.dot(&rh) + i.mass * p.norm_squared())
            - outer(&rh, &p)
            - outer(&p, &rh)
            - outer(&p, &p) * i.mass;
        Inertia {
            mass: i.mass,
            h: rh + p * i.mass,
            i_o: congruence(&self.rot, &i.i_o) + shift,
        }
    }
}

/// A spatial velocity or acceleration: linear part `v` of the frame origin, angular `w`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    pub v: V3,
    pub w: V3,
}

impl Motion {
    pub fn zero() -> Self {
        Motion {
            v: V3::zeros(),
            w: V3::zeros(),
        }
    }

    #[inline]
    pub fn scale(&self, s: f64) -> Motion {
        Motion {
            v: self.v * s,
            w: self.w * s,
        }
    }

    #[inline]
    pub fn add(&self, o: &Motion) -> Motion {
        Motion {
            v: self.v + o.v,
            w: self.w + o.w,
        }
    }

    /// `self × m` (motion cross product).
    #[inline]
    pub fn cross(&self, m: &Motion) -> Motion {
        Motion {
            v: self.w.cross(&m.v) + self.v.cross(&m.w),
            w: self.w.cross(&m.w),
        }
    }

    /// `self ×* f` (the dual cross product, on wrenches).
    #[inline]
    pub fn cross_wrench(&self, f: &Wrench) -> Wrench {
        Wrench {
            f: self.w.cross(&f.f),
            n: self.w.cross(&f.n) + self.v.cross(&f.f),
        }
    }

    /// Power pairing `m · f`.
    #[inline]
    pub fn dot(&self, f: &Wrench) -> f64 {
        self.v.dot(&f.f) + self.w.dot(&f.n)
    }
}

/// A force `f` and its moment `n` about the frame origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench {
    pub f: V3,
    pub n: V3,
}

impl Wrench {
    pub fn zero() -> Self {
        Wrench {
            f: V3::zeros(),
            n: V3::zeros(),
        }
    }

    #[inline]
    pub fn add(&self, o: &Wrench) -> Wrench {
        Wrench {
            f: self.f + o.f,
            n: self.n + o.n,
        }
    }

    #[inline]
    pub fn sub(&self, o: &Wrench) -> Wrench {
        Wrench {
            f: self.f - o.f,
            n: self.n - o.n,
        }
    }
}

/// Rigid-body inertia about the frame origin: mass, first moment `h = m c` and the
/// rotational inertia `I_O` about the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    pub mass: f64,
    pub h: V3,
    pub i_o: M3,
}

impl Inertia {
    pub fn zero() -> Self {
        Inertia {
            mass: 0.0,
            h: V3::zeros(),
            i_o: M3::zeros(),
        }
    }

    /// From mass, centre of mass `c` and inertia `i_c` about the centre of mass
    /// (parallel-axis theorem: `I_O = I_c + m (|c|² E − c cᵀ)`).
    pub fn from_com(mass: f64, c: V3, i_c: M3) -> Self {
        Inertia {
            mass,
            h: c * mass,
            i_o: i_c - skew(&c) * skew(&c) * mass,
        }
    }

    /// Centre of mass (the origin for a mass-less body).
    pub fn com(&self) -> V3 {
        if self.mass > 0.0 {
            self.h / self.mass
        } else {
            V3::zeros()
        }
    }

    /// Rotational inertia about the centre of mass.
    pub fn i_com(&self) -> M3 {
        let c = self.com();
        self.i_o + skew(&c) * skew(&c) * self.mass
    }

    #[inline]
    pub fn add(&self, o: &Inertia) -> Inertia {
        Inertia {
            mass: self.mass + o.mass,
            h: self.h + o.h,
            i_o: self.i_o + o.i_o,
        }
    }

    /// Momentum `I v`: `(m v − h × ω, I_O ω + h × v)`.
    #[inline]
    pub fn momentum(&self, m: &Motion) -> Wrench {
        Wrench {
            f: m.v * self.mass - self.h.cross(&m.w),
            n: mv(&self.i_o, &m.w) + self.h.cross(&m.v),
        }
    }

    /// Kinetic energy `½ vᵀ I v`.
    pub fn kinetic_energy(&self, m: &Motion) -> f64 {
        0.5 * m.dot(&self.momentum(m))
    }
}
