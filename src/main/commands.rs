//! Each subcommand: its flags into an `app` request, the outcome through `output`. The
//! text for stdout is returned; stderr gets what was written and warnings.

use super::args::*;
use dicycle::app::{self, Error};
use dicycle::output::{self, owned};
use std::io::IsTerminal;
use std::path::Path;

/// Runs one command; returns what goes to stdout.
pub fn run(cli: Cli) -> Result<String, Error> {
    match cli.command {
        Command::Simulate(a) => simulate(a),
        Command::Sweep(a) => sweep(a),
        Command::Merge(a) => super::cluster::merge(a),
        Command::Optimize(a) => optimize(a),
        Command::Control { action } => match action {
            ControlCmd::Design(a) => design(a),
            ControlCmd::PushLimit(a) => push_limit(a),
            ControlCmd::Robustness(a) => robustness(a),
            ControlCmd::MotorSize(a) => motor_size(a),
            ControlCmd::Range(a) => range(a),
            ControlCmd::Climb(a) => climb(a),
        },
        Command::Inspect(a) => inspect(a),
        Command::Report { out } => report(&out),
        Command::Serve(a) => serve(a),
        Command::Linearize(a) => linearize(a),
        Command::ExportFmu(a) => super::fmu::export_fmu(a),
        Command::Keys { markdown } => Ok(match markdown {
            true => dicycle::scenario::keys::markdown_table(),
            false => dicycle::scenario::keys::text_table(),
        }),
    }
}

/// A line to stderr: progress and error messages are best effort, since the exit
/// status already says how the run ended.
pub fn note(text: &str) {
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr(), "{text}");
}

/// Says on stderr what a command wrote.
pub fn wrote(path: &Path) {
    note(&format!("wrote {}", path.display()));
}

pub fn write(path: &Path, text: &str) -> Result<(), Error> {
    output::files::write_file(path, text.as_bytes()).map_err(Error::failure)
}

pub fn pretty(json: &serde_json::Value) -> String {
    format!("{json:#}\n")
}

fn simulate(a: SimulateArgs) -> Result<String, Error> {
    let flags = [
        ("model", a.model),
        ("components", a.components),
        ("input.force", a.force),
        ("initial.theta", a.theta0),
        ("stop.rule", a.stop),
        ("stop.t_end", a.t_end),
        ("solver.rtol", a.rtol),
        ("solver.atol", a.atol),
        ("control.kind", a.controller),
        ("control.target_speed", a.target_speed),
    ];
    let scenario = a.common.spec(&flags)?.resolve()?;
    let out = a.out.as_deref();
    let _lock = out
        .map(|d| owned::open_out_dir(d, Some(owned::RUN)))
        .transpose()?;
    if let Some(file) = &a.animate {
        output::check_out_file("animate", file).map_err(Error::input)?;
    }
    let sampled = out.is_some() || a.animate.is_some();
    let sim = app::simulate(app::Simulate::new(scenario).sampled(sampled))?;
    let (files, player) =
        output::simulation::write_simulation(&sim, out, a.plot, a.animate.is_some())?;
    if let Some(dir) = out {
        files.iter().for_each(|f| wrote(&dir.join(f)));
    }
    if let (Some(file), Some(data)) = (&a.animate, player) {
        write(file, &output::animate::animation_html(&data))?;
        wrote(file);
    }
    let (scenario, run) = (&sim.scenario, &sim.run);
    Ok(match a.format {
        Format::Json => pretty(&output::run_json(scenario, run)),
        Format::Csv => output::run_csv(scenario, run),
        Format::Table => output::run_table(scenario, run),
    })
}

