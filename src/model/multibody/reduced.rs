//! The multibody model on the planar state `y = [x, ẋ, θ, θ̇]`.
//!
//! The joint coordinates are an exact linear map of `r = (x, θ)`, `q = S r` (the
//! bindings, and rolling ψ = x/R). With S constant, the reduced equations are
//! `Sᵀ M S r̈ = Sᵀ (Q − h)`: the rolling contact does no work and drops out.

use super::Model;
use super::algorithms::{self, Data, crba, rnea};
use super::closed::ClosedForm;
use super::spatial::rotation;
use crate::model::plant::{Channel, Effort, PLANAR_CHANNELS, PLANAR_ROLES, Plant, Roles};
use crate::ode::State;
use std::cell::{RefCell, RefMut};

/// The workspace the tree algorithms write: made on first use, kept beside the model.
#[derive(Debug, Clone)]
struct Work {
    data: Data,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
}

/// `(x, ẋ, θ, θ̇, F, τ) -> (ẍ, θ̈)` for a built model: from its closed form where it has
/// one ([`super::closed`]), else by RNEA and CRBA over the tree.
#[derive(Debug)]
pub struct Reduced<'m> {
    pub model: &'m Model,
    closed: Option<&'m ClosedForm>,
    work: RefCell<Option<Work>>,
}

impl<'m> Reduced<'m> {
    pub fn new(model: &'m Model) -> Self {
        Reduced {
            model,
            closed: model.closed.as_ref(),
            work: RefCell::new(None),
        }
    }

    /// The same plant evaluated by the tree algorithms alone, closed form or not (what
    /// the closed form is checked against).
    pub fn tree(model: &'m Model) -> Self {
        Reduced {
            closed: None,
            ..Reduced::new(model)
        }
    }

    /// Whether the right-hand side is the closed form.
    pub fn is_closed(&self) -> bool {
        self.closed.is_some()
    }

    fn work(&self) -> RefMut<'_, Work> {
        RefMut::map(self.work.borrow_mut(), |w| {
            w.get_or_insert_with(|| {
                let n = self.model.nq();
                Work {
                    data: Data::new(self.model),
                    q: vec![0.0; n],
                    qd: vec![0.0; n],
                    qdd: vec![0.0; n],
                }
            })
        })
    }

    /// The reduced mass matrix and bias at `y` under thrust `force`:
    /// `([A', B'], [B', C'], Sᵀ(h − Q))`.
    #[inline]
    pub fn reduced_terms(&self, y: &State<4>, force: f64) -> ([[f64; 2]; 2], [f64; 2]) {
        match self.closed {
            Some(c) => c.terms(self.model.gravity, &[y[0], y[1], y[2], y[3]], force),
            None => self.tree_terms(y, force),
        }
    }

    /// [`Reduced::reduced_terms`] by RNEA and CRBA over the tree.
    pub fn tree_terms(&self, y: &State<4>, force: f64) -> ([[f64; 2]; 2], [f64; 2]) {
        let mut w = self.work();
        let Work { data, q, qd, qdd } = &mut *w;
        expand(self.model, y, q, qd);
        // qdd stays zero from `new`: RNEA at zero acceleration gives the bias.
        rnea(self.model, data, q, qd, qdd, force);
        crba(self.model, data);
        let dot = |w: &[f64], v: &[f64]| w.iter().zip(v).map(|(a, b)| a * b).sum::<f64>();
        let (rm, rt) = (&self.model.reduce_m, &self.model.reduce_tau);
        let m01 = dot(&rm[1], &data.m);
        let m = [[dot(&rm[0], &data.m), m01], [m01, dot(&rm[2], &data.m)]];
        let h = [dot(&rt[0], &data.tau), dot(&rt[1], &data.tau)];
        (m, h)
    }

    /// Kinetic plus potential energy \[J\], from body velocities (not from M).
    pub fn energy(&self, y: &State<4>) -> f64 {
        let mut w = self.work();
        let Work { data, q, qd, .. } = &mut *w;
        expand(self.model, y, q, qd);
        algorithms::energy(self.model, data, q, qd)
    }

    /// Every body's world pose at `y`, in the order of the file.
    pub fn poses(&self, y: &State<4>, out: &mut Vec<super::Pose>) {
        let mut w = self.work();
        let Work { data, q, qd, .. } = &mut *w;
        expand(self.model, y, q, qd);
        algorithms::poses(self.model, data, q, out);
    }
}

