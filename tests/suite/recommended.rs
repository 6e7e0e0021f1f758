//! `models/recommended-transporter.toml`, the seed's recommended chassis (Sec. 5.1): the
//! base pitches with the handlebar and the user, the handlebar on the base's front edge.

use crate::common::dicycle;
use crate::spatial_model::{NoEvents, PlanarHub, Ride};
use dicycle::model::multibody::{ComponentFile, Model, Reduced};
use dicycle::model::spatial::{self, Params, Spatial};
use dicycle::ode::{self, Options, State};
use nalgebra::{Matrix3, Vector3};

const FILE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/models/recommended-transporter.toml"
);

fn tree(beta: f64) -> Model {
    let text = std::fs::read_to_string(FILE).expect("the bundled file");
    let file = ComponentFile::parse(&text, FILE).expect("it parses");
    Model::build(&file, beta).expect("it builds")
}

fn params(beta: f64) -> Params {
    let ground = spatial::Ground {
        slope: 0.0,
        stator_on_chassis: true,
    };
    Params::from_tree(&tree(beta), ground).expect("it fits the spatial layout")
}

fn close(got: f64, want: f64, tol: f64, what: &str) {
    assert!(
        (got - want).abs() <= tol * want.abs().max(1.0),
        "{what}: {got} vs {want} (diff {:e})",
        got - want
    );
}

/// A part: mass, centre of mass from the axle midpoint O, central inertia, world axes.
struct Part {
    m: f64,
    c: Vector3<f64>,
    i: Matrix3<f64>,
}

/// Seed Table 2's base, handlebar and user at the places Sec. 5.1 recommends, composed
/// by hand at x = θ = 0: the base centred on the axle, the handlebar's lower end on the
/// base's front edge E = (lx/2, 0, 0) and leaned by β about y through E, the user at
/// its far end.
fn hand_chassis(beta: f64) -> Part {
    let (lx, ly, lz, mb) = (0.254, 0.6, 0.0635, 5.0);
    let (r, h, mh) = (0.01, 1.0, 1.5);
    let rot = Matrix3::new(
        beta.cos(),
        0.0,
        beta.sin(),
        0.0,
        1.0,
        0.0,
        -beta.sin(),
        0.0,
        beta.cos(),
    );
    let up = rot * Vector3::z();
    let edge = Vector3::new(lx / 2.0, 0.0, 0.0);
    let turned = |d: Matrix3<f64>| rot * d * rot.transpose();
    let across = mh * (3.0 * r * r + h * h) / 12.0;
    let parts = [
        Part {
            m: mb,
            c: Vector3::zeros(),
            i: Matrix3::from_diagonal(&Vector3::new(
                mb * (ly * ly + lz * lz) / 12.0,
                mb * (lx * lx + lz * lz) / 12.0,
                mb * (lx * lx + ly * ly) / 12.0,
            )),
        },
        Part {
            m: mh,
            c: edge + 0.5 * h * up,
            i: turned(Matrix3::from_diagonal(&Vector3::new(
                across,
                across,
                0.5 * mh * r * r,
            ))),
        },
        Part {
            m: 61.0,
            c: edge + h * up,
            i: turned(Matrix3::from_diagonal(&Vector3::new(19.0, 20.0, 2.0))),
        },
    ];
    let m: f64 = parts.iter().map(|p| p.m).sum();
    let c = parts.iter().map(|p| p.m * p.c).sum::<Vector3<f64>>() / m;
    // Parallel axes: I_c = Σ I_i + m_i (|d|² E − d dᵀ), d from the composite centre.
    let i = parts
        .iter()
        .map(|p| {
            let d = p.c - c;
            p.i + p.m * (d.norm_squared() * Matrix3::identity() - d * d.transpose())
        })
        .sum::<Matrix3<f64>>();
    Part { m, c, i }
}

