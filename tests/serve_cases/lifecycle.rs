use crate::serve_support::*;
use serde_json::json;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

fn cli(args: &[&str]) {
    cli_in(Path::new(env!("CARGO_MANIFEST_DIR")), args);
}

fn lines(path: &Path) -> usize {
    std::fs::read(path).map_or(0, |b| b.iter().filter(|c| **c == b'\n').count())
}

/// SIGTERM mid-sweep: the server exits 0, variants.csv holds whole rows only (each with
/// every column), the job is left to resume (no state.json), and at the next start it
/// carries on to the bytes `dicycle sweep --out` writes.
#[test]
fn sigterm_mid_sweep_exits_0_and_resumes_to_the_clis_bytes() {
    let data = data_dir("sigterm");
    let mut s = start(&data, &[]);
    // 21 × 601 variants, four blocks of 4096 rows: stopped after the second at the latest.
    let force = "vary.input.force=250:310:0.1";
    let req = json!({"study": {"bundled": "studies/table5-iteration1.toml"},
        "set": {"vary.input.force": "250:310:0.1"}});
    let job = post(&s.addr, "/api/jobs", &req).json();
    let id = job["id"].as_str().unwrap().to_string();
    let total = job["total"].as_u64().unwrap() as usize;
    let dir = data.join("jobs").join(&id);
    let csv = dir.join("sweep").join("variants.csv");
    let started = Instant::now();
    while lines(&csv) < 20 {
        assert!(started.elapsed() < Duration::from_secs(120), "no rows");
        std::thread::sleep(Duration::from_millis(5));
    }
    let pid = s.child.id().to_string();
    assert!(
        Command::new("kill")
            .args(["-TERM", &pid])
            .status()
            .unwrap()
            .success()
    );
    let status = loop {
        if let Some(st) = s.child.try_wait().unwrap() {
            break st;
        }
        assert!(
            started.elapsed() < Duration::from_secs(180),
            "still running after SIGTERM"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(status.code(), Some(0), "{status}");
    let before = std::fs::read(&csv).unwrap();
    assert_eq!(before.last(), Some(&b'\n'), "no partial row");
    let mut r = csv::ReaderBuilder::new().from_reader(&before[..]);
    let width = r.headers().unwrap().len();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.expect("a whole row")).collect();
    assert!(rows.iter().all(|x| x.len() == width && !x[0].is_empty()));
    assert!(
        rows.len() >= 19 && rows.len() < total,
        "{} of {total} rows",
        rows.len()
    );
    assert!(!dir.join("state.json").exists(), "left to resume");

    let s = start(&data, &[]);
    let ev = events(&s.addr, &format!("/api/jobs/{id}/events"));
    let last = ev.last().map(|(e, d)| (e.clone(), d["state"].clone()));
    assert_eq!(last, Some(("done".into(), json!("done"))));
    let out = data_dir("sigterm-cli");
    let o = out.to_str().unwrap();
    cli(&[
        "sweep",
        "studies/table5-iteration1.toml",
        "--set",
        force,
        "--out",
        o,
    ]);
    let want = std::fs::read(out.join("variants.csv")).unwrap();
    assert_eq!(std::fs::read(&csv).unwrap(), want);
    assert!(want.starts_with(&before));
}

/// `/report/`: the report's page and its files, the same run files the CLI writes; a
/// path out of the folder (or to a hidden file) is a 404.
#[test]
fn report_is_served_and_cannot_be_escaped() {
    let s = start(&data_dir("report"), &[]);
    let page = get(&s.addr, "/report/");
    assert_eq!(page.status, 200, "{}", page.text());
    let html = page.text();
    assert!(html.contains("<html"), "{}", &html[..html.len().min(200)]);
    assert!(html.contains("href=\"fig08-simulink-82N/plot.svg\""));
    let svg = get(&s.addr, "/report/fig08-simulink-82N/plot.svg");
    assert_eq!(svg.status, 200);
    assert!(svg.text().contains("<svg"));
    let served = get(&s.addr, "/report/fig08-simulink-82N/trajectory.csv");
    let out = data_dir("report-cli");
    let o = out.to_str().unwrap();
    cli(&[
        "simulate",
        "--scenario",
        "scenarios/fig08-simulink-82N.toml",
        "--out",
        o,
    ]);
    assert_eq!(
        served.body,
        std::fs::read(out.join("trajectory.csv")).unwrap()
    );
    assert_eq!(get(&s.addr, "/report").status, 308, "to /report/");
    for bad in [
        "/report/../request.json",
        "/report/%2e%2e/jobs",
        "/report/..%2f..%2fCargo.toml",
        "/report/.lock",
        "/report/fig08-simulink-82N/../../report/index.html",
        "/report/%2fetc%2fpasswd",
        "/report/no-such-file.svg",
    ] {
        assert_eq!(get(&s.addr, bad).status, 404, "{bad}");
    }
}

/// `--open` hands the URL to the desktop's opener (`xdg-open` here; a fake one on PATH
/// writes what it was given).
#[test]
fn open_hands_the_url_to_the_opener() {
    let bin = data_dir("open-bin");
    std::fs::create_dir_all(&bin).unwrap();
    let got = bin.join("opened.txt");
    let script = bin.join(if cfg!(target_os = "macos") {
        "open"
    } else {
        "xdg-open"
    });
    std::fs::write(
        &script,
        format!(
            "#!/bin/sh\necho \"$@\" > {}.tmp\nmv {0}.tmp {0}\n",
            got.display()
        ),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = std::env::join_paths(
        std::iter::once(bin.clone())
            .chain(std::env::split_paths(&std::env::var_os("PATH").unwrap())),
    )
    .unwrap();
    let s = start_env(&data_dir("open"), &["--open"], &[("PATH", path)]);
    let started = Instant::now();
    while !got.exists() {
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "the opener was not run"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let url = std::fs::read_to_string(&got).unwrap();
    assert_eq!(url.trim(), format!("http://{}/", s.addr));
    let quiet = data_dir("open-not");
    std::fs::remove_file(&got).unwrap();
    let _s = start_env(
        &quiet,
        &[],
        &[("PATH", std::env::join_paths([bin.clone()]).unwrap())],
    );
    std::thread::sleep(Duration::from_millis(300));
    assert!(!got.exists(), "no --open, no opener");
}
