//! The closed-form reduced dynamics (src/model/multibody/closed.rs) against RNEA and CRBA
//! over the same tree: the bundled vehicles and random planar trees at random states,
//! thrusts and torques, to rounding; trees without a closed form keep the tree path.

use crate::common::{Rng, link, tree_model};
use dicycle::model::multibody::spatial::{Inertia, Motion, Placement, V3, rotation};
use dicycle::model::multibody::{BodyForce, ComponentFile, Coupling, Link, Model, Reduced};
use dicycle::ode::State;

/// The largest difference of `reduced_terms` between the closed form and the tree at
/// `y` under `force`, relative to the size of the terms (M entries times 1 + |ṙ|², the
/// thrust, and gravity's scale `g_scale`).
fn mismatch(model: &Model, y: &State<4>, force: f64, g_scale: f64) -> f64 {
    let (closed, tree) = (Reduced::new(model), Reduced::tree(model));
    assert!(closed.is_closed() && !tree.is_closed());
    let (mc, hc) = closed.reduced_terms(y, force);
    let (mt, ht) = tree.reduced_terms(y, force);
    let m_scale = mt.iter().flatten().fold(0.0_f64, |a, v| a.max(v.abs()));
    let v2 = y[1] * y[1] + y[3] * y[3];
    let h_scale = m_scale * (1.0 + v2) + force.abs() + g_scale;
    let mut worst = 0.0_f64;
    for i in 0..2 {
        worst = worst.max((hc[i] - ht[i]).abs() / h_scale);
        for j in 0..2 {
            worst = worst.max((mc[i][j] - mt[i][j]).abs() / m_scale);
        }
    }
    worst
}

fn random_state(rng: &mut Rng) -> State<4> {
    State::<4>::new(
        5.0 * rng.next(),
        3.0 * rng.next(),
        3.2 * rng.next(),
        4.0 * rng.next(),
    )
}

/// Every component file in models/ (what the report and the scenarios use) and the
/// test data's modified transporter.
fn component_files() -> Vec<String> {
    let root = env!("CARGO_MANIFEST_DIR");
    let mut paths: Vec<String> = std::fs::read_dir(format!("{root}/models"))
        .unwrap()
        .map(|e| e.unwrap().path().display().to_string())
        .filter(|p| p.ends_with(".toml"))
        .collect();
    paths.sort();
    assert!(paths.len() >= 4, "{paths:?}");
    paths.push(format!("{root}/tests/data/modified-transporter.toml"));
    paths
}

#[test]
fn bundled_vehicles_have_an_exact_closed_form() {
    let mut rng = Rng(3);
    let mut worst = 0.0_f64;
    for path in component_files() {
        let file = ComponentFile::parse(&std::fs::read_to_string(&path).unwrap(), &path).unwrap();
        for beta in [0.0, 0.01, -0.3] {
            let model = Model::build(&file, beta).unwrap();
            let form = model.closed.as_ref().expect("a planar vehicle");
            if path.ends_with("/seed-transporter.toml") {
                // Only the lean turns a mass off its axis: one frequency, w = (0, 1).
                assert_eq!(form.waves.len(), 1, "{:?}", form.waves);
                assert_eq!(form.waves[0].w, [0.0, 1.0]);
            }
            let g_scale = model.gravity * model.total_mass();
            let (closed, tree) = (Reduced::new(&model), Reduced::tree(&model));
            for _ in 0..200 {
                let y = random_state(&mut rng);
                let (f, qx, tau) = (400.0 * rng.next(), 50.0 * rng.next(), 80.0 * rng.next());
                worst = worst.max(mismatch(&model, &y, f, g_scale));
                let (a, b) = (closed.accel_q(&y, f, qx, tau), tree.accel_q(&y, f, qx, tau));
                let scale = 1.0 + a.0.abs().max(a.1.abs());
                worst = worst.max((a.0 - b.0).abs().max((a.1 - b.1).abs()) / scale);
            }
        }
    }
    eprintln!("bundled vehicles: closed form against the tree, worst {worst:e}");
    assert!(worst <= 1e-12, "worst {worst:e}");
}

fn random_inertia(rng: &mut Rng) -> Inertia {
    if rng.next() < -0.8 {
        return Inertia::zero();
    }
    rng.cuboid_inertia(0.05, (0.5, 10.0), 0.4)
}

