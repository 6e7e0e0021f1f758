//! `simulate --plot`: the scope view drawn from the same samples as trajectory.csv.

use std::process::Command;

fn run(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dicycle"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn plot_has_three_labelled_panels_the_fall_and_the_limit() {
    let dir = std::env::temp_dir().join(format!("dicycle-plot-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.display().to_string();
    let (code, stderr) = run(&[
        "simulate",
        "--force",
        "294.4",
        "--beta",
        "0.01",
        "--theta0",
        "0.24",
        "--stop",
        "handlebar",
        "--out",
        &d,
        "--plot",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let svg = std::fs::read_to_string(dir.join("plot.svg")).unwrap();
    assert!(svg.starts_with("<svg"));
    for label in [
        "x [m]",
        "θ [rad]",
        "ẋ [m/s]",
        "t [s]",
        "20 km/h = 5.5556 m/s",
    ] {
        assert!(svg.contains(label), "{label} missing");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let marker = format!(
        "{} at t = {:.4} s",
        summary["end"]["reason"].as_str().unwrap(),
        summary["end"]["t"].as_f64().unwrap()
    );
    assert!(svg.contains(&marker), "{marker} missing");
    // One blue data line per panel, one point per trajectory sample.
    let samples = std::fs::read_to_string(dir.join("trajectory.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    let lines: Vec<&str> = svg
        .split("<polyline")
        .skip(1)
        .filter(|p| p.contains("stroke=\"#0000FF\" stroke-width=\"2\""))
        .collect();
    assert_eq!(lines.len(), 3);
    for l in lines {
        let points = l
            .split("points=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        assert_eq!(points.split_whitespace().count(), samples);
    }
    let png = std::fs::read(dir.join("plot.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    assert!(png.len() > 20_000, "a drawn image, not a blank one");
}

#[test]
fn plot_needs_out() {
    let (code, stderr) = run(&["simulate", "--plot"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("--out"), "{stderr}");
}

#[test]
fn sweep_plot_draws_every_variant_and_the_best() {
    let dir = std::env::temp_dir().join(format!("dicycle-swplot-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.display().to_string();
    let study = format!(
        "{}/studies/table5-iteration1.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let (code, stderr) = run(&[
        "sweep",
        &study,
        "--out",
        &d,
        "--plot",
        "--set",
        "model=nonlinear",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let svg = std::fs::read_to_string(dir.join("sweep.svg")).unwrap();
    for label in ["input.force [N]", "end.x [m]", "Table 5, iteration 1"] {
        assert!(svg.contains(label), "{label} missing");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let best = format!(
        "end.x = {:.4} m",
        summary["best"]["end.x"].as_f64().unwrap()
    );
    assert!(svg.contains(&best), "{best} missing");
    // One marker per variant, plus the ring round the best.
    assert_eq!(svg.matches("<circle").count(), 273 + 1);
    let heat = std::fs::read_to_string(dir.join("heatmap.svg")).unwrap();
    assert!(heat.contains("initial.theta [rad]") && heat.contains("grey = infeasible"));
    assert!(dir.join("sweep.png").exists() && dir.join("heatmap.png").exists());
}

#[test]
fn comparison_plot_puts_the_three_models_on_one_chart() {
    let dir = std::env::temp_dir().join(format!("dicycle-cmpplot-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.display().to_string();
    let study = format!("{}/studies/comparison.toml", env!("CARGO_MANIFEST_DIR"));
    let (code, stderr) = run(&["sweep", &study, "--out", &d, "--plot"]);
    assert_eq!(code, 0, "{stderr}");
    let svg = std::fs::read_to_string(dir.join("comparison.svg")).unwrap();
    let csv = std::fs::read_to_string(dir.join("variants.csv")).unwrap();
    // Each model's legend entry and fall marker, with the time its CSV row holds.
    for row in csv.lines().skip(1) {
        let f: Vec<&str> = row.split(',').collect();
        let t: f64 = f[2].parse().unwrap();
        let marker = format!("{}: {} at t = {t:.4} s", f[0], f[1]);
        assert!(svg.contains(&marker), "{marker} missing");
    }
    // Three panels × three models.
    let data_lines = svg
        .split("<polyline")
        .filter(|p| p.contains("stroke-width=\"2\"") && p.contains("points="))
        .count();
    assert!(data_lines >= 9, "{data_lines} data lines");
    assert!(dir.join("comparison.png").exists());
}
