//! "The real transporter", continued: the seed's own studies on the recommended chassis
//! (the S1 fall, Table 5's optimum), the steepest hill the hub motors hold, and what the
//! motors and pack must be. Every number is read back from a file this run wrote.

use super::sources::{Json, table, text};
use super::{Cell, Table, bundled, run_sweep};
use crate::app;
use crate::error::Error;
use crate::output;
use crate::scenario::Scenario;
use std::path::Path;

const RECOMMENDED: &str = "models/recommended-transporter.toml";
const CLIMB: &str = "scenarios/slope-climb.toml";
const SPEEDS: [(f64, &str); 2] = [(1.5, "1.5 m/s"), (20.0 / 3.6, "20 km/h")];

fn write_json(out: &Path, file: &str, v: &serde_json::Value) -> Result<Json, Error> {
    output::files::write_file(&out.join(file), format!("{v:#}\n").as_bytes())
        .map_err(Error::failure)?;
    Json::load(out, file)
}

fn on_recommended(s: Scenario) -> Result<Scenario, Error> {
    let model = bundled::MODELS
        .iter()
        .find(|b| b.path == RECOMMENDED)
        .expect("bundled");
    s.with_components_text(model.path, model.text)
}

/// The SimulationX optimum's run (S1) on one tree: its summary.json.
fn s1(out: &Path, name: &str, recommended: bool) -> Result<Json, Error> {
    let sets: Vec<_> = [
        ("model", "multibody"),
        ("initial.theta", "0.24"),
        ("input.beta", "0.01"),
        ("input.force", "294.4"),
        ("stop.rule", "handlebar"),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    let s = Scenario::resolve(None, &sets)?.into_scenario();
    let s = if recommended { on_recommended(s)? } else { s };
    let sim = app::simulate(app::Simulate::new(s.validated()?))?;
    let json = output::run_json(&sim.scenario, &sim.run);
    write_json(out, &format!("real-transporter/s1-{name}.json"), &json)
}

/// The S1 fall and Table 5 (iteration 1) on both trees.
fn seed_studies(out: &Path) -> Result<Table, Error> {
    let runs = [s1(out, "seed", false)?, s1(out, "recommended", true)?];
    // The seed tree's grid is the Table 5 section's; the recommended one's is run here.
    let grids = [
        Json::load(out, "table5-iteration1/summary.json")?,
        run_sweep(out, "studies/table5-recommended.toml")?.1,
    ];
    let mut rows = Vec::new();
    type Pick = fn(&Json) -> Result<Cell, Error>;
    let lines: [(&str, Pick); 4] = [
        ("S1 (θ0 = 0.24, β = 0.01, F = 294.4 N): end", |j| {
            j.text("/end/reason")
        }),
        ("S1: t at the end [s]", |j| j.num("/end/t", 5)),
        ("S1: distance [m]", |j| j.num("/end/x", 5)),
        ("S1: max |ẋ| [m/s]", |j| j.num("/max_speed/v", 4)),
    ];
    for (what, pick) in lines {
        rows.push(vec![text(what), pick(&runs[0])?, pick(&runs[1])?]);
    }
    for (what, pointer, digits) in [
        ("Table 5 it. 1: best distance [m]", "/best/end.x", 5),
        ("Table 5 it. 1: its θ0 [rad]", "/best/initial.theta", 2),
        ("Table 5 it. 1: its F [N]", "/best/input.force", 1),
        ("Table 5 it. 1: its max |ẋ| [m/s]", "/best/max_speed.v", 4),
        (
            "Table 5 it. 1: feasible variants (≤ 20 km/h)",
            "/counts/feasible",
            0,
        ),
    ] {
        rows.push(vec![
            text(what),
            grids[0].num(pointer, digits)?,
            grids[1].num(pointer, digits)?,
        ]);
    }
    Ok(table(
        "The seed's own studies on both trees (model = multibody, handlebar rule)",
        &[
            "",
            "seed (models/seed-transporter.toml)",
            "recommended (models/recommended-transporter.toml)",
        ],
        rows,
    ))
}

/// `dicycle control climb` on one chassis, written as JSON.
fn climb(out: &Path, name: &str, sets: &[(&str, &str)], recommended: bool) -> Result<Json, Error> {
    let sets = [&[("drive.kind", "motor")][..], sets].concat();
    let mut s = app::bundled_scenario_with(CLIMB, &sets)?;
    if recommended {
        s = on_recommended(s.into_scenario())?.validated()?;
    }
    let rows = app::climb(&s, &SPEEDS.map(|s| s.0))?;
    write_json(
        out,
        &format!("real-transporter/climb-{name}.json"),
        &output::control::climb_json(&rows),
    )
}

fn climb_table(out: &Path) -> Result<Table, Error> {
    let chassis = [
        ("seed", "seed, 15 A", &[][..], false),
        ("recommended", "recommended, 15 A", &[][..], true),
        (
            "seed-30A",
            "seed, 30 A",
            &[("drive.motor.current_limit", "30")][..],
            false,
        ),
    ];
    let mut rows = Vec::new();
    for (name, what, sets, rec) in chassis {
        let j = climb(out, name, sets, rec)?;
        for (i, (_, speed)) in SPEEDS.iter().enumerate() {
            let at = |f: &str| format!("/climb/{i}/{f}");
            rows.push(vec![
                text(what),
                text(speed),
                j.num(&at("steepest"), 5)?,
                j.text(&at("limit"))?,
                j.num(&at("at_steepest/torque"), 4)?,
                j.num(&at("at_steepest/current"), 3)?,
                j.num(&at("at_steepest/battery_power"), 1)?,
                j.num(&at("at_steepest/pitch"), 5)?,
                j.num(&at("bus_voltage"), 4)?,
                j.num(&at("slip"), 4)?,
            ]);
        }
    }
    Ok(table(
        "The steepest hill the hub motors hold at a steady speed with the seed's rider (docs/motor.md, \"Climbing\"); each bound alone beside it",
        &[
            "chassis, current limit",
            "speed",
            "steepest [rad]",
            "limited by",
            "torque per wheel [N·m]",
            "current [A]",
            "battery [W]",
            "pitch there [rad]",
            "bus voltage bound [rad]",
            "grip bound (μ = 0.9) [rad]",
        ],
        rows,
    ))
}

fn motor_tables(out: &Path) -> Result<Vec<Table>, Error> {
    let ride = app::bundled_scenario("scenarios/motor-ride.toml")?;
    let sizing = app::size_motor(&ride)?;
    let m = write_json(
        out,
        "real-transporter/motor-size.json",
        &output::control::motor_sizing_json(&sizing),
    )?;
    let sizing = table(
        "The smallest current limit with which the controlled motor ride (scenarios/motor-ride.toml) survives its push",
        &[
            "current limit per motor [A]",
            "to [A]",
            "wheel torque there [N·m]",
            "energy drawn [Wh]",
        ],
        vec![vec![
            m.num("/motor_sizing/current_limit", 3)?,
            m.num("/motor_sizing/tolerance", 3)?,
            m.num("/motor_sizing/peak_torque", 3)?,
            m.num("/motor_sizing/energy", 4)?,
        ]],
    );
    let s = Scenario::resolve(
        None,
        &[
            ("model", "spatial"),
            ("drive.kind", "motor"),
            ("ground.rolling_resistance", "0.012"),
            ("air.drag_area", "0.6"),
        ]
        .map(|(k, v)| (k.to_string(), v.to_string())),
    )?;
    let speeds = [5.0, 10.0, 15.0, 20.0].map(|k| k / 3.6);
    let rows = app::range(&s, &speeds)?;
    let r = write_json(
        out,
        "real-transporter/range.json",
        &output::control::range_json(&rows),
    )?;
    let mut cells = Vec::new();
    for (i, kmh) in ["5", "10", "15", "20"].iter().enumerate() {
        let at = |f: &str| format!("/range/{i}/{f}");
        cells.push(vec![
            text(&format!("{kmh} km/h")),
            r.num(&at("torque"), 4)?,
            r.num(&at("current"), 3)?,
            r.num(&at("battery_power"), 2)?,
            r.num(&at("energy_per_km"), 2)?,
            r.num(&at("range_full"), 1)?,
        ]);
    }
    let range = table(
        "Range on a full 561.6 Wh pack at steady speeds (seed vehicle, C_rr = 0.012, C_d A = 0.6 m²)",
        &[
            "speed",
            "torque per wheel [N·m]",
            "current [A]",
            "battery [W]",
            "energy [Wh/km]",
            "range [km]",
        ],
        cells,
    );
    Ok(vec![sizing, range])
}

/// The tables, and the commands that reproduce them.
pub(super) fn sizing(out: &Path) -> Result<(Vec<Table>, Vec<String>), Error> {
    super::subdir(out, "real-transporter")?;
    let mut tables = vec![seed_studies(out)?, climb_table(out)?];
    tables.extend(motor_tables(out)?);
    let commands = vec![
        format!("dicycle simulate --model multibody --components {RECOMMENDED} --force 294.4 --beta 0.01 --theta0 0.24 --stop handlebar"),
        "dicycle sweep studies/table5-recommended.toml".into(),
        format!("dicycle control climb --scenario {CLIMB} --set drive.kind=motor --speed 1.5 --speed 20km/h"),
        format!("dicycle control climb --scenario {CLIMB} --set drive.kind=motor --set components={RECOMMENDED} --speed 1.5 --speed 20km/h"),
        "dicycle control motor-size --scenario scenarios/motor-ride.toml".into(),
        "dicycle control range --model spatial --set drive.kind=motor --set ground.rolling_resistance=0.012 --set air.drag_area=0.6".into(),
    ];
    Ok((tables, commands))
}
