//! What the Python package asks of `app` beyond the CLI: an ensemble of runs without a
//! study file, a sweep's rows in memory as columns, a trajectory as columns and a
//! scenario from TOML text. Each is checked against the path the CLI takes.

use dicycle::app::{self, Ensemble, Kind, OnError, ScenarioSpec, Simulate, TableColumn};
use dicycle::output;
use dicycle::units::fmt_num;

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

fn run_end(sets: &[(&str, f64)]) -> dicycle::sim::Run {
    run_on(ScenarioSpec::new(), sets)
}

fn run_on(mut spec: ScenarioSpec, sets: &[(&str, f64)]) -> dicycle::sim::Run {
    for (k, v) in sets {
        spec = spec.set(k, &v.to_string());
    }
    app::simulate(Simulate::new(spec.resolve().unwrap()))
        .unwrap()
        .run
}

#[test]
fn each_row_is_the_run_simulate_gives() {
    let outcomes = strings(&["end.x", "max_speed.v", "end.t"]);
    let values = [82.0, 70.0, 90.0, 95.0, 60.0, 50.0];
    // The nonlinear model, and the multibody one with a part's field as a key.
    let cases = [
        (ScenarioSpec::new(), ["input.force", "vehicle.user_mass"]),
        (
            ScenarioSpec::new().set("model", "multibody"),
            ["input.force", "parts.wheel1.mass"],
        ),
    ];
    for (spec, keys) in cases {
        let base = spec.resolve().unwrap();
        let key_names = strings(&keys);
        let out = app::ensemble(&Ensemble {
            scenario: &base,
            keys: &key_names,
            values: &values,
            outcomes: &outcomes,
            on_error: OnError::Raise,
        })
        .unwrap();
        assert_eq!(out.len(), 9);
        for (row, got) in values.chunks(2).zip(out.chunks(3)) {
            let run = run_on(spec.clone(), &[(keys[0], row[0]), (keys[1], row[1])]);
            assert_eq!(got, [run.end.x, run.max_speed.v, run.end.t], "{keys:?}");
        }
    }
}

#[test]
fn a_bad_row_names_its_row_key_and_range_or_gives_nan() {
    let base = ScenarioSpec::new().resolve().unwrap();
    let keys = strings(&["vehicle.user_mass"]);
    let outcomes = strings(&["end.x"]);
    let values = [80.0, -5.0, 70.0, -6.0];
    let mut req = Ensemble {
        scenario: &base,
        keys: &keys,
        values: &values,
        outcomes: &outcomes,
        on_error: OnError::Raise,
    };
    let e = app::ensemble(&req).expect_err("a negative mass");
    assert_eq!(e.kind(), Kind::Input);
    assert_eq!(
        e.to_string(),
        "params row 1: vehicle.user_mass = -5: must be positive and finite (0 < value < inf)"
    );
    req.on_error = OnError::Nan;
    let out = app::ensemble(&req).unwrap();
    assert_eq!(out[0], run_end(&[("vehicle.user_mass", 80.0)]).end.x);
    assert!(out[1].is_nan() && out[3].is_nan());
    assert_eq!(out[2], run_end(&[("vehicle.user_mass", 70.0)]).end.x);
}

#[test]
fn a_solver_failure_is_a_failure_of_its_row() {
    let base = ScenarioSpec::new().resolve().unwrap();
    let keys = strings(&["initial.xdot"]);
    let outcomes = strings(&["end.x"]);
    let e = app::ensemble(&Ensemble {
        scenario: &base,
        keys: &keys,
        values: &[0.0, 1e300],
        outcomes: &outcomes,
        on_error: OnError::Raise,
    })
    .expect_err("the state overflows");
    assert_eq!(e.kind(), Kind::Failure);
    assert!(e.to_string().starts_with("params row 1: "), "{e}");
}

