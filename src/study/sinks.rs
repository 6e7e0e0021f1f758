//! The sweep's optional sinks: a cancel flag read after each block, and the Parquet
//! file beside variants.csv (feature `parquet`).

use super::Study;
use super::row::{Row, RowSink};
use super::sweep::SweepError;
use std::path::Path;

/// Stops the sweep after a block once its flag is set: the last sink of a round, so
/// the block's rows are in the file first.
pub(super) struct CancelSink<'a>(pub(super) &'a std::sync::atomic::AtomicBool);

impl RowSink for CancelSink<'_> {
    fn put(&mut self, _rows: &[Row]) -> Result<(), SweepError> {
        match self.0.load(std::sync::atomic::Ordering::Relaxed) {
            true => Err(SweepError::Cancelled),
            false => Ok(()),
        }
    }
}

/// The Parquet sink beside `csv`, when asked for.
pub(super) fn parquet_sink(
    study: &Study,
    csv: Option<&Path>,
    on: bool,
) -> Result<Option<Box<dyn RowSink>>, SweepError> {
    let Some(csv) = csv.filter(|_| on) else {
        return Ok(None);
    };
    #[cfg(feature = "parquet")]
    {
        let path = super::parquet::parquet_path(csv);
        Ok(Some(Box::new(super::parquet::ParquetSink::create(
            &path, study,
        )?)))
    }
    #[cfg(not(feature = "parquet"))]
    {
        let _ = (study, csv);
        Err(no_parquet())
    }
}

pub(super) fn no_parquet() -> SweepError {
    SweepError::Input(
        "--parquet: this dicycle was built without Parquet; build it with cargo build --release --features parquet".into(),
    )
}
