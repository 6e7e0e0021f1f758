//! Plots of runs, drawn with plotters into SVG. Text is laid out with the embedded
//! DejaVu Sans (`assets/fonts/`, Bitstream Vera licence), so no system font is needed.
//! Everything drawn comes from the same samples and run that the CSV and JSON hold.

use crate::control::SPEED_LIMIT;
use crate::sim::{EndReason, Run, Sample};
use plotters::prelude::*;
use std::path::Path;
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

/// One run on a trajectory plot.
pub struct Trace<'a> {
    /// The legend entry (a model's name); empty for a single run.
    pub label: String,
    pub samples: &'a [Sample],
    pub run: &'a Run,
}

const TRACE_COLORS: [RGBColor; 5] = [
    BLUE,
    RGBColor(0, 140, 0),
    RGBColor(210, 105, 0),
    RGBColor(150, 0, 150),
    RGBColor(0, 140, 160),
];

/// A drawing for any plotters backend, so that one drawing gives both files.
trait Figure {
    const SIZE: (u32, u32);
    fn draw<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String>;
}

/// Writes `DIR/<stem>.svg` and `DIR/<stem>.png` from one figure.
fn write_figure<F: Figure>(dir: &Path, stem: &str, fig: &F) -> Result<(), String> {
    let mut svg = String::new();
    fig.draw(SVGBackend::with_string(&mut svg, F::SIZE).into_drawing_area())?;
    let path = dir.join(format!("{stem}.svg"));
    std::fs::write(&path, &svg).map_err(|e| format!("{}: cannot write: {e}", path.display()))?;
    let path = dir.join(format!("{stem}.png"));
    fig.draw(BitMapBackend::new(&path, F::SIZE).into_drawing_area())
}

struct Traces<'a> {
    title: &'a str,
    traces: &'a [Trace<'a>],
}

impl Figure for Traces<'_> {
    const SIZE: (u32, u32) = (900, 860);
    fn draw<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String> {
        draw_traces(root, self.title, self.traces)
    }
}

/// `DIR/<stem>.svg` and `.png`: one run (the seed's scope view, Fig. 7–11) or several on
/// one set of panels (the Fig. 15–16 comparison). See [`draw_traces`].
pub fn write_traces(
    dir: &Path,
    stem: &str,
    title: &str,
    traces: &[Trace<'_>],
) -> Result<(), String> {
    write_figure(dir, stem, &Traces { title, traces })
}

/// x, θ and ẋ against time on stacked panels, each labelled with its units, with each
/// fall marked and the 20 km/h limit on the speed panel.
fn draw_traces<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    traces: &[Trace<'_>],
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
    let t_end = traces
        .iter()
        .filter_map(|t| t.samples.last())
        .map(|s| s.t)
        .fold(1e-9, f64::max);
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("plot: {e}");
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, (FAMILY, 15).into_font()).map_err(err)?;
    let areas = root.split_evenly((panels.len(), 1));
    for (i, (area, p)) in areas.iter().zip(&panels).enumerate() {
        let (mut lo, mut hi) = traces
            .iter()
            .flat_map(|t| t.samples.iter().map(|s| (p.value)(s)))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        // The +20 km/h line always; the −20 km/h one when a run goes backward.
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
        for (k, t) in traces.iter().enumerate() {
            let color = TRACE_COLORS[k % TRACE_COLORS.len()];
            let values: Vec<(f64, f64)> = t.samples.iter().map(|s| (s.t, (p.value)(s))).collect();
            let series = chart
                .draw_series(LineSeries::new(values, color.stroke_width(2)))
                .map_err(err)?;
            if !t.label.is_empty() {
                series.label(t.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            }
            if matches!(
                t.run.end.reason,
                EndReason::FellForward | EndReason::FellBackward
            ) {
                let tf = t.run.end.t;
                chart
                    .draw_series(DashedLineSeries::new(
                        [(tf, lo), (tf, hi)],
                        4,
                        4,
                        color.stroke_width(1),
                    ))
                    .map_err(err)?;
                if i == 0 {
                    let who = if t.label.is_empty() {
                        String::new()
                    } else {
                        format!("{}: ", t.label)
                    };
                    chart
                        .draw_series(std::iter::once(Text::new(
                            format!("{who}{} at t = {:.4} s", t.run.end.reason.name(), tf),
                            (0.3 * t_end, hi - (0.5 + 1.4 * k as f64) * pad),
                            (FAMILY, 13).into_font().color(&color),
                        )))
                        .map_err(err)?;
                }
            }
        }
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
        if traces.iter().any(|t| !t.label.is_empty()) && i == 1 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font((FAMILY, 13))
                .position(SeriesLabelPosition::UpperLeft)
                .draw()
                .map_err(err)?;
        }
    }
    root.present().map_err(err)?;
    Ok(())
}

