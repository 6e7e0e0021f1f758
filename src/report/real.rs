//! "The real transporter": the spatial model (issue 13) on the bundled rides, and the
//! seed's recommended chassis (Sec. 5.1) against its own, each number read from a file
//! this run wrote.

use super::sources::{Json, table, text};
use super::{Section, bundled, figure, simulate, simulate_command, subdir};
use crate::app;
use crate::error::Error;
use crate::output;
use crate::scenario::Scenario;
use std::path::Path;

const RIDES: [(&str, &str); 5] = [
    (
        "scenarios/turn-circle.toml",
        "a steady circle at 3 m/s and 0.5 rad/s",
    ),
    ("scenarios/figure-eight.toml", "a circle each way"),
    ("scenarios/spin-in-place.toml", "1.5 rad/s on the spot"),
    ("scenarios/slope-climb.toml", "1.5 m/s up a 6° slope"),
    ("scenarios/slalom.toml", "±0.3 rad of handlebar every 2.5 s"),
];

const RECOMMENDED: &str = "models/recommended-transporter.toml";

/// Writes `DIR/real-transporter/<name>.json`, the spatial linearisation of one chassis.
fn linearised(out: &Path, name: &str, scenario: Scenario) -> Result<Json, Error> {
    let valid = scenario.validated()?;
    let (p, l) = app::linearize_spatial(&valid)?;
    let mut v = output::spatial::linearize_json(&p, &l);
    v["params"] = serde_json::to_value(p).expect("plain data");
    let file = format!("real-transporter/{name}.json");
    output::files::write_file(&out.join(&file), format!("{v:#}\n").as_bytes())
        .map_err(Error::failure)?;
    Json::load(out, &file)
}

fn chassis(out: &Path) -> Result<super::Table, Error> {
    subdir(out, "real-transporter")?;
    let mut base = Scenario::default();
    base.model = crate::model::ModelKind::Spatial;
    let model = bundled::MODELS
        .iter()
        .find(|b| b.path == RECOMMENDED)
        .expect("bundled");
    let seed = linearised(out, "seed", base.clone())?;
    let rec = linearised(
        out,
        "recommended",
        base.with_components_text(model.path, model.text)?,
    )?;
    let mut rows = Vec::new();
    for (what, pointer, digits) in [
        ("mass that pitches [kg]", "/params/chassis/mass", 3),
        (
            "its centre of mass ahead of the axle [m]",
            "/params/chassis/com/0",
            4,
        ),
        (
            "its centre of mass above the axle [m]",
            "/params/chassis/com/2",
            4,
        ),
        ("level base [kg]", "/params/base/mass", 3),
        ("pitch at rest θ* [rad]", "/trim/theta", 5),
        ("unstable pole [1/s]", "/pitch/eigenvalues/3/re", 5),
        ("θ̈ per wheel torque [rad/s²/(N·m)]", "/pitch/B/3/0", 5),
        ("ψ̈ per right-wheel torque [rad/s²/(N·m)]", "/yaw/B/1/1", 5),
    ] {
        rows.push(vec![
            text(what),
            seed.num(pointer, digits)?,
            rec.num(pointer, digits)?,
        ]);
    }
    Ok(table(
        "The seed's chassis (level base) against the recommended one (the base pitches with the rider, the handlebar on its front edge)",
        &[
            "",
            "seed (models/seed-transporter.toml)",
            "recommended (models/recommended-transporter.toml)",
        ],
        rows,
    ))
}

pub(super) fn real_transporter(out: &Path) -> Result<Section, Error> {
    let (mut rows, mut figures, mut commands) = (Vec::new(), Vec::new(), Vec::new());
    let (mut player, mut setup) = (None, String::new());
    for (path, what) in RIDES {
        let animate = path.ends_with("turn-circle.toml");
        let (s, j, p) = simulate(out, path, animate)?;
        if p.is_some() {
            player = p;
            setup = format!(
                "spatial model on {}; LQR on both wheel torques; rider.lean {} and rider.steer {} (rad); solver rtol {}, atol {}",
                s.components
                    .as_deref()
                    .unwrap_or("models/seed-transporter.toml"),
                s.rider
                    .lean
                    .as_ref()
                    .map_or("none".into(), |f| f.describe()),
                s.rider
                    .steer
                    .as_ref()
                    .map_or("none".into(), |f| f.describe()),
                output::fmt_num(s.solver.rtol),
                output::fmt_num(s.solver.atol),
            );
        }
        let id = bundled::stem(path);
        rows.push(vec![
            text(id),
            text(what),
            j.text("/end/reason")?,
            j.num("/max_speed/v", 4)?,
            j.num("/end/xdot", 4)?,
            j.num("/end/yawdot", 4)?,
            j.num("/end/yaw", 3)?,
            j.num("/end/px", 2)?,
            j.num("/end/py", 2)?,
        ]);
        figures.push(figure(
            format!("{id}/plot.svg"),
            &format!("{id}: x, θ and ẋ against t"),
        ));
        commands.push(simulate_command(path));
    }
    commands.push("dicycle linearize --model spatial --format json".into());
    commands.push(format!(
        "dicycle linearize --model spatial --components {RECOMMENDED} --format json"
    ));
    let (more, more_commands) = super::sizing::sizing(out)?;
    commands.extend(more_commands);
    Ok(Section {
        id: "real-transporter".into(),
        title: "The real transporter: turning, a torque per wheel, the recommended chassis, hills and motors (beyond the report)".into(),
        intro: "The seed keeps to forward motion. dicycle's spatial model (docs/model.md) lets the transporter turn: each wheel rolls without slip in 3D, driven by its own hub torque, and an LQR on both torques balances it and follows the rider's handlebar (docs/control.md). Units: m, m/s, rad, rad/s.".into(),
        setup,
        commands,
        figures,
        tables: vec![
            table(
                "Bundled rides on the spatial model (the seed has no numbers to compare)",
                &["scenario", "what", "end", "max |ẋ| [m/s]", "ẋ at the end [m/s]", "ψ̇ at the end [rad/s]", "ψ at the end [rad]", "px at the end [m]", "py at the end [m]"],
                rows,
            ),
            chassis(out)?,
        ]
        .into_iter()
        .chain(more)
        .collect(),
        player,
        notes: vec![
            "The recommended chassis falls forward in the S1 run where the seed's falls back: its rider stands ahead of the axle at θ = 0, so the same start leans its centre of mass further. Table 5's optimum moves to a start about 0.13 rad more upright, which gives about the same lean of the centre of mass (docs/reproduction.md).".into(),
            "The climb is limited by the motors' current limit at every speed to 20 km/h, not by the pack or the grip: both chassis weigh the same, so they climb the same hill, each from its own rest pitch. Accelerating uphill takes M a r / 2 more torque a wheel and the LQR's transient more again, so a ride needs margin below the steady bound (docs/motor.md, \"Climbing\").".into(),
            "In a steady turn the centrifugal force acts sideways, so the seed's chassis, upright about its principal axes at rest, does not pitch at all; the recommended one, its rider ahead of the axle, pitches a little (docs/control.md, \"Riding the spatial model\").".into(),
        ],
    })
}
