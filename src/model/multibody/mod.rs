//! The multibody model: the seed's SimulationX vehicle (Sec. 3.5) assembled from parts
//! and joints, with a small rigid-body core in generalised coordinates.
//!
//! The model (immutable description) is kept apart from the data (workspace), as in
//! Pinocchio; the algorithms read `algorithm(model, data, q, …)`:
//!
//! ```text
//! file.toml ─file─▶ ComponentFile ─(parts, β)─ build ─▶ Model { links, bodies, forces }
//! (q)            ─forward_kinematics─▶ (li_m_i, o_m_i)
//! (q, q̇, q̈, F)  ─rnea─▶ (τ)            inverse dynamics, gravity as a base acceleration
//! (q)            ─crba─▶ (M)            composite rigid bodies
//! (x, ẋ, θ, θ̇)  ─reduced─▶ (ẍ, θ̈)      q = S·(x, θ): rolling reduced away, Sᵀ M S, Sᵀ τ
//! ```
//!
//! - [`spatial`]: placements, twists, wrenches, inertias;
//! - [`file`](mod@file): the component file schema and `parts.<body>.<field>` overrides;
//! - [`build`]: validation, fixed-joint merging, the rolling coupling;
//! - [`closed`]: the planar tree's reduced dynamics as trigonometric sums, once per
//!   variant;
//! - [`algorithms`]: forward kinematics, RNEA, CRBA, energy, poses;
//! - [`reduced`]: the planar right-hand side in (x, θ), the lumped equivalent, the
//!   handlebar angle.

pub mod algorithms;
pub mod build;
pub mod closed;
pub mod file;
pub mod reduced;
pub mod spatial;

pub use algorithms::Data;
pub use build::ModelError;
pub use file::ComponentFile;
pub use reduced::{Lumped, Reduced};
use spatial::{Inertia, M3, Motion, Placement, V3};

/// A body's world pose: position \[m\] and unit quaternion `[w, x, y, z]`.
pub type Pose = (V3, [f64; 4]);
/// Every body's pose at one time \[s\].
pub type PoseRow = (f64, Vec<Pose>);

/// A movable composite body: one joint and everything fixed to what it moves.
/// Links are in topological order (a parent's index is below its children's).
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub joint: String,
    /// The file body the joint moves.
    pub body: String,
    pub parent: Option<usize>,
    /// Joint frame in the parent link's frame (or the world) at q = 0.
    pub placement: Placement,
    pub revolute: bool,
    /// Unit joint axis in the joint frame.
    pub axis: V3,
    /// Motion subspace S in the link frame.
    pub subspace: Motion,
    /// Composite inertia of the merged bodies, in the link frame.
    pub inertia: Inertia,
    pub coupling: Coupling,
    /// The joint angle does not enter the dynamics: a revolute leaf, symmetric about
    /// its axis through the joint, with no force on it (a wheel). Dynamics skip its
    /// rotation; poses do not.
    pub spin_free: bool,
    /// In the dynamics the link moves by translation only relative to its parent
    /// (identity placement rotation; prismatic, or spin-free): cheaper transforms.
    pub translates: bool,
    /// The joint frame is not rotated in the parent (`placement.rot = E`).
    pub plain: bool,
    /// A spin-free link's inertia in its parent's frame, which never changes.
    pub fixed_up: Option<Inertia>,
    /// CRBA's starting composite: own inertia plus the children's `fixed_up`.
    pub composite0: Inertia,
}

/// `q_link = ratio · r[reduced]`, with `r = (x, θ)`: the rolling constraint and the
/// bindings as one exact linear map. Turning, where rolling is non-holonomic, would
/// replace this constant map by a velocity constraint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coupling {
    pub reduced: usize,
    pub ratio: f64,
}

/// A body force of magnitude `input.force`.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyForce {
    pub name: String,
    pub link: usize,
    /// Point of application in the link frame.
    pub point: V3,
    /// Unit direction: in the world if `world`, else in the link frame.
    pub direction: V3,
    pub world: bool,
}

