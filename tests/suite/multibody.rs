//! The multibody model against physics: the analytic model configured alike, an
//! independent hand reduction (tools/reference_multibody.py), energy, linearisation,
//! and bad model files.

use crate::common;
use common::{load_json, rel_err};
use dicycle::input::Force;
use dicycle::model::linear::StateSpace;
use dicycle::model::multibody::{ComponentFile, Model, Reduced};
use dicycle::model::{ModelKind, Planar};
use dicycle::ode::State;
use dicycle::scenario::Scenario;
use dicycle::sim::{Method, Run, StopRule};
use dicycle::vehicle::Constants;

fn root(p: &str) -> String {
    format!("{}/{p}", env!("CARGO_MANIFEST_DIR"))
}

fn component(p: &str) -> ComponentFile {
    let path = root(p);
    ComponentFile::parse(&std::fs::read_to_string(&path).unwrap(), &path).unwrap()
}

fn seed_file() -> ComponentFile {
    component("models/seed-transporter.toml")
}

fn scenario(model: ModelKind, components: Option<&str>) -> Scenario {
    let mut s = Scenario::default();
    s.model = model;
    s.components = components.map(root);
    s.solver.rtol = 1e-12;
    s.solver.atol = 1e-14;
    s.solver.method = Method::Dop853;
    s
}

fn run(s: &Scenario) -> Run {
    s.validate().unwrap();
    s.setup().unwrap().run().unwrap()
}

