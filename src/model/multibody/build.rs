//! Component file → [`Model`]: validation, topological order, fixed-joint merging and
//! the rolling reduction.
//!
//! ```text
//! ComponentFile ─(names, parents, cycles)─▶ order ─(shapes, inertias)─▶ bodies
//!   ─merge fixed joints─▶ links (movable composite bodies) ─bind, rolling─▶ Model
//! ```

use super::file::{BodySpec, ComponentFile, ForceFrame, JointKind, PlaceSpec, Shape};
use super::spatial::{Inertia, M3, Placement, V3, rotation};
use super::{BodyForce, BodyInfo, Coupling, Link, Model, Motion};
use nalgebra::SymmetricEigen;
use std::collections::HashMap;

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
    let p = SymmetricEigen::new(0.5 * (i + i.transpose())).eigenvalues;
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

struct Resolved {
    /// Index of the parent body in the file, or None for ground.
    parent: Option<usize>,
    shape_inertia: Inertia,
    /// Body frame in its parent's body frame at q = 0, split around the joint:
    /// parent ─joint_place─▶ joint frame ─(joint motion)─▶ ─body_place─▶ body.
    joint_place: Placement,
    body_place: Placement,
    axis: V3,
    kind: JointKind,
    joint_name: String,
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
        if file.bodies.is_empty() {
            return Err(err("body", "the model has no bodies"));
        }
        if file.bodies.len() > MAX_BODIES {
            return Err(err(
                "body",
                format!(
                    "{} bodies: a component file has 1 to {MAX_BODIES} bodies",
                    file.bodies.len()
                ),
            ));
        }
        // Name lookups by hash: the build stays linear in the number of bodies.
        let mut by_name: HashMap<&str, usize> = HashMap::with_capacity(file.bodies.len());
        let mut joints: HashMap<&str, usize> = HashMap::new();
        for (i, b) in file.bodies.iter().enumerate() {
            let key = format!("body {}", b.name);
            if b.name.is_empty() || b.name == GROUND {
                return Err(err(key, "a body needs a name other than \"ground\""));
            }
            if by_name.insert(b.name.as_str(), i).is_some() {
                return Err(err(key, "two bodies have this name"));
            }
            if let Some(j) = &b.joint.name
                && let Some(&other) = joints.get(j.as_str())
            {
                return Err(err(
                    format!("body {}.joint.name", b.name),
                    format!(
                        "{j:?} is already the joint of body {:?}",
                        file.bodies[other].name
                    ),
                ));
            }
            if let Some(j) = &b.joint.name {
                joints.insert(j.as_str(), i);
            }
        }
        let index = |name: &str| by_name.get(name).copied();
        let parents: Vec<Option<usize>> = file
            .bodies
            .iter()
            .map(|b| {
                if b.parent == GROUND {
                    return Ok(None);
                }
                index(&b.parent).map(Some).ok_or_else(|| {
                    err(
                        format!("body {}.parent", b.name),
                        format!(
                            "{:?} is not a body in the file (use \"ground\" for the world)",
                            b.parent
                        ),
                    )
                })
            })
            .collect::<Result<_, _>>()?;
        let order = topological(file, &parents)?;

        // Per body: inertia from the shape, and where it sits (in file order).
        let mut resolved = Vec::with_capacity(file.bodies.len());
        for (i, b) in file.bodies.iter().enumerate() {
            resolved.push(resolve(file, b, parents[i])?);
        }

        let bind = &file.bind;
        let joint_body = |name: &str, what: &str| {
            resolved
                .iter()
                .position(|r| r.joint_name == name)
                .ok_or_else(|| err(format!("bind.{what}"), format!("no joint named {name:?}")))
        };
        let translation_body = joint_body(&bind.translation, "translation")?;
        let lean_body = joint_body(&bind.lean, "lean")?;
        if resolved[translation_body].kind != JointKind::Prismatic {
            return Err(err(
                "bind.translation",
                format!(
                    "joint {:?} must be an unlocked prismatic joint",
                    bind.translation
                ),
            ));
        }
        if resolved[lean_body].kind != JointKind::Revolute {
            return Err(err(
                "bind.lean",
                format!("joint {:?} must be an unlocked revolute joint", bind.lean),
            ));
        }
        let handlebar_body = index(&bind.handlebar).ok_or_else(|| {
            err(
                "bind.handlebar",
                format!("no body named {:?}", bind.handlebar),
            )
        })?;