/// The rows of a sweep's `variants.csv`, as the plots read them.
pub struct SweepRows<'a> {
    pub name: &'a str,
    pub header: &'a [String],
    pub rows: &'a [Vec<String>],
    /// Varied numeric keys, in study order (the last varies fastest).
    pub axes: &'a [String],
    /// The plotted output (the objective's, else `end.x`) and its units.
    pub metric: &'a str,
    pub unit: &'a str,
    /// Units of each axis.
    pub axis_units: &'a [String],
    /// Whether the objective maximises the output (the best point is its largest).
    pub maximize: bool,
}

impl SweepRows<'_> {
    fn col(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|c| c == name)
    }
}

struct SweepFigure<'a>(&'a SweepRows<'a>);
struct HeatFigure<'a>(&'a SweepRows<'a>);

impl Figure for SweepFigure<'_> {
    const SIZE: (u32, u32) = (900, 600);
    fn draw<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String> {
        draw_sweep(root, self.0)
    }
}

impl Figure for HeatFigure<'_> {
    const SIZE: (u32, u32) = (900, 700);
    fn draw<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String> {
        draw_heat(root, self.0)
    }
}

/// Distance (or the objective) against the fastest-varying key (seed Fig. 12–14), one
/// series per value of the slower key; infeasible variants hollow, the best labelled.
/// Two keys also get a heat map. Returns the files written.
pub fn write_sweep(dir: &Path, s: &SweepRows<'_>) -> Result<Vec<String>, String> {
    font_ready()?;
    write_figure(dir, "sweep", &SweepFigure(s))?;
    let mut written = vec!["sweep.svg".to_string(), "sweep.png".to_string()];
    if s.axes.len() == 2 {
        write_figure(dir, "heatmap", &HeatFigure(s))?;
        written.extend(["heatmap.svg".to_string(), "heatmap.png".to_string()]);
    }
    Ok(written)
}

struct Point {
    x: f64,
    series: f64,
    value: f64,
    feasible: bool,
}

fn points(s: &SweepRows<'_>) -> Result<Vec<Point>, String> {
    let x_key = s
        .axes
        .last()
        .ok_or("a sweep plot needs a varied numeric key")?;
    let xc = s.col(x_key).ok_or("no column for the varied key")?;
    let sc = (s.axes.len() >= 2)
        .then(|| s.col(&s.axes[s.axes.len() - 2]))
        .flatten();
    let vc = s.col(s.metric).ok_or("no column for the plotted output")?;
    let fc = s.col("feasible").ok_or("no feasible column")?;
    Ok(s.rows
        .iter()
        .filter_map(|r| {
            Some(Point {
                x: r[xc].parse().ok()?,
                series: sc.map_or(Some(0.0), |c| r[c].parse().ok())?,
                value: r[vc].parse().ok()?,
                feasible: r[fc] == "true",
            })
        })
        .collect())
}

fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

