//! Component file → [`Model`]: validation, topological order, fixed-joint merging and
//! the rolling reduction.
//!
//! ```text
//! ComponentFile ─(names, parents, cycles)─▶ order ─(shapes, inertias)─▶ bodies
//!   ─merge fixed joints─▶ links (movable composite bodies) ─bind, rolling─▶ Model
//! ```
//!
//! One pass a file: `check` (names, order, shapes, `bind`), `merge` (fixed joints, β),
//! `couple` (translation, lean, rolling, forces); `Model::build` runs them in turn.

mod check;
mod couple;
mod merge;

use super::file::ComponentFile;
use super::spatial::{Inertia, M3, V3};
use super::{BodyInfo, Link, Model};
use nalgebra::SymmetricEigen;

/// The most bodies a component file may have. The build is linear in the bodies, but
/// every unlocked joint adds a coordinate and the dynamics are quadratic in those.
pub const MAX_BODIES: usize = 10_000;
/// The most movable links (unlocked joints: the translation, the lean, rolling wheels).
pub const MAX_LINKS: usize = 256;

/// A model file that cannot be built; `key` names the body or key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key}: {msg}")]
pub struct ModelError {
    pub key: String,
    pub msg: String,
}

fn err(key: impl Into<String>, msg: impl Into<String>) -> ModelError {
    ModelError {
        key: key.into(),
        msg: msg.into(),
    }
}

const GROUND: &str = "ground";
/// Relative tolerance of the inertia checks (symmetry, PSD, triangle inequality).
const INERTIA_TOL: f64 = 1e-9;
/// Geometry that must hold exactly (a horizontal axle, a wheel on the ground).
const GEOMETRY_TOL: f64 = 1e-9;

fn unit(key: &str, v: V3) -> Result<V3, ModelError> {
    let n = v.norm();
    if !(n.is_finite() && n > 0.0) {
        return Err(err(
            key,
            format!("axis [{}, {}, {}] has zero length", v.x, v.y, v.z),
        ));
    }
    Ok(v / n)
}

fn finite3(key: &str, v: &[f64; 3]) -> Result<V3, ModelError> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(V3::from(*v))
    } else {
        Err(err(key, format!("{v:?} must be finite")))
    }
}

/// Symmetric, positive semi-definite and obeying the triangle inequality
/// (each principal moment at most the sum of the other two).
pub fn check_inertia(i: &M3) -> Result<(), String> {
    let scale = i.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if !i.iter().all(|v| v.is_finite()) {
        return Err("inertia entries must be finite".into());
    }
    let tol = INERTIA_TOL * scale.max(f64::MIN_POSITIVE);
    if (i - i.transpose()).iter().any(|d| d.abs() > tol) {
        return Err("inertia is not symmetric".into());
    }
    // Halves first, so entries near f64::MAX do not overflow; the iteration is capped
    // (nalgebra's `new` loops forever on a non-finite matrix).
    let sym = 0.5 * i + 0.5 * i.transpose();
    let p = SymmetricEigen::try_new(sym, f64::EPSILON, 1000)
        .ok_or_else(|| String::from("inertia: its principal moments did not converge"))?
        .eigenvalues;
    if let Some(m) = p.iter().find(|&&m| m < -tol) {
        return Err(format!(
            "inertia is not positive semi-definite (principal moment {m} kg*m^2)"
        ));
    }
    for k in 0..3 {
        let (a, b, c) = (p[k], p[(k + 1) % 3], p[(k + 2) % 3]);
        if a > b + c + tol {
            return Err(format!(
                "inertia is not physical: principal moment {a} kg*m^2 exceeds the sum of the other two ({b} + {c}) (triangle inequality)"
            ));
        }
    }
    Ok(())
}

