//! What `simulate` writes: the run's folder (trajectory, scenario, summary, plot, poses)
//! and the player's data, for the CLI and the report alike.

use super::{animate, files, multibody, plot, run_json, run_title, write_trajectory};
use crate::app::Simulated;
use crate::error::Error;
use crate::scenario::Scenario;
use crate::sim::{Run, Sample};
use serde_json::Value;
use std::path::Path;

/// Writes what a sampled simulation `sim` was asked for: with `dir`, its run folder
/// ([`write_run_dir`], plots with `plot`); with `player`, the player's data
/// ([`animate::player_json`]) is returned. Poses of a multibody run are computed once,
/// for the player's frames, and shared with poses.csv where those are every sample.
/// Returns the names written in `dir` and the player's data.
pub fn write_simulation(
    sim: &Simulated,
    dir: Option<&Path>,
    plot: bool,
    player: bool,
) -> Result<(Vec<&'static str>, Option<Value>), Error> {
    let Some(samples) = sim.samples.as_deref() else {
        return Ok((vec![], None));
    };
    let (scenario, setup, run) = (&sim.scenario, &sim.setup, &sim.run);
    // Poses in memory only for the player's frames; poses.csv streams them.
    let frames = animate::frames(samples);
    let poses = player.then(|| setup.poses(&frames)).flatten();
    let mut written = vec![];
    if let Some(dir) = dir {
        let same = frames.len() == samples.len();
        let rows = poses.as_deref().filter(|_| same);
        // A spatial run's poses turn off the tree's plane: made here, every sample.
        let turned = setup
            .spatial
            .is_some()
            .then(|| setup.poses(samples))
            .flatten();
        let tree = match &turned {
            Some(r) => setup.multibody.as_deref().map(|t| (t, Some(&r[..]))),
            None => setup.planar_tree().map(|t| (t, rows)),
        };
        let json = run_json(scenario, run);
        written = write_run_dir(dir, scenario, run, samples, &json, tree, plot)
            .map_err(Error::failure)?;
    }
    let data = player.then(|| {
        let scene = animate::Scene::of(setup, scenario, &frames, poses);
        animate::player_json(&run_title(scenario), scenario, run, &frames, &scene)
    });
    Ok((written, data))
}

/// `simulate --out DIR`: trajectory.csv, scenario.toml and summary.json (`json`, the
/// run's [`run_json`]); with `plot`, plot.svg and plot.png; for the multibody model,
/// poses.csv and bodies.json, from `poses` when they were computed already, else
/// streamed one sample at a time. Returns the file names written.
pub fn write_run_dir(
    dir: &Path,
    scenario: &Scenario,
    run: &Run,
    samples: &[Sample],
    json: &Value,
    multibody: Option<(
        &crate::model::multibody::Model,
        Option<&[crate::model::multibody::PoseRow]>,
    )>,
    plot: bool,
) -> Result<Vec<&'static str>, String> {
    let write = |name: &str, text: &str| files::write_file(&dir.join(name), text.as_bytes());
    let mut files = vec!["trajectory.csv", "scenario.toml", "summary.json"];
    let mut t = files::Staged::new(&dir.join("trajectory.csv"))?;
    write_trajectory(&mut t.w, run, samples).map_err(|e| t.fail(e))?;
    t.commit()?;
    write("scenario.toml", &scenario.to_toml()?)?;
    write("summary.json", &format!("{json:#}\n"))?;
    if plot {
        let trace = plot::Trace {
            label: String::new(),
            samples,
            run,
        };
        plot::write_traces(dir, "plot", &run_title(scenario), &[trace])?;
        files.extend(["plot.svg", "plot.png"]);
    }
    if let Some((tree, rows)) = multibody {
        let mut p = files::Staged::new(&dir.join("poses.csv"))?;
        multibody::write_poses(&mut p.w, tree, samples, rows).map_err(|e| p.fail(e))?;
        p.commit()?;
        write(
            "bodies.json",
            &format!("{:#}\n", multibody::bodies_json(tree)),
        )?;
        files.extend(["poses.csv", "bodies.json"]);
    }
    Ok(files)
}