fn draw_sweep<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    s: &SweepRows<'_>,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("plot: {e}");
    let pts = points(s)?;
    let x_key = s.axes.last().expect("checked in points");
    let (x0, x1) = range(pts.iter().map(|p| p.x));
    let (y0, y1) = range(pts.iter().map(|p| p.value));
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(s.name, (FAMILY, 16))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(format!(
            "{x_key} [{}]",
            s.axis_units.last().map_or("", |u| u)
        ))
        .y_desc(format!("{} [{}]", s.metric, s.unit))
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 14))
        .draw()
        .map_err(err)?;
    let mut series: Vec<f64> = pts.iter().map(|p| p.series).collect();
    series.sort_by(f64::total_cmp);
    series.dedup();
    for (k, sv) in series.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        let line: Vec<(f64, f64)> = pts
            .iter()
            .filter(|p| p.series == *sv)
            .map(|p| (p.x, p.value))
            .collect();
        chart
            .draw_series(LineSeries::new(line, color.stroke_width(1)))
            .map_err(err)?;
        chart
            .draw_series(pts.iter().filter(|p| p.series == *sv).map(|p| {
                let style = if p.feasible {
                    color.filled()
                } else {
                    RED.stroke_width(1)
                };
                Circle::new((p.x, p.value), 3, style)
            }))
            .map_err(err)?;
    }
    let sign = if s.maximize { 1.0 } else { -1.0 };
    if let Some(best) = pts
        .iter()
        .filter(|p| p.feasible)
        .max_by(|a, b| (sign * a.value).total_cmp(&(sign * b.value)))
    {
        chart
            .draw_series([Circle::new((best.x, best.value), 7, BLACK.stroke_width(2))])
            .map_err(err)?;
        let slow = (s.axes.len() >= 2)
            .then(|| format!(", {} = {}", s.axes[s.axes.len() - 2], best.series));
        chart
            .draw_series(std::iter::once(Text::new(
                format!(
                    "best feasible: {} = {:.4} {} at {} = {}{}",
                    s.metric,
                    best.value,
                    s.unit,
                    x_key,
                    best.x,
                    slow.unwrap_or_default()
                ),
                (x0 + 0.02 * (x1 - x0), y1 - 0.04 * (y1 - y0)),
                (FAMILY, 13).into_font(),
            )))
            .map_err(err)?;
    }
    chart
        .draw_series(std::iter::once(Text::new(
            "filled: feasible, red ring: infeasible",
            (x0 + 0.02 * (x1 - x0), y1 - 0.09 * (y1 - y0)),
            (FAMILY, 12).into_font().color(&RED),
        )))
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// The 2-parameter grid as a heat map of the plotted output; infeasible cells grey.
fn draw_heat<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    s: &SweepRows<'_>,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("plot: {e}");
    let pts = points(s)?;
    let mut xs: Vec<f64> = pts.iter().map(|p| p.x).collect();
    let mut ys: Vec<f64> = pts.iter().map(|p| p.series).collect();
    for v in [&mut xs, &mut ys] {
        v.sort_by(f64::total_cmp);
        v.dedup();
    }
    let half = |v: &[f64]| {
        if v.len() > 1 {
            0.5 * (v[1] - v[0])
        } else {
            0.5
        }
    };
    let (hx, hy) = (half(&xs), half(&ys));
    let (x0, x1) = (xs[0] - hx, xs[xs.len() - 1] + hx);
    let (y0, y1) = (ys[0] - hy, ys[ys.len() - 1] + hy);
    let (v0, v1) = pts
        .iter()
        .filter(|p| p.feasible)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.value), b.max(p.value))
        });
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{}: {} [{}], grey = infeasible", s.name, s.metric, s.unit),
            (FAMILY, 16),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let n = s.axes.len();
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(format!("{} [{}]", s.axes[n - 1], s.axis_units[n - 1]))
        .y_desc(format!("{} [{}]", s.axes[n - 2], s.axis_units[n - 2]))
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 14))
        .draw()
        .map_err(err)?;
    chart
        .draw_series(pts.iter().map(|p| {
            let color = if p.feasible && v1 > v0 {
                let u = ((p.value - v0) / (v1 - v0)).clamp(0.0, 1.0);
                // dark blue → yellow
                RGBColor(
                    (30.0 + 225.0 * u) as u8,
                    (30.0 + 190.0 * u) as u8,
                    (120.0 * (1.0 - u)) as u8,
                )
            } else if p.feasible {
                RGBColor(30, 30, 120)
            } else {
                RGBColor(200, 200, 200)
            };
            Rectangle::new(
                [(p.x - hx, p.series - hy), (p.x + hx, p.series + hy)],
                color.filled(),
            )
        }))
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(Text::new(
            format!("dark {v0:.3} {} … yellow {v1:.3} {}", s.unit, s.unit),
            (x0 + 0.02 * (x1 - x0), y1 - 0.05 * (y1 - y0)),
            (FAMILY, 13).into_font().color(&WHITE),
        )))
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}