#[test]
fn the_chassis_is_base_handlebar_and_user_composed_at_the_front_edge() {
    let (r, h, mw) = (0.127, 0.127, 15.0);
    for beta in [0.0, 0.01, 0.05, 5f64.to_radians()] {
        let p = params(beta);
        let want = hand_chassis(beta);
        let tag = |q: &str| format!("beta = {beta}: {q}");
        // The translating part carries nothing: the base pitches.
        assert_eq!(p.base.mass, 0.0, "{}", tag("base mass"));
        close(p.chassis.mass, want.m, 1e-12, &tag("chassis mass"));
        for k in 0..3 {
            close(
                p.chassis.com[k],
                want.c[k],
                1e-12,
                &tag(&format!("com[{k}]")),
            );
            for j in 0..3 {
                close(
                    p.chassis.inertia[k][j],
                    want.i[(k, j)],
                    1e-12,
                    &tag(&format!("inertia[{k}][{j}]")),
                );
            }
        }
        for w in &p.wheels {
            close(w.mass, mw, 1e-12, &tag("wheel mass"));
            close(w.spin, 0.5 * mw * r * r, 1e-12, &tag("wheel J"));
            close(
                w.diametral,
                mw * (3.0 * r * r + h * h) / 12.0,
                1e-12,
                &tag("wheel K"),
            );
        }
        close(p.radius, r, 1e-12, &tag("radius"));
        // The seed's track: the base's half width plus half a wheel.
        close(p.half_track, 0.3 + h / 2.0, 1e-12, &tag("half track"));

        // The planar constants `inspect` prints, from the same hand composition.
        let l = tree(beta).lumped();
        let total = want.m + 2.0 * mw;
        close(l.a, total + 2.0 * 0.5 * mw, 1e-12, &tag("A"));
        close(l.b, want.m * want.c.x.hypot(want.c.z), 1e-12, &tag("B"));
        let about_pivot = want.i[(1, 1)] + want.m * (want.c.x.powi(2) + want.c.z.powi(2));
        close(l.c, about_pivot, 1e-12, &tag("C"));
        close(
            l.com_angle,
            want.c.x.atan2(want.c.z),
            1e-12,
            &tag("com angle"),
        );
    }
}

#[test]
fn the_handlebar_stays_the_stop_rule_and_leans_by_beta_about_the_front_edge() {
    for beta in [0.0, 0.01, 0.3] {
        let t = tree(beta);
        assert!(t.handlebar_planar.is_some(), "every rotation is about y");
        for (x, theta) in [(0.0, 0.0), (1.5, 0.24), (-0.7, -1.1)] {
            close(
                t.handlebar_angle(x, theta),
                theta + beta,
                1e-14,
                "handlebar angle",
            );
            close(t.handlebar_angle_3d(x, theta), theta + beta, 1e-14, "3D");
        }
        // The base is on the lean joint but not under the handlebar: β and θ do not fuse.
        assert!(!t.beta_symmetric);
        // The handlebar's lower end sits on the front edge whatever β is.
        let hb = t.bodies.iter().find(|b| b.name == "handlebar1").unwrap();
        let link = hb.link.expect("on the lean joint");
        assert_eq!(link, t.lean);
        let lower = hb.in_link.point(&Vector3::new(0.0, 0.0, -0.5));
        for (k, want) in [0.127, 0.0, 0.0].iter().enumerate() {
            close(lower[k], *want, 1e-15, "lower end on the edge");
        }
    }
}

fn run<const M: usize, S: ode::System<M>>(sys: S, y: State<M>, t0: f64, t1: f64) -> State<M> {
    let opts = Options {
        rtol: 1e-12,
        atol: 1e-14,
        ..Options::default()
    };
    ode::integrate(sys, ode::Dop853, opts, t0, y, t1, &[], &NoEvents, &mut ())
        .unwrap()
        .y
}

