//! `simulate --animate FILE.html`: one offline page whose embedded run is the run the
//! JSON and CSV report (same samples, same end), with poses that are the multibody tree's
//! own or, for the analytic models, a sketch placed by the physics (axle at z = R, rider
//! at L_G along φ = θ + β).

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde_json::Value;
use std::path::{Path, PathBuf};

use crate::common;
use common::dicycle;

fn tmp(name: &str) -> PathBuf {
    common::fresh_dir(&format!("animate-{name}"))
}

/// Runs with --animate and --out; returns (player data, summary.json, trajectory rows).
fn animate(dir: &Path, extra: &[&str]) -> (Value, Value, Vec<Vec<f64>>, String) {
    let html_path = dir.join("run.html");
    let out = dir.join("out");
    let mut args = vec![
        "simulate",
        "--animate",
        html_path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    let (code, _, stderr) = dicycle(&args);
    assert_eq!(code, 0, "{stderr}");
    let html = std::fs::read_to_string(&html_path).unwrap();
    let open = "<script type=\"application/json\" id=\"run\">";
    let start = html.find(open).unwrap() + open.len();
    let end = start + html[start..].find("</script>").unwrap();
    let data: Value = serde_json::from_str(&html[start..end].replace("<\\/", "</")).unwrap();
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let rows = std::fs::read_to_string(out.join("trajectory.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (data, summary, rows, html)
}

fn column(data: &Value, key: &str) -> Vec<f64> {
    data[key]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

fn check_same_run(data: &Value, summary: &Value, rows: &[Vec<f64>]) {
    assert_eq!(data["end"]["reason"], summary["end"]["reason"]);
    assert_eq!(data["end"]["t"], summary["end"]["t"]);
    let (t, x, xd, th) = (
        column(data, "t"),
        column(data, "x"),
        column(data, "xdot"),
        column(data, "theta"),
    );
    assert_eq!(t.len(), rows.len());
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(
            [t[k], x[k], xd[k], th[k]],
            [r[0], r[1], r[2], r[3]],
            "sample {k}"
        );
    }
    let nb = data["bodies"].as_array().unwrap().len();
    let poses = data["poses"].as_array().unwrap();
    assert_eq!(poses.len(), rows.len());
    for p in poses {
        let p: Vec<f64> = p
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(p.len(), 7 * nb);
        for b in 0..nb {
            let q = &p[7 * b + 3..7 * b + 7];
            let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!((n - 1.0).abs() < 1e-5, "quaternion norm {n}");
        }
    }
}

#[test]
fn multibody_animation_carries_the_runs_samples_and_the_trees_poses() {
    let dir = tmp("mb");
    let (data, summary, rows, html) = animate(
        &dir,
        &["--scenario", "scenarios/fig11-simulationx-initial.toml"],
    );
    check_same_run(&data, &summary, &rows);
    // The poses are poses.csv's, to the page's 1e-6 rounding.
    let poses_csv = std::fs::read_to_string(dir.join("out/poses.csv")).unwrap();
    for (k, line) in poses_csv.lines().skip(1).enumerate() {
        let csv: Vec<f64> = line
            .split(',')
            .skip(1)
            .map(|v| v.parse().unwrap())
            .collect();
        let page = data["poses"][k].as_array().unwrap();
        for (i, v) in csv.iter().enumerate() {
            assert!(
                (page[i].as_f64().unwrap() - v).abs() <= 5.1e-7,
                "sample {k} value {i}"
            );
        }
    }
    assert_eq!(data["bodies"].as_array().unwrap().len(), 9);
    // Self-contained: the viewer and styles are inline, nothing is fetched (three.js's own
    // comments cite web pages, so its inline modules are left out of the search).
    assert!(
        html.contains("export class Viewer"),
        "viewer script embedded"
    );
    let html = crate::common::without_vendored(&html);
    for bad in ["http://", "https://", "<script src", "<link "] {
        assert!(!html.contains(bad), "{bad}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn analytic_sketch_is_placed_by_the_state() {
    let dir = tmp("nl");
    let (data, summary, rows, _) = animate(
        &dir,
        &[
            "--force",
            "82",
            "--beta",
            "5deg",
            "--set",
            "vehicle.wheel_radius=0.2",
        ],
    );
    check_same_run(&data, &summary, &rows);
    let beta = 5f64.to_radians();
    let (r, lg) = (0.2, 1.0);
    let names: Vec<&str> = data["bodies"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["name"].as_str().unwrap())
        .collect();
    // A transporter and a rider, not a box on a stick.
    assert_eq!(
        names,
        [
            "base",
            "wheel1",
            "wheel2",
            "column",
            "handlebar",
            "leg1",
            "leg2",
            "torso",
            "arm1",
            "arm2",
            "head"
        ]
    );
    assert_eq!(data["stop_rule"], "theta");
    // The rider is sized so that a standing person's centre of mass (0.55 of the height)
    // is at L_G; the head's centre is at 0.9 of the height.
    let height = lg / 0.55;
    for (k, row) in rows.iter().enumerate() {
        let p: Vec<f64> = data["poses"][k]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let (x, theta) = (row[1], row[3]);
        let phi = theta + beta;
        // Axle (base) at (x, 0, R); both wheels on the axle, spun by ψ = x/R.
        for (got, want) in p[0..3].iter().zip([x, 0.0, r]) {
            assert!(
                (got - want).abs() < 1e-6,
                "sample {k}: base {got} vs {want}"
            );
        }
        for w in [1, 2] {
            assert!((p[7 * w] - x).abs() < 1e-6 && (p[7 * w + 2] - r).abs() < 1e-6);
            let psi = 2.0 * p[7 * w + 5].atan2(p[7 * w + 3]);
            let d = (psi - x / r).rem_euclid(2.0 * std::f64::consts::PI);
            assert!(
                d.min(2.0 * std::f64::consts::PI - d) < 1e-5,
                "wheel angle {psi} vs {}",
                x / r
            );
        }
        // Torso and head on the line through the axle at φ from vertical.
        for (body, dist) in [(7, 0.65 * height), (10, 0.9 * height)] {
            let c = &p[7 * body..7 * body + 3];
            let (dx, dz) = (c[0] - x, c[2] - r);
            assert!(
                ((dx * dx + dz * dz).sqrt() - dist).abs() < 2e-6,
                "sample {k}"
            );
            assert!((dx.atan2(dz) - phi).abs() < 1e-5, "sample {k}: lean");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_handlebar_rule_carries_beta_for_the_theta_plus_beta_readout() {
    let dir = tmp("hb");
    let (data, _, _, html) = animate(
        &dir,
        &[
            "--force",
            "294.4",
            "--beta",
            "0.01",
            "--theta0",
            "0.24",
            "--stop",
            "handlebar",
        ],
    );
    assert_eq!(data["stop_rule"], "handlebar");
    assert_eq!(data["beta"].as_f64(), Some(0.01));
    // The player shows θ + β when the rule is the handlebar's, and fits its width.
    assert!(html.contains("run.stop_rule === \"handlebar\""));
    assert!(html.contains("\\u03b8 + \\u03b2 = "));
    let css = dicycle::output::animate::PLAYER_CSS;
    assert!(html.contains("this.views.clientWidth"));
    assert!(!css.contains("660px"), "a fixed-width player");
    assert!(html.contains("name=\"viewport\""));
    let _ = std::fs::remove_dir_all(&dir);
}

/// trajectory.csv's columns by header name (the unit in brackets dropped).
fn csv_columns(path: &Path) -> std::collections::HashMap<String, Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let names: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|h| h.split(" [").next().unwrap().to_string())
        .collect();
    let mut cols: std::collections::HashMap<String, Vec<f64>> =
        names.iter().map(|n| (n.clone(), vec![])).collect();
    for line in lines {
        for (name, v) in names.iter().zip(line.split(',')) {
            cols.get_mut(name).unwrap().push(v.parse().unwrap());
        }
    }
    cols
}

/// Body `b`'s pose at sample `k` of the page in the vehicle's frame: carried back from the
/// track's point (px, py) and turned back by the yaw.
fn in_vehicle_frame(data: &Value, k: usize, b: usize) -> (Vector3<f64>, UnitQuaternion<f64>) {
    let p: Vec<f64> = data["poses"][k].as_array().unwrap()[7 * b..7 * b + 7]
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let at = |key: &str| data[key][k].as_f64().unwrap();
    let back = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -at("yaw"));
    let q = UnitQuaternion::from_quaternion(Quaternion::new(p[3], p[4], p[5], p[6]));
    (
        back * Vector3::new(p[0] - at("px"), p[1] - at("py"), p[2]),
        back * q,
    )
}

#[test]
fn spatial_animation_carries_the_track_the_yaw_and_each_wheels_rate() {
    let dir = tmp("spatial");
    let (data, summary, rows, _) = animate(&dir, &["--scenario", "scenarios/turn-circle.toml"]);
    check_same_run(&data, &summary, &rows);
    let csv = csv_columns(&dir.join("out/trajectory.csv"));
    // The track, the heading and the wheel rates are trajectory.csv's, same digits.
    for (key, unit) in [
        ("px", "m"),
        ("py", "m"),
        ("yaw", "rad"),
        ("wheel_speed_left", "rad/s"),
        ("wheel_speed_right", "rad/s"),
    ] {
        assert_eq!(column(&data, key), csv[key], "{key}");
        assert_eq!(data["units"][key], unit, "{key}");
    }
    // A turning ride: the track leaves the start's axis and the heading turns.
    let (py, yaw) = (column(&data, "py"), column(&data, "yaw"));
    assert!(py.iter().any(|v| v.abs() > 5.0));
    assert!(yaw.last().unwrap().abs() > 6.0);
    let rates = [
        column(&data, "wheel_speed_left"),
        column(&data, "wheel_speed_right"),
    ];
    assert!(
        rates[0]
            .iter()
            .zip(&rates[1])
            .any(|(l, r)| (l - r).abs() > 1.0),
        "the wheels turn alike"
    );
    let names: Vec<&str> = data["bodies"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["name"].as_str().unwrap())
        .collect();
    let wheels = ["wheel1", "wheel2"].map(|w| names.iter().position(|n| *n == w).unwrap());
    let t = column(&data, "t");
    for k in 0..t.len() {
        // The drawn wheels straddle the track's point, one each side of the heading.
        let [a, b] = wheels.map(|w| in_vehicle_frame(&data, k, w).0);
        assert!(
            (a + b).xy().norm() < 2e-5 && a.x.abs() < 1e-5 && a.y * b.y < 0.0,
            "sample {k}: wheels at {a:?} and {b:?}"
        );
        if k + 1 == t.len() {
            break;
        }
        // Each wheel turns about its axle, in the vehicle's frame, at its own rate.
        for w in wheels {
            let (at, q0) = in_vehicle_frame(&data, k, w);
            let rate = &rates[if at.y > 0.0 { 0 } else { 1 }];
            let step = in_vehicle_frame(&data, k + 1, w).1 * q0.inverse();
            let (axis, angle) = step
                .axis_angle()
                .map_or((Vector3::y(), 0.0), |(a, g)| (a.into_inner(), g));
            assert!(
                angle < 1e-6 || axis.y.abs() > 1.0 - 1e-6,
                "sample {k}: axis {axis:?}"
            );
            let want = 0.5 * (rate[k] + rate[k + 1]) * (t[k + 1] - t[k]);
            assert!(
                (angle * axis.y.signum() - want).abs() < 1e-4,
                "sample {k}: wheel {w} turned {angle} rad about {axis:?}, its rate gives {want}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn animate_refuses_bad_paths() {
    let dir = tmp("bad");
    let missing = dir.join("no-such-dir").join("a.html");
    for (path, says) in [
        (dir.to_str().unwrap().to_string(), "is a directory"),
        (missing.to_str().unwrap().to_string(), "does not exist"),
    ] {
        let (code, stdout, stderr) = dicycle(&["simulate", "--force", "82", "--animate", &path]);
        assert_eq!(code, 2, "{stderr}");
        assert!(stdout.is_empty(), "nothing simulated: {stdout}");
        assert!(
            stderr.contains(says) && stderr.contains("--animate"),
            "{stderr}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
