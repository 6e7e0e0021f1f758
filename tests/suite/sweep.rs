//! Sweeps: against the scipy reference, streaming, failures, and resume after a real kill.

use crate::common;
use common::{load_json, rel_err, study_file};
use dicycle::study::{Study, sweep};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dicycle"))
}

fn tmpdir(name: &str) -> PathBuf {
    crate::common::fresh_dir(&format!("sweep-{name}"))
}

/// The best variant and every feasibility flag agree with scipy DOP853 on the same grid.
#[test]
fn table5_iteration1_matches_the_reference() {
    let reference = load_json("reference_table5_iter1.json");
    // The reference is the analytic model (tools/reference_sweep.py).
    let sets = [
        ("model".to_string(), "nonlinear".to_string()),
        ("solver.rtol".to_string(), "1e-11".to_string()),
        ("solver.atol".to_string(), "1e-14".to_string()),
    ];
    let study = Study::load(&study_file("table5-iteration1.toml"), &sets).unwrap();
    let dir = tmpdir("ref");
    let summary = sweep::sweep(
        &study,
        &sweep::Options {
            out: Some(&dir),
            ..Default::default()
        },
    )
    .unwrap();
    let csv = std::fs::read_to_string(dir.join("variants.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let variants = reference["variants"].as_array().unwrap();
    assert_eq!(rows.len(), variants.len());
    let limit = reference["limit"].as_f64().unwrap();
    assert_eq!(limit, 20.0 / 3.6);
    for (row, v) in rows.iter().zip(variants) {
        assert_eq!(
            row[col("initial.theta")].parse::<f64>().unwrap(),
            v["theta0"].as_f64().unwrap()
        );
        assert_eq!(
            row[col("input.force")].parse::<f64>().unwrap(),
            v["force"].as_f64().unwrap()
        );
        assert_eq!(row[col("end.reason")], v["reason"].as_str().unwrap());
        let vmax: f64 = row[col("max_speed.v")].parse().unwrap();
        assert!(
            rel_err(vmax, v["max_speed_v"].as_f64().unwrap()) < 1e-8,
            "{row:?}"
        );
        assert!(
            rel_err(row[col("end.x")].parse().unwrap(), v["x"].as_f64().unwrap()) < 1e-8,
            "{row:?}"
        );
        // The flag follows the reference's max speed against exactly 20/3.6 m/s.
        let want = v["max_speed_v"].as_f64().unwrap() <= limit;
        assert_eq!(row[col("feasible")] == "true", want, "{row:?}");
    }
    let best = &summary.to_json()["best"];
    let rb = &reference["best"];
    assert_eq!(best["initial.theta"].as_f64(), rb["theta0"].as_f64());
    assert_eq!(best["input.force"].as_f64(), rb["force"].as_f64());
    assert!(rel_err(best["end.x"].as_f64().unwrap(), rb["x"].as_f64().unwrap()) < 1e-8);
    assert_eq!(
        summary.counts().feasible as usize,
        variants.iter().filter(|v| v["feasible"] == true).count()
    );
}

/// Kill a real `dicycle sweep` process at a random point, resume it, and get the same
/// bytes as an uninterrupted run.
#[test]
fn killed_sweep_resumes_to_identical_csv() {
    let study = tmpdir("kill-study").join("big.toml");
    std::fs::write(
        &study,
        r#"
name = "resume test"
constraints = ["max_speed.v <= 20 km/h"]
objective = "maximize end.x"
[scenario]
stop.rule = "handlebar"
input.beta = 0.01
solver.rtol = 1e-6
solver.atol = 1e-9
[vary]
"initial.theta" = { from = 0.0, to = 0.3, step = 0.001 }
"input.force" = { from = 200, to = 349.5, step = 0.5 }
"#,
    )
    .unwrap();
    let full = tmpdir("full");
    let started = std::time::Instant::now();
    let st = bin()
        .args([
            "sweep",
            study.to_str().unwrap(),
            "--out",
            full.to_str().unwrap(),
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let run_ms = started.elapsed().as_millis() as u64;
    let expected = std::fs::read(full.join("variants.csv")).unwrap();
    assert_eq!(
        expected.iter().filter(|&&b| b == b'\n').count(),
        301 * 300 + 1
    );

    // Kill times spread over the run, from a seed that differs per test run.
    let mut seed = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos() as u64;
    let mut interrupted = 0;
    for attempt in 0..4 {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let delay = run_ms / 10 + (seed >> 33) % (run_ms * 8 / 10).max(1);
        let dir = tmpdir(&format!("killed{attempt}"));
        let mut child = bin()
            .args([
                "sweep",
                study.to_str().unwrap(),
                "--out",
                dir.to_str().unwrap(),
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay));
        let _ = child.kill(); // SIGKILL: no chance to tidy up
        child.wait().unwrap();
        let partial = std::fs::read(dir.join("variants.csv")).unwrap_or_default();
        if !partial.is_empty() && partial.len() < expected.len() {
            interrupted += 1;
        }
        let st = bin()
            .args([
                "sweep",
                study.to_str().unwrap(),
                "--out",
                dir.to_str().unwrap(),
                "--resume",
            ])
            .output()
            .unwrap();
        assert!(
            st.status.success(),
            "resume after {delay} ms: {}",
            String::from_utf8_lossy(&st.stderr)
        );
        let resumed = std::fs::read(dir.join("variants.csv")).unwrap();
        assert!(
            resumed == expected,
            "killed after {delay} ms ({} bytes written): resumed CSV differs",
            partial.len()
        );
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        let full_summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(full.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["best"], full_summary["best"]);
        assert_eq!(summary["counts"], full_summary["counts"]);
    }
    assert!(
        interrupted > 0,
        "no kill landed mid-sweep (run takes {run_ms} ms)"
    );
}

#[test]
fn resume_against_a_changed_study_is_refused() {
    let dir = tmpdir("changed");
    let study = dir.join("s.toml");
    std::fs::write(&study, "[vary]\n\"input.force\" = [60, 70, 80]\n").unwrap();
    let out = dir.join("out");
    let st = bin()
        .args([
            "sweep",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(st.status.success());
    let st = bin()
        .args([
            "sweep",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--resume",
            "--set",
            "solver.rtol=1e-7",
        ])
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(2));
    let err = String::from_utf8_lossy(&st.stderr);
    assert!(err.contains("--resume") && err.contains("changed"), "{err}");
}

#[test]
fn failed_variants_are_recorded_and_the_sweep_goes_on() {
    let dir = tmpdir("fail");
    let study = dir.join("s.toml");
    std::fs::write(
        &study,
        "objective = \"maximize end.x\"\n[vary]\n\"input.force\" = [82, 1e300, 90]\n",
    )
    .unwrap();
    let st = bin()
        .args([
            "sweep",
            study.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    assert_eq!(
        st.status.code(),
        Some(0),
        "a sweep with failed variants completed"
    );
    let v: serde_json::Value = serde_json::from_slice(&st.stdout).unwrap();
    assert_eq!(v["counts"]["variants"], 3);
    assert_eq!(v["counts"]["failed"], 1);
    assert_eq!(v["best"]["input.force"], 82.0);
    let csv = std::fs::read_to_string(dir.join("variants.csv")).unwrap();
    let row = csv.lines().nth(2).unwrap();
    assert!(
        row.starts_with("1e300,,") && row.contains("step size underflow"),
        "{row}"
    );
}

#[test]
fn table4_boundaries_are_the_physical_ones() {
    let study = Study::load(&study_file("table4.toml"), &[]).unwrap();
    let s = sweep::sweep(&study, &sweep::Options::default()).unwrap();
    let b = &s.boundaries;
    assert_eq!(b.len(), 3, "{b:?}");
    let k = dicycle::vehicle::Vehicle::default().constants();
    let (g, beta) = (9.81, 5f64.to_radians());
    // ẍ(0+) = (C·F − B²·g·β)/D changes sign at F = B²gβ/C.
    assert!(
        rel_err(b[0].at, k.b * k.b * g * beta / k.c) < 1e-12,
        "{:?}",
        b[0]
    );
    // The fall direction flips at the trim force A·g·β.
    assert!(rel_err(b[2].at, k.a * g * beta) < 1e-9, "{:?}", b[2]);
    assert!(b[1].at > b[0].at && b[1].at < b[2].at);
    // The seed's 65 N separates "immediate negative" from "an initial positive region":
    // the sign of ẍ(0+); x at the fall has no seed number (docs/studies.md).
    assert_eq!(
        (b[0].seed, b[1].seed, b[2].seed),
        (Some(65.0), None, Some(83.0))
    );
}

#[test]
fn bundled_studies_pin_model_and_stop_rule() {
    for (file, model, rule) in [
        ("table4.toml", "linear", "theta"),
        ("table5-iteration1.toml", "multibody", "handlebar"),
        ("table5-iteration2.toml", "multibody", "handlebar"),
        ("beta-effect.toml", "multibody", "handlebar"),
    ] {
        let text = std::fs::read_to_string(study_file(file)).unwrap();
        assert!(
            text.contains(&format!("model = \"{model}\"")),
            "{file} pins model"
        );
        assert!(
            text.contains(&format!("stop.rule = \"{rule}\"")),
            "{file} pins stop.rule"
        );
        let s = Study::load(&study_file(file), &[("model".into(), "linear".into())]).unwrap();
        assert_eq!(
            s.base.model.name(),
            "linear",
            "{file} runs on another model with --set"
        );
    }
}

/// `studies/comparison.toml` puts the three models on the seed's Sec. 4.3 inputs; each
/// row equals a direct run of that model.
#[test]
fn comparison_study_runs_the_three_models_on_one_input() {
    let study = Study::load(&study_file("comparison.toml"), &[]).unwrap();
    assert_eq!(study.count(), 3);
    let models: Vec<_> = (0..3)
        .map(|k| study.variant(k).unwrap().model.name())
        .collect();
    assert_eq!(models, ["linear", "nonlinear", "multibody"]);
    for k in 0..3 {
        let s = study.variant(k).unwrap();
        assert_eq!((s.input.beta, s.initial.theta), (0.01, 0.24));
        assert_eq!(s.stop.rule.name(), "handlebar");
        let run = s.setup().unwrap().run().unwrap();
        let mut direct = dicycle::scenario::Scenario::default();
        direct.model = s.model;
        direct.input.force = dicycle::input::Force::Step {
            value: 294.4,
            t0: 0.0,
        };
        direct.input.beta = 0.01;
        direct.initial.theta = 0.24;
        direct.stop.rule = dicycle::sim::StopRule::Handlebar;
        assert_eq!(direct.setup().unwrap().run().unwrap().end, run.end);
    }
}