        // Merge: each body goes to the link of its nearest movable ancestor joint.
        let mut links: Vec<Link> = Vec::new();
        let mut link_of: Vec<Option<usize>> = vec![None; file.bodies.len()];
        // Body frame in its link frame (or in the world for bodies fixed to ground).
        let mut in_link: Vec<Placement> = vec![Placement::identity(); file.bodies.len()];
        let mut lean_link = None;
        for &i in &order {
            let r = &resolved[i];
            let (parent_link, parent_in_link) = match r.parent {
                None => (None, Placement::identity()),
                Some(p) => (link_of[p], in_link[p]),
            };
            let joint_in_link = parent_in_link.then(&r.joint_place);
            let mut body_place = r.body_place;
            let beta_axis = if i == handlebar_body {
                let axis = match (r.kind, lean_link) {
                    (JointKind::Revolute, _) if i == lean_body => r.axis,
                    (JointKind::Fixed, Some(l)) if parent_link == Some(l) => {
                        let a: &Link = &links[l];
                        joint_in_link.rot.transpose() * a.axis
                    }
                    _ => {
                        return Err(err(
                            "bind.handlebar",
                            format!(
                                "body {:?} must hang on the lean joint {:?}, directly or by fixed joints",
                                bind.handlebar, bind.lean
                            ),
                        ));
                    }
                };
                Some(axis)
            } else {
                None
            };
            if let Some(a) = beta_axis {
                body_place = Placement::rotation(rotation(&a, beta)).then(&body_place);
            }
            match r.kind {
                JointKind::Fixed => {
                    link_of[i] = parent_link;
                    in_link[i] = joint_in_link.then(&body_place);
                }
                JointKind::Revolute | JointKind::Prismatic => {
                    let l = links.len();
                    if i == lean_body {
                        lean_link = Some(l);
                    }
                    links.push(Link {
                        joint: r.joint_name.clone(),
                        body: file.bodies[i].name.clone(),
                        parent: parent_link,
                        placement: joint_in_link,
                        revolute: r.kind == JointKind::Revolute,
                        axis: r.axis,
                        inertia: Inertia::zero(),
                        coupling: Coupling {
                            reduced: 0,
                            ratio: 0.0,
                        },
                        subspace: Motion::zero(),
                        spin_free: false,
                        translates: false,
                        plain: false,
                        fixed_up: None,
                        composite0: Inertia::zero(),
                    });
                    link_of[i] = Some(l);
                    in_link[i] = body_place;
                }
            }
            if let Some(l) = link_of[i] {
                let add = in_link[i].inertia(&r.shape_inertia);
                links[l].inertia = links[l].inertia.add(&add);
            }
        }
        if links.len() > MAX_LINKS {
            return Err(err(
                "body",
                format!(
                    "{} unlocked joints: a component file has at most {MAX_LINKS} (each is a coordinate of the dynamics)",
                    links.len()
                ),
            ));
        }
        let translation = link_of[translation_body].expect("a prismatic joint makes a link");
        let lean = lean_link.expect("a revolute joint makes a link");
        for l in &mut links {
            l.subspace = if l.revolute {
                Motion {
                    v: V3::zeros(),
                    w: l.axis,
                }
            } else {
                Motion {
                    v: l.axis,
                    w: V3::zeros(),
                }
            };
        }

        // World placement of every link at q = 0, for geometric checks.
        let mut world = vec![Placement::identity(); links.len()];
        for l in 0..links.len() {
            world[l] = match links[l].parent {
                None => links[l].placement,
                Some(p) => world[p].then(&links[l].placement),
            };
        }
        if links[translation].parent.is_some() {
            return Err(err(
                "bind.translation",
                format!(
                    "joint {:?} must attach to the ground (directly or by fixed joints)",
                    bind.translation
                ),
            ));
        }
        let travel = world[translation].rot * links[translation].axis;
        if travel.z.abs() > GEOMETRY_TOL {
            return Err(err(
                "bind.translation",
                format!(
                    "joint {:?} must move horizontally; its axis in the world is [{:.6}, {:.6}, {:.6}]",
                    bind.translation, travel.x, travel.y, travel.z
                ),
            ));
        }
        links[translation].coupling = Coupling {
            reduced: 0,
            ratio: 1.0,
        };
        links[lean].coupling = Coupling {
            reduced: 1,
            ratio: 1.0,
        };
        if links[lean].parent != Some(translation) {
            return Err(err(
                "bind.lean",
                format!(
                    "joint {:?} must ride on the translating part {:?} (by fixed joints at most)",
                    bind.lean, bind.translation
                ),
            ));
        }

