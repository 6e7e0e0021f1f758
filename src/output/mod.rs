//! What a run looks like to the outside: JSON (stable field names, with units), CSV and
//! plain-text tables. Only this room and the CLI format; nothing here computes physics.

use crate::scenario::Scenario;
use crate::sim::{ClosedLoop, Run};
use serde_json::{Value, json};
use std::fmt::Write as _;

pub mod animate;
pub mod control;
pub mod fmu;
pub mod linearize;
pub use linearize::{linearize_json, linearize_table};
mod trajectory;
pub use crate::files::{self, prepare_out_dir};
pub mod multibody;
pub mod owned;
pub mod plot;
pub mod simulation;
pub mod spatial;

pub use crate::units::fmt_num;
pub use trajectory::{
    TrajectoryColumn, trajectory_columns, trajectory_csv, trajectory_header, write_trajectory,
};

/// A one-line description of what a run simulates, for plot and player titles.
pub fn run_title(scenario: &Scenario) -> String {
    let spatial = scenario.model == crate::model::ModelKind::Spatial;
    let drive = match scenario.control.kind {
        crate::scenario::ControlKind::Lqr if spatial => {
            "LQR on both wheel torques to the rider's lean and steer".to_string()
        }
        crate::scenario::ControlKind::None if spatial => {
            let t = |f: &Option<crate::input::Force>| {
                f.as_ref()
                    .map_or("none".into(), |f| f.describe().replace(" N", " N*m"))
            };
            match scenario.drive.kind {
                crate::scenario::DriveKind::Torque => format!(
                    "torque {}, left {}, right {}",
                    t(&scenario.input.torque),
                    t(&scenario.input.torque_left),
                    t(&scenario.input.torque_right)
                ),
                _ => format!("F: {}", scenario.input.force.describe()),
            }
        }
        crate::scenario::ControlKind::Lqr => format!(
            "LQR controller to {} m/s",
            plot::num(scenario.control.target_speed, 5)
        ),
        crate::scenario::ControlKind::None => {
            format!("F: {}", scenario.input.force.describe())
        }
    };
    // A digital controller names its rate and delay (docs/control.md).
    let drive = match scenario.sampling() {
        Some(d) => format!(
            "{drive}, sampled at {} Hz, delay {} s",
            plot::num(d.rate, 5),
            plot::num(d.delay, 5)
        ),
        None => drive,
    };
    format!(
        "{} model, {drive}, beta = {:.4} rad, theta0 = {:.4} rad, stop rule {}",
        scenario.model.name(),
        scenario.input.beta,
        scenario.initial.theta,
        scenario.stop.rule.name()
    )
}

/// Units of every numeric field of [`run_json`] for a run without a hub drive, by JSON
/// path: the run channels'.
pub fn run_units() -> Vec<(&'static str, &'static str)> {
    crate::sim::channels::units(false, false).collect()
}

fn units_map(pairs: &[(&str, &str)]) -> Value {
    Value::Object(
        pairs
            .iter()
            .map(|(k, u)| (k.to_string(), Value::String(u.to_string())))
            .collect(),
    )
}

/// `end` of [`run_json`]: the reason, the time and every state channel by name.
fn end_json(run: &Run) -> Value {
    let e = &run.end;
    let mut m = serde_json::Map::new();
    m.insert("reason".into(), e.reason.name().into());
    m.insert("t".into(), e.t.into());
    for (c, v) in run.channels.iter().zip(e.state.iter()) {
        m.insert(c.name.into(), (*v).into());
    }
    Value::Object(m)
}

/// [`run_units`], with the end state's entries taken from the plant's channels.
fn run_units_map(run: &Run) -> Value {
    let mut m = serde_json::Map::new();
    let ride = run.closed_loop.is_some_and(|c| c.ride.is_some());
    for (k, u) in crate::sim::channels::units(run.drive.is_some(), ride) {
        if k.starts_with("end.") && k != "end.t" {
            continue;
        }
        m.insert(k.to_string(), Value::String(u.to_string()));
        if k == "end.t" {
            for c in run.channels {
                m.insert(format!("end.{}", c.name), c.unit.into());
            }
        }
    }
    // With a hub drive the controller commands a torque or a voltage.
    if let Some(d) = &run.drive
        && m.contains_key("closed_loop.max_force")
    {
        m.insert("closed_loop.max_force".into(), d.command_unit.into());
    }
    Value::Object(m)
}

/// `drive` of [`run_json`] for a hub drive (none for the seed's thrust): its channels.
fn drive_json(run: &Run) -> Option<Value> {
    run.drive.map(|_| {
        let fields = crate::sim::channels::hub_channels().map(|c| {
            let name = c.name.strip_prefix("drive.").unwrap_or(c.name);
            (name.to_string(), c.json(run))
        });
        Value::Object(fields.collect())
    })
}

