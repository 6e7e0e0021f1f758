//! `variants.parquet` beside `variants.csv` (`sweep --parquet`, feature `parquet`): the
//! same columns, typed, with each column's unit in its field metadata and the study's
//! hash and units in the file's. Written under a temporary name and renamed when the
//! round is complete, so a kill never leaves a torn file; on `--resume` it is rebuilt
//! from the rows the CSV's checksums prove, then carried on.
//!
//! ```text
//! rows (a chunk) ─▶ RecordBatch (Float64 | Utf8 | Boolean columns) ─▶ ArrowWriter ─▶ .tmp ─rename─▶ .parquet
//! ```

use super::Study;
use super::row::{Columns, Outcome, Row, RowSink};
use super::sweep::{SweepError, column_units, study_hash};
use arrow_array::{ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use std::collections::HashMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Rows per row group: a few chunks, so that memory stays flat on a million rows.
const ROW_GROUP: usize = 65_536;

pub struct ParquetSink {
    cols: Columns,
    schema: Arc<Schema>,
    writer: Option<ArrowWriter<File>>,
    path: PathBuf,
    tmp: PathBuf,
}

fn io(path: &Path, e: impl std::fmt::Display) -> SweepError {
    SweepError::Io(format!("{}: {e}", path.display()))
}

/// The Parquet file beside a round's CSV.
pub fn parquet_path(csv: &Path) -> PathBuf {
    csv.with_extension("parquet")
}

fn schema(study: &Study, cols: &Columns) -> Schema {
    let units = column_units(study);
    let field = |name: &str, ty: DataType, nullable: bool| {
        let mut f = Field::new(name, ty, nullable);
        if let Some(u) = units.get(name).and_then(|u| u.as_str()) {
            f = f.with_metadata(HashMap::from([("unit".to_string(), u.to_string())]));
        }
        f
    };
    let mut fields: Vec<Field> = (cols.axes.iter())
        .map(|(k, model)| match model {
            true => field(k, DataType::Utf8, false),
            false => field(k, DataType::Float64, false),
        })
        .collect();
    fields.push(field("end.reason", DataType::Utf8, false));
    for m in &cols.metrics {
        // Null where the variant did not run (the CSV's empty cell).
        fields.push(field(m.path(), DataType::Float64, true));
    }
    fields.push(field("feasible", DataType::Boolean, false));
    if cols.classify {
        fields.push(field("class", DataType::Utf8, false));
    }
    fields.push(field("error", DataType::Utf8, false));
    let meta = HashMap::from([
        (
            "dicycle.units".to_string(),
            serde_json::Value::Object(units).to_string(),
        ),
        ("dicycle.study_hash".to_string(), study_hash(study)),
        ("dicycle.version".to_string(), crate::VERSION.to_string()),
    ]);
    Schema::new(fields).with_metadata(meta)
}

impl ParquetSink {
    /// A new file for the rows of `study`'s round at `path` (written as `path.tmp`).
    pub fn create(path: &Path, study: &Study) -> Result<ParquetSink, SweepError> {
        let cols = Columns::of(study);
        let schema = Arc::new(schema(study, &cols));
        let tmp = path.with_extension("parquet.tmp");
        let file = crate::files::create_file(&tmp).map_err(SweepError::Io)?;
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_max_row_group_row_count(Some(ROW_GROUP))
            .build();
        let writer =
            ArrowWriter::try_new(file, schema.clone(), Some(props)).map_err(|e| io(&tmp, e))?;
        Ok(ParquetSink {
            cols,
            schema,
            writer: Some(writer),
            path: path.to_path_buf(),
            tmp,
        })
    }

    fn batch(&self, rows: &[Row]) -> Result<RecordBatch, SweepError> {
        let text = |f: &dyn Fn(&Row) -> String| -> ArrayRef {
            Arc::new(StringArray::from_iter_values(rows.iter().map(f)))
        };
        let mut arrays: Vec<ArrayRef> = vec![];
        for (a, (_, model)) in self.cols.axes.iter().enumerate() {
            arrays.push(match model {
                true => text(&|r| r.values[a].text()),
                false => Arc::new(Float64Array::from_iter_values(
                    rows.iter().map(|r| r.values[a].num().unwrap_or(f64::NAN)),
                )),
            });
        }
        arrays.push(text(&|r| r.ran().map_or("", |x| x.reason.name()).into()));
        for i in 0..self.cols.metrics.len() {
            let v = rows.iter().map(|r| r.ran().map(|x| x.metrics[i]));
            arrays.push(Arc::new(Float64Array::from_iter(v)));
        }
        let feasible = rows.iter().map(|r| Some(r.feasible()));
        arrays.push(Arc::new(BooleanArray::from_iter(feasible)));
        if self.cols.classify {
            arrays.push(text(&|r| {
                r.ran()
                    .and_then(|x| x.class)
                    .map_or("", |c| c.name())
                    .into()
            }));
        }
        arrays.push(text(&|r| match &r.outcome {
            Outcome::Failed(e) => e.clone(),
            Outcome::Ran(_) => String::new(),
        }));
        RecordBatch::try_new(self.schema.clone(), arrays).map_err(|e| io(&self.tmp, e))
    }
}

impl RowSink for ParquetSink {
    fn put(&mut self, rows: &[Row]) -> Result<(), SweepError> {
        let batch = self.batch(rows)?;
        let w = self.writer.as_mut().expect("open until finish");
        w.write(&batch).map_err(|e| io(&self.tmp, e))
    }

    fn finish(&mut self) -> Result<(), SweepError> {
        if let Some(w) = self.writer.take() {
            w.close().map_err(|e| io(&self.tmp, e))?;
            std::fs::rename(&self.tmp, &self.path).map_err(|e| io(&self.path, e))?;
        }
        Ok(())
    }
}
