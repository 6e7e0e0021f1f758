//! The animation: one run as a self-contained HTML page (`simulate --animate FILE.html`)
//! or as a player embedded in the report. The page carries the run's samples and every
//! body's pose per sample; the three.js viewer `web/viewer.js`, embedded at build time with
//! the vendored three.js, draws them (lit, with shadows, follow, orbit and side cameras,
//! play/pause, scrub, speed and read-outs). Format: docs/formats.md, "Animation".

use super::multibody::shape_json;
use crate::model::multibody::{Model, Pose, PoseRow};
use crate::scenario::Scenario;
use crate::sim::{Run, Sample, Setup};
use crate::vehicle::Vehicle;
use nalgebra::Vector3;
use serde_json::{Value, json};

/// The viewer's ES modules, embedded at build time, by their paths under `web/`: three.js
/// and its OrbitControls (vendored, tools/vendor-web.sh) and dicycle's viewer.
const MODULES: [(&str, &str); 4] = [
    (
        "vendor/three/three.core.js",
        include_str!("../../web/vendor/three/three.core.js"),
    ),
    (
        "vendor/three/three.module.js",
        include_str!("../../web/vendor/three/three.module.js"),
    ),
    (
        "vendor/three/addons/controls/OrbitControls.js",
        include_str!("../../web/vendor/three/addons/controls/OrbitControls.js"),
    ),
    ("viewer.js", include_str!("../../web/viewer.js")),
];
/// Turns the modules into blob: URLs and mounts the viewer (works from file://).
const LOADER_JS: &str = include_str!("../../web/offline.js");
/// The viewer's styles, shared with the report page and the lab.
pub const PLAYER_CSS: &str = include_str!("../../web/viewer.css");

/// The viewer for an offline page: each module as `<script type="text/plain"
/// data-module=PATH>` (inert until the loader runs), then the loader. No module holds
/// `</script` or `<!--` (a unit test checks), so each is carried as it is.
pub fn viewer_scripts() -> String {
    let mut s = String::new();
    for (path, code) in MODULES {
        s += &format!("<script type=\"text/plain\" data-module=\"{path}\">\n{code}</script>\n");
    }
    s + &format!("<script>\n{LOADER_JS}</script>\n")
}

/// What the player draws: the bodies and, per sample, every body's pose.
pub struct Scene {
    /// Where the shapes come from, said under the player.
    pub geometry: String,
    /// `[{name, shape, color}]`, as `bodies.json` writes them.
    pub bodies: Vec<Value>,
    pub poses: Vec<Vec<Pose>>,
}

impl Scene {
    /// The scene of a run: the tree's bodies with `poses` (the run's
    /// [`Setup::poses`]) for the multibody model, a sketch otherwise.
    pub fn of(
        setup: &Setup,
        scenario: &Scenario,
        samples: &[Sample],
        poses: Option<Vec<PoseRow>>,
    ) -> Scene {
        match (&setup.multibody, poses) {
            (Some(tree), Some(rows)) => Scene::multibody(tree, rows),
            _ => Scene::schematic(&scenario.vehicle, scenario.input.beta, samples),
        }
    }

    /// The multibody tree's own bodies and poses.
    pub fn multibody(model: &Model, rows: Vec<PoseRow>) -> Scene {
        Scene {
            geometry: format!("Bodies and poses of the multibody model ({})", model.name),
            bodies: model
                .bodies
                .iter()
                .map(|b| json!({"name": b.name, "shape": shape_json(&b.shape), "color": b.color}))
                .collect(),
            poses: rows.into_iter().map(|(_, p)| p).collect(),
        }
    }