        // Rolling: ψ̇ = ẋ / (R (a × ẑ)·d), from a zero contact-point velocity.
        for (k, roll) in file.rolling.iter().enumerate() {
            let key = format!("rolling[{k}]");
            let wb = index(&roll.wheel).ok_or_else(|| {
                err(
                    format!("{key}.wheel"),
                    format!("no body named {:?}", roll.wheel),
                )
            })?;
            let r = &resolved[wb];
            if r.kind != JointKind::Revolute {
                return Err(err(
                    format!("{key}.wheel"),
                    format!(
                        "body {:?} is attached by a {} joint; rolling needs an unlocked revolute joint",
                        roll.wheel,
                        match r.kind {
                            JointKind::Fixed => "fixed (or locked)",
                            JointKind::Prismatic => "prismatic",
                            JointKind::Revolute => "revolute",
                        }
                    ),
                ));
            }
            let radius = roll.radius;
            if !(radius.is_finite() && radius > 0.0) {
                return Err(err(
                    format!("{key}.radius"),
                    format!("{radius} m: must be positive and finite"),
                ));
            }
            let w = link_of[wb].expect("a revolute joint makes a link");
            if w == lean || links[w].parent != Some(translation) {
                return Err(err(
                    format!("{key}.wheel"),
                    format!(
                        "body {:?} must hang on the translation joint {:?} (by fixed joints at most)",
                        roll.wheel, bind.translation
                    ),
                ));
            }
            let a = world[w].rot * links[w].axis;
            let lever = a.cross(&V3::z()).dot(&travel);
            if a.z.abs() > GEOMETRY_TOL || a.dot(&travel).abs() > GEOMETRY_TOL {
                return Err(err(
                    format!("{key}.wheel"),
                    "the wheel axis must be horizontal and perpendicular to the travel direction",
                ));
            }
            let height = world[w].pos.z;
            if (height - radius).abs() > GEOMETRY_TOL * radius.max(1.0) {
                return Err(err(
                    format!("{key}.radius"),
                    format!(
                        "{radius} m, but the axle of {:?} is {height} m above the ground: the wheel would not touch it",
                        roll.wheel
                    ),
                ));
            }
            if links[w].coupling.ratio != 0.0 {
                return Err(err(
                    format!("{key}.wheel"),
                    format!("body {:?} rolls twice", roll.wheel),
                ));
            }
            links[w].coupling = Coupling {
                reduced: 0,
                ratio: 1.0 / (radius * lever),
            };
        }
        if let Some(l) = links.iter().find(|l| l.coupling.ratio == 0.0) {
            return Err(err(
                format!("body {}.joint", l.body),
                format!(
                    "joint {:?} is free but is neither bind.translation, bind.lean nor a rolling wheel; make it fixed or set locked = true",
                    l.joint
                ),
            ));
        }