fn expand(model: &Model, y: &State<4>, q: &mut [f64], qd: &mut [f64]) {
    for (i, l) in model.links.iter().enumerate() {
        let k = 2 * l.coupling.reduced;
        q[i] = l.coupling.ratio * y[k];
        qd[i] = l.coupling.ratio * y[k + 1];
    }
}

impl Reduced<'_> {
    /// (ẍ, θ̈) under the file's thrust `force` alone.
    #[inline]
    pub fn accel(&self, y: &State<4>, force: f64) -> (f64, f64) {
        self.accel_q(y, force, 0.0, 0.0)
    }

    /// (ẍ, θ̈) under thrust `force` and generalised forces `qx` on x, `torque` on θ.
    pub fn accel_q(&self, y: &State<4>, force: f64, qx: f64, torque: f64) -> (f64, f64) {
        let (m, h) = self.reduced_terms(y, force);
        let (r0, r1) = (qx - h[0], torque - h[1]);
        let inv = 1.0 / (m[0][0] * m[1][1] - m[0][1] * m[1][0]);
        (
            (m[1][1] * r0 - m[0][1] * r1) * inv,
            (m[0][0] * r1 - m[1][0] * r0) * inv,
        )
    }
}

impl Plant<4> for Reduced<'_> {
    const CHANNELS: &'static [Channel] = PLANAR_CHANNELS;
    const ROLES: Roles = PLANAR_ROLES;

    fn rates(&self, y: &State<4>, e: &Effort) -> State<4> {
        let (xdd, thdd) = self.accel_q(y, e.thrust, e.q[0], e.q[1]);
        State::<4>::new(y[1], xdd, y[3], thdd)
    }
}

impl Model {
    /// The rolling radius R of the wheels, ψ = x/R (their mean, should they differ):
    /// what a hub torque's x-force τ/R divides by. None without a rolling wheel.
    pub fn rolling_radius(&self) -> Option<f64> {
        let wheels: Vec<f64> = self
            .links
            .iter()
            .filter(|l| l.revolute && l.coupling.reduced == 0 && l.coupling.ratio != 0.0)
            .map(|l| 1.0 / l.coupling.ratio.abs())
            .collect();
        (!wheels.is_empty()).then(|| wheels.iter().sum::<f64>() / wheels.len() as f64)
    }

    /// The handlebar's angle from vertical in the x–z plane, `atan2(a_x, a_z)` of its
    /// length axis `a` in the world \[rad\]: what the `handlebar` stop rule watches.
    pub fn handlebar_angle(&self, x: f64, theta: f64) -> f64 {
        if let Some((offset, c)) = self.handlebar_planar {
            return offset + c[0] * x + c[1] * theta;
        }
        self.handlebar_angle_3d(x, theta)
    }

    /// [`Model::handlebar_angle`] by composing the rotations of the chain.
    pub fn handlebar_angle_3d(&self, x: f64, theta: f64) -> f64 {
        let (link, axis) = self.handlebar;
        let mut a = axis;
        let mut j = Some(link);
        while let Some(k) = j {
            let l = &self.links[k];
            if l.revolute {
                let r = [x, theta][l.coupling.reduced] * l.coupling.ratio;
                a = rotation(&l.axis, r) * a;
            }
            a = l.placement.rot * a;
            j = l.parent;
        }
        a.x.atan2(a.z)
    }