    /// The analytic models have no bodies, only a wheel radius and the distance L_G to the
    /// rider's centre of mass. They are drawn as a transporter and a rider sized from those:
    /// two wheels rolling (ψ = x/R) under a flat base, and a handlebar column, bar and
    /// rider (legs, torso, arms to the grips, head) leaning together at φ = θ + β about the
    /// axle (docs/model.md). The rider is as tall as puts a standing person's centre of mass
    /// (0.55 of the height above the feet) at L_G.
    pub fn schematic(vehicle: &Vehicle, beta: f64, samples: &[Sample]) -> Scene {
        let r = vehicle.wheel_radius;
        let lg = vehicle.com_distance;
        let track = 0.3 + 0.5 * r;
        let h = (lg / 0.55).max(0.3);
        let parts = sketch_parts(r, track, h);
        let bodies = parts
            .iter()
            .map(|p| json!({"name": p.name, "color": p.color, "shape": p.shape}))
            .collect();
        let poses = samples
            .iter()
            .map(|s| {
                let (x, theta) = (s.y[0], s.y[2]);
                let axle = Vector3::new(x, 0.0, r);
                let phi = theta + beta;
                let spin = about_y(x / r);
                let (c, sn) = (phi.cos(), phi.sin());
                parts
                    .iter()
                    .map(|p| match p.frame {
                        Frame::Base => (axle + p.at, IDENTITY),
                        Frame::Wheel => (axle + p.at, spin),
                        // Rotation by φ about +y: (x, z) → (x c + z s, −x s + z c).
                        Frame::Lean => (
                            axle + Vector3::new(
                                p.at.x * c + p.at.z * sn,
                                p.at.y,
                                -p.at.x * sn + p.at.z * c,
                            ),
                            about_y(phi),
                        ),
                    })
                    .collect()
            })
            .collect();
        Scene {
            geometry: format!(
                "A sketch sized from the vehicle parameters (wheel radius {r} m, L_G = {lg} m: a rider {} m tall); the analytic models have no body shapes",
                super::plot::num(h, 3)
            ),
            bodies,
            poses,
        }
    }
}

/// What a sketch part moves with.
#[derive(Clone, Copy)]
enum Frame {
    /// Translates with the axle.
    Base,
    /// Translates with the axle and spins by ψ = x/R.
    Wheel,
    /// Leans with the rider at φ about the axle; `at` is in the leaning frame.
    Lean,
}

struct Part {
    name: &'static str,
    color: &'static str,
    shape: Value,
    frame: Frame,
    /// The part's centre relative to the axle (in the leaning frame for `Lean`).
    at: Vector3<f64>,
}

/// The transporter and rider of [`Scene::schematic`]: wheel radius `r`, half-track
/// `track`, rider height `h`, the rider's feet at the axle, facing +x.
fn sketch_parts(r: f64, track: f64, h: f64) -> Vec<Part> {
    let cyl = |radius: f64, len: f64, axis: [f64; 3]| json!({"kind": "cylinder", "radius": radius, "height": len, "axis": axis});
    let v = Vector3::new;
    let grip_x = 0.12 * h;
    let grip_z = 0.56 * h;
    let (shoulder_y, shoulder_z) = (0.12 * h, 0.79 * h);
    let mut parts = vec![
        Part {
            name: "base",
            color: "#4c566a",
            shape: json!({"kind": "cuboid", "lx": (2.6 * r).max(2.0 * grip_x + 0.06), "ly": 2.0 * track - r, "lz": 0.2 * r}),
            frame: Frame::Base,
            at: v(0.0, 0.0, 0.0),
        },
        Part {
            name: "wheel1",
            color: "#2e3440",
            shape: cyl(r, 0.6 * r, [0.0, 1.0, 0.0]),
            frame: Frame::Wheel,
            at: v(0.0, track, 0.0),
        },
        Part {
            name: "wheel2",
            color: "#2e3440",
            shape: cyl(r, 0.6 * r, [0.0, 1.0, 0.0]),
            frame: Frame::Wheel,
            at: v(0.0, -track, 0.0),
        },
        Part {
            name: "column",
            color: "#d08770",
            shape: cyl(0.018, grip_z, [0.0, 0.0, 1.0]),
            frame: Frame::Lean,
            at: v(grip_x, 0.0, 0.5 * grip_z),
        },
        Part {
            name: "handlebar",
            color: "#d08770",
            shape: cyl(0.016, 0.3 * h, [0.0, 1.0, 0.0]),
            frame: Frame::Lean,
            at: v(grip_x, 0.0, grip_z),
        },
    ];
    let leg = 0.48 * h;
    for (name, y) in [("leg1", 0.06 * h), ("leg2", -0.06 * h)] {
        parts.push(Part {
            name,
            color: "#3b4252",
            shape: cyl(0.032 * h, leg, [0.0, 0.0, 1.0]),
            frame: Frame::Lean,
            at: v(0.0, y, 0.5 * leg),
        });
    }
    parts.push(Part {
        name: "torso",
        color: "#5e81ac",
        shape: json!({"kind": "cuboid", "lx": 0.12 * h, "ly": 0.2 * h, "lz": 0.34 * h}),
        frame: Frame::Lean,
        at: v(0.0, 0.0, leg + 0.17 * h),
    });
    for (name, y) in [("arm1", shoulder_y), ("arm2", -shoulder_y)] {
        // From the shoulder to the grip, as one straight cylinder.
        let (a, b) = (v(0.0, y, shoulder_z), v(grip_x, y, grip_z));
        let d = b - a;
        parts.push(Part {
            name,
            color: "#5e81ac",
            shape: cyl(0.022 * h, d.norm(), [d.x / d.norm(), 0.0, d.z / d.norm()]),
            frame: Frame::Lean,
            at: 0.5 * (a + b),
        });
    }
    parts.push(Part {
        name: "head",
        color: "#e5c29f",
        shape: json!({"kind": "sphere", "radius": 0.065 * h}),
        frame: Frame::Lean,
        at: v(0.0, 0.0, 0.9 * h),
    });
    parts
}