        let forces = file
            .forces
            .iter()
            .enumerate()
            .map(|(k, f)| {
                let key = format!("force[{k}]");
                let b = index(&f.body).ok_or_else(|| {
                    err(format!("{key}.body"), format!("no body named {:?}", f.body))
                })?;
                let dir = f
                    .direction
                    .vector()
                    .map_err(|m| err(format!("{key}.direction"), m))?;
                let dir = unit(&format!("{key}.direction"), dir)?;
                let point = finite3(&format!("{key}.point"), &f.point)?;
                let link = link_of[b].ok_or_else(|| {
                    err(
                        format!("{key}.body"),
                        format!(
                            "body {:?} is fixed to the ground; a force on it does nothing",
                            f.body
                        ),
                    )
                })?;
                Ok(BodyForce {
                    name: f.name.clone(),
                    link,
                    point: in_link[b].point(&point),
                    direction: match f.frame {
                        ForceFrame::World => dir,
                        ForceFrame::Body => in_link[b].rot * dir,
                    },
                    world: f.frame == ForceFrame::World,
                })
            })
            .collect::<Result<Vec<_>, ModelError>>()?;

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
        let beta_symmetric = beta_symmetric(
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

fn topological(file: &ComponentFile, parents: &[Option<usize>]) -> Result<Vec<usize>, ModelError> {
    const UNSEEN: usize = usize::MAX;
    const ON_WALK: usize = usize::MAX - 1;
    let n = parents.len();
    // Depths, memoised: each body is walked once. A walk that meets a body on the
    // current walk has found a cycle.
    let mut depth = vec![UNSEEN; n];
    let mut walk: Vec<usize> = Vec::new();
    for i in 0..n {
        let mut j = Some(i);
        while let Some(b) = j {
            match depth[b] {
                ON_WALK => {
                    let start = walk.iter().position(|&w| w == b).unwrap_or(0);
                    let mut chain: Vec<&str> = walk[start..]
                        .iter()
                        .map(|&w| file.bodies[w].name.as_str())
                        .collect();
                    chain.push(file.bodies[b].name.as_str());
                    return Err(err(
                        format!("body {}.parent", file.bodies[i].name),
                        format!("the parents form a cycle: {}", chain.join(" -> ")),
                    ));
                }
                UNSEEN => {
                    depth[b] = ON_WALK;
                    walk.push(b);
                    j = parents[b];
                }
                _ => break,
            }
        }
        // Unwind: the last body walked sits on a known depth (or on the ground).
        let mut d = j.map_or(0, |b| depth[b] + 1);
        while let Some(b) = walk.pop() {
            depth[b] = d;
            d += 1;
        }
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| depth[i]);
    Ok(order)
}

fn resolve(
    file: &ComponentFile,
    b: &BodySpec,
    parent: Option<usize>,
) -> Result<Resolved, ModelError> {
    let key = |k: &str| format!("body {}.{k}", b.name);
    if !(b.mass.is_finite() && b.mass >= 0.0) {
        return Err(err(
            key("mass"),
            format!("{} kg: must be non-negative and finite", b.mass),
        ));
    }
    for (name, v) in b.shape.lengths() {
        if !(v.is_finite() && v > 0.0) {
            return Err(err(
                key(&format!("shape.{}.{name}", b.shape.kind())),
                format!("{v} m: must be positive and finite"),
            ));
        }
    }
    if !is_color(&b.color) {
        return Err(err(
            key("color"),
            format!("{:?}: expected \"#rrggbb\"", b.color),
        ));
    }
    let (com, i_com) = b
        .shape
        .inertia(b.mass)
        .map_err(|m| err(key(&format!("shape.{}", b.shape.kind())), m))?;
    if let Shape::General(g) = &b.shape {
        finite3(&key("shape.general.com"), &g.com)?;
    }
    check_inertia(&i_com).map_err(|m| err(key(&format!("shape.{}", b.shape.kind())), m))?;

    let j = &b.joint;
    let joint_name = j
        .name
        .clone()
        .unwrap_or_else(|| format!("{}.joint", b.name));
    let kind = if j.locked { JointKind::Fixed } else { j.kind };
    let axis = match (j.kind, &j.axis) {
        (JointKind::Fixed, None) => V3::z(),
        (JointKind::Fixed, Some(_)) => {
            return Err(err(key("joint.axis"), "a fixed joint has no axis"));
        }
        (_, None) => {
            return Err(err(
                key("joint.axis"),
                "revolute and prismatic joints need an axis, such as \"y\" or [0, 1, 0]",
            ));
        }
        (_, Some(a)) => unit(
            &key("joint.axis"),
            a.vector().map_err(|m| err(key("joint.axis"), m))?,
        )?,
    };
    let anchor = match (j.anchor, parent) {
        (None, _) => V3::zeros(),
        (Some(_), None) => {
            return Err(err(
                key("joint.anchor"),
                "the ground has no faces to anchor to",
            ));
        }
        (Some(f), Some(p)) => file.bodies[p]
            .shape
            .face(f)
            .map_err(|m| err(key("joint.anchor"), m))?,
    };
    let at = finite3(&key("joint.at"), &j.at)?;
    let joint_rot = rotation_of(&key("joint.rotation"), j.rotation.as_ref())?;
    let joint_place = Placement {
        rot: joint_rot,
        pos: at + anchor,
    };
    let body_place = place(&key("place"), &b.place, &b.shape)?;
    Ok(Resolved {
        parent,
        shape_inertia: Inertia::from_com(b.mass, com, i_com),
        joint_place,
        body_place,
        axis,
        kind,
        joint_name,
    })
}

fn rotation_of(key: &str, r: Option<&super::file::RotationSpec>) -> Result<M3, ModelError> {
    match r {
        None => Ok(M3::identity()),
        Some(r) => {
            let a = r.axis.vector().map_err(|m| err(format!("{key}.axis"), m))?;
            let a = unit(&format!("{key}.axis"), a)?;
            if !r.angle.is_finite() {
                return Err(err(format!("{key}.angle"), "must be finite"));
            }
            Ok(rotation(&a, r.angle))
        }
    }
}

fn place(key: &str, p: &PlaceSpec, shape: &Shape) -> Result<Placement, ModelError> {
    let rot = rotation_of(&format!("{key}.rotation"), p.rotation.as_ref())?;
    let anchor = match p.anchor {
        None => V3::zeros(),
        Some(f) => shape.face(f).map_err(|m| err(format!("{key}.anchor"), m))?,
    };
    let at = finite3(&format!("{key}.at"), &p.at)?;
    Ok(Placement {
        rot,
        pos: rot * (at - anchor),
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

fn is_color(c: &str) -> bool {
    c.len() == 7 && c.starts_with('#') && c[1..].chars().all(|h| h.is_ascii_hexdigit())
}
