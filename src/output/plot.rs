//! Plots of runs, drawn with plotters into SVG. Text is laid out with the embedded
//! DejaVu Sans (`assets/fonts/`, Bitstream Vera licence), so no system font is needed.
//! Everything drawn comes from the same samples and run that the CSV and JSON hold.

use crate::control::SPEED_LIMIT;
use crate::sim::{EndReason, Run, Sample};
use plotters::prelude::*;
use std::sync::OnceLock;

const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

fn font_ready() -> Result<(), String> {
    static READY: OnceLock<Result<(), String>> = OnceLock::new();
    READY
        .get_or_init(|| {
            plotters::style::register_font(FAMILY, FontStyle::Normal, FONT)
                .map_err(|_| "the embedded font is not a valid TrueType file".to_string())
        })
        .clone()
}

/// One stacked panel: a label with its units and the value per sample.
struct Panel<'a> {
    label: &'a str,
    value: fn(&Sample) -> f64,
    /// Horizontal reference lines (value, caption).
    lines: Vec<(f64, String)>,
}

const SIZE: (u32, u32) = (900, 860);

/// The seed's scope view (Fig. 7–11) as SVG text: see [`draw_trajectory`].
pub fn trajectory_svg(title: &str, samples: &[Sample], run: &Run) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        draw_trajectory(root, title, samples, run)?;
    }
    Ok(svg)
}

/// The same plot as a PNG file.
pub fn trajectory_png(
    path: &std::path::Path,
    title: &str,
    samples: &[Sample],
    run: &Run,
) -> Result<(), String> {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    draw_trajectory(root, title, samples, run)
}

/// x, θ and ẋ against time on stacked panels, each labelled with its units, with the
/// fall event marked and the 20 km/h limit on the speed panel.
fn draw_trajectory<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    samples: &[Sample],
    run: &Run,
) -> Result<(), String> {
    font_ready()?;
    let limit = format!("20 km/h = {:.4} m/s", SPEED_LIMIT);
    let panels = [
        Panel {
            label: "x [m]",
            value: |s| s.y[0],
            lines: vec![],
        },
        Panel {
            label: "θ [rad]",
            value: |s| s.y[2],
            lines: vec![],
        },
        Panel {
            label: "ẋ [m/s]",
            value: |s| s.y[1],
            lines: vec![(SPEED_LIMIT, limit.clone()), (-SPEED_LIMIT, String::new())],
        },
    ];
    let t_end = samples.last().map_or(1.0, |s| s.t).max(1e-9);
    {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("plot: {e}");
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, (FAMILY, 15).into_font()).map_err(err)?;
        let areas = root.split_evenly((panels.len(), 1));
        let fell = matches!(
            run.end.reason,
            EndReason::FellForward | EndReason::FellBackward
        );
        for (i, (area, p)) in areas.iter().zip(&panels).enumerate() {
            let values: Vec<(f64, f64)> = samples.iter().map(|s| (s.t, (p.value)(s))).collect();
            let (mut lo, mut hi) = values
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &(_, v)| {
                    (a.min(v), b.max(v))
                });
            // The +20 km/h line always; the −20 km/h one when the run goes backward.
            let lines: Vec<&(f64, String)> = p
                .lines
                .iter()
                .filter(|(v, _)| *v > 0.0 || lo < 0.0)
                .collect();
            for (v, _) in &lines {
                lo = lo.min(*v);
                hi = hi.max(*v);
            }
            let pad = ((hi - lo) * 0.08).max(1e-9);
            let (lo, hi) = (lo - pad, hi + pad);
            let last = i + 1 == panels.len();
            let mut chart = ChartBuilder::on(area)
                .margin(8)
                .x_label_area_size(if last { 40 } else { 18 })
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..t_end, lo..hi)
                .map_err(err)?;
            let mut mesh = chart.configure_mesh();
            mesh.y_desc(p.label)
                .label_style((FAMILY, 13))
                .axis_desc_style((FAMILY, 15));
            if last {
                mesh.x_desc("t [s]");
            }
            mesh.draw().map_err(err)?;
            chart
                .draw_series(LineSeries::new(values, BLUE.stroke_width(2)))
                .map_err(err)?
                .label(p.label);
            for (v, caption) in lines {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(0.0, *v), (t_end, *v)],
                        6,
                        4,
                        RED.stroke_width(1),
                    ))
                    .map_err(err)?;
                if !caption.is_empty() {
                    chart
                        .draw_series(std::iter::once(Text::new(
                            caption.clone(),
                            (0.01 * t_end, *v),
                            (FAMILY, 12).into_font().color(&RED),
                        )))
                        .map_err(err)?;
                }
            }
            if fell {
                let t = run.end.t;
                chart
                    .draw_series(DashedLineSeries::new(
                        [(t, lo), (t, hi)],
                        4,
                        4,
                        BLACK.stroke_width(1),
                    ))
                    .map_err(err)?;
                if i == 0 {
                    chart
                        .draw_series(std::iter::once(Text::new(
                            format!("{} at t = {:.4} s", run.end.reason.name(), t),
                            (0.55 * t_end.min(t), hi - 0.5 * pad),
                            (FAMILY, 13).into_font(),
                        )))
                        .map_err(err)?;
                }
            }
        }
        root.present().map_err(err)?;
    }
    Ok(())
}