const IDENTITY: [f64; 4] = [1.0, 0.0, 0.0, 0.0];

/// The unit quaternion (w, x, y, z) of a rotation by `a` about +y.
fn about_y(a: f64) -> [f64; 4] {
    [(0.5 * a).cos(), 0.0, (0.5 * a).sin(), 0.0]
}

/// Poses to 1e-6 m: the player draws pixels, and the page stays small.
fn round6(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}

/// The most frames a player page carries: at 60 frames a second that is over 5 minutes
/// of real-time playback, and it keeps a page of a million-sample run to a few MB.
pub const MAX_FRAMES: usize = 20_000;

/// The samples a player shows: all of them, or, past [`MAX_FRAMES`], every k-th one
/// and the last (the end state is always shown).
pub fn frames(samples: &[Sample]) -> std::borrow::Cow<'_, [Sample]> {
    if samples.len() <= MAX_FRAMES {
        return std::borrow::Cow::Borrowed(samples);
    }
    let k = samples.len().div_ceil(MAX_FRAMES - 1);
    let mut out: Vec<Sample> = samples.iter().step_by(k).copied().collect();
    if let Some(last) = samples.last()
        && out.last().is_none_or(|s| s.t < last.t)
    {
        out.push(*last);
    }
    std::borrow::Cow::Owned(out)
}

/// The player's input: the samples the run's trajectory.csv holds, the end the JSON
/// reports, and the scene. Keys and units: docs/formats.md.
pub fn player_json(
    title: &str,
    scenario: &Scenario,
    run: &Run,
    samples: &[Sample],
    scene: &Scene,
) -> Value {
    let col = |i: usize| samples.iter().map(|s| s.y[i]).collect::<Vec<f64>>();
    let poses: Vec<Vec<f64>> = scene
        .poses
        .iter()
        .map(|row| {
            row.iter()
                .flat_map(|(p, q)| [p.x, p.y, p.z, q[0], q[1], q[2], q[3]])
                .map(round6)
                .collect()
        })
        .collect();
    let mut data = json!({
        "title": title,
        "model": scenario.model.name(),
        "beta": scenario.input.beta,
        "stop_rule": scenario.stop.rule.name(),
        "t": samples.iter().map(|s| s.t).collect::<Vec<f64>>(),
        "x": col(0),
        "xdot": col(1),
        "theta": col(2),
        "end": {"reason": run.end.reason.name(), "t": run.end.t},
        "units": {"t": "s", "x": "m", "xdot": "m/s", "theta": "rad", "beta": "rad", "poses": "m and unit quaternions (w, x, y, z)"},
        "geometry": scene.geometry,
        "bodies": scene.bodies,
        "poses": poses,
        "version": crate::VERSION,
    });
    add_track(&mut data, run, samples);
    data
}