fn outputs(r: &Run) -> [(&'static str, f64); 5] {
    [
        ("t", r.end.t),
        ("x", r.end.x),
        ("xdot", r.end.xdot),
        ("theta", r.end.theta),
        ("max_speed.v", r.max_speed.v),
    ]
}

#[test]
fn analytic_equivalent_reproduces_the_nonlinear_model() {
    let cases = [
        (
            0.01,
            0.24,
            Force::Step {
                value: 294.4,
                t0: 0.0,
            },
            StopRule::Handlebar,
        ),
        (
            5f64.to_radians(),
            0.0,
            Force::Step {
                value: 65.0,
                t0: 0.0,
            },
            StopRule::Theta,
        ),
        (
            5f64.to_radians(),
            0.0,
            Force::Step {
                value: 82.0,
                t0: 0.0,
            },
            StopRule::Theta,
        ),
        (
            5f64.to_radians(),
            15f64.to_radians(),
            Force::Step {
                value: 82.0,
                t0: 0.0,
            },
            StopRule::Handlebar,
        ),
        (
            0.01,
            0.1,
            Force::Pulse {
                value: 300.0,
                t0: 0.2,
                duration: 0.5,
            },
            StopRule::Handlebar,
        ),
        (
            -0.05,
            0.0,
            Force::Ramp {
                slope: -40.0,
                t0: 0.1,
                initial: 5.0,
            },
            StopRule::Theta,
        ),
    ];
    let mut worst: f64 = 0.0;
    for (beta, theta0, force, stop) in cases {
        let mut runs = vec![];
        for (model, file) in [
            (ModelKind::Nonlinear, None),
            (
                ModelKind::Multibody,
                Some("models/analytic-equivalent.toml"),
            ),
        ] {
            let mut s = scenario(model, file);
            s.input.beta = beta;
            s.initial.theta = theta0;
            s.input.force = force.clone();
            s.stop.rule = stop;
            runs.push(run(&s));
        }
        assert_eq!(runs[0].end.reason, runs[1].end.reason, "{force:?}");
        for ((what, a), (_, m)) in outputs(&runs[0]).into_iter().zip(outputs(&runs[1])) {
            let e = rel_err(m, a);
            worst = worst.max(e);
            assert!(e <= 1e-9, "{force:?} {what}: multibody {m}, nonlinear {a}");
        }
    }
    eprintln!("analytic equivalent: worst {worst:e}");
}

#[test]
fn lumped_constants_equal_the_independent_reduction() {
    let data = load_json("reference_multibody.json");
    for (name, v) in data["vehicles"].as_object().unwrap() {
        let file = component(v["file"].as_str().unwrap());
        let tree = Model::build(&file, 0.01).unwrap();
        let l = tree.lumped();
        for (what, got) in [("A", l.a), ("B", l.b), ("C", l.c)] {
            let want = v[what].as_f64().unwrap();
            assert!(
                (got - want).abs() <= 1e-12 * want,
                "{name} {what}: tree {got}, hand reduction {want}"
            );
        }
        assert!(
            (l.com_angle - 0.01).abs() < 1e-15,
            "{name}: com angle {}",
            l.com_angle
        );
        assert!((l.coupling_at_zero - l.b * 0.01f64.cos()).abs() < 1e-12 * l.b);
    }
}

#[test]
fn runs_equal_the_independent_reduction() {
    let data = load_json("reference_multibody.json");
    let mut worst: (f64, String) = (0.0, String::new());
    for case in data["cases"].as_array().unwrap() {
        let name = case["name"].as_str().unwrap();
        let file = data["vehicles"][case["vehicle"].as_str().unwrap()]["file"]
            .as_str()
            .unwrap();
        let mut s = scenario(ModelKind::Multibody, Some(file));
        s.input.force = serde_json::from_value(case["input"].clone()).unwrap();
        s.input.beta = case["beta"].as_f64().unwrap();
        s.initial.theta = case["theta0"].as_f64().unwrap();
        s.stop.t_end = case["t_end"].as_f64().unwrap();
        s.stop.rule = match case["stop"].as_str().unwrap() {
            "theta" => StopRule::Theta,
            _ => StopRule::Handlebar,
        };
        // The closed form (what a run uses) and the tree algorithms, both against it.
        let setup = s.setup().unwrap();
        let mut tree = setup.clone();
        let mut bare = (**setup.multibody.as_ref().unwrap()).clone();
        assert!(bare.closed.take().is_some(), "{name}: a closed form");
        tree.multibody = Some(std::sync::Arc::new(bare));
        for r in [setup.run().unwrap(), tree.run().unwrap()] {
            check_case(name, &r, &case["expected"], &mut worst);
        }
    }
    eprintln!("independent reduction: worst {:e} at {}", worst.0, worst.1);
    assert!(worst.0 <= 1e-9, "worst {:e} at {}", worst.0, worst.1);
}

fn check_case(name: &str, r: &Run, exp: &serde_json::Value, worst: &mut (f64, String)) {
    assert_eq!(
        r.end.reason.name(),
        exp["reason"].as_str().unwrap(),
        "{name}"
    );
    for (what, got) in outputs(r) {
        let key = if what == "max_speed.v" {
            "max_speed_v"
        } else {
            what
        };
        let want = exp[key].as_f64().unwrap();
        let e = rel_err(got, want);
        if e > worst.0 {
            *worst = (e, format!("{name} {what}: {got} vs {want}"));
        }
    }
}

#[test]
fn unforced_energy_is_conserved() {
    for file in [
        "models/seed-transporter.toml",
        "tests/data/modified-transporter.toml",
    ] {
        let mut s = scenario(ModelKind::Multibody, Some(file));
        s.input.force = Force::Step {
            value: 0.0,
            t0: 0.0,
        };
        s.input.beta = 0.03;
        s.initial.theta = 0.2;
        s.initial.xdot = 1.5;
        s.initial.thetadot = -0.4;
        s.stop.rule = StopRule::Handlebar;
        s.validate().unwrap();
        let setup = s.setup().unwrap();
        let (_, samples) = setup.run_sampled(0.01).unwrap();
        let tree = setup.multibody.as_deref().unwrap();
        let reduced = Reduced::new(tree);
        // The run integrated the closed form; the energy is the bodies' own.
        assert!(reduced.is_closed(), "{file}");
        let e0 = reduced.energy(&samples[0].y.state::<4>().unwrap());
        let drift = samples
            .iter()
            .map(|p| (reduced.energy(&p.y.state::<4>().unwrap()) - e0).abs() / e0.abs())
            .fold(0.0, f64::max);
        eprintln!("{file}: {} samples, energy drift {drift:e}", samples.len());
        assert!(samples.len() > 50);
        assert!(drift <= 1e-9, "{file}: relative drift {drift:e}");
    }
}

/// Central differences of the tree's right-hand side about φ = θ + β = 0, against the
/// analytic state space of its lumped equivalent.
#[test]
fn finite_difference_linearisation_equals_the_lumped_state_space() {
    for path in [
        "models/seed-transporter.toml",
        "tests/data/modified-transporter.toml",
    ] {
        let file = component(path);
        let beta = 0.02;
        let tree = Model::build(&file, beta).unwrap();
        let l = tree.lumped();
        let planar = Planar {
            k: Constants {
                a: l.a,
                b: l.b,
                c: l.c,
            },
            g: file.gravity,
            beta,
        };
        let ss = StateSpace::new(&planar);
        let rhs = |tree: &Model, y: &State<4>, f: f64| {
            let (xdd, thdd) = Reduced::new(tree).accel(y, f);
            State::<4>::new(y[1], xdd, y[3], thdd)
        };
        let y0 = State::<4>::new(0.3, 0.0, -beta, 0.0);
        let h = 1e-6;
        let mut a_fd = nalgebra::Matrix4::<f64>::zeros();
        for j in 0..4 {
            let mut e = State::<4>::zeros();
            e[j] = h;
            let col = (rhs(&tree, &(y0 + e), 0.0) - rhs(&tree, &(y0 - e), 0.0)) / (2.0 * h);
            a_fd.set_column(j, &col);
        }
        let b_f = (rhs(&tree, &y0, h) - rhs(&tree, &y0, -h)) / (2.0 * h);
        // β moves the handlebar; hold φ fixed by moving θ the other way, then add back
        // the θ column: ∂/∂β at fixed θ.
        let up = Model::build(&file, beta + h).unwrap();
        let down = Model::build(&file, beta - h).unwrap();
        let b_beta = (rhs(&up, &y0, 0.0) - rhs(&down, &y0, 0.0)) / (2.0 * h);
        let scale = ss.a.abs().max();
        for i in 0..4 {
            for j in 0..4 {
                let e = (a_fd[(i, j)] - ss.a[(i, j)]).abs() / scale;
                assert!(
                    e <= 1e-6,
                    "{path}: A[{i}][{j}] fd {} vs {}",
                    a_fd[(i, j)],
                    ss.a[(i, j)]
                );
            }
            let sf = ss.b.column(0).abs().max();
            assert!(
                (b_f[i] - ss.b[(i, 0)]).abs() <= 1e-6 * sf,
                "{path}: B_F[{i}]"
            );
            assert!(
                (b_beta[i] - ss.b[(i, 1)]).abs() <= 1e-6 * scale,
                "{path}: B_beta[{i}]"
            );
        }
    }
}

#[test]
fn handlebar_angle_is_theta_plus_beta_for_the_seed() {
    let tree = Model::build(&seed_file(), 0.07).unwrap();
    assert!(tree.handlebar_planar.is_some());
    for theta in [-1.5, -0.3, 0.0, 0.24, 1.2] {
        let a = tree.handlebar_angle(2.0, theta);
        let chain = tree.handlebar_angle_3d(2.0, theta);
        assert!((a - (theta + 0.07)).abs() < 1e-14, "{theta}: {a}");
        assert!((chain - (theta + 0.07)).abs() < 1e-14, "{theta}: {chain}");
    }
}

#[test]
fn poses_follow_the_rolling_wheel_and_the_lean() {
    let tree = Model::build(&seed_file(), 0.0).unwrap();
    let reduced = Reduced::new(&tree);
    let mut poses = vec![];
    let r = 0.127;
    let x = 0.5 * std::f64::consts::PI * r; // a quarter turn of the wheel
    reduced.poses(&State::<4>::new(x, 0.0, 0.3, 0.0), &mut poses);
    let idx = |n: &str| tree.bodies.iter().position(|b| b.name == n).unwrap();
    let (p, q) = poses[idx("wheel1")];
    assert!((p.x - x).abs() < 1e-15 && (p.z - r).abs() < 1e-15);
    // A quarter turn about +y: q = (cos π/4, 0, sin π/4, 0).
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert!(
        (q[0] - h).abs() < 1e-12 && (q[2] - h).abs() < 1e-12,
        "{q:?}"
    );
    let (p, q) = poses[idx("body1")];
    assert!((p.x - (x + 0.3f64.sin())).abs() < 1e-14);
    assert!((p.z - (r + 0.3f64.cos())).abs() < 1e-14);
    let norm: f64 = q.iter().map(|c| c * c).sum();
    assert!((norm - 1.0).abs() < 1e-14);
}

fn build_error(edit: impl FnOnce(&mut ComponentFile)) -> String {
    let mut f = seed_file();
    edit(&mut f);
    Model::build(&f, 0.0).unwrap_err().to_string()
}

fn body<'a>(
    f: &'a mut ComponentFile,
    name: &str,
) -> &'a mut dicycle::model::multibody::file::BodySpec {
    f.bodies.iter_mut().find(|b| b.name == name).unwrap()
}

