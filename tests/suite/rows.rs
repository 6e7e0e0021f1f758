//! Typed sweep rows: the CSV sink and its resume codec give back exactly the rows that
//! went in, the memory sink sees the same rows as variants.csv, and study files carry a
//! schema version.

use crate::common::{dicycle, fresh_dir};
use dicycle::scenario::parse_table;
use dicycle::study::resume::{CsvSink, read_rows};
use dicycle::study::{Columns, MemorySink, Outcome, Row, RowSink, Study, sweep};
use std::path::Path;

/// Linear model, short runs: a model axis, a force axis whose middle value breaks the
/// scenario's range (a failed row), classes, a constraint and an objective.
const STUDY: &str = r#"
name = "rows"
constraints = ["max_speed.v <= 3"]
objective = "maximize end.x"
[scenario]
model = "linear"
stop.t_end = 2.0
input.beta = "5deg"
[vary]
model = ["linear", "nonlinear"]
"solver.rtol" = [1e-8, -1, 1e-9]
"input.force" = [40, 70, 90]
[classify]
scheme = "table4"
"#;

fn study(text: &str) -> Study {
    Study::from_table(parse_table(text, "rows.toml").unwrap(), Path::new("."), &[]).unwrap()
}

/// Every field of every row equal, floats by their bits.
fn assert_same(a: &[Row], b: &[Row]) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x, y);
        if let (Outcome::Ran(p), Outcome::Ran(q)) = (&x.outcome, &y.outcome) {
            let bits = |v: &[f64]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&p.metrics), bits(&q.metrics));
        }
    }
}

#[test]
fn rows_round_trip_through_the_csv_sink() {
    let s = study(STUDY);
    let rows = sweep::rows(&s).unwrap();
    assert_eq!(rows.len(), 18);
    let failed = rows.iter().filter(|r| r.ran().is_none()).count();
    assert_eq!(failed, 6, "rtol = -1 is refused for each model and force");
    assert!(rows.iter().any(|r| r.feasible()) && rows.iter().any(|r| !r.feasible()));
    let cols = Columns::of(&s);
    let dir = fresh_dir("rows-roundtrip");
    let path = dir.join("variants.csv");
    let mut sink = CsvSink::create(&path, &cols).unwrap();
    // Two blocks, as the sweep writes them.
    sink.put(&rows[..7]).unwrap();
    sink.put(&rows[7..]).unwrap();
    drop(sink);
    assert_same(&read_rows(&path, &cols).unwrap(), &rows);
    for r in &rows {
        assert_eq!(&cols.parse(r.index, &cols.record(r)).unwrap(), r);
    }
}

#[test]
fn the_memory_sink_sees_what_variants_csv_holds() {
    let s = study(STUDY);
    let dir = fresh_dir("rows-memory");
    let opts = sweep::Options {
        out: Some(&dir),
        keep_rows: true,
        ..Default::default()
    };
    let summary = sweep::sweep(&s, &opts).unwrap();
    let mut mem = MemorySink::default();
    sweep::stream(&s, 0, &mut [&mut mem]).unwrap();
    // keep_rows: the round holds the same rows (what the Python package hands on).
    assert_eq!(summary.rounds[0].rows, mem.0);
    let cols = Columns::of(&s);
    assert_same(
        &read_rows(&dir.join("variants.csv"), &cols).unwrap(),
        &mem.0,
    );
    // And byte for byte: the memory rows, encoded, are the file.
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(cols.names()).unwrap();
    mem.0
        .iter()
        .for_each(|r| w.write_record(cols.record(r)).unwrap());
    let bytes = w.into_inner().unwrap();
    assert_eq!(std::fs::read(dir.join("variants.csv")).unwrap(), bytes);
    // The summary's best is the best feasible memory row.
    let (_, best) = summary.best().unwrap();
    let col = cols.metric(s.objective.unwrap().metric).unwrap();
    let top = (mem.0.iter().filter(|r| r.feasible()))
        .map(|r| r.ran().unwrap().metrics[col])
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(best.row.ran().unwrap().metrics[col], top);
    assert_eq!(summary.counts().failed, 6);
}

#[test]
fn schema_1_is_the_default_and_others_are_refused() {
    let plain = study(STUDY);
    let versioned = study(&format!("schema = 1\n{STUDY}"));
    assert_eq!(plain, versioned);
    assert_same(
        &sweep::rows(&plain).unwrap(),
        &sweep::rows(&versioned).unwrap(),
    );
    for bad in ["schema = 2", "schema = \"1\"", "schema = 0"] {
        let text = format!("{bad}\n{STUDY}");
        let e = Study::from_table(parse_table(&text, "t.toml").unwrap(), Path::new("."), &[])
            .unwrap_err();
        assert!(e.is_input());
        let msg = e.to_string();
        assert!(
            msg.starts_with("schema: ") && msg.contains("reads schema 1"),
            "{msg}"
        );
    }
    let dir = fresh_dir("rows-schema");
    let file = dir.join("future.toml");
    std::fs::write(&file, format!("schema = 2\nnew_key = 3\n{STUDY}")).unwrap();
    let (code, _, err) = dicycle(&["sweep", file.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("schema") && err.contains("reads schema 1"),
        "{err}"
    );
    // --set reaches the schema too.
    std::fs::write(&file, STUDY).unwrap();
    let (code, _, err) = dicycle(&["sweep", file.to_str().unwrap(), "--set", "schema=9"]);
    assert_eq!(code, 2, "{err}");
}