#[test]
fn equal_torques_without_yaw_give_the_planar_multibody_run_to_1e_9() {
    let beta = 0.05;
    let t = tree(beta);
    let plant = Spatial::new(params(beta));
    let torque = 20.0;
    let (mut y, mut p) = (State::<{ spatial::STATES }>::zeros(), State::<4>::zeros());
    y[spatial::THETA] = -0.1;
    p[2] = -0.1;
    let mut time = 0.0;
    // To 1 s: the rider falls back, but not yet through the ground.
    for k in 1..=5 {
        let t1 = 0.2 * k as f64;
        let ride = Ride {
            plant,
            torque: [[0.5 * torque, 0.0]; 2],
        };
        y = run(ride, y, time, t1);
        let planar = PlanarHub {
            reduced: Reduced::new(&t),
            torque,
            radius: plant.params.radius,
            sigma: 1.0,
        };
        p = run(planar, p, time, t1);
        time = t1;
        for (i, j, what) in [
            (spatial::X, 0, "x"),
            (spatial::V, 1, "xdot"),
            (spatial::THETA, 2, "theta"),
            (spatial::THETADOT, 3, "thetadot"),
        ] {
            close(y[i], p[j], 1e-9, &format!("t = {t1}: {what}"));
        }
        assert!(y[spatial::YAW].abs() < 1e-15 && y[spatial::PY].abs() < 1e-15);
        close(
            y[spatial::PX],
            y[spatial::X],
            1e-12,
            "px = x on a straight run",
        );
    }
    // Something happened: the rider fell well away from the start.
    let theta = y[spatial::THETA];
    assert!(
        theta < -1.0 && theta > -std::f64::consts::FRAC_PI_2,
        "theta {theta}"
    );
    assert!(y[spatial::X].abs() > 0.1, "x {}", y[spatial::X]);
}

#[test]
fn the_cli_simulates_the_file_as_a_multibody_model() {
    let components = format!("components={FILE}");
    let (code, out, err) = dicycle(&[
        "simulate",
        "--set",
        "model=multibody",
        "--set",
        &components,
        "--set",
        "input.force=82",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    let end = &v["end"];
    // The user leans 0.21 rad ahead of the axle at θ = 0 (β = 5°), and 82 N is below
    // the trim force: the rider falls forward, within seconds.
    assert_eq!(end["reason"], "fell_forward", "{out}");
    let f = |x: &serde_json::Value| x.as_f64().unwrap();
    close(
        f(&end["theta"]),
        std::f64::consts::FRAC_PI_2,
        1e-9,
        "theta at the fall",
    );
    assert!(f(&end["t"]) > 0.1 && f(&end["t"]) < 5.0, "{out}");
    // It ran this file's tree: its start accelerations are this tree's.
    let beta = f(&v["scenario"]["input"]["beta"]);
    let t = tree(beta);
    let (xdd, thdd) = Reduced::new(&t).accel(&State::<4>::zeros(), 82.0);
    close(f(&v["start"]["xddot"]), xdd, 1e-12, "start xddot");
    close(f(&v["start"]["thetaddot"]), thdd, 1e-12, "start thetaddot");
}

/// The file with the base's mass set to `base_mass`, built with `beta`.
fn with_base_mass(base_mass: f64, beta: f64) -> Model {
    let text = std::fs::read_to_string(FILE).unwrap();
    assert_eq!(
        text.matches("mass = 5.0").count(),
        1,
        "only the base has 5 kg"
    );
    let text = text.replace("mass = 5.0", &format!("mass = {base_mass:?}"));
    Model::build(&ComponentFile::parse(&text, FILE).unwrap(), beta).unwrap()
}

#[test]
fn beta_leans_about_the_front_edge_so_theta_and_beta_do_not_fuse() {
    // Even with a mass-less base, β turns the user about the edge and θ about the axle:
    // the same θ + β is another vehicle, so the tree must not claim β-symmetry (the
    // optimiser would fuse θ0 and β).
    for base_mass in [5.0, 0.0] {
        let pitch = |beta: f64| {
            let t = with_base_mass(base_mass, beta);
            assert!(!t.beta_symmetric, "base mass {base_mass}, beta {beta}");
            let mut y = State::<4>::zeros();
            y[2] = 0.3 - beta;
            Reduced::new(&t).accel(&y, 0.0).1
        };
        let (a, b) = (pitch(0.01), pitch(0.2));
        assert!((a - b).abs() > 1e-3 * a.abs(), "theta'' {a} vs {b}");
    }
}