impl Model {
    /// Builds and validates the tree. `beta` leans the `bind.handlebar` body about the
    /// lean axis (seed Table 2, "Input Beta").
    pub fn build(file: &ComponentFile, beta: f64) -> Result<Model, ModelError> {
        let g = file.gravity;
        if !(g.is_finite() && g >= 0.0) {
            return Err(err(
                "gravity",
                format!("{g} m/s^2: must be non-negative and finite"),
            ));
        }
        let (by_name, parents) = check::names(file)?;
        let order = check::topological(file, &parents)?;

        // Per body: inertia from the shape, and where it sits (in file order).
        let mut resolved = Vec::with_capacity(file.bodies.len());
        for (i, b) in file.bodies.iter().enumerate() {
            resolved.push(check::resolve(file, b, parents[i])?);
        }
        let binds = check::binds(file, &resolved, &by_name)?;
        let mut merged = merge::merge(file, &resolved, &order, &binds, beta)?;
        couple::couple(file, &resolved, &by_name, &mut merged)?;
        let forces = couple::forces(file, &by_name, &merged)?;
        let merge::Merged {
            links,
            link_of,
            in_link,
            translation,
            lean,
        } = merged;
        let handlebar_body = binds.handlebar;

        let bodies = file
            .bodies
            .iter()
            .enumerate()
            .map(|(i, b)| {
                let (com, i_com) = b.shape.inertia(b.mass).expect("checked in resolve");
                BodyInfo {
                    name: b.name.clone(),
                    parent: b.parent.clone(),
                    joint: resolved[i].joint_name.clone(),
                    joint_kind: file.bodies[i].joint.kind,
                    locked: file.bodies[i].joint.locked,
                    link: link_of[i],
                    in_link: in_link[i],
                    mass: b.mass,
                    com,
                    inertia: i_com,
                    shape: b.shape.clone(),
                    color: b.color.clone(),
                }
            })
            .collect();
        let hb_link =
            link_of[handlebar_body].expect("checked: the handlebar hangs on the lean joint");
        // β turns the handlebar about its joint origin, θ about the lean axis: they add
        // only when that origin is on the axis.
        let beta_centre = match parents[handlebar_body] {
            Some(p) if link_of[handlebar_body] == link_of[p] => {
                in_link[p].then(&resolved[handlebar_body].joint_place).pos
            }
            _ => V3::zeros(),
        };
        let on_axis = beta_centre.cross(&links[lean].axis).norm()
            <= GEOMETRY_TOL * beta_centre.norm().max(1.0);
        let beta_symmetric = on_axis
            && beta_symmetric(
                file,
                &order,
                &parents,
                &link_of,
                &links,
                lean,
                handlebar_body,
            );
        let mut model = Model {
            name: file.name.clone(),
            gravity: g,
            links,
            bodies,
            forces,
            translation,
            lean,
            handlebar: (
                hb_link,
                in_link[handlebar_body].rot * file.bodies[handlebar_body].shape.length_axis(),
            ),
            beta,
            handlebar_planar: None,
            beta_symmetric,
            reduce_m: Default::default(),
            reduce_tau: Default::default(),
            closed: None,
        };
        model.prepare();
        Ok(model)
    }
}

fn beta_symmetric(
    file: &ComponentFile,
    order: &[usize],
    parents: &[Option<usize>],
    link_of: &[Option<usize>],
    links: &[Link],
    lean: usize,
    handlebar: usize,
) -> bool {
    // In topological order a parent is settled before its children: one pass each
    // (links are in topological order too).
    let mut below_lean = vec![false; links.len()];
    for l in 0..links.len() {
        below_lean[l] = l == lean || links[l].parent.is_some_and(|p| below_lean[p]);
    }
    let mut under = vec![false; parents.len()];
    for &b in order {
        under[b] = b == handlebar || parents[b].is_some_and(|p| under[p]);
    }
    (0..file.bodies.len()).all(|b| {
        let carried = link_of[b].is_some_and(|l| below_lean[l]);
        !carried || file.bodies[b].mass == 0.0 || under[b]
    })
}

/// Inertia unchanged by any rotation about the unit axis `a` through the origin:
/// h ∥ a and I_O = α a aᵀ + γ (E − a aᵀ).
pub(super) fn axisymmetric(i: &Inertia, a: &V3) -> bool {
    let scale = i.i_o.abs().max().max(i.mass * 1e-6).max(f64::MIN_POSITIVE);
    let alpha = a.dot(&(i.i_o * a));
    let gamma = 0.5 * (i.i_o.trace() - alpha);
    let ideal = a * a.transpose() * alpha + (M3::identity() - a * a.transpose()) * gamma;
    i.h.cross(a).norm() <= 1e-14 * i.mass.max(1.0) && (i.i_o - ideal).abs().max() <= 1e-14 * scale
}
