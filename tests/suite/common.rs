//! Shared helpers for the integration tests.
#![allow(dead_code)]

use dicycle::input::Force;
use dicycle::model::ModelKind;
use dicycle::model::multibody::file::{Cuboid, Shape};
use dicycle::model::multibody::spatial::{Inertia, Motion, Placement, V3, rotation};
use dicycle::model::multibody::{BodyForce, Coupling, Link, Model};
use dicycle::scenario::Scenario;
use dicycle::sim::{Method, StopRule};
use dicycle::vehicle::Vehicle;
use serde_json::Value;

/// |got − ref| / max(|ref|, 1): the error measure every accuracy criterion uses.
pub fn rel_err(got: f64, reference: f64) -> f64 {
    (got - reference).abs() / reference.abs().max(1.0)
}

pub fn load_json(name: &str) -> Value {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(&path).expect("reference data present"))
        .expect("valid JSON")
}

/// A scenario from one case of `tests/data/reference_runs.json`.
pub fn scenario_from_case(case: &Value, rtol: f64, atol: f64, method: Method) -> Scenario {
    let mut s = Scenario::default();
    s.model = match case["model"].as_str().unwrap() {
        "linear" => ModelKind::Linear,
        _ => ModelKind::Nonlinear,
    };
    s.vehicle = serde_json::from_value::<Vehicle>(case["vehicle"].clone()).unwrap();
    s.input.force = serde_json::from_value::<Force>(case["input"].clone()).unwrap();
    s.input.beta = case["beta"].as_f64().unwrap();
    s.initial.theta = case["theta0"].as_f64().unwrap();
    s.initial.x = case["x0"].as_f64().unwrap();
    s.initial.xdot = case["xdot0"].as_f64().unwrap();
    s.initial.thetadot = case["thetadot0"].as_f64().unwrap();
    s.stop.rule = match case["stop"].as_str().unwrap() {
        "theta" => StopRule::Theta,
        _ => StopRule::Handlebar,
    };
    s.stop.t_end = case["t_end"].as_f64().unwrap();
    s.stop.x_max = case["x_max"].as_f64();
    s.solver.rtol = rtol;
    s.solver.atol = atol;
    s.solver.method = method;
    s.validate().expect("reference case is valid");
    s
}

/// Runs the `dicycle` binary: (exit status, stdout, stderr).
pub fn dicycle(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dicycle"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

/// A fresh, empty temporary directory for one test.
pub fn fresh_dir(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("dicycle-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A bundled study's file, `studies/NAME`.
pub fn study_file(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("studies")
        .join(name)
}

/// `∫ₐᵇ f` by adaptive Simpson to `tol`: the recursion narrows in on kinks.
pub fn quad(f: &dyn Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> f64 {
    /// One interval: its ends, f at its ends and middle, and its Simpson estimate.
    struct Piece {
        a: f64,
        b: f64,
        f: [f64; 3],
        whole: f64,
    }
    fn go(f: &dyn Fn(f64) -> f64, p: Piece, tol: f64, depth: u32) -> f64 {
        let m = 0.5 * (p.a + p.b);
        let (flm, frm) = (f(0.5 * (p.a + m)), f(0.5 * (m + p.b)));
        let [fa, fm, fb] = p.f;
        let left = (m - p.a) / 6.0 * (fa + 4.0 * flm + fm);
        let right = (p.b - m) / 6.0 * (fm + 4.0 * frm + fb);
        let err = left + right - p.whole;
        if depth == 0 || err.abs() <= 15.0 * tol {
            return left + right + err / 15.0;
        }
        let (l, r) = (
            Piece {
                a: p.a,
                b: m,
                f: [fa, flm, fm],
                whole: left,
            },
            Piece {
                a: m,
                b: p.b,
                f: [fm, frm, fb],
                whole: right,
            },
        );
        go(f, l, 0.5 * tol, depth - 1) + go(f, r, 0.5 * tol, depth - 1)
    }
    let fs = [f(a), f(0.5 * (a + b)), f(b)];
    let whole = (b - a) / 6.0 * (fs[0] + 4.0 * fs[1] + fs[2]);
    go(f, Piece { a, b, f: fs, whole }, tol, 50)
}

/// A scenario file (or the defaults) with `key = value` overrides, validated.
pub fn scenario_with(
    file: Option<&str>,
    sets: &[(&str, &str)],
) -> dicycle::scenario::ValidScenario {
    let sets: Vec<_> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    dicycle::scenario::Scenario::resolve(file.map(std::path::Path::new), &sets).unwrap()
}

/// A page without the vendored modules it carries inline (`<script type="text/plain"
/// data-module="vendor/…">`, three.js, whose comments cite web pages).
pub fn without_vendored(html: &str) -> String {
    let mut out = String::new();
    let mut rest = html;
    while let Some(i) = rest.find("data-module=\"vendor/") {
        out += &rest[..i];
        rest = rest[i..].find("</script>").map_or("", |j| &rest[i + j..]);
    }
    out + rest
}

/// splitmix64: deterministic, dependency-free.
pub struct Rng(pub u64);
impl Rng {
    pub fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    pub fn v3(&mut self) -> V3 {
        V3::new(self.next(), self.next(), self.next())
    }

    /// A randomly turned cuboid of `mass_lo + mass_span·|u|` kg, each side at least
    /// `min_side`, its centre of mass within `com_scale` of the origin on each axis.
    pub fn cuboid_inertia(
        &mut self,
        min_side: f64,
        (mass_lo, mass_span): (f64, f64),
        com_scale: f64,
    ) -> Inertia {
        let dims = self.v3().abs() + V3::new(min_side, min_side, min_side);
        let mass = mass_lo + mass_span * self.next().abs();
        let (_, ic) = Shape::Cuboid(Cuboid {
            lx: dims.x,
            ly: dims.y,
            lz: dims.z,
        })
        .inertia(mass)
        .unwrap();
        let r = rotation(&self.v3().normalize(), 3.0 * self.next());
        Inertia::from_com(mass, self.v3() * com_scale, r * ic * r.transpose())
    }
}

/// A multibody link for hand-made trees: a revolute joint about `axis` or a prismatic
/// one along it, coupled as `q = r[0]`, no shortcuts set (Model::prepare sets them).
pub fn link(
    parent: Option<usize>,
    placement: Placement,
    revolute: bool,
    axis: V3,
    inertia: Inertia,
) -> Link {
    let (v, w) = if revolute {
        (V3::zeros(), axis)
    } else {
        (axis, V3::zeros())
    };
    Link {
        joint: String::new(),
        body: String::new(),
        parent,
        placement,
        revolute,
        axis,
        subspace: Motion { v, w },
        inertia,
        coupling: Coupling {
            reduced: 0,
            ratio: 1.0,
        },
        spin_free: false,
        translates: false,
        plain: false,
        fixed_up: None,
        composite0: inertia,
    }
}

/// A prepared multibody model of hand-made links and forces (no bodies to draw).
pub fn tree_model(name: &str, links: Vec<Link>, forces: Vec<BodyForce>) -> Model {
    let mut m = Model {
        name: name.into(),
        gravity: 9.81,
        links,
        bodies: vec![],
        forces,
        translation: 0,
        lean: 0,
        handlebar: (0, V3::z()),
        beta: 0.0,
        handlebar_planar: None,
        beta_symmetric: false,
        reduce_m: Default::default(),
        reduce_tau: Default::default(),
        closed: None,
    };
    m.prepare();
    m
}
