//! `dicycle report`: every bundled seed scenario and study ([`crate::bundled`]), run as
//! the files pin them, into one directory: each run's files (`summary.json`,
//! `trajectory.csv`, `variants.csv`, figures) in its own folder, and `index.html` that
//! shows them beside the seed's numbers. Every number in a table is read from the JSON or
//! CSV written in the same run, and names that source (`data-src`), so the page cannot
//! disagree with the files.
//!
//! (bundled files) -> (runs, sweeps, optimum) -> (`DIR/<id>/*`) -> (sections) -> index.html

pub mod figures;
pub mod html;

mod real;
mod runs;
mod sizing;
mod sources;
mod studies;

use crate::app;
use crate::bundled;
use crate::error::Error;
use crate::output::{self, animate};
use crate::scenario::Scenario;
use crate::study::Study;
use sources::{Csv, Json};
use std::path::Path;

/// One table cell. A `Num` shows a value read from `src`: `FILE#/json/pointer` for JSON,
/// `FILE#ROW/COLUMN` for a CSV (ROW counts data rows from 0).
#[derive(Debug, Clone)]
pub enum Cell {
    Text(String),
    Num {
        text: String,
        src: String,
    },
    /// A number or words quoted from the seed.
    Seed(String),
    /// Prose with numbers in it: each number a `Num`, naming its source as a table's do.
    Words(Vec<Cell>),
}

#[derive(Debug, Clone)]
pub struct Table {
    pub caption: String,
    pub head: Vec<String>,
    pub rows: Vec<Vec<Cell>>,
}

#[derive(Debug, Clone)]
pub struct Figure {
    /// Relative to the report directory.
    pub file: String,
    pub caption: String,
}

#[derive(Debug, Clone, Default)]
pub struct Section {
    pub id: String,
    pub title: String,
    pub intro: String,
    /// Which model, parameters and stop rule produced it.
    pub setup: String,
    /// The commands that reproduce it, from the repository root.
    pub commands: Vec<String>,
    pub figures: Vec<Figure>,
    pub tables: Vec<Table>,
    /// An embedded player ([`animate::player_fragment`]).
    pub player: Option<String>,
    /// Why dicycle's numbers differ from the seed's.
    pub notes: Vec<String>,
}

/// The report's steps, for progress lines, in the order they run: Table 4 first, because
/// the Simulink section's prose cites its boundaries. The page keeps the seed's order.
pub const STEPS: &[&str] = &[
    "Table 4 classes",
    "Simulink runs, Fig. 7-10",
    "SimulationX initial run, Fig. 11",
    "Table 5, iteration 1 (Fig. 12)",
    "Table 5, iteration 2 (Fig. 13)",
    "Optimiser beyond the grid",
    "Effect of beta, Fig. 14",
    "Simulink against SimulationX, Fig. 15-16",
    "Controlled rides (Sec. 5.2)",
    "The real transporter (spatial model)",
];

/// The sections on the page, as [`STEPS`] indices: the seed's order.
const PAGE: [usize; 10] = [1, 0, 2, 3, 4, 5, 6, 7, 8, 9];

// PAGE is a permutation of the steps: no section is dropped or shown twice.
const _: () = {
    let mut seen = [false; 10];
    let mut i = 0;
    while i < PAGE.len() {
        assert!(PAGE[i] < STEPS.len() && !seen[PAGE[i]]);
        seen[PAGE[i]] = true;
        i += 1;
    }
};

/// Runs everything into `out` and writes `out/index.html`. `progress(step, title)` is
/// called before each step (0-based, of [`STEPS`]).
pub fn report(out: &Path, progress: &mut dyn FnMut(usize, &str)) -> Result<Vec<Section>, Error> {
    let _lock = output::owned::open_out_dir(out, None)?;
    type Step = fn(&Path) -> Result<Section, Error>;
    let steps: [Step; 10] = [
        studies::table4,
        runs::simulink_runs,
        runs::fig11,
        studies::table5_iteration1,
        studies::table5_iteration2,
        studies::optimum,
        studies::beta_effect,
        studies::comparison,
        runs::controlled,
        real::real_transporter,
    ];
    let mut done = Vec::with_capacity(steps.len());
    for (i, step) in steps.iter().enumerate() {
        progress(i, STEPS[i]);
        done.push(Some(step(out)?));
    }
    let sections: Vec<Section> = PAGE.iter().filter_map(|&i| done[i].take()).collect();
    let page = html::page(&sections);
    output::files::write_file(&out.join("index.html"), page.as_bytes()).map_err(Error::failure)?;
    Ok(sections)
}

// --- running the bundled files -----------------------------------------------------------

