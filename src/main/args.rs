//! The command line as clap parses it: subcommands, flags, help texts. Nothing here
//! runs; [`super::commands`] hands each request to `dicycle::app`.

use clap::{Parser, Subcommand, ValueEnum};
use dicycle::app::{Error, ScenarioSpec};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "dicycle",
    version,
    about = "Simulator and design tool for two-wheeled self-balancing transporters",
    after_help = "Examples:\n  dicycle report --out out/report\n  dicycle simulate --force 82 --beta 5deg\n  dicycle sweep studies/table4.toml\n\nScenario keys for --set: dicycle keys, docs/scenarios.md. Studies: docs/studies.md."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum Format {
    Table,
    Json,
    Csv,
}

#[derive(clap::Args)]
pub struct ScenarioArgs {
    /// Scenario file (TOML); flags and --set apply on top of it.
    #[arg(long, value_name = "FILE.toml")]
    pub scenario: Option<PathBuf>,
    /// Override any scenario key, e.g. --set vehicle.user_mass=80 (repeatable, applied in
    /// order). Every key and its units: docs/scenarios.md.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// User lean beta relative to the transporter, radians or with a unit (5deg) [default: 5deg].
    #[arg(long, allow_hyphen_values = true)]
    pub beta: Option<String>,
}

// Parsed once per process: the size of the largest variant does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
pub enum Command {
    /// Simulate one scenario until the rider falls, x_max is reached or t_end.
    #[command(
        after_help = "Examples:\n  dicycle simulate --force 82 --beta 5deg\n  dicycle simulate --scenario scenarios/fig11-simulationx-initial.toml --out out/fig11 --plot\n  dicycle simulate --scenario scenarios/cruise-limit.toml --animate out/cruise.html"
    )]
    Simulate(SimulateArgs),
    /// Run a study: every variant in parallel, streamed to DIR/variants.csv.
    #[command(
        after_help = "Examples:\n  dicycle sweep studies/table4.toml\n  dicycle sweep studies/table4.toml --set vehicle.user_mass=100 --set vary.input.force=30:200:0.5\n  dicycle sweep studies/table5-iteration1.toml --out out/t5 --plot"
    )]
    Sweep(SweepArgs),
    /// Put the shards of a `sweep --shard` (or `control robustness --shard`) back
    /// together: the same variants.csv and summary.json as one machine writes.
    #[command(
        after_help = "Examples:\n  dicycle sweep studies/table4.toml --shard 0/2 --out out/t4/shard-0\n  dicycle sweep studies/table4.toml --shard 1/2 --out out/t4/shard-1\n  dicycle merge out/t4/shard-0 out/t4/shard-1 --out out/t4/merged\n\nOn Slurm and Kubernetes: deploy/slurm/sweep.sbatch, deploy/k8s/sweep-job.yaml, docs/studies.md."
    )]
    Merge(MergeArgs),
    /// Search the study's numeric ranges continuously for the best feasible point,
    /// starting from the grid's best.
    #[command(
        after_help = "Examples:\n  dicycle optimize studies/table5-iteration1.toml\n  dicycle optimize studies/table5-iteration1.toml --set model=nonlinear --format json"
    )]
    Optimize(OptimizeArgs),
    /// The balance and speed controller: design, push limit, robustness.
    #[command(
        after_help = "Examples:\n  dicycle control design\n  dicycle control push-limit\n  dicycle control robustness --samples 10000"
    )]
    Control {
        #[command(subcommand)]
        action: ControlCmd,
    },
    /// A component model: every body's mass and inertia, the merged links, the total
    /// mass and the lumped planar equivalent (the seed's A, B, C).
    #[command(
        after_help = "Examples:\n  dicycle inspect\n  dicycle inspect models/analytic-equivalent.toml --set parts.wheel1.mass=20kg"
    )]
    Inspect(InspectArgs),
    /// Reproduce the seed report: run every bundled scenario and study into DIR, with
    /// figures, tables beside the seed's numbers and animations, in DIR/index.html.
    #[command(
        after_help = "Examples:\n  dicycle report --out out/report    # then open out/report/index.html"
    )]
    Report {
        /// Output directory.
        #[arg(long, value_name = "DIR", default_value = "report")]
        out: PathBuf,
    },
    /// The web lab: simulate, ride, run studies and read the report in the browser
    /// (built with `--features serve`; docs/serve.md).
    #[command(
        after_help = "Examples:\n  dicycle serve                  # then open http://127.0.0.1:8787/\n  dicycle serve --port 9000 --open --data-dir out/lab"
    )]
    Serve(ServeArgs),
    /// The linear model's state-space form, eigenvalues and trim (--numeric: by finite
    /// differences; --margins, --bode: the LQR loop's margins and Bode plot).
    #[command(
        after_help = "Examples:\n  dicycle linearize --beta 5deg\n  dicycle linearize --set vehicle.user_mass=80 --format json\n  dicycle linearize --scenario scenarios/motor-ride.toml --numeric\n  dicycle linearize --scenario scenarios/cruise-limit.toml --margins --bode out/bode.svg"
    )]
    Linearize(LinearizeArgs),
    /// Write the model as an FMU (FMI 2.0 or 3.0, Model Exchange and Co-Simulation) for
    /// Simulink, OpenModelica, SimulationX or any FMI importer (docs/fmu.md).
    #[command(
        after_help = "Examples:\n  cargo build --release -p dicycle-fmu   # the FMU's binary, once\n  dicycle export-fmu --model nonlinear --out out/dicycle_nonlinear.fmu\n  dicycle export-fmu --model multibody --components models/analytic-equivalent.toml --fmi 3 --out out/mb.fmu\n  dicycle export-fmu --model nonlinear --drive torque --out out/dicycle_nonlinear_torque.fmu"
    )]
    ExportFmu(ExportFmuArgs),
    /// Every scenario key (--set, study axes): its unit, default, allowed values and meaning.
    Keys {
        /// The markdown table of docs/scenarios.md.
        #[arg(long)]
        markdown: bool,
    },
}