#[test]
fn unknown_keys_outputs_and_ragged_rows_are_bad_input() {
    let base = ScenarioSpec::new().resolve().unwrap();
    let run = |keys: &[&str], values: &[f64], outcomes: &[&str]| {
        app::ensemble(&Ensemble {
            scenario: &base,
            keys: &strings(keys),
            values,
            outcomes: &strings(outcomes),
            on_error: OnError::Nan,
        })
        .expect_err("bad input")
    };
    let e = run(&["input.forc"], &[1.0], &["end.x"]);
    assert!(
        e.to_string()
            .starts_with("input.forc: unknown parameter; a study can vary model, ")
    );
    let e = run(&["input.force"], &[1.0], &["end.y"]);
    assert!(
        e.to_string()
            .starts_with("outcomes: unknown output \"end.y\"; outputs are ")
    );
    let e = run(&["input.force", "input.beta"], &[1.0, 2.0, 3.0], &["end.x"]);
    assert_eq!(
        e.to_string(),
        "params: 3 values do not make rows of 2 (one value per key)"
    );
    let e = run(&[], &[], &["end.x"]);
    assert_eq!(e.kind(), Kind::Input);
}

#[test]
fn the_variants_table_is_variants_csv_by_column() {
    let study = app::bundled_study("studies/table4.toml").unwrap();
    let dir = crate::common::fresh_dir("ensemble-table");
    let swept = app::sweep(app::Sweep {
        study: &study,
        out: Some(dir.clone()),
        resume: false,
        progress: None,
        keep_rows: true,
        shard: None,
        parquet: false,
    })
    .unwrap();
    let table = app::variants_table(&swept.summary.rounds[0]);
    let mut csv = csv::Reader::from_path(dir.join("variants.csv")).unwrap();
    let header: Vec<String> = csv.headers().unwrap().iter().map(String::from).collect();
    let names: Vec<&String> = table.iter().map(|(n, _)| n).collect();
    assert_eq!(names, header.iter().collect::<Vec<_>>());
    let records: Vec<csv::StringRecord> = csv.records().map(Result::unwrap).collect();
    assert_eq!(records.len(), 141);
    for (j, (_, col)) in table.iter().enumerate() {
        for (i, rec) in records.iter().enumerate() {
            let text = match col {
                TableColumn::Num(v) if v[i].is_nan() => String::new(),
                TableColumn::Num(v) => fmt_num(v[i]),
                TableColumn::Bool(v) => v[i].to_string(),
                TableColumn::Text(v) => v[i].clone(),
            };
            assert_eq!(text, rec[j], "row {i}, column {}", header[j]);
        }
    }
}

#[test]
fn trajectory_columns_are_trajectory_csv_by_column() {
    for sets in [
        vec![("input.force", "82")],
        vec![("drive.kind", "motor"), ("control.kind", "lqr")],
        vec![("model", "spatial"), ("drive.kind", "torque")],
    ] {
        let mut spec = ScenarioSpec::new();
        for (k, v) in &sets {
            spec = spec.set(k, v);
        }
        let sim = app::simulate(Simulate::new(spec.resolve().unwrap()).sampled(true)).unwrap();
        let samples = sim.samples.as_deref().unwrap();
        let csv = output::trajectory_csv(&sim.run, samples);
        let cols = output::trajectory_columns(&sim.run, samples);
        let mut lines = csv.lines();
        let header: Vec<String> = cols
            .iter()
            .map(|c| format!("{} [{}]", c.name, c.unit))
            .collect();
        assert_eq!(lines.next().unwrap(), header.join(","), "{sets:?}");
        for (i, line) in lines.enumerate() {
            let row: Vec<String> = cols.iter().map(|c| c.values[i].to_string()).collect();
            assert_eq!(line, row.join(","), "{sets:?} sample {i}");
        }
        assert_eq!(cols[0].values.len(), samples.len());
    }
}

#[test]
fn a_scenario_text_resolves_as_its_file_does() {
    let path = "scenarios/fig08-simulink-82N.toml";
    let text = std::fs::read_to_string(path).unwrap();
    let from_file = ScenarioSpec::new().file(path).set("input.force", "80");
    let from_text = ScenarioSpec::new().text(text).set("input.force", "80");
    assert_eq!(from_file.resolve().unwrap(), from_text.resolve().unwrap());
    // Without a file or text the control use cases start from the controlled cruise.
    assert!(!ScenarioSpec::new().has_source());
    let e = ScenarioSpec::new()
        .text("input = [")
        .resolve()
        .expect_err("bad TOML");
    assert_eq!(e.kind(), Kind::Input);
    assert!(e.to_string().starts_with("scenario"), "{e}");
}