/// One body of the file, as built.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyInfo {
    pub name: String,
    pub parent: String,
    pub joint: String,
    pub joint_kind: file::JointKind,
    pub locked: bool,
    /// The link that carries it; None for bodies fixed to the ground.
    pub link: Option<usize>,
    /// Its frame in the link frame (or the world).
    pub in_link: Placement,
    pub mass: f64,
    /// Centre of mass in the body frame.
    pub com: V3,
    /// Inertia about the centre of mass, body axes.
    pub inertia: M3,
    pub shape: file::Shape,
    pub color: String,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub name: String,
    pub gravity: f64,
    pub links: Vec<Link>,
    pub bodies: Vec<BodyInfo>,
    pub forces: Vec<BodyForce>,
    /// Link of `bind.translation` (x) and of `bind.lean` (θ).
    pub translation: usize,
    pub lean: usize,
    /// The handlebar's link and its length axis in that link's frame.
    pub handlebar: (usize, V3),
    /// The β the model was built with \[rad\].
    pub beta: f64,
    /// When every rotation on the handlebar's chain is about ±y, its angle is exactly
    /// `offset + c·(x, θ)`: angles about one axis add. Set by [`Model::prepare`].
    pub handlebar_planar: Option<(f64, [f64; 2])>,
    /// Every mass the lean joint carries hangs on the handlebar, and β turns it about
    /// a point on the lean axis, so θ and β enter only as θ + β (what the optimiser's
    /// θ0 + β fusion needs).
    pub beta_symmetric: bool,
    /// Sᵀ M S and Sᵀ τ as dot products with fixed weights (row-major `nq × nq` for
    /// M₀₀, M₀₁, M₁₁; `nq` for τ₀, τ₁): no indexed accumulation on the hot path.
    pub reduce_m: [Vec<f64>; 3],
    pub reduce_tau: [Vec<f64>; 2],
    /// The reduced dynamics in closed form where the tree is planar about y (what
    /// [`Reduced`] evaluates then); None: the tree algorithms. Set by [`Model::prepare`].
    pub closed: Option<closed::ClosedForm>,
}

impl Model {
    /// Derives the dynamics shortcuts (`spin_free`, `translates`, `fixed_up`,
    /// `composite0`) from the links and forces. [`Model::build`] calls it; call it
    /// again after editing links by hand.
    pub fn prepare(&mut self) {
        let n = self.links.len();
        for l in 0..n {
            let leaf = !self.links.iter().any(|k| k.parent == Some(l));
            let pushed = self.forces.iter().any(|f| f.link == l);
            let link = &self.links[l];
            let spin_free = link.revolute
                && leaf
                && !pushed
                && l != self.handlebar.0
                && build::axisymmetric(&link.inertia, &link.axis);
            let plain = link.placement.rot == M3::identity();
            let translates = plain && (!link.revolute || spin_free);
            let link = &mut self.links[l];
            link.plain = plain;
            link.spin_free = spin_free;
            link.translates = translates;
            link.fixed_up = (spin_free && translates && link.parent.is_some())
                .then(|| link.placement.inertia_translation(&link.inertia));
        }
        self.handlebar_planar = self.planar_handlebar();
        self.reduce_m = std::array::from_fn(|_| vec![0.0; n * n]);
        self.reduce_tau = std::array::from_fn(|_| vec![0.0; n]);
        for (i, li) in self.links.iter().enumerate() {
            let (ci, ki) = (li.coupling.ratio, li.coupling.reduced);
            self.reduce_tau[ki][i] = ci;
            for (j, lj) in self.links.iter().enumerate() {
                let (cj, kj) = (lj.coupling.ratio, lj.coupling.reduced);
                // (0,0) → M₀₀, (1,1) → M₁₁, and M₀₁ from the (0,1) entries alone.
                match (ki, kj) {
                    (0, 0) => self.reduce_m[0][i * n + j] = ci * cj,
                    (0, 1) => self.reduce_m[1][i * n + j] = ci * cj,
                    (1, 1) => self.reduce_m[2][i * n + j] = ci * cj,
                    _ => {}
                }
            }
        }
        for l in 0..n {
            self.links[l].composite0 = self.links[l].inertia;
        }
        for l in 0..n {
            if let (Some(up), Some(p)) = (self.links[l].fixed_up, self.links[l].parent) {
                self.links[p].composite0 = self.links[p].composite0.add(&up);
            }
        }
        self.closed = closed::ClosedForm::derive(self);
    }

    fn planar_handlebar(&self) -> Option<(f64, [f64; 2])> {
        let about_y = |r: &M3| (r * V3::y() - V3::y()).norm() <= 1e-12;
        let (link, axis) = self.handlebar;
        let mut chain = vec![];
        let mut j = Some(link);
        while let Some(k) = j {
            chain.push(k);
            j = self.links[k].parent;
        }
        let mut rot = M3::identity();
        let mut c = [0.0; 2];
        for &k in chain.iter().rev() {
            let l = &self.links[k];
            if !about_y(&l.placement.rot) {
                return None;
            }
            rot *= l.placement.rot;
            if l.revolute {
                let sign = (rot * l.axis).dot(&V3::y());
                if (sign.abs() - 1.0).abs() > 1e-12 {
                    return None;
                }
                c[l.coupling.reduced] += sign.signum() * l.coupling.ratio;
            }
        }
        let a = rot * axis;
        (a.y.abs() <= 1e-12).then(|| (a.x.atan2(a.z), c))
    }

    pub fn nq(&self) -> usize {
        self.links.len()
    }

    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass).sum()
    }
}