#[derive(Subcommand)]
pub enum ControlCmd {
    /// LQR gains K (F = -K·e), the Riccati solution P and the closed-loop poles.
    #[command(
        after_help = "Examples:\n  dicycle control design\n  dicycle control design --q 1,1,100,1 --r 0.001 --format json"
    )]
    Design(DesignArgs),
    /// The largest push (0.2 s at t = 5 s by default), forward and backward, after which the
    /// controlled rider stays up and within 20 km/h, by bisection.
    #[command(
        after_help = "Examples:\n  dicycle control push-limit\n  dicycle control push-limit --set vehicle.user_mass=100 --format json"
    )]
    PushLimit(PushLimitArgs),
    /// Monte Carlo over riders (mass 40-120 kg, L_G 0.8-1.2 m, lean ±0.1 rad) on fixed gains.

    #[command(
        after_help = "Examples:\n  dicycle control robustness --samples 10000\n  dicycle control robustness --samples 1000 --seed 7 --out out/mc"
    )]
    Robustness(RobustnessArgs),
    /// The smallest hub-motor current limit with which the controlled ride survives its push.
    #[command(
        after_help = "Examples:\n  dicycle control motor-size --scenario scenarios/motor-ride.toml\n  dicycle control motor-size --scenario scenarios/motor-ride.toml --set input.push.force=150 --format json"
    )]
    MotorSize(PushLimitArgs),
    /// The range on one charge at steady speeds: spatial model, DC motors, rolling
    /// resistance and drag (docs/motor.md, "Range").
    #[command(
        after_help = "Examples:\n  dicycle control range --scenario scenarios/nxtway-gs.toml --set ground.rolling_resistance=0.02 --speed 0.2 --speed 0.4\n  dicycle control range --model spatial --set drive.kind=motor --set ground.rolling_resistance=0.01 --set air.drag_area=0.6 --format json"
    )]
    Range(RangeArgs),
    /// The steepest hill the motors climb at steady speeds, and what limits it: the
    /// current limit, the bus voltage, the tyres' grip or the lean (docs/motor.md, "Climbing").
    #[command(
        after_help = "Examples:\n  dicycle control climb --model spatial --set drive.kind=motor\n  dicycle control climb --scenario scenarios/slope-climb.toml --speed 1.5 --format json"
    )]
    Climb(RangeArgs),
}

#[derive(clap::Args)]
pub struct RangeArgs {
    #[command(flatten)]
    pub common: ScenarioArgs,
    /// linear | nonlinear | multibody | spatial: range and climb need spatial.
    #[arg(long)]
    pub model: Option<String>,
    /// A steady speed, m/s or with a unit (15km/h); repeatable [default: 5, 10, 15 and 20 km/h].
    #[arg(long)]
    pub speed: Vec<String>,
    /// Output: table (for reading), json, or csv (simulate; elsewhere the same as table).
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
}