fn sweep(a: SweepArgs) -> Result<String, Error> {
    let study = app::load_study(&a.study, &a.sets)?;
    let shard = a.shard()?;
    let stale = (!a.resume).then_some(owned::SWEEP);
    let _lock = a
        .out
        .as_deref()
        .map(|d| owned::open_out_dir(d, stale))
        .transpose()?;
    let bar = ProgressBar::default();
    let tell = |p: dicycle::study::Progress<'_>| bar.show(p);
    let req = app::Sweep {
        study: &study,
        out: a.out.clone(),
        resume: a.resume,
        progress: std::io::stderr().is_terminal().then_some(&tell as _),
        keep_rows: false,
        shard: shard
            .map(|s| super::cluster::source(&a).map(|src| (s, src)))
            .transpose()?,
        parquet: a.parquet,
    };
    let swept = app::sweep_lanes(req, a.lanes)?;
    if let (Some(s), Some(dir)) = (shard, &a.out) {
        return super::cluster::shard_done(s, &study, dir, &swept);
    }
    let json = output::sweep_json(&swept);
    warn(&swept);
    if let Some(dir) = &a.out {
        write_sweep(&study, dir, &json, &swept, a.plot)?;
        if a.parquet {
            let rounds = json["rounds"].as_array().into_iter().flatten();
            let files = rounds.filter_map(|r| r["file"].as_str());
            files.for_each(|f| wrote(&dir.join(Path::new(f).with_extension("parquet"))));
        }
    }
    Ok(sweep_text(&study, &json, &swept, a.format))
}

/// What `sweep` and `merge` write into DIR beside the rows: summary.json, the plots.
pub fn write_sweep(
    study: &dicycle::study::Study,
    dir: &Path,
    json: &serde_json::Value,
    swept: &app::Swept,
    plot: bool,
) -> Result<(), Error> {
    wrote(&dir.join("study.json"));
    for r in json["rounds"].as_array().into_iter().flatten() {
        if let Some(f) = r["file"].as_str() {
            wrote(&dir.join(f));
        }
    }
    write(&dir.join("summary.json"), &pretty(json))?;
    wrote(&dir.join("summary.json"));
    if plot {
        let boundaries = &swept.summary.boundaries;
        let figs = dicycle::report::figures::sweep_figures(study, dir, boundaries)?;
        figs.iter().for_each(|f| wrote(&dir.join(f)));
    }
    Ok(())
}

/// The sweep's warnings on stderr (before the files it wrote).
pub fn warn(swept: &app::Swept) {
    for w in &swept.warnings {
        note(&format!("warning: {w}"));
    }
}

/// The sweep's summary on stdout.
pub fn sweep_text(
    study: &dicycle::study::Study,
    json: &serde_json::Value,
    swept: &app::Swept,
    format: Format,
) -> String {
    match format {
        Format::Json => pretty(json),
        Format::Table | Format::Csv => {
            output::sweep_table(&study.name, json, &swept.units, swept.elapsed)
        }
    }
}

fn optimize(a: OptimizeArgs) -> Result<String, Error> {
    let study = app::load_study(&a.study, &a.sets)?;
    let opt = app::optimize(app::Optimize {
        study: &study,
        tol: a.tol,
    })?;
    let json = output::optimize_json(&study, &opt);
    Ok(match a.format {
        Format::Json => pretty(&json),
        Format::Table | Format::Csv => {
            output::optimize_table(&study.name, &json, &opt.units, opt.objective)
        }
    })
}

fn design(a: DesignArgs) -> Result<String, Error> {
    let flags = [
        ("control.q", a.q.map(|q| format!("[{q}]"))),
        ("control.r", a.r),
    ];
    let scenario = app::control_scenario(&a.common.spec(&flags)?, &[])?;
    let json = output::control::design_json(&app::design(&scenario)?);
    Ok(match a.format {
        Format::Json => pretty(&json),
        _ => output::control::design_table(&json),
    })
}

fn push_limit(a: PushLimitArgs) -> Result<String, Error> {
    let scenario = app::control_scenario(&a.common.spec(&[])?, &app::PUSH_DEFAULTS)?;
    let limits = app::push_limits(&scenario)?;
    Ok(match a.format {
        Format::Json => pretty(&output::control::push_limits_json(&limits)),
        _ => output::control::push_limits_table(&limits),
    })
}

fn motor_size(a: PushLimitArgs) -> Result<String, Error> {
    let sizing = app::size_motor(&a.common.spec(&[])?.resolve()?)?;
    Ok(match a.format {
        Format::Json => pretty(&output::control::motor_sizing_json(&sizing)),
        _ => output::control::motor_sizing_table(&sizing),
    })
}

fn range(a: RangeArgs) -> Result<String, Error> {
    let (scenario, speeds) = steady_speeds(&a)?;
    let rows = app::range(&scenario, &speeds)?;
    Ok(match a.format {
        Format::Json => pretty(&output::control::range_json(&rows)),
        _ => output::control::range_table(&rows),
    })
}

