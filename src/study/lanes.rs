//! A sweep's variants solved in SIMD lanes where they allow it (`sim::solve_lanes`:
//! the analytic nonlinear model under a thrust alone), the rest one by one; the rows
//! are the same either way, bit for bit.
//!
//! `variants ─(par over blocks of BLOCK)─▶ lane-ready? ─yes─▶ solve_lanes ─┐
//!                                                   └─no──▶ Setup::run ───┴▶ rows in order`

use super::Study;
use super::axis::AxisValue;
use super::row::Row;
use super::select::Metric;
use super::sweep::Planner;
use crate::ode::LaneWork;
use crate::sim::{Lanes, Run, Setup, solve_lanes};
use rayon::prelude::*;
use std::ops::Range;

/// Variants per lane batch: enough to keep the lanes busy past the short solves, few
/// enough that a chunk still spreads over every thread.
const BLOCK: usize = 32;

/// The rows of variants `ks`, in order, and the lanes' work.
pub(super) fn rows(
    study: &Study,
    metrics: &[Metric],
    ks: Range<u64>,
    plan: &Planner<'_>,
    lanes: Lanes,
) -> (Vec<Row>, LaneWork) {
    let width = match lanes {
        Lanes::Scalar => {
            let rows = ks
                .into_par_iter()
                .map(|k| super::sweep::evaluate_planned(study, metrics, k, plan))
                .collect();
            return (rows, LaneWork::default());
        }
        Lanes::Auto => Lanes::auto_width(),
        Lanes::Width(w) => w,
    };
    let ks: Vec<u64> = ks.collect();
    let blocks: Vec<(Vec<Row>, LaneWork)> = ks
        .par_chunks(BLOCK)
        .map(|block| block_rows(study, metrics, block, plan, width))
        .collect();
    let mut work = LaneWork::default();
    let mut rows = Vec::with_capacity(ks.len());
    for (r, w) in blocks {
        rows.extend(r);
        work.lane_steps += w.lane_steps;
        work.idle += w.idle;
    }
    (rows, work)
}

fn block_rows(
    study: &Study,
    metrics: &[Metric],
    block: &[u64],
    plan: &Planner<'_>,
    width: usize,
) -> (Vec<Row>, LaneWork) {
    let prepared: Vec<_> = block
        .iter()
        .map(|&k| (k, variant_setup(study, k, plan)))
        .collect();
    let ready: Vec<_> = prepared
        .iter()
        .filter_map(|(_, (_, s))| s.as_ref().ok().filter(|s| s.lane_ready()))
        .collect();
    let (runs, work) = solve_lanes(&ready, width);
    let mut runs = runs.into_iter();
    let rows = prepared
        .into_iter()
        .map(|(k, (values, setup))| {
            let result = setup.and_then(|s| {
                let run = if s.lane_ready() {
                    runs.next().expect("one run per lane-ready setup")
                } else {
                    s.run()
                };
                run.map_err(|e| e.to_string())
            });
            row_of(study, metrics, k, values, result)
        })
        .collect();
    (rows, work)
}

/// Variant `k`'s axis values and setup (or why it has none).
pub(super) fn variant_setup(
    study: &Study,
    k: u64,
    plan: &Planner<'_>,
) -> (Vec<AxisValue>, Result<Setup, String>) {
    let mut idx = vec![0; study.axes.len()];
    study.indices(k, &mut idx);
    let values = study
        .axes
        .iter()
        .zip(&idx)
        .map(|(a, &i)| a.value(i))
        .collect();
    let setup = study
        .variant_at(&idx)
        .map_err(|e| e.to_string())
        .and_then(|s| plan(&s).map_err(|e| e.to_string()));
    (values, setup)
}

/// Variant `k`'s row from its run.
pub(super) fn row_of(
    study: &Study,
    metrics: &[Metric],
    k: u64,
    values: Vec<AxisValue>,
    result: Result<Run, String>,
) -> Row {
    match result {
        Ok(run) => Row::of_run(study, metrics, k, values, &run),
        Err(e) => Row::failed(k, values, &e),
    }
}

/// The lanes' work on every variant of `study` (how many lane-steps ran idle), as the
/// sweep batches them.
pub fn lane_work(study: &Study, lanes: Lanes) -> LaneWork {
    let metrics = study.metric_columns();
    let plan = |s: &crate::scenario::ValidScenario| s.setup();
    rows(study, &metrics, 0..study.count(), &plan, lanes).1
}
