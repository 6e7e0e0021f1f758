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
