//! The running totals of a round: counts, the best feasible variant, and the indicator
//! changes between neighbours that the Table 4 bisection starts from. Fed the rows in
//! order, by the sweep as it runs, by `--resume` from the CSV, and by `merge` from the
//! shards' CSVs, so that all three give the same summary.

use super::Study;
use super::classify::Indicator;
use super::row::{Columns, Row, RowSink};
use super::select::Metric;
use super::sweep::{Best, Counts, Round, SweepError};

/// Running totals over the rows in order; rebuilt from the CSV on resume.
pub(super) struct Tally<'a> {
    pub study: &'a Study,
    pub cols: &'a Columns,
    pub objective_col: Option<usize>,
    pub counts: Counts,
    pub best: Option<Best>,
    pub prev: Option<Row>,
    pub transitions: Vec<(f64, f64, Indicator)>,
}

impl Tally<'_> {
    fn indicator(&self, row: &Row, ind: Indicator) -> Option<bool> {
        let ran = row.ran()?;
        let metric = |m| self.cols.metric(m).map(|i| ran.metrics[i]);
        match ind {
            Indicator::StartXddot => metric(Metric::StartXddot).map(|v| v > 0.0),
            Indicator::EndX => metric(Metric::EndX).map(|v| v >= 0.0),
            Indicator::FallDirection => Some(ran.reason == crate::sim::EndReason::FellBackward),
        }
    }

    pub fn add(&mut self, row: &Row) {
        self.counts.variants += 1;
        if row.ran().is_none() {
            self.counts.failed += 1;
        }
        if let Some(ran) = row.ran().filter(|r| r.feasible) {
            self.counts.feasible += 1;
            if let (Some(obj), Some(col)) = (self.study.objective, self.objective_col) {
                let score = obj.score(ran.metrics[col]);
                if self.best.as_ref().is_none_or(|b| score > b.score) {
                    self.best = Some(Best {
                        score,
                        index: row.index,
                        row: row.clone(),
                    });
                }
            }
        }
        if self.study.classify.is_some_and(|c| c.boundaries) {
            if let Some(prev) = &self.prev {
                for ind in Indicator::ALL {
                    if let (Some(a), Some(b)) =
                        (self.indicator(prev, ind), self.indicator(row, ind))
                        && a != b
                    {
                        let at = |r: &Row| r.values[0].num().unwrap_or(f64::NAN);
                        self.transitions.push((at(prev), at(row), ind));
                    }
                }
            }
            self.prev = Some(row.clone());
        }
    }
}

impl RowSink for Tally<'_> {
    fn put(&mut self, rows: &[Row]) -> Result<(), SweepError> {
        rows.iter().for_each(|r| self.add(r));
        Ok(())
    }
}

impl<'a> Tally<'a> {
    pub fn new(study: &'a Study, cols: &'a Columns) -> Tally<'a> {
        Tally {
            study,
            cols,
            objective_col: study.objective.and_then(|o| cols.metric(o.metric)),
            counts: Counts::default(),
            best: None,
            prev: None,
            transitions: vec![],
        }
    }
}

impl Tally<'_> {
    /// The round these rows made, written to `file`.
    pub fn into_round(self, file: Option<std::path::PathBuf>, rows: Vec<Row>) -> Round {
        Round {
            study: self.study.clone(),
            file,
            counts: self.counts,
            best: self.best,
            transitions: self.transitions,
            rows,
        }
    }
}