    /// The cart–pendulum the tree reduces to in the plane (docs/model.md).
    pub fn lumped(&self) -> Lumped {
        let reduced = Reduced::tree(self);
        let (m, _) = reduced.tree_terms(&State::<4>::zeros(), 0.0);
        let mut w = reduced.work();
        let Work { data, q, .. } = &mut *w;
        algorithms::forward_kinematics(self, data, q);
        let pend = data.ic[self.lean];
        let pivot = data.o_m_i[self.lean];
        let d = pivot.rot * pend.com();
        let l = d.x.hypot(d.z);
        Lumped {
            a: m[0][0],
            b: pend.mass * l,
            c: m[1][1],
            coupling_at_zero: m[0][1],
            pendulum_mass: pend.mass,
            com_distance: l,
            com_angle: d.x.atan2(d.z),
            total_mass: self.total_mass(),
        }
    }
}

impl Model {
    /// Every number the dynamics and `inspect` use is finite, and the lumped planar
    /// equivalent has a positive definite mass matrix. Parts that each pass their own
    /// checks can still overflow together (61 kg at a centre of mass 1e308 m out) or
    /// leave nothing to move (every mass zero). Err: a message naming the body.
    pub fn check_numbers(&self) -> Result<(), String> {
        let finite = |m: &super::spatial::M3| m.iter().all(|v| v.is_finite());
        for b in &self.bodies {
            if !(b.mass.is_finite() && b.com.iter().all(|v| v.is_finite()) && finite(&b.inertia)) {
                return Err(format!(
                    "body {}: its mass {} kg, centre of mass or inertia is not finite",
                    b.name, b.mass
                ));
            }
        }
        for k in &self.links {
            for i in [&k.inertia, &k.composite0] {
                if !(i.mass.is_finite() && i.h.iter().all(|v| v.is_finite()) && finite(&i.i_o)) {
                    return Err(format!(
                        "body {}: the inertia of what joint {} carries overflows (mass {} kg, first moment {:?} kg*m); keep masses and distances so that mass*distance^2 is finite",
                        k.body,
                        k.joint,
                        i.mass,
                        [i.h.x, i.h.y, i.h.z]
                    ));
                }
            }
        }
        let l = self.lumped();
        let k = crate::vehicle::Constants {
            a: l.a,
            b: l.b,
            c: l.c,
        };
        k.check(self.gravity)
            .map_err(|e| format!("the lumped planar equivalent: {e}"))?;
        for (what, v) in [
            ("pendulum mass [kg]", l.pendulum_mass),
            ("pendulum com distance [m]", l.com_distance),
            ("pendulum com angle [rad]", l.com_angle),
            ("M12 at theta = 0 [kg*m]", l.coupling_at_zero),
            ("total mass [kg]", l.total_mass),
        ] {
            if !v.is_finite() {
                return Err(format!(
                    "the lumped planar equivalent: {what} = {v} is not finite"
                ));
            }
        }
        Ok(())
    }
}

/// The seed's constants for the tree: `A ẍ + B cos φ θ̈ − B sin φ θ̇² = F`,
/// `C θ̈ + B cos φ ẍ − B g sin φ = 0`, with φ = θ + `com_angle`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Lumped {
    /// Effective translational mass: every mass plus Σ I_wheel/R² \[kg\].
    pub a: f64,
    /// m·l of everything the lean joint carries [kg·m].
    pub b: f64,
    /// Its inertia about the pivot axis [kg·m²].
    pub c: f64,
    /// M₁₂ at θ = 0, = B cos(com_angle) [kg·m].
    pub coupling_at_zero: f64,
    pub pendulum_mass: f64,
    /// l: pivot to the pendulum's centre of mass \[m\].
    pub com_distance: f64,
    /// The pendulum's centre of mass from vertical at θ = 0 \[rad\] (β for the seed).
    pub com_angle: f64,
    pub total_mass: f64,
}