#[derive(clap::Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub common: ScenarioArgs,
    /// linear | nonlinear | multibody | spatial [default: nonlinear].
    #[arg(long)]
    pub model: Option<String>,
    /// Component file for --model multibody or spatial [default: models/seed-transporter.toml, built in].
    #[arg(long, value_name = "FILE.toml")]
    pub components: Option<String>,
    /// Step force at t = 0, newtons (or with a unit: 0.3kN).
    #[arg(long, allow_hyphen_values = true)]
    pub force: Option<String>,
    /// Initial tilt theta0 of the transporter, radians or 15deg [default: 0].
    #[arg(long, allow_hyphen_values = true)]
    pub theta0: Option<String>,
    /// theta | handlebar [default: theta].
    #[arg(long)]
    pub stop: Option<String>,
    /// End time, seconds [default: 30].
    #[arg(long = "t-end", allow_hyphen_values = true)]
    pub t_end: Option<String>,
    /// Relative tolerance [default: 1e-9].
    #[arg(long, allow_hyphen_values = true)]
    pub rtol: Option<String>,
    /// Absolute tolerance [default: 1e-12].
    #[arg(long, allow_hyphen_values = true)]
    pub atol: Option<String>,
    /// none | lqr: close the loop with the LQR balance and speed controller.
    #[arg(long)]
    pub controller: Option<String>,
    /// The rider's speed command for the controller, m/s or with a unit (15km/h).
    #[arg(long = "target-speed", allow_hyphen_values = true)]
    pub target_speed: Option<String>,
    /// Output: table (for reading), json, or csv (simulate; elsewhere the same as table).
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
    /// Write trajectory.csv (every output.dt), scenario.toml and summary.json here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Also draw x, theta and xdot against time into DIR/plot.svg and plot.png (needs --out).
    #[arg(long, requires = "out")]
    pub plot: bool,
    /// Write the run as one self-contained HTML page: a 3D view (three.js; follow, orbit and
    /// side cameras) with play/pause, scrub, speed and readouts of t, x, xdot and theta.
    #[arg(long, value_name = "FILE.html")]
    pub animate: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct SweepArgs {
    /// Study file (TOML).
    pub study: PathBuf,
    /// Write variants.csv (one row per variant, in order), study.json and summary.json here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Carry on an interrupted sweep in --out DIR (the study must be unchanged).
    #[arg(long, requires = "out")]
    pub resume: bool,
    /// Also draw the objective (or end.x) against the varied keys into DIR/sweep.svg,
    /// sweep.png and, for two keys, heatmap.svg and heatmap.png.
    #[arg(long, requires = "out", conflicts_with_all = ["shard", "shard_from_env"])]
    pub plot: bool,
    /// Run only slice I of N (0 ≤ I < N) of the variants, into --out DIR with a
    /// manifest (shard.json); `dicycle merge` puts the slices together.
    #[arg(
        long,
        value_name = "I/N",
        requires = "out",
        conflicts_with = "shard_from_env"
    )]
    pub shard: Option<String>,
    /// Take I and N from a Slurm job array (SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT)
    /// or a Kubernetes Indexed Job (JOB_COMPLETION_INDEX, DICYCLE_SHARD_COUNT).
    #[arg(long, requires = "out")]
    pub shard_from_env: bool,
    /// Also write each round as Parquet beside its CSV (DIR/variants.parquet: the same
    /// columns, units in the schema metadata); needs a build with --features parquet.
    #[arg(long, requires = "out")]
    pub parquet: bool,
    /// Override a study key (max_variants=…), a varied axis (vary.input.force=30:100:0.5,
    /// FROM:TO:STEP, or a list [30, 65]) or a base-scenario key (model=…, solver.rtol=…;
    /// docs/scenarios.md, docs/studies.md).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Output: table (for reading), json, or csv (simulate; elsewhere the same as table).
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
    /// SIMD lanes for the variants that allow them: auto (the CPU's width), scalar, or a
    /// width of 1, 2, 4 or 8 (one the CPU lacks is emulated); the rows are the same at each
    #[arg(long, value_name = "W", default_value = "auto", value_parser = parse_lanes)]
    pub lanes: dicycle::app::Lanes,
}