fn subdir(out: &Path, id: &str) -> Result<std::path::PathBuf, Error> {
    let dir = out.join(id);
    // A file or a link named like the folder is bad input, as for --out itself.
    output::files::sub_dir(&dir).map_err(Error::input)?;
    Ok(dir)
}

/// A bundled scenario, as `simulate --out DIR/<stem> --plot` runs it; returns the
/// scenario, its summary.json and, with `player`, the animation's fragment.
fn simulate(
    out: &Path,
    path: &str,
    player: bool,
) -> Result<(Scenario, Json, Option<String>), Error> {
    let s = app::bundled_scenario(path)?;
    let id = bundled::stem(path);
    let dir = subdir(out, id)?;
    let mut req = app::Simulate::new(s).sampled(true);
    req.name = Some(path.into());
    let sim = app::simulate(req)?;
    let (_, data) = output::simulation::write_simulation(&sim, Some(&dir), true, player)?;
    let fragment = data.map(|d| animate::player_fragment(&format!("run-{id}"), &d));
    let summary = Json::load(out, &format!("{id}/summary.json"))?;
    Ok((sim.scenario.into_scenario(), summary, fragment))
}

/// A bundled study, as `sweep --out DIR/<stem> --plot` runs it; returns its summary.json,
/// variants.csv and figures.
fn run_sweep(out: &Path, path: &str) -> Result<(Study, Json, Csv, Vec<String>), Error> {
    let st = app::bundled_study(path)?;
    let id = bundled::stem(path);
    let dir = subdir(out, id)?;
    let swept = app::sweep(app::Sweep {
        study: &st,
        out: Some(dir.clone()),
        resume: false,
        progress: None,
        keep_rows: false,
        shard: None,
        parquet: false,
    })?;
    let json = format!("{:#}\n", swept.summary.to_json());
    output::files::write_file(&dir.join("summary.json"), json.as_bytes())
        .map_err(Error::failure)?;
    let files = figures::sweep_figures(&st, &dir, &swept.summary.boundaries)?;
    let figs = files
        .into_iter()
        .filter(|f| f.ends_with(".svg"))
        .map(|f| format!("{id}/{f}"))
        .collect();
    Ok((
        st,
        Json::load(out, &format!("{id}/summary.json"))?,
        Csv::load(out, id)?,
        figs,
    ))
}

/// An angle as a person reads it: radians, and degrees where it is not round in radians.
fn angle(a: f64) -> String {
    let deg = a.to_degrees();
    if (deg - deg.round()).abs() < 1e-9 && deg.round() != 0.0 {
        format!("{:.6} rad ({}°)", a, deg.round())
    } else {
        format!("{} rad", output::fmt_num(a))
    }
}

fn describe(s: &Scenario) -> String {
    describe_varied(s, &[])
}

/// The base scenario in words; the keys in `varied` are said to vary.
fn describe_varied(s: &Scenario, varied: &[&str]) -> String {
    let or_varied = |key: &str, given: String| {
        if varied.contains(&key) {
            "varied".to_string()
        } else {
            given
        }
    };
    let mut d = format!(
        "{} model; F: {}; β = {}; θ0 = {}; stop rule {}; solver rtol {}, atol {}",
        or_varied("model", s.model.name().to_string()),
        or_varied("input.force", s.input.force.describe()),
        or_varied("input.beta", angle(s.input.beta)),
        or_varied("initial.theta", angle(s.initial.theta)),
        s.stop.rule.name(),
        output::fmt_num(s.solver.rtol),
        output::fmt_num(s.solver.atol),
    );
    if s.control.kind == crate::scenario::ControlKind::Lqr {
        d.push_str(&format!(
            "; LQR controller, target speed {} m/s",
            output::fmt_num(s.control.target_speed)
        ));
    }
    d
}

fn describe_study(st: &Study) -> String {
    let axes: Vec<String> = st
        .axes
        .iter()
        .map(|a| format!("{} ({} values)", a.key(), a.len()))
        .collect();
    let keys: Vec<&str> = st.axes.iter().map(|a| a.key()).collect();
    let mut d = format!(
        "{}; varied: {}",
        describe_varied(&st.base, &keys),
        axes.join(" × ")
    );
    if !st.constraints.is_empty() {
        let c: Vec<String> = st.constraints.iter().map(|c| c.text.clone()).collect();
        d.push_str(&format!("; constraints: {}", c.join(", ")));
    }
    d
}

fn figure(file: String, caption: &str) -> Figure {
    Figure {
        file,
        caption: caption.into(),
    }
}

fn sweep_command(path: &str) -> String {
    format!(
        "dicycle sweep {path} --out report/{} --plot",
        bundled::stem(path)
    )
}

fn simulate_command(path: &str) -> String {
    format!(
        "dicycle simulate --scenario {path} --out report/{} --plot",
        bundled::stem(path)
    )
}