/// The `simulate --format json` object.
pub fn run_json(scenario: &Scenario, run: &Run) -> Value {
    let mut v = json!({
        "model": scenario.model.name(),
        "start": { "xddot": run.start.xddot, "thetaddot": run.start.thetaddot },
        "end": end_json(run),
        "max_speed": { "v": run.max_speed.v, "t": run.max_speed.t },
        "stats": {
            "rhs_evals": run.stats.rhs_evals,
            "steps": run.stats.steps,
            "rejected": run.stats.rejected,
            "method": scenario.solver.method.resolve(scenario.solver.rtol).name(),
        },
        "closed_loop": run.closed_loop,
        "units": run_units_map(run),
        "scenario": scenario.to_json(),
        "version": crate::VERSION,
    });
    if let (Some(o), Some(d)) = (v.as_object_mut(), drive_json(run)) {
        // Last, and only for a hub drive: the seed's outputs stay as they were.
        o.insert("drive".into(), d);
    }
    v
}

/// Column names of [`run_csv`], the same names as the JSON paths: `model` and the run
/// channels marked `csv`.
pub fn run_csv_header() -> String {
    let mut h = String::from("model");
    for c in crate::sim::channels::csv_columns() {
        h.push(',');
        h.push_str(c.name);
    }
    h
}

/// `simulate --format csv`: a header and one row.
pub fn run_csv(scenario: &Scenario, run: &Run) -> String {
    let mut row = scenario.model.name().to_string();
    for c in crate::sim::channels::csv_columns() {
        row.push(',');
        row.push_str(&c.text(run));
    }
    format!("{}\n{row}\n", run_csv_header())
}

/// `simulate --format table`: for people.
pub fn run_table(scenario: &Scenario, run: &Run) -> String {
    let e = &run.end;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "dicycle {}: {} model, stop rule {}, beta = {:.6} rad ({:.4} deg)",
        crate::VERSION,
        scenario.model.name(),
        scenario.stop.rule.name(),
        scenario.input.beta,
        scenario.input.beta.to_degrees()
    );
    let _ = writeln!(s, "  end          {} at t = {:.9} s", e.reason.name(), e.t);
    let _ = writeln!(s, "  x            {:.9} m", e.x);
    let _ = writeln!(s, "  xdot         {:.9} m/s", e.xdot);
    let _ = writeln!(
        s,
        "  theta        {:.9} rad ({:.4} deg)",
        e.theta,
        e.theta.to_degrees()
    );
    let _ = writeln!(s, "  thetadot     {:.9} rad/s", e.thetadot);
    // The plant's further channels (the spatial model's ground position and yaw).
    for (c, v) in run.channels.iter().zip(e.state.iter()).skip(4) {
        let _ = writeln!(s, "  {:<12} {v:.9} {}", c.name, c.unit);
    }
    let _ = writeln!(
        s,
        "  max speed    {:.9} m/s ({:.4} km/h) at t = {:.9} s",
        run.max_speed.v,
        run.max_speed.v * 3.6,
        run.max_speed.t
    );
    match run.closed_loop {
        Some(c @ ClosedLoop { ride: Some(r), .. }) => {
            let _ = writeln!(
                s,
                "  controller   stayed up: {}, max |tau| {:.3} N*m left, {:.3} N*m right, max |theta - theta*| {:.6} rad, saturated {:.6} s, max |v*yawdot| {:.6} m/s^2, governed to {:.6} m/s and {:.6} m/s^2, max pushback {:.6} rad",
                c.stayed_up,
                r.max_torque_left,
                r.max_torque_right,
                c.max_lean,
                c.saturated_time,
                r.max_lateral,
                c.governed_speed,
                r.governed_lateral,
                r.max_pushback
            );
        }
        Some(c) => {
            let _ = writeln!(
                s,
                "  controller   stayed up: {}, max |F| {:.3} N, max |theta+beta| {:.6} rad, saturated {:.6} s, governed target {:.6} m/s",
                c.stayed_up,
                c.max_force.unwrap_or(f64::NAN),
                c.max_lean,
                c.saturated_time,
                c.governed_speed
            );
        }
        None => {}
    }
    let _ = writeln!(
        s,
        "  solver       {} rhs evaluations, {} steps, {} rejected",
        run.stats.rhs_evals, run.stats.steps, run.stats.rejected
    );
    s
}

