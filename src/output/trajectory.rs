//! `trajectory.csv`: the sampled run, one row per sample, each column with its unit.

use crate::model::Channel;
use crate::sim::channels::{DRIVE_COLUMNS, wheel_columns};
use crate::sim::{Run, Sample};

/// The header of `trajectory.csv`: time, each state channel with its unit, the
/// drive's command, with a hub drive its torque, current and power, and on the spatial
/// model each wheel's torque, speed, load and needed friction.
pub fn trajectory_header(channels: &[Channel], hub: Option<&str>, wheels: bool) -> String {
    let mut h = String::from("t [s]");
    for c in channels {
        h.push_str(&format!(",{} [{}]", c.name, c.unit));
    }
    match hub {
        None => h.push_str(",force [N]"),
        Some(unit) => {
            h.push_str(&format!(",command [{unit}]"));
            for c in drive_columns(unit) {
                h.push_str(&format!(",{} [{}]", c.name, c.unit));
            }
        }
    }
    if wheels {
        for c in wheel_columns(hub == Some("V")) {
            h.push_str(&format!(",{} [{}]", c.name, c.unit));
        }
    }
    h
}

/// The drive's columns for a command in `unit`: the state of charge only on a battery.
fn drive_columns(unit: &str) -> impl Iterator<Item = &'static crate::sim::channels::DriveColumn> {
    let battery = unit == "V";
    DRIVE_COLUMNS
        .iter()
        .filter(move |c| battery || c.name != "state_of_charge")
}

/// The sampled trajectory written by `simulate --out`.
pub fn trajectory_csv(run: &Run, samples: &[Sample]) -> String {
    let mut s = Vec::with_capacity(64 * samples.len() + 80);
    write_trajectory(&mut s, run, samples).expect("writing to memory");
    String::from_utf8(s).expect("ASCII")
}

/// What a trajectory's columns are: the hub drive's command unit, and whether it has
/// wheel columns.
fn layout(run: &Run, samples: &[Sample]) -> (Option<&'static str>, bool) {
    let hub = run.drive.map(|d| d.command_unit);
    (hub, samples.first().is_some_and(|s| s.wheels.is_some()))
}

/// One sample's values, in the order of [`trajectory_header`], appended to `row`.
fn sample_values(p: &Sample, hub: Option<&str>, row: &mut Vec<f64>) {
    row.push(p.t);
    row.extend(p.y.iter().copied());
    row.push(p.force);
    if let Some(d) = p.drive {
        row.extend(drive_columns(hub.unwrap_or("")).map(|c| (c.value)(&d)));
    }
    if let Some(ws) = p.wheels {
        row.extend(wheel_columns(hub == Some("V")).map(|c| (c.value)(&ws)));
    }
}

/// [`trajectory_csv`], streamed to `w` row by row.
pub fn write_trajectory(
    w: &mut impl std::io::Write,
    run: &Run,
    samples: &[Sample],
) -> std::io::Result<()> {
    let (hub, wheels) = layout(run, samples);
    writeln!(w, "{}", trajectory_header(run.channels, hub, wheels))?;
    let mut row = Vec::new();
    for p in samples {
        row.clear();
        sample_values(p, hub, &mut row);
        let mut sep = "";
        for v in &row {
            write!(w, "{sep}{v}")?;
            sep = ",";
        }
        writeln!(w)?;
    }
    Ok(())
}

/// One column of a trajectory, in memory: its name and unit as trajectory.csv heads it
/// (`theta [rad]`) and every sample's value.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryColumn {
    pub name: String,
    pub unit: String,
    pub values: Vec<f64>,
}

/// The trajectory as columns: the same names, units and numbers as
/// [`trajectory_csv`] (for the Python package's arrays).
pub fn trajectory_columns(run: &Run, samples: &[Sample]) -> Vec<TrajectoryColumn> {
    let (hub, wheels) = layout(run, samples);
    let header = trajectory_header(run.channels, hub, wheels);
    let mut cols: Vec<TrajectoryColumn> = header
        .split(',')
        .map(|h| {
            let (name, unit) = h.split_once(" [").unwrap_or((h, "]"));
            TrajectoryColumn {
                name: name.into(),
                unit: unit.trim_end_matches(']').into(),
                values: Vec::with_capacity(samples.len()),
            }
        })
        .collect();
    let mut row = Vec::with_capacity(cols.len());
    for p in samples {
        row.clear();
        sample_values(p, hub, &mut row);
        cols.iter_mut()
            .zip(&row)
            .for_each(|(c, &v)| c.values.push(v));
    }
    cols
}