#[test]
fn bad_model_files_name_the_body_or_key() {
    use dicycle::model::multibody::file::{Axis, JointKind, Shape};
    type Edit = Box<dyn FnOnce(&mut ComponentFile)>;
    let cases: Vec<(Edit, &[&str])> = vec![
        (
            Box::new(|f| body(f, "base").parent = "head".into()),
            &[
                "body base.parent",
                "cycle: base -> head -> torso -> handlebar1 -> base",
            ],
        ),
        (
            Box::new(|f| body(f, "wheel1").parent = "axle".into()),
            &["body wheel1.parent", "\"axle\" is not a body"],
        ),
        (
            Box::new(|f| body(f, "wheel2").mass = -1.0),
            &["body wheel2.mass", "-1 kg", "non-negative"],
        ),
        (
            Box::new(|f| {
                if let Shape::General(g) = &mut body(f, "body1").shape {
                    g.inertia = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 5.0]];
                }
            }),
            &["body body1.shape.general", "triangle inequality"],
        ),
        (
            Box::new(|f| {
                if let Shape::General(g) = &mut body(f, "body1").shape {
                    g.inertia = [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
                }
            }),
            &["body body1.shape.general", "not symmetric"],
        ),
        (
            Box::new(|f| {
                if let Shape::General(g) = &mut body(f, "body1").shape {
                    g.inertia = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
                }
            }),
            &["body body1.shape.general", "positive semi-definite"],
        ),
        (
            Box::new(|f| body(f, "wheel1").joint.axis = Some(Axis::Vector([0.0, 0.0, 0.0]))),
            &["body wheel1.joint.axis", "zero length"],
        ),
        (
            Box::new(|f| {
                let j = &mut body(f, "wheel2").joint;
                j.kind = JointKind::Fixed;
                j.axis = None;
            }),
            &["rolling[1].wheel", "wheel2", "fixed", "revolute"],
        ),
        (
            Box::new(|f| body(f, "wheel2").joint.locked = true),
            &["rolling[1].wheel", "locked", "revolute"],
        ),
        (
            Box::new(|f| body(f, "wheel1").joint.kind = JointKind::Prismatic),
            &["rolling[0].wheel", "prismatic"],
        ),
        (
            Box::new(|f| f.rolling[0].radius = 0.2),
            &["rolling[0].radius", "would not touch"],
        ),
        (
            Box::new(|f| body(f, "wheel2").joint.name = Some("revoluteJoint1".into())),
            &[
                "body wheel2.joint.name",
                "already the joint of body \"wheel1\"",
            ],
        ),
        (
            Box::new(|f| body(f, "handlebar1").parent = "wheel1".into()),
            &["bind.lean", "must ride on the translating part"],
        ),
        (
            Box::new(|f| f.bind.lean = "nope".into()),
            &["bind.lean", "no joint named \"nope\""],
        ),
        (
            Box::new(|f| {
                f.rolling.pop();
            }),
            &["body wheel2.joint", "revoluteJoint2", "neither"],
        ),
    ];
    for (edit, want) in cases {
        let msg = build_error(edit);
        for w in want {
            assert!(msg.contains(w), "{msg:?} lacks {w:?}");
        }
    }
}

