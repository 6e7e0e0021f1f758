//! The animation: one run as a self-contained HTML page (`simulate --animate FILE.html`)
//! or as a player embedded in the report. The page carries the run's samples and every
//! body's pose per sample; `assets/player/player.js`, embedded at build time, draws them
//! (a 3D view and a side view, with play/pause, scrub, speed and readouts). Format:
//! docs/formats.md, "Animation".

use super::multibody::shape_json;
use crate::model::multibody::{Model, Pose, PoseRow};
use crate::scenario::Scenario;
use crate::sim::{Run, Sample, Setup};
use crate::vehicle::Vehicle;
use nalgebra::Vector3;
use serde_json::{Value, json};

/// The player, plain JavaScript on Canvas 2D (no libraries).
pub const PLAYER_JS: &str = include_str!("../../assets/player/player.js");
/// Its styles, shared with the report page.
pub const PLAYER_CSS: &str = include_str!("../../assets/player/player.css");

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
    /// rider's centre of mass. They are drawn as a sketch sized from those: two wheels
    /// rolling (ψ = x/R), a flat base, and a handlebar and rider leaning at φ = θ + β
    /// (docs/model.md), the rider's centre of mass at L_G from the axle.
    pub fn schematic(vehicle: &Vehicle, beta: f64, samples: &[Sample]) -> Scene {
        let r = vehicle.wheel_radius;
        let lg = vehicle.com_distance;
        let track = 0.3 + 0.5 * r;
        let rider_h = (0.9 * lg).max(0.2);
        let bodies = vec![
            json!({"name": "base", "color": "#4c566a",
                "shape": {"kind": "cuboid", "lx": 2.0 * r, "ly": 2.0 * track - r, "lz": 0.25 * r}}),
            json!({"name": "wheel1", "color": "#2e3440",
                "shape": {"kind": "cylinder", "radius": r, "height": r, "axis": [0.0, 1.0, 0.0]}}),
            json!({"name": "wheel2", "color": "#2e3440",
                "shape": {"kind": "cylinder", "radius": r, "height": r, "axis": [0.0, 1.0, 0.0]}}),
            json!({"name": "handlebar", "color": "#d08770",
                "shape": {"kind": "cylinder", "radius": 0.012, "height": lg, "axis": [0.0, 0.0, 1.0]}}),
            json!({"name": "rider", "color": "#5e81ac",
                "shape": {"kind": "cuboid", "lx": 0.25, "ly": 0.4, "lz": rider_h}}),
        ];
        let poses = samples
            .iter()
            .map(|s| {
                let (x, theta) = (s.y[0], s.y[2]);
                let axle = Vector3::new(x, 0.0, r);
                let phi = theta + beta;
                let lean = about_y(phi);
                let up = Vector3::new(phi.sin(), 0.0, phi.cos());
                let spin = about_y(x / r);
                vec![
                    (axle, IDENTITY),
                    (axle + Vector3::new(0.0, track, 0.0), spin),
                    (axle - Vector3::new(0.0, track, 0.0), spin),
                    (axle + up * (0.5 * lg), lean),
                    (axle + up * lg, lean),
                ]
            })
            .collect();
        Scene {
            geometry: format!(
                "A sketch from the vehicle parameters (wheel radius {r} m, L_G = {lg} m); the analytic models have no body shapes"
            ),
            bodies,
            poses,
        }
    }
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
    json!({
        "title": title,
        "model": scenario.model.name(),
        "beta": scenario.input.beta,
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
    })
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
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{title}</title>\n<style>\nbody {{ font-family: sans-serif; margin: 1.5em; color: #2e3440; }}\n{PLAYER_CSS}</style>\n</head>\n<body>\n{}<script>\n{PLAYER_JS}</script>\n</body>\n</html>\n",
        player_fragment("run", data)
    )
}
