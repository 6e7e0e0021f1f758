//! `dicycle serve` from outside, over loopback (docs/serve.md): every endpoint, each
//! limit's 4xx naming its flag, paths and Origins refused, a sweep job equal to the
//! CLI's, and SIGKILL mid-sweep then a restart losing no row. Built with
//! `--features serve` only (`cargo test --release --features serve --test serve`).

mod serve_cases;
mod serve_support;

use serde_json::json;
use serve_support::*;
use std::process::Command;
use std::time::{Duration, Instant};

fn assert_error(r: &Reply, status: u16, kind: &str, key: &str) {
    assert_eq!(r.status, status, "{}", r.text());
    let e = &r.json()["error"];
    assert_eq!(e["kind"], kind, "{}", r.text());
    assert_eq!(e["key"], key, "{}", r.text());
    assert!(e["message"].as_str().is_some_and(|m| !m.is_empty()));
}

fn cli(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_dicycle"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("dicycle")
}

#[test]
fn endpoints_answer() {
    let s = start(&data_dir("endpoints"), &[]);
    let a = &s.addr;
    let doc = get(a, "/api/openapi.json").json();
    assert!(doc["paths"]["/api/simulate"]["post"].is_object(), "{doc}");
    let keys = get(a, "/api/keys").json();
    let force = keys["keys"]
        .as_array()
        .unwrap()
        .iter()
        .find(|k| k["name"] == "input.force")
        .cloned();
    assert_eq!(force.expect("input.force")["unit"], "N");
    let b = get(a, "/api/bundled").json();
    assert!(
        b["studies"]
            .as_array()
            .unwrap()
            .iter()
            .any(|s| s["name"] == "studies/table4.toml")
    );
    let t = get(a, "/api/bundled/scenarios/cruise-limit.toml");
    assert_eq!(t.status, 200);
    assert!(t.text().contains("target_speed"));
    for (path, body) in [
        (
            "/api/linearize",
            json!({"scenario": {"set": {"input.beta": "5deg"}}}),
        ),
        ("/api/control/design", json!({})),
        (
            "/api/inspect",
            json!({"set": {"parts.wheel1.mass": "20kg"}}),
        ),
        (
            "/api/inspect",
            json!({"components": {"bundled": "models/recommended-transporter.toml"}}),
        ),
    ] {
        let r = post(a, path, &body);
        assert_eq!(r.status, 200, "{path}: {}", r.text());
        assert!(r.json().is_object());
    }
    let r = post(
        a,
        "/api/optimize",
        &json!({"study": {"bundled": "studies/table4.toml"}, "tol": 0.01}),
    );
    assert!(r.status == 200 || r.status == 400, "{}", r.text());
    assert_error(&get(a, "/api/nothing"), 404, "bad_input", "path");
    assert_error(&get(a, "/api/simulate"), 405, "bad_input", "method");
    assert_error(
        &request(
            a,
            "POST",
            "/api/simulate",
            "Content-Type: application/json\r\n",
            b"{",
        ),
        400,
        "bad_input",
        "body",
    );
}