/// `sweep --format table`: counts, the best variant, boundaries and notes; numbers to six
/// significant digits (boundaries to ten) with the units of `units` (column → unit).
pub fn sweep_table(
    name: &str,
    summary: &Value,
    units: &serde_json::Map<String, Value>,
    elapsed: std::time::Duration,
) -> String {
    let mut s = String::new();
    let c = &summary["counts"];
    let title = if name.is_empty() {
        "study".to_string()
    } else {
        name.to_string()
    };
    let _ = writeln!(
        s,
        "{title}: {} variants, {} feasible, {} failed ({:.3} s)",
        c["variants"],
        c["feasible"],
        c["failed"],
        elapsed.as_secs_f64()
    );
    let feasible = c["feasible"].as_u64().unwrap_or(0) > 0;
    let best = |b: &Value| match (b.is_null(), feasible) {
        // Without an objective nothing is "best"; feasibility still counts.
        (true, true) => "none: the study has no objective".to_string(),
        _ => compact(b, units),
    };
    if let Some(rounds) = summary["rounds"].as_array().filter(|r| r.len() > 1) {
        for (i, r) in rounds.iter().enumerate() {
            let label = if i == 0 {
                "grid".to_string()
            } else {
                format!("refine {i}")
            };
            let _ = writeln!(
                s,
                "  {label:<9} {} variants, best {}",
                r["counts"]["variants"],
                best(&r["best"])
            );
        }
    }
    let _ = writeln!(s, "best      {}", best(&summary["best"]));
    for b in summary["boundaries"].as_array().into_iter().flatten() {
        let key = b["key"].as_str().unwrap_or("");
        let unit = units.get(key).and_then(Value::as_str).unwrap_or("");
        let seed = b["seed"]
            .as_f64()
            .map_or(String::new(), |v| format!(" (seed: {v} {unit})"));
        let what = match b["indicator"].as_str().unwrap_or("") {
            "start_xddot" => "ẍ(0+) changes sign",
            "end_x" => "x at the fall changes sign",
            "fall_direction" => "the fall turns backward",
            other => other,
        };
        let at = b["at"].as_f64().map_or("?".into(), |v| plot::num(v, 10));
        let _ = writeln!(s, "boundary  {key} = {at} {unit} where {what}{seed}");
    }
    for n in summary["notes"].as_array().into_iter().flatten() {
        let _ = writeln!(s, "note      {}", n.as_str().unwrap_or(""));
    }
    s
}

/// A variant as `key=value unit` pairs, numbers to six significant digits.
fn compact(v: &Value, units: &serde_json::Map<String, Value>) -> String {
    match v.as_object() {
        None => "none feasible".into(),
        Some(o) => o
            .iter()
            .filter(|(k, v)| !(k.as_str() == "error" && v.as_str() == Some("")))
            .map(
                |(k, v)| match (v.as_f64(), units.get(k).and_then(Value::as_str)) {
                    (Some(x), Some(u)) if !u.is_empty() && u != "1" => {
                        format!("{k}={} {u}", plot::num(x, 6))
                    }
                    (Some(x), _) => format!("{k}={}", plot::num(x, 6)),
                    _ => format!(
                        "{k}={}",
                        v.as_str().map_or_else(|| v.to_string(), String::from)
                    ),
                },
            )
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// `optimize --format table`; `objective` is the objective's output and its unit.
pub fn optimize_table(
    name: &str,
    v: &Value,
    units: &serde_json::Map<String, Value>,
    objective: (&str, &str),
) -> String {
    let mut s = String::new();
    let title = if name.is_empty() { "study" } else { name };
    let _ = writeln!(
        s,
        "{title}: pattern search, {} evaluations, converged: {}",
        v["evaluations"], v["converged"]
    );
    let _ = writeln!(s, "grid best {}", compact(&v["grid_best"], units));
    let _ = writeln!(s, "optimum   {}", compact(&v["best"], units));
    let gain = v["improvement"]
        .as_f64()
        .map_or("?".into(), |g| plot::num(g, 6));
    let _ = writeln!(
        s,
        "gain      {gain} {} in {} over the grid best",
        objective.1, objective.0
    );
    for c in v["active_constraints"].as_array().into_iter().flatten() {
        let _ = writeln!(s, "active    {}", c.as_str().unwrap_or(""));
    }
    for n in v["notes"].as_array().into_iter().flatten() {
        let _ = writeln!(s, "note      {}", n.as_str().unwrap_or(""));
    }
    s
}

/// Checks that `--<flag> FILE` can be written: not a directory, in a directory that exists.
pub fn check_out_file(flag: &str, path: &std::path::Path) -> Result<(), String> {
    if path.is_dir() {
        return Err(format!(
            "--{flag} {}: is a directory; give a file name such as run.html",
            path.display()
        ));
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => std::path::Path::new("."),
    };
    if !parent.is_dir() {
        return Err(format!(
            "--{flag} {}: the directory {} does not exist",
            path.display(),
            parent.display()
        ));
    }
    Ok(())
}

/// `sweep --format json` and its summary.json: the summary with every column's unit.
pub fn sweep_json(swept: &crate::app::Swept) -> Value {
    let mut json = swept.summary.to_json();
    json["units"] = swept.units.clone().into();
    json
}

/// `optimize --format json`: the optimum with every field's unit.
pub fn optimize_json(study: &crate::study::Study, opt: &crate::app::Optimized) -> Value {
    let mut json = opt.optimum.to_json(study);
    json["units"] = opt.units.clone().into();
    json
}