/// A random tree whose rotations are all about ±y; prismatic joints (any direction) sit
/// only in frames that do not turn, unless `slide_in_turning` puts one in a turning one.
fn random_planar_tree(rng: &mut Rng, n: usize, slide_in_turning: bool) -> Model {
    let mut links: Vec<Link> = vec![];
    let mut turning = vec![];
    for i in 0..n {
        let parent = (i > 0 && rng.next() > -0.8)
            .then(|| ((rng.next() + 1.0) * 0.5 * i as f64) as usize % i);
        let turns = parent.is_some_and(|p: usize| turning[p]);
        let revolute = turns || rng.next() > -0.2;
        let axis = if revolute {
            V3::y() * rng.next().signum()
        } else {
            rng.v3().normalize()
        };
        let placement = Placement {
            rot: rotation(&(V3::y() * rng.next().signum()), 3.0 * rng.next()),
            pos: rng.v3() * 0.5,
        };
        let mut l = link(parent, placement, revolute, axis, random_inertia(rng));
        l.coupling = Coupling {
            reduced: usize::from(rng.next() > 0.0),
            ratio: if rng.next() < -0.9 {
                0.0
            } else {
                2.0 * rng.next()
            },
        };
        turning.push(turns || (revolute && l.coupling.ratio != 0.0));
        links.push(l);
    }
    if slide_in_turning {
        let p = (0..n).find(|&i| turning[i]).expect("a turning link");
        let axis = V3::new(0.6, 0.0, 0.8);
        let mut l = link(
            Some(p),
            Placement::identity(),
            false,
            axis,
            random_inertia(rng),
        );
        l.coupling.ratio = 0.7;
        links.push(l);
    }
    let m = links.len();
    let forces = (0..3)
        .map(|k| BodyForce {
            name: format!("f{k}"),
            link: ((rng.next() + 1.0) * 0.5 * m as f64) as usize % m,
            point: rng.v3() * 0.5,
            direction: rng.v3().normalize(),
            world: k % 2 == 0,
        })
        .collect();
    tree_model("random planar", links, forces)
}

#[test]
fn random_planar_trees_have_an_exact_closed_form() {
    let mut rng = Rng(17);
    let mut worst = 0.0_f64;
    let mut waves = 0;
    for trial in 0..60 {
        let model = random_planar_tree(&mut rng, 2 + trial % 7, false);
        let form = model.closed.as_ref().expect("planar about y");
        waves = waves.max(form.waves.len());
        let g_scale = model.gravity * model.links.iter().map(|l| l.inertia.mass).sum::<f64>();
        for _ in 0..50 {
            let y = random_state(&mut rng);
            worst = worst.max(mismatch(&model, &y, 300.0 * rng.next(), g_scale));
        }
    }
    eprintln!("random planar trees: worst {worst:e}, up to {waves} frequencies");
    assert!(waves >= 3, "the trees turn at several frequencies");
    assert!(worst <= 1e-12, "worst {worst:e}");
}

/// Reduced::new on a tree without a closed form is the tree path, bit for bit.
fn falls_back(model: &Model) {
    assert!(model.closed.is_none());
    let (plant, tree) = (Reduced::new(model), Reduced::tree(model));
    assert!(!plant.is_closed());
    let y = State::<4>::new(0.3, -1.2, 0.4, 0.9);
    assert_eq!(plant.reduced_terms(&y, 50.0), tree.tree_terms(&y, 50.0));
}

#[test]
fn trees_without_a_closed_form_keep_the_tree_algorithms() {
    let mut rng = Rng(23);
    // A slider in a turning frame: its displacement enters M squared.
    falls_back(&random_planar_tree(&mut rng, 4, true));
    // A revolute axis 1e-6 off y, and a joint frame turned about x.
    let mut tilted = random_planar_tree(&mut rng, 3, false);
    let axis = V3::new(0.0, 1.0, 1e-6).normalize();
    let l = &mut tilted.links[2];
    (l.axis, l.revolute, l.subspace) = (
        axis,
        true,
        Motion {
            v: V3::zeros(),
            w: axis,
        },
    );
    tilted.prepare();
    falls_back(&tilted);
    let mut rolled = random_planar_tree(&mut rng, 3, false);
    rolled.links[1].placement.rot = rotation(&V3::x(), 0.1);
    rolled.prepare();
    falls_back(&rolled);
    // Upside down about x: y becomes −y, so a y rotation in it turns the other way.
    let mut flipped = random_planar_tree(&mut rng, 3, false);
    flipped.links[1].placement.rot = rotation(&V3::x(), std::f64::consts::PI);
    flipped.prepare();
    falls_back(&flipped);
}