fn climb(a: RangeArgs) -> Result<String, Error> {
    let (scenario, speeds) = steady_speeds(&a)?;
    let rows = app::climb(&scenario, &speeds)?;
    Ok(match a.format {
        Format::Json => pretty(&output::control::climb_json(&rows)),
        _ => output::control::climb_table(&rows),
    })
}

/// The scenario and `--speed`s of `range` and `climb` [default: 5, 10, 15 and 20 km/h].
fn steady_speeds(a: &RangeArgs) -> Result<(dicycle::scenario::ValidScenario, Vec<f64>), Error> {
    let scenario = a.common.spec(&[("model", a.model.clone())])?.resolve()?;
    let speeds = if a.speed.is_empty() {
        vec![5.0 / 3.6, 10.0 / 3.6, 15.0 / 3.6, 20.0 / 3.6]
    } else {
        a.speed
            .iter()
            .map(|s| {
                dicycle::units::parse(s, dicycle::units::Dim::Speed)
                    .map_err(|e| Error::input(format!("--speed {s:?}: {e}")))
            })
            .collect::<Result<_, _>>()?
    };
    Ok((scenario, speeds))
}

fn robustness(a: RobustnessArgs) -> Result<String, Error> {
    app::RobustnessRequest::check_samples(a.samples)?;
    let shard = a.shard()?;
    let req = app::RobustnessRequest {
        scenario: app::control_scenario(&a.common.spec(&[])?, &[])?,
        samples: a.samples,
        seed: a.seed,
    };
    // Bad input exits before --out is touched.
    req.check()?;
    if let (Some(shard), Some(dir)) = (shard, &a.out) {
        return super::cluster::robustness_shard(&req, shard, dir);
    }
    let out = a.out.as_deref();
    // Held until the run is written.
    let _lock = out
        .map(|d| owned::open_out_dir(d, Some(owned::ROBUSTNESS)))
        .transpose()?;
    let mut csv = out
        .map(output::control::RobustnessCsv::create)
        .transpose()?;
    let summary = app::robustness(&req, |block| match csv.as_mut() {
        Some(c) => c.write(block),
        None => Ok(()),
    })?;
    if let Some(c) = csv {
        c.commit()?;
    }
    let json = output::control::robustness_json(&summary);
    if let Some(dir) = out {
        write(&dir.join("summary.json"), &pretty(&json))?;
        wrote(&dir.join("robustness.csv"));
        wrote(&dir.join("summary.json"));
    }
    Ok(match a.format {
        Format::Json => pretty(&json),
        _ => output::control::robustness_line(&summary),
    })
}

fn inspect(a: InspectArgs) -> Result<String, Error> {
    let mut req = app::Inspect {
        file: a.file,
        beta: a.beta,
        parts: vec![],
        spatial: a.model == InspectModel::Spatial,
    };
    for s in &a.sets {
        req.assign(s)?;
    }
    let m = app::inspect(&req)?;
    if let Some(p) = &m.spatial {
        return Ok(match a.format {
            Format::Json => pretty(&output::spatial::inspect_json(&m.source, p)),
            Format::Table | Format::Csv => output::spatial::inspect_table(&m.source, p),
        });
    }
    Ok(match a.format {
        Format::Json => pretty(&output::multibody::inspect_json(&m.source, &m.tree)),
        Format::Table | Format::Csv => output::multibody::inspect_table(&m.source, &m.tree),
    })
}

#[cfg(feature = "serve")]
fn serve(a: ServeArgs) -> Result<String, Error> {
    let limits = dicycle::serve::Limits {
        max_body: a.max_body,
        max_t_end: a.max_t_end,
        max_samples: a.max_samples,
        max_variants: a.max_variants,
        max_jobs: a.max_jobs,
    };
    let config = dicycle::serve::Config {
        bind: a.bind,
        port: a.port,
        open: a.open,
        data_dir: a.data_dir,
        limits,
    };
    dicycle::serve::run(config)?;
    Ok(String::new())
}

#[cfg(not(feature = "serve"))]
fn serve(_: ServeArgs) -> Result<String, Error> {
    Err(Error::input(
        "serve: this dicycle was built without the web server; build it with: cargo install --path . --features serve",
    ))
}

