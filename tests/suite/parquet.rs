//! `sweep --parquet` (feature `parquet`): variants.parquet read back with the parquet
//! crate's own reader holds what variants.csv holds, cell by cell, with the units in
//! the schema; after a resume it is whole again.

use crate::common::dicycle;
#[cfg(feature = "parquet")]
use arrow_array::{Array, BooleanArray, Float64Array, RecordBatch, StringArray};
#[cfg(feature = "parquet")]
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
#[cfg(feature = "parquet")]
use std::path::Path;
use std::path::PathBuf;

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dicycle-parquet-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn study_file(name: &str) -> String {
    format!("{}/studies/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[cfg(feature = "parquet")]
/// Every cell of the Parquet file as the CSV writes it (nulls as empty cells).
fn parquet_as_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>, serde_json::Value) {
    let file = std::fs::File::open(path).unwrap();
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
    let schema = builder.schema().clone();
    let names: Vec<String> = schema.fields().iter().map(|f| f.name().clone()).collect();
    let mut units = serde_json::Map::new();
    for f in schema.fields() {
        if let Some(u) = f.metadata().get("unit") {
            units.insert(f.name().clone(), u.clone().into());
        }
    }
    let file_units: serde_json::Value =
        serde_json::from_str(&schema.metadata()["dicycle.units"]).unwrap();
    assert_eq!(serde_json::Value::Object(units), file_units);
    let mut rows = vec![];
    for batch in builder.build().unwrap() {
        let batch: RecordBatch = batch.unwrap();
        for r in 0..batch.num_rows() {
            let cell = |c: usize| -> String {
                let col = batch.column(c);
                if col.is_null(r) {
                    return String::new();
                }
                if let Some(a) = col.as_any().downcast_ref::<Float64Array>() {
                    return dicycle::units::fmt_num(a.value(r));
                }
                if let Some(a) = col.as_any().downcast_ref::<BooleanArray>() {
                    return a.value(r).to_string();
                }
                let a = col.as_any().downcast_ref::<StringArray>().unwrap();
                a.value(r).to_string()
            };
            rows.push((0..batch.num_columns()).map(cell).collect());
        }
    }
    (names, rows, file_units)
}

#[cfg(feature = "parquet")]
fn csv_cells(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut rdr = csv::Reader::from_path(path).unwrap();
    let header = rdr.headers().unwrap().iter().map(String::from).collect();
    let rows = rdr
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

#[cfg(feature = "parquet")]
fn same_as_csv(dir: &Path) {
    let (names, rows, units) = parquet_as_csv(&dir.join("variants.parquet"));
    let (header, csv_rows) = csv_cells(&dir.join("variants.csv"));
    assert_eq!(names, header);
    assert_eq!(rows.len(), csv_rows.len());
    for (i, (p, c)) in rows.iter().zip(&csv_rows).enumerate() {
        assert_eq!(p, c, "row {i}");
    }
    let study: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("study.json")).unwrap()).unwrap();
    assert_eq!(units, study["units"]);
}

#[cfg(feature = "parquet")]
/// Table 4 (a model-free numeric axis, classes) and the model comparison (a model axis).
#[test]
fn parquet_holds_the_csv_cells_and_units() {
    for name in ["table4.toml", "comparison.toml", "table5-iteration1.toml"] {
        let dir = tmpdir(name);
        let (code, _, err) = dicycle(&[
            "sweep",
            &study_file(name),
            "--out",
            dir.to_str().unwrap(),
            "--parquet",
        ]);
        assert_eq!(code, 0, "{err}");
        same_as_csv(&dir);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[cfg(feature = "parquet")]
/// A failed variant: null outputs, its message in `error`.
#[test]
fn parquet_keeps_failed_variants() {
    let dir = tmpdir("failed");
    let study = dir.join("s.toml");
    // A force of 1e300 N fails the step size control (tests/suite/sweep.rs).
    std::fs::write(
        &study,
        "objective = \"maximize end.x\"\n[vary]\n\"input.force\" = [82, 1e300, 90]\n",
    )
    .unwrap();
    let out = dir.join("out");
    let (code, _, err) = dicycle(&[
        "sweep",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--parquet",
    ]);
    assert_eq!(code, 0, "{err}");
    let (_, rows) = csv_cells(&out.join("variants.csv"));
    assert!(
        rows.iter().any(|r| !r.last().unwrap().is_empty()),
        "no variant failed"
    );
    same_as_csv(&out);
    let _ = std::fs::remove_dir_all(&dir);
}

#[cfg(feature = "parquet")]
/// A sweep cut short (the CSV cut inside a block, no Parquet file yet) resumes into a
/// whole Parquet file.
#[test]
fn parquet_resumes() {
    let dir = tmpdir("resume");
    let d = dir.to_str().unwrap();
    let study = study_file("table5-iteration2.toml");
    let args = |resume: bool| {
        let mut a = vec![
            "sweep",
            &study,
            "--out",
            d,
            "--parquet",
            "--set",
            "vary.input.force=290:300:0.001",
        ];
        if resume {
            a.push("--resume");
        }
        dicycle(&a)
    };
    assert_eq!(args(false).0, 0);
    let csv = dir.join("variants.csv");
    let len = std::fs::metadata(&csv).unwrap().len();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&csv)
        .unwrap()
        .set_len(len * 2 / 3)
        .unwrap();
    std::fs::remove_file(dir.join("variants.parquet")).unwrap();
    let (code, _, err) = args(true);
    assert_eq!(code, 0, "{err}");
    same_as_csv(&dir);
    let (_, rows) = csv_cells(&csv);
    assert_eq!(rows.len(), 10_001);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The Parquet file goes beside the CSV in --out DIR.
#[test]
fn parquet_needs_out() {
    let (code, _, err) = dicycle(&["sweep", &study_file("table4.toml"), "--parquet"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--out"), "{err}");
}

/// A build without the feature refuses the flag as bad input and says how to get it.
#[cfg(not(feature = "parquet"))]
#[test]
fn parquet_needs_the_feature() {
    let dir = tmpdir("nofeature");
    let (code, _, err) = dicycle(&[
        "sweep",
        &study_file("table4.toml"),
        "--out",
        dir.to_str().unwrap(),
        "--parquet",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--features parquet"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
