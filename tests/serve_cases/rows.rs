use crate::serve_support::*;
use serde_json::{Value, json};

/// Each `row` event is its variants.csv line as a flat object keyed by the header, in
/// its order, numbers as numbers; the job's `varied` names the input columns.
#[test]
fn row_events_are_the_csv_lines_keyed_by_its_header() {
    let s = start(&data_dir("rows"), &[]);
    let r = post(
        &s.addr,
        "/api/jobs",
        &json!({"study": {"bundled": "studies/table4.toml"}, "set": {"vary.input.force": "30:40:2"}}),
    );
    assert_eq!(r.status, 201, "{}", r.text());
    let job = r.json();
    assert_eq!(job["varied"], json!(["input.force"]));
    let id = job["id"].as_str().unwrap();
    let ev = events(&s.addr, &format!("/api/jobs/{id}/events"));
    let rows: Vec<&Value> = ev
        .iter()
        .filter(|(e, _)| e == "row")
        .map(|(_, d)| d)
        .collect();
    let csv = get(&s.addr, &format!("/api/jobs/{id}/variants.csv")).text();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let lines: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), lines.len());
    assert_eq!(rows.len(), 6, "30, 32, …, 40 N");
    for (row, line) in rows.iter().zip(&lines) {
        let obj = row.as_object().expect("a flat object");
        let keys: Vec<&str> = obj.keys().map(String::as_str).collect();
        assert_eq!(keys, header);
        for ((k, v), cell) in obj.iter().zip(line.split(',')) {
            match cell.parse::<f64>() {
                Ok(x) if x.is_finite() => assert_eq!(v.as_f64(), Some(x), "{k}"),
                _ => assert_eq!(v.as_str(), Some(cell), "{k}"),
            }
        }
    }
    let forces: Vec<f64> = rows
        .iter()
        .map(|r| r["input.force"].as_f64().unwrap())
        .collect();
    assert_eq!(forces, [30.0, 32.0, 34.0, 36.0, 38.0, 40.0]);
    assert!(rows[0]["end.x"].is_number() && rows[0]["end.reason"].is_string());
}

/// A study run with an uploaded component file (`components: {toml}`) gives the rows of
/// `dicycle sweep` on a study that names the same file, byte for byte, and not those of
/// the bundled file it was edited from (a 90 kg user, so the upload took effect).
#[test]
fn a_study_with_an_uploaded_component_file_equals_the_cli() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let bundled =
        std::fs::read_to_string(root.join("models/recommended-transporter.toml")).unwrap();
    assert!(bundled.contains("mass = 61.0"), "the user's mass line");
    let edited = bundled.replacen("mass = 61.0", "mass = 90.0", 1);
    let study = "name = \"uploaded chassis\"\n\n[scenario]\nmodel = \"multibody\"\nstop.rule = \"theta\"\ninitial.theta = 0.1\n\n[vary]\n\"input.force\" = [50.0, 150.0, 250.0]\n";
    let s = start(&data_dir("uploaded-components"), &[]);
    let job_csv = |components: Value| {
        let r = post(
            &s.addr,
            "/api/jobs",
            &json!({"study": {"toml": study}, "components": components}),
        );
        assert_eq!(r.status, 201, "{}", r.text());
        let id = r.json()["id"].as_str().unwrap().to_string();
        let ev = events(&s.addr, &format!("/api/jobs/{id}/events"));
        assert_eq!(ev.last().map(|(e, _)| e.as_str()), Some("done"));
        get(&s.addr, &format!("/api/jobs/{id}/variants.csv")).text()
    };
    let uploaded = job_csv(json!({"toml": edited}));
    let from_bundled = job_csv(json!({"bundled": "models/recommended-transporter.toml"}));
    let dir = data_dir("uploaded-components-cli");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("chassis.toml"), &edited).unwrap();
    let named = study.replace(
        "[scenario]\n",
        "[scenario]\ncomponents = \"chassis.toml\"\n",
    );
    std::fs::write(dir.join("study.toml"), named).unwrap();
    cli_in(&dir, &["sweep", "study.toml", "--out", "out"]);
    let cli = std::fs::read_to_string(dir.join("out/variants.csv")).unwrap();
    assert_eq!(uploaded, cli);
    assert_eq!(uploaded.lines().count(), 4, "{uploaded}");
    assert_ne!(uploaded, from_bundled, "a 90 kg user runs differently");
}