/// The JSON run and the files equal what `dicycle simulate --out` writes.
#[test]
fn simulate_equals_the_cli() {
    let s = start(&data_dir("simulate"), &[]);
    let req = json!({"scenario": {"set": {"input.force": "82", "input.beta": "5deg"}}});
    let r = post(&s.addr, "/api/simulate", &req);
    assert_eq!(r.status, 200, "{}", r.text());
    let v = r.json();
    assert_eq!(v["summary"]["end"]["reason"], "fell_forward");
    assert_eq!(v["units"]["theta"], "rad");
    let out = data_dir("simulate-cli");
    let o = cli(&[
        "simulate",
        "--force",
        "82",
        "--beta",
        "5deg",
        "--format",
        "json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(v["summary"], printed);
    let files = post(
        &s.addr,
        "/api/simulate/files",
        &json!({"scenario": req["scenario"]}),
    )
    .json();
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert_eq!(files["trajectory_csv"].as_str(), Some(csv.as_str()));
    let toml = std::fs::read_to_string(out.join("scenario.toml")).unwrap();
    assert_eq!(files["scenario_toml"].as_str(), Some(toml.as_str()));
    let n = csv.lines().count() - 1;
    assert_eq!(v["trajectory"]["t"].as_array().map(Vec::len), Some(n));
}

#[test]
fn bad_input_and_paths_refused() {
    let s = start(&data_dir("refuse"), &[]);
    let a = &s.addr;
    let sim =
        |scenario: serde_json::Value| post(a, "/api/simulate", &json!({ "scenario": scenario }));
    assert_error(
        &sim(json!({"set": {"input.beta": "9"}})),
        400,
        "bad_input",
        "input.beta",
    );
    assert_error(
        &sim(json!({"set": {"components": "/etc/passwd"}})),
        400,
        "bad_input",
        "components",
    );
    assert_error(
        &sim(json!({"toml": "model = \"multibody\"\ncomponents = \"/etc/passwd\""})),
        400,
        "bad_input",
        "components",
    );
    assert_error(
        &sim(json!({"bundled": "../Cargo.toml"})),
        400,
        "bad_input",
        "bundled",
    );
    assert_error(
        &sim(json!({"components": {"bundled": "../../etc/passwd"}})),
        400,
        "bad_input",
        "components.bundled",
    );
    let study = json!({"study": {"toml": "scenario_file = \"/etc/passwd\"\n[vary]\n\"input.force\" = [1, 2]"}});
    assert_error(
        &post(a, "/api/jobs", &study),
        400,
        "bad_input",
        "scenario_file",
    );
    for p in [
        "/..%2f..%2fCargo.toml",
        "/../Cargo.toml",
        "/report/..%2f..%2fjobs",
        "/.git/config",
    ] {
        let r = get(a, p);
        assert!(r.status == 404 || r.status == 400, "{p}: {}", r.status);
    }
}

#[test]
fn limits_are_4xx_naming_their_flag() {
    let s = start(
        &data_dir("limits"),
        &["--max-body", "2000", "--max-jobs", "1"],
    );
    let a = &s.addr;
    let big = format!("{{\"scenario\": {{\"toml\": \"# {}\"}}}}", "x".repeat(5000));
    let r = request(
        a,
        "POST",
        "/api/simulate",
        "Content-Type: application/json\r\n",
        big.as_bytes(),
    );
    assert_error(&r, 413, "limit", "max-body");
    let sim = |set: serde_json::Value| post(a, "/api/simulate", &json!({"scenario": {"set": set}}));
    assert_error(
        &sim(json!({"stop.t_end": "500"})),
        422,
        "limit",
        "max-t-end",
    );
    assert_error(
        &sim(json!({"stop.t_end": "100", "output.dt": "2e-4"})),
        422,
        "limit",
        "max-samples",
    );
    let huge = json!({"study": {"bundled": "studies/table4.toml"}, "set": {"vary.input.force": "0:1000:0.001"}});
    assert_error(&post(a, "/api/jobs", &huge), 422, "limit", "max-variants");
    let t5 = json!({"study": {"bundled": "studies/table5-iteration1.toml"}});
    let first = post(a, "/api/jobs", &t5);
    assert_eq!(first.status, 201, "{}", first.text());
    assert_error(&post(a, "/api/jobs", &t5), 429, "limit", "max-jobs");
}

#[test]
fn ride_checks_origin_and_streams_frames() {
    let s = start(&data_dir("ride"), &[]);
    let (status, _) = websocket(&s.addr, "/api/ride", Some("http://evil.example"));
    assert_eq!(status, 403);
    let own = format!("http://{}", s.addr);
    let (status, ws) = websocket(&s.addr, "/api/ride", Some(&own));
    assert_eq!(status, 101);
    let mut ws = ws.expect("upgraded");
    assert_eq!(ws_recv(&mut ws)["type"], "hello");
    ws_send(&mut ws, r#"{"type": "command", "lean": 1.0}"#);
    let started = Instant::now();
    let mut last = json!(null);
    while started.elapsed() < Duration::from_secs(3) {
        let f = ws_recv(&mut ws);
        if f["type"] == "frame" {
            last = f;
        }
    }
    let (t, speed) = (last["t"].as_f64().unwrap(), last["speed"].as_f64().unwrap());
    assert!(
        (t - 3.0).abs() < 0.3,
        "simulated {t} s in 3 s of wall clock"
    );
    assert!(speed > 0.5 && speed <= 20.0 / 3.6, "{last}");
    ws_send(&mut ws, r#"{"type": "speed", "factor": 9}"#);
    let err = (0..100)
        .map(|_| ws_recv(&mut ws))
        .find(|m| m["type"] == "error")
        .expect("an error");
    assert_eq!(err["error"]["key"], "factor");
}

/// A job streamed to its end equals `dicycle sweep --out`'s variants.csv, byte for byte.
#[test]
fn sweep_job_equals_the_cli() {
    let s = start(&data_dir("job"), &[]);
    let r = post(
        &s.addr,
        "/api/jobs",
        &json!({"study": {"bundled": "studies/table4.toml"}}),
    );
    assert_eq!(r.status, 201, "{}", r.text());
    let id = r.json()["id"].as_str().unwrap().to_string();
    let ev = events(&s.addr, &format!("/api/jobs/{id}/events"));
    let rows = ev.iter().filter(|(e, _)| e == "row").count();
    let (last, done) = ev.last().expect("events");
    assert_eq!(
        (last.as_str(), done["state"].as_str()),
        ("done", Some("done")),
        "{done}"
    );
    let out = data_dir("job-cli");
    assert!(
        cli(&[
            "sweep",
            "studies/table4.toml",
            "--out",
            out.to_str().unwrap()
        ])
        .status
        .success()
    );
    let want = std::fs::read(out.join("variants.csv")).unwrap();
    let got = get(&s.addr, &format!("/api/jobs/{id}/variants.csv"));
    assert_eq!(got.body, want);
    assert_eq!(rows, want.iter().filter(|b| **b == b'\n').count() - 1);
    assert_eq!(get(&s.addr, &format!("/api/jobs/{id}/summary")).status, 200);
}

/// SIGKILL mid-sweep: at the next start the job carries on and the finished file equals
/// the CLI's, so no finished row was lost (nor one written twice).
#[test]
fn killed_mid_sweep_resumes_losing_no_row() {
    let data = data_dir("kill");
    let mut s = start(&data, &[]);
    let req = json!({"study": {"bundled": "studies/table5-iteration1.toml"}});
    let id = post(&s.addr, "/api/jobs", &req).json()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let csv = data
        .join("jobs")
        .join(&id)
        .join("sweep")
        .join("variants.csv");
    let started = Instant::now();
    while std::fs::read(&csv).map_or(0, |b| b.iter().filter(|c| **c == b'\n').count()) < 20 {
        assert!(started.elapsed() < Duration::from_secs(120), "no rows");
        std::thread::sleep(Duration::from_millis(5));
    }
    s.child.kill().expect("SIGKILL");
    s.child.wait().expect("wait");
    let before = std::fs::read(&csv).unwrap();
    let s = start(&data, &[]);
    let ev = events(&s.addr, &format!("/api/jobs/{id}/events"));
    assert_eq!(
        ev.last().map(|(e, d)| (e.as_str(), d["state"].clone())),
        Some(("done", json!("done")))
    );
    let after = std::fs::read(&csv).unwrap();
    let out = data_dir("kill-cli");
    assert!(
        cli(&[
            "sweep",
            "studies/table5-iteration1.toml",
            "--out",
            out.to_str().unwrap()
        ])
        .status
        .success()
    );
    assert_eq!(after, std::fs::read(out.join("variants.csv")).unwrap());
    // Every whole row on disk at the kill is still there, unchanged, at the file's start.
    let whole = before
        .iter()
        .rposition(|b| *b == b'\n')
        .map_or(0, |i| i + 1);
    assert!(whole > 0 && after.starts_with(&before[..whole]));
}