fn report(out: &Path) -> Result<String, Error> {
    let started = std::time::Instant::now();
    let steps = dicycle::report::STEPS.len();
    let mut last = started;
    let mut progress = |i: usize, title: &str| {
        if i > 0 {
            note(&format!(
                "      done in {:.2} s",
                last.elapsed().as_secs_f64()
            ));
        }
        last = std::time::Instant::now();
        note(&format!("[{}/{steps}] {title}", i + 1));
    };
    let since = std::time::SystemTime::now();
    dicycle::report::report(out, &mut progress)?;
    note(&format!(
        "      done in {:.2} s",
        last.elapsed().as_secs_f64()
    ));
    owned::written_since(out, since)
        .iter()
        .for_each(|f| wrote(f));
    Ok(format!(
        "report written to {} in {:.1} s\n",
        out.join("index.html").display(),
        started.elapsed().as_secs_f64()
    ))
}

fn linearize(a: LinearizeArgs) -> Result<String, Error> {
    let flags = [
        ("model", a.model.clone()),
        ("components", a.components.clone()),
    ];
    let scenario = a.common.spec(&flags)?.resolve()?;
    if a.numeric || a.margins || a.bode.is_some() || a.bode_csv.is_some() {
        return linearize_numeric(&a, &scenario);
    }
    if scenario.model == dicycle::model::ModelKind::Spatial {
        let (p, l) = app::linearize_spatial(&scenario)?;
        return Ok(match a.format {
            Format::Json => pretty(&output::spatial::linearize_json(&p, &l)),
            Format::Table | Format::Csv => output::spatial::linearize_table(&p, &l),
        });
    }
    let p = app::linearize(&scenario)?;
    Ok(match a.format {
        Format::Json => pretty(&output::linearize_json(&scenario, &p)),
        Format::Table | Format::Csv => output::linearize_table(&scenario, &p),
    })
}

/// `linearize --numeric`, `--margins`, `--bode`, `--bode-csv`.
fn linearize_numeric(
    a: &LinearizeArgs,
    scenario: &dicycle::scenario::ValidScenario,
) -> Result<String, Error> {
    let files = [("bode", &a.bode), ("bode-csv", &a.bode_csv)];
    for (flag, file) in files {
        if let Some(f) = file {
            output::check_out_file(flag, f).map_err(Error::input)?;
        }
    }
    let asked = match (a.margins, &a.bode) {
        (true, _) => "--margins",
        (false, Some(_)) => "--bode",
        (false, None) => "--bode-csv",
    };
    if !(a.margins || a.bode.is_some() || a.bode_csv.is_some()) {
        let lin = app::linearize_numeric(scenario)?;
        return Ok(match a.format {
            Format::Json => pretty(&output::linearize::numeric_json(&lin, None)),
            Format::Table | Format::Csv => output::linearize::numeric_table(&lin),
        });
    }
    let m = app::margins(scenario, asked)?;
    if a.bode.is_some() || a.bode_csv.is_some() {
        let curves = app::bode(&m, 600);
        if let Some(f) = &a.bode {
            let title = format!(
                "Bode plot of L(jω) = K (jωI - A)^-1 B, {} model, drive.kind = {}",
                m.lin.model, m.lin.drive
            );
            let svg = output::plot::bode_svg(&title, &m, &curves).map_err(Error::failure)?;
            write(f, &svg)?;
            wrote(f);
        }
        if let Some(f) = &a.bode_csv {
            write(f, &output::linearize::bode_csv(&curves))?;
            wrote(f);
        }
    }
    Ok(match a.format {
        Format::Json => pretty(&output::linearize::numeric_json(&m.lin, Some(&m))),
        Format::Table | Format::Csv => {
            let mut s = match a.numeric {
                true => output::linearize::numeric_table(&m.lin),
                false => String::new(),
            };
            s.push_str(&output::linearize::margins_table(&m));
            s
        }
    })
}

/// The sweep's progress on stderr: one indicatif bar per round.
#[derive(Default)]
struct ProgressBar(std::cell::RefCell<Option<indicatif::ProgressBar>>);

impl ProgressBar {
    fn show(&self, p: dicycle::study::Progress<'_>) {
        let mut slot = self.0.borrow_mut();
        let bar = slot.get_or_insert_with(|| {
            let b = indicatif::ProgressBar::new(p.total);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{msg} [{bar:40}] {pos}/{len} variants, {per_sec}, eta {eta}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            b.set_message(p.label.to_string());
            b
        });
        bar.set_position(p.done);
        if p.finished {
            bar.finish_and_clear();
            *slot = None;
        }
    }
}