/// A run on the ground plane (the spatial model's) also carries the axle midpoint's track
/// (px, py), the yaw and each wheel's rate, for the player's track, cameras and readouts;
/// the planar runs' data stays as it was.
fn add_track(data: &mut Value, run: &Run, samples: &[Sample]) {
    let index = |name: &str| run.channels.iter().position(|c| c.name == name);
    let (Some(px), Some(py), Some(yaw)) = (index("px"), index("py"), index("yaw")) else {
        return;
    };
    let mut add = Vec::new();
    for (key, i) in [("px", px), ("py", py), ("yaw", yaw)] {
        let unit = if key == "yaw" { "rad" } else { "m" };
        add.push((
            key,
            unit,
            samples.iter().map(|s| s.y[i]).collect::<Vec<f64>>(),
        ));
    }
    let wheels: Option<Vec<_>> = samples.iter().map(|s| s.wheels).collect();
    if let Some(w) = wheels.filter(|w| !w.is_empty()) {
        add.push((
            "wheel_speed_left",
            "rad/s",
            w.iter().map(|w| w.speed[0]).collect(),
        ));
        add.push((
            "wheel_speed_right",
            "rad/s",
            w.iter().map(|w| w.speed[1]).collect(),
        ));
    }
    for (key, unit, values) in add {
        data["units"][key] = json!(unit);
        data[key] = json!(values);
    }
}

/// The run data as a `<script type="application/json">` element with this id, and the
/// player's mount point. `</` is escaped so no string can end the script early.
pub fn player_fragment(id: &str, data: &Value) -> String {
    let text = data.to_string().replace("</", "<\\/");
    format!(
        "<div class=\"dicycle-player\" data-run=\"{id}\"></div>\n<script type=\"application/json\" id=\"{id}\">{text}</script>\n"
    )
}

/// Escapes text for HTML element content and attribute values.
pub fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&#39;"),
            c => s.push(c),
        }
    }
    s
}

/// `simulate --animate FILE.html`: one page, no network, the run embedded.
pub fn animation_html(data: &Value) -> String {
    let title = escape(data["title"].as_str().unwrap_or("dicycle run"));
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>{title}</title>\n<style>\nbody {{ font-family: sans-serif; margin: 1em; color: #2e3440; }}\n{PLAYER_CSS}</style>\n</head>\n<body>\n{}{}</body>\n</html>\n",
        player_fragment("run", data),
        viewer_scripts()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_embedded_module_can_end_its_script_element_early() {
        for (path, code) in MODULES {
            let lower = code.to_ascii_lowercase();
            assert!(
                !lower.contains("</script") && !lower.contains("<!--"),
                "{path}"
            );
        }
        // The loader points these imports at the modules' blob: URLs (web/offline.js).
        assert!(MODULES[1].1.contains("from './three.core.js'"));
        assert!(MODULES[2].1.contains("from 'three'"));
        assert!(MODULES[3].1.contains("from \"three\""));
        assert!(
            MODULES[3]
                .1
                .contains("from \"three/addons/controls/OrbitControls.js\"")
        );
    }

    #[test]
    fn a_long_run_is_thinned_to_max_frames_keeping_both_ends() {
        let sample = |i: usize| Sample {
            t: i as f64,
            y: crate::model::Values::of(&crate::ode::State::<4>::zeros()),
            force: 0.0,
            drive: None,
            wheels: None,
        };
        let few: Vec<Sample> = (0..MAX_FRAMES).map(sample).collect();
        assert!(matches!(frames(&few), std::borrow::Cow::Borrowed(_)));
        let many: Vec<Sample> = (0..1_000_001).map(sample).collect();
        let f = frames(&many);
        assert!(f.len() <= MAX_FRAMES, "{}", f.len());
        assert_eq!(f[0].t, 0.0);
        assert_eq!(f.last().unwrap().t, 1_000_000.0);
        assert!(f.windows(2).all(|w| w[0].t < w[1].t));
    }
}