/// `(T, V)` from body velocities and heights (algorithms::energy, not from M): the
/// energy at `y` less the energy at rest in the same pose.
fn kinetic_potential(tree: &Reduced, y: &State<4>) -> (f64, f64) {
    let v = tree.energy(&State::<4>::new(y[0], 0.0, y[2], 0.0));
    (tree.energy(y) - v, v)
}

/// ½ ṙᵀ M ṙ of the closed form against the kinetic energy of the bodies, and M positive
/// definite where both coordinates move mass (every vehicle).
#[test]
fn closed_mass_matrix_is_the_kinetic_energy_and_positive_definite() {
    let mut rng = Rng(29);
    let mut worst = 0.0_f64;
    let mut check = |model: &Model, rng: &mut Rng, definite: bool| {
        let (closed, tree) = (Reduced::new(model), Reduced::tree(model));
        assert!(closed.is_closed());
        for _ in 0..50 {
            let y = random_state(rng);
            let (m, _) = closed.reduced_terms(&y, 0.0);
            let (v0, v1) = (y[1], y[3]);
            let quad = 0.5 * (m[0][0] * v0 * v0 + 2.0 * m[0][1] * v0 * v1 + m[1][1] * v1 * v1);
            let (t, _) = kinetic_potential(&tree, &y);
            let scale = (m[0][0].abs() + m[1][1].abs()) * (v0 * v0 + v1 * v1);
            worst = worst.max((quad - t).abs() / scale);
            assert!(m[0][1] == m[1][0]);
            if definite {
                let det = m[0][0] * m[1][1] - m[0][1] * m[0][1];
                assert!(
                    m[0][0] > 0.0 && det > 1e-9 * m[0][0] * m[1][1],
                    "{m:?} at {y:?}"
                );
            }
        }
    };
    for path in component_files() {
        let file = ComponentFile::parse(&std::fs::read_to_string(&path).unwrap(), &path).unwrap();
        check(&Model::build(&file, 0.05).unwrap(), &mut rng, true);
    }
    for trial in 0..40 {
        let model = random_planar_tree(&mut rng, 2 + trial % 7, false);
        check(&model, &mut rng, false);
    }
    eprintln!("closed M against the bodies' kinetic energy: worst {worst:e}");
    assert!(worst <= 1e-12, "worst {worst:e}");
}

/// Unforced, the closed form's flow conserves the bodies' energy: dE/dt along
/// (ṙ, r̈ = −M⁻¹h) by central differences of algorithms::energy is zero to the
/// differences' error. A wrong sign in the bias or in gravity breaks it at order one.
#[test]
fn closed_form_flow_conserves_energy_unforced() {
    let mut rng = Rng(31);
    let mut worst = 0.0_f64;
    let mut checked = 0;
    let mut check = |model: &Model, rng: &mut Rng| {
        let (closed, tree) = (Reduced::new(model), Reduced::tree(model));
        assert!(closed.is_closed());
        let g_scale = model.gravity * model.links.iter().map(|l| l.inertia.mass).sum::<f64>();
        for _ in 0..30 {
            let y = random_state(rng);
            let (m, _) = closed.reduced_terms(&y, 0.0);
            let det = m[0][0] * m[1][1] - m[0][1] * m[0][1];
            if det <= 1e-6 * m[0][0] * m[1][1] {
                continue; // a coordinate that moves no mass: no acceleration to take
            }
            let (xdd, thdd) = closed.accel(&y, 0.0);
            let rate = State::<4>::new(y[1], xdd, y[3], thdd);
            let h = 1e-5;
            let de = (tree.energy(&(y + rate * h)) - tree.energy(&(y - rate * h))) / (2.0 * h);
            // The size of the power terms that must cancel.
            let (v, a) = ([y[1], y[3]], [xdd, thdd]);
            let mv = |i: usize| (m[i][0] * v[0]).abs() + (m[i][1] * v[1]).abs();
            let scale = (mv(0) * (a[0].abs() + v[0] * v[0]) + mv(1) * (a[1].abs() + v[1] * v[1]))
                + g_scale * (v[0].abs() + v[1].abs());
            worst = worst.max(de.abs() / scale);
            checked += 1;
        }
    };
    for path in component_files() {
        let file = ComponentFile::parse(&std::fs::read_to_string(&path).unwrap(), &path).unwrap();
        check(&Model::build(&file, -0.02).unwrap(), &mut rng);
    }
    for trial in 0..40 {
        let model = random_planar_tree(&mut rng, 2 + trial % 7, false);
        check(&model, &mut rng);
    }
    eprintln!("closed-form power balance: {checked} states, worst {worst:e}");
    assert!(checked > 1000, "{checked}");
    assert!(worst <= 1e-7, "worst {worst:e}");
}