#[test]
fn unknown_keys_and_part_fields_are_errors() {
    let text = std::fs::read_to_string(root("models/seed-transporter.toml")).unwrap();
    let bad = text.replacen("mass = 5.0", "mass = 5.0\nmas = 1", 1);
    let e = ComponentFile::parse(&bad, "x.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("mas"), "{e}");
    let mut s = scenario(ModelKind::Multibody, None);
    s.parts
        .entry("wheel1".into())
        .or_default()
        .set("lx", 0.1)
        .unwrap();
    let e = s.validate().unwrap_err().to_string();
    assert!(
        e.contains("parts.wheel1.lx") && e.contains("cylinder"),
        "{e}"
    );
    let mut s = scenario(ModelKind::Multibody, None);
    s.parts
        .entry("wheel9".into())
        .or_default()
        .set("mass", 1.0)
        .unwrap();
    let e = s.validate().unwrap_err().to_string();
    assert!(e.contains("parts.wheel9"), "{e}");
}

#[test]
fn parts_change_the_lumped_constants_as_the_formulas_say() {
    let mut s = scenario(ModelKind::Multibody, None);
    s.parts
        .entry("wheel1".into())
        .or_default()
        .set("mass", 20.0)
        .unwrap();
    s.parts
        .entry("handlebar1".into())
        .or_default()
        .set("height", 1.2)
        .unwrap();
    let (tree, planar) = s.multibody_tree().unwrap();
    // Wheel: +5 kg of mass and +½·5 kg of I/R². Handlebar 1.2 m: the user moves with
    // its far end (anchor "+z"), to l = 1.2 m.
    assert!((planar.k.a - (112.5 + 7.5)).abs() < 1e-12, "{}", planar.k.a);
    let b = 61.0 * 1.2 + 1.5 * 0.6;
    assert!((planar.k.b - b).abs() < 1e-12, "{}", planar.k.b);
    let c = 20.0 + 61.0 * 1.44 + 1.5 * (3.0 * 1e-4 + 1.44) / 12.0 + 1.5 * 0.36;
    assert!((planar.k.c - c).abs() < 1e-12, "{}", planar.k.c);
    assert_eq!(tree.total_mass(), 102.5);
}

/// Skipping a wheel's rotation (its inertia is symmetric about the axle) changes
/// nothing: the same reduced mass matrix and bias with and without the shortcut.
#[test]
fn spin_free_wheels_are_exact() {
    let tree = Model::build(&seed_file(), 0.01).unwrap();
    let spin: Vec<_> = tree.links.iter().map(|l| l.spin_free).collect();
    assert_eq!(spin, [false, true, true, false], "the two wheels");
    let mut full = tree.clone();
    full.links.iter_mut().for_each(|l| {
        l.spin_free = false;
        l.translates = false;
        l.plain = false;
        l.fixed_up = None;
        l.composite0 = l.inertia;
    });
    let (a, b) = (Reduced::tree(&tree), Reduced::tree(&full));
    for y in [
        State::<4>::new(0.37, 1.2, 0.3, -0.8),
        State::<4>::new(-2.0, -0.4, -1.1, 2.5),
    ] {
        let (ma, ha) = a.reduced_terms(&y, 120.0);
        let (mb, hb) = b.reduced_terms(&y, 120.0);
        for i in 0..2 {
            assert!((ha[i] - hb[i]).abs() < 1e-12 * (1.0 + hb[i].abs()));
            for j in 0..2 {
                assert!((ma[i][j] - mb[i][j]).abs() < 1e-12 * mb[i][j].abs().max(1.0));
            }
        }
    }
}

#[test]
fn beta_symmetry_is_detected() {
    use dicycle::model::multibody::file::JointKind;
    let tree = Model::build(&seed_file(), 0.01).unwrap();
    assert!(
        tree.beta_symmetric,
        "every mass on the lean joint hangs on the handlebar"
    );
    // Put a 5 kg frame on the lean joint and the handlebar on the frame: β now leans
    // the handlebar relative to a mass that θ alone moves.
    let mut f = seed_file();
    let mut frame = body(&mut f, "torso").clone();
    frame.name = "frame".into();
    frame.parent = "base".into();
    frame.mass = 5.0;
    frame.joint = body(&mut f, "handlebar1").joint.clone();
    f.bodies.push(frame);
    let hb = body(&mut f, "handlebar1");
    hb.parent = "frame".into();
    hb.joint.kind = JointKind::Fixed;
    hb.joint.axis = None;
    hb.joint.name = None;
    hb.joint.anchor = Some(dicycle::model::multibody::file::Face::MinusZ);
    let tree = Model::build(&f, 0.01).unwrap();
    assert!(!tree.beta_symmetric);
    // Without the frame's mass it is symmetric again.
    body(&mut f, "frame").mass = 0.0;
    assert!(Model::build(&f, 0.01).unwrap().beta_symmetric);
}