/// `--lanes`: auto, scalar or a width of 1, 2, 4 or 8.
fn parse_lanes(text: &str) -> Result<dicycle::app::Lanes, String> {
    use dicycle::app::Lanes;
    match text {
        "auto" => Ok(Lanes::Auto),
        "scalar" => Ok(Lanes::Scalar),
        "1" | "2" | "4" | "8" => Ok(Lanes::Width(text.parse().expect("a digit"))),
        _ => Err(format!(
            "--lanes = {text} is not allowed: auto, scalar, 1, 2, 4 or 8"
        )),
    }
}

#[derive(clap::Args)]
pub struct MergeArgs {
    /// The shards' --out folders, every slice once, in any order.
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Write the merged variants.csv, study.json and summary.json (or robustness.csv and
    /// summary.json) here.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Also draw the sweep's plots, as `sweep --plot` does.
    #[arg(long)]
    pub plot: bool,
    /// Output: table (for reading), json, or csv (the same as table).
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
}

#[derive(clap::Args)]
pub struct OptimizeArgs {
    /// Study file (TOML) with an objective and, usually, constraints.
    pub study: PathBuf,
    /// Override a study key, an axis or a base-scenario key, as for sweep
    /// (docs/scenarios.md, docs/studies.md).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Final mesh as a fraction of each variable's range.
    #[arg(long, default_value_t = 1e-10)]
    pub tol: f64,
    /// Output: table (for reading), json, or csv (simulate; elsewhere the same as table).
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
}

#[derive(clap::Args)]
pub struct InspectArgs {
    /// Component file (TOML) [default: models/seed-transporter.toml, built in].
    pub file: Option<String>,
    /// The handlebar lean beta the tree is built with, radians or 5deg [default: 5deg].
    #[arg(long, allow_hyphen_values = true)]
    pub beta: Option<String>,
    /// Override a part, e.g. --set parts.wheel1.mass=20 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// multibody: every body, the merged links and the planar lumped equivalent;
    /// spatial: the parameters of the 3D model (chassis, level base, wheels, track).
    #[arg(long, value_enum, default_value = "multibody")]
    pub model: InspectModel,
    /// Output: table (for reading), json, or csv (simulate; elsewhere the same as table).
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum InspectModel {
    Multibody,
    Spatial,
}

#[derive(clap::Args)]
pub struct ServeArgs {
    /// TCP port.
    #[arg(long, default_value_t = 8787)]
    pub port: u16,
    /// Address to listen on; anything but loopback lets others use it.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: std::net::IpAddr,
    /// Open the lab in the default browser.
    #[arg(long)]
    pub open: bool,
    /// Sweep jobs and the generated report [default: the user's data folder, dicycle/].
    #[arg(long, value_name = "DIR")]
    pub data_dir: Option<PathBuf>,
    /// Largest request body, bytes.
    #[arg(long, value_name = "BYTES", default_value_t = 1 << 20)]
    pub max_body: usize,
    /// Longest stop.t_end a request may ask for, seconds.
    #[arg(long, value_name = "SECONDS", default_value_t = 120.0)]
    pub max_t_end: f64,
    /// Most output samples of one simulate (t_end / output.dt).
    #[arg(long, value_name = "N", default_value_t = 200_000)]
    pub max_samples: u64,
    /// Most variants of one sweep job.
    #[arg(long, value_name = "N", default_value_t = 100_000)]
    pub max_variants: u64,
    /// Most sweep or optimize jobs at once (rides: four times this).
    #[arg(long, value_name = "N", default_value_t = 2)]
    pub max_jobs: usize,
}

#[derive(clap::Args)]
pub struct ExportFmuArgs {
    /// linear | nonlinear | multibody.
    #[arg(long)]
    pub model: String,
    /// Component file for --model multibody [default: models/seed-transporter.toml, built in].
    #[arg(long, value_name = "FILE.toml")]
    pub components: Option<PathBuf>,
    /// The input that drives it: force (the seed's thrust F, N) or torque (the total
    /// hub torque tau, N*m, its reaction on the pitching chassis).
    #[arg(long, default_value = "force")]
    pub drive: String,
    /// The FMI version: 2 (2.0, what Simulink, OpenModelica and SimulationX import most
    /// widely) or 3 (3.0).
    #[arg(long, default_value = "2")]
    pub fmi: String,
    /// The .fmu file to write.
    #[arg(long, value_name = "FILE.fmu")]
    pub out: PathBuf,
    /// The compiled FMU binary (`cargo build --release -p dicycle-fmu`) [default:
    /// libdicycle_fmu.so next to this executable].
    #[arg(long, value_name = "FILE.so")]
    pub binary: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct LinearizeArgs {
    #[command(flatten)]
    pub common: ScenarioArgs,
    /// linear | nonlinear | multibody: the planar model; spatial: its forward-pitch and
    /// yaw blocks with the wheel torques as inputs [default: nonlinear].
    #[arg(long)]
    pub model: Option<String>,
    /// Component file for --model multibody or spatial [default: models/seed-transporter.toml, built in].
    #[arg(long, value_name = "FILE.toml")]
    pub components: Option<String>,
    /// The numeric linearisation of the scenario's own right-hand side (plant and drive)
    /// about its trim, with the analytic one's largest difference (docs/control.md).
    #[arg(long)]
    pub numeric: bool,
    /// Gain, phase and delay margins of the LQR loop(s) broken at the plant input (needs
    /// control.kind = "lqr").
    #[arg(long)]
    pub margins: bool,
    /// Write the Bode plot of the LQR loop(s) to this SVG file (implies --margins).
    #[arg(long, value_name = "FILE.svg")]
    pub bode: Option<PathBuf>,
    /// Write the Bode data (loop, w [rad/s], |L| [dB], phase [deg]) to this CSV file
    /// (implies --margins).
    #[arg(long = "bode-csv", value_name = "FILE.csv")]
    pub bode_csv: Option<PathBuf>,
    /// Output: table (for reading), json, or csv (simulate; elsewhere the same as table).
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
}

#[derive(clap::Args)]
pub struct DesignArgs {
    #[command(flatten)]
    pub common: ScenarioArgs,
    /// Diagonal of the state weight Q for e = [x, xdot, theta, thetadot], comma-separated,
    /// in 1/m^2, 1/(m/s)^2, 1/rad^2, 1/(rad/s)^2 [default: 1,1,10,1].
    #[arg(long, allow_hyphen_values = true)]
    pub q: Option<String>,
    /// Weight R on the force, 1/N^2, in J = ∫ eᵀQe + R·F² dt [default: 0.01].
    #[arg(long, allow_hyphen_values = true)]
    pub r: Option<String>,
    /// Output: table (for reading), json, or csv (simulate; elsewhere the same as table).
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
}

#[derive(clap::Args)]
pub struct PushLimitArgs {
    #[command(flatten)]
    pub common: ScenarioArgs,
    /// Output: table (for reading), json, or csv (simulate; elsewhere the same as table).
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
}

#[derive(clap::Args)]
pub struct RobustnessArgs {
    #[command(flatten)]
    pub common: ScenarioArgs,
    /// Number of riders sampled.
    #[arg(long, default_value_t = 1000)]
    pub samples: u64,
    /// Random seed; the same seed gives the same riders on any thread count.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write robustness.csv (every sample) and summary.json here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Run only slice I of N (0 ≤ I < N) of the riders, into --out DIR with a
    /// manifest (shard.json); `dicycle merge` puts the slices together.
    #[arg(
        long,
        value_name = "I/N",
        requires = "out",
        conflicts_with = "shard_from_env"
    )]
    pub shard: Option<String>,
    /// Take I and N from a Slurm job array (SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT)
    /// or a Kubernetes Indexed Job (JOB_COMPLETION_INDEX, DICYCLE_SHARD_COUNT).
    #[arg(long, requires = "out")]
    pub shard_from_env: bool,
    /// Output: table (for reading), json, or csv (simulate; elsewhere the same as table).
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
}

impl ScenarioArgs {
    /// The scenario request: the file, then `flags` (a subcommand's own, given ones
    /// only), then --beta, then each --set, in order.
    pub fn spec(&self, flags: &[(&str, Option<String>)]) -> Result<ScenarioSpec, Error> {
        let beta = ("input.beta", self.beta.clone());
        let mut spec = ScenarioSpec {
            file: self.scenario.clone(),
            sets: flags
                .iter()
                .chain(std::iter::once(&beta))
                .filter_map(|(k, v)| v.as_ref().map(|v| (k.to_string(), v.clone())))
                .collect(),
            text: None,
        };
        for s in &self.sets {
            spec = spec.assign(s)?;
        }
        Ok(spec)
    }
}
