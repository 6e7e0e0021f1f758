//! Scenario files: the TOML schema, `--set key=value` overrides and validation.
//!
//! ```text
//! file.toml ─parse─▶ toml::Table ─--set─▶ toml::Table ─serde (deny_unknown_fields)─▶ Scenario
//!           ─validate─▶ Scenario ─build─▶ sim::Setup
//! ```
//! Keys are the stable names that `--set`, studies and the JSON output share, e.g.
//! `input.force`, `vehicle.user_mass`, `stop.rule`. The schema is in `docs/scenarios.md`.

use crate::control::closed_loop::{Controller, Reference};
use crate::control::{SPEED_LIMIT, lqr};
use crate::input::Force;
use crate::model::linear::StateSpace;
use crate::model::multibody::{self, ComponentFile, file::PartOverride};
use crate::model::{ModelKind, Planar, Push};
use crate::ode::{Options, State};
use crate::sim::{Method, Setup, StopRule};
use crate::units::{self, Dim};
use crate::vehicle::Vehicle;
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::f64::consts::FRAC_PI_2;
use std::fmt;
use std::path::Path;
use std::sync::{Arc, Mutex, OnceLock};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    pub model: ModelKind,
    /// The component file of `model = "multibody"`; none: the built-in
    /// `models/seed-transporter.toml`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub components: Option<String>,
    /// `parts.<body>.<field>` overrides of the component file.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub parts: BTreeMap<String, PartOverride>,
    pub vehicle: Vehicle,
    pub input: InputCfg,
    pub initial: Initial,
    pub stop: StopCfg,
    pub solver: SolverCfg,
    pub output: OutputCfg,
    pub control: ControlCfg,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum ControlKind {
    /// Open loop: the thrust is `input.force` alone (the seed's runs).
    #[default]
    None,
    /// LQR balance and speed control (docs/control.md).
    Lqr,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlCfg {
    pub kind: ControlKind,
    /// Diagonal of Q for e = [x, ẋ, θ, θ̇] − reference.
    pub q: [f64; 4],
    pub r: f64,
    /// The rider's command [m/s], reached at `rate_limit`.
    #[serde(deserialize_with = "units::speed")]
    pub target_speed: f64,
    #[serde(deserialize_with = "units::acceleration")]
    pub rate_limit: f64,
    /// Actuator limit on |F| [N].
    #[serde(deserialize_with = "units::force")]
    pub force_limit: f64,
    /// The vehicle the gains and feed-forward are designed for, when it is not the one
    /// simulated (a heavier rider on gains designed for 61 kg). Missing keys take the
    /// defaults.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub design_vehicle: Option<Vehicle>,
}

impl Default for ControlCfg {
    fn default() -> Self {
        ControlCfg {
            kind: ControlKind::None,
            q: [1.0, 1.0, 10.0, 1.0],
            r: 0.01,
            target_speed: 0.0,
            rate_limit: 0.5,
            force_limit: 400.0,
            design_vehicle: None,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InputCfg {
    /// A number (a step at t = 0) or a table with `kind = "step" | "ramp" | "pulse" | "table"`.
    #[serde(deserialize_with = "force_input")]
    pub force: Force,
    /// β, the user's lean relative to the transporter [rad].
    #[serde(deserialize_with = "units::angle")]
    pub beta: f64,
    /// A horizontal push at the rider's centre of mass.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub push: Option<Push>,
}

impl Default for InputCfg {
    fn default() -> Self {
        InputCfg {
            force: Force::default(),
            beta: 5f64.to_radians(),
            push: None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Initial {
    #[serde(deserialize_with = "units::length")]
    pub x: f64,
    #[serde(deserialize_with = "units::speed")]
    pub xdot: f64,
    #[serde(deserialize_with = "units::angle")]
    pub theta: f64,
    #[serde(deserialize_with = "units::angular_speed")]
    pub thetadot: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StopCfg {
    pub rule: StopRule,
    #[serde(deserialize_with = "units::time")]
    pub t_end: f64,
    #[serde(
        deserialize_with = "units::opt_length",
        skip_serializing_if = "Option::is_none"
    )]
    pub x_max: Option<f64>,
}

impl Default for StopCfg {
    fn default() -> Self {
        StopCfg {
            rule: StopRule::Theta,
            t_end: 30.0,
            x_max: None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverCfg {
    #[serde(deserialize_with = "units::plain")]
    pub rtol: f64,
    #[serde(deserialize_with = "units::plain")]
    pub atol: f64,
    pub method: Method,
}

impl Default for SolverCfg {
    fn default() -> Self {
        SolverCfg {
            rtol: 1e-9,
            atol: 1e-12,
            method: Method::Auto,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputCfg {
    /// Trajectory sample interval for `--out` [s].
    #[serde(deserialize_with = "units::time")]
    pub dt: f64,
}

impl Default for OutputCfg {
    fn default() -> Self {
        OutputCfg { dt: 0.01 }
    }
}

fn force_input<'de, D: Deserializer<'de>>(d: D) -> Result<Force, D::Error> {
    struct V;
    impl<'de> Visitor<'de> for V {
        type Value = Force;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a force in N (a step at t = 0), such as 82 or \"82N\", or a table with kind = step | ramp | pulse | table")
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<Force, E> {
            Ok(Force::Step { value: v, t0: 0.0 })
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<Force, E> {
            self.visit_f64(v as f64)
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<Force, E> {
            self.visit_f64(v as f64)
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<Force, E> {
            units::parse(v, Dim::Force)
                .map_err(E::custom)
                .and_then(|f| self.visit_f64(f))
        }
        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Force, A::Error> {
            Force::deserialize(de::value::MapAccessDeserializer::new(map))
        }
    }
    d.deserialize_any(V)
}

/// Bad input: always names the key (or file) and, for a bad value, the allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    #[error("{path}: {msg}")]
    Io { path: String, msg: String },
    #[error("{path}: TOML parse error at line {line}, column {col}: {msg}")]
    Parse {
        path: String,
        line: usize,
        col: usize,
        msg: String,
    },
    #[error("{key}: {msg}")]
    Field { key: String, msg: String },
    /// Valid input on which a computation failed (exit 1, not 2).
    #[error("{key}: {msg}")]
    Failed { key: String, msg: String },
    #[error("{key} = {}: must be {allowed}", short_number(*.value))]
    Range {
        key: String,
        value: f64,
        allowed: String,
    },
}

impl ScenarioError {
    /// Bad input (exit 2), or a failure while running on valid input (exit 1).
    pub fn is_input(&self) -> bool {
        !matches!(self, ScenarioError::Failed { .. })
    }

    fn range(key: &str, value: f64, allowed: impl Into<String>) -> Self {
        ScenarioError::Range {
            key: key.into(),
            value,
            allowed: allowed.into(),
        }
    }
}

/// The largest input file dicycle reads [bytes]: the bundled files are a few KiB; a
/// 10,000-body component file is about 2 MiB.
pub const MAX_INPUT_FILE: u64 = 16 << 20;
/// The most trajectory samples a run may ask for (`stop.t_end / output.dt`): 48 MB of
/// samples in memory; trajectory.csv and poses.csv are streamed to disk.
pub const MAX_SAMPLES: f64 = 1e6;
/// The most parts of a dotted `--set` key: the TOML parser's nesting limit for files.
pub const MAX_KEY_DEPTH: usize = 80;
/// The longest `--set` key [bytes].
pub const MAX_KEY_LEN: usize = 1024;

/// At most `n` characters of `text` for a message, marked when cut.
pub fn shorten(text: &str, n: usize) -> String {
    match text.char_indices().nth(n) {
        Some((i, _)) => format!("{}...", &text[..i]),
        None => text.to_string(),
    }
}

/// Reads an input file: a regular file of at most [`MAX_INPUT_FILE`] bytes. Errors name
/// `key` (the key or flag that named the file) and the path.
pub fn read_text(path: &Path, key: &str) -> Result<String, ScenarioError> {
    use std::io::Read;
    let bad = |msg: String| ScenarioError::Field {
        key: key.into(),
        msg: format!("{:?}: {msg}", path.display().to_string()),
    };
    if path.as_os_str().is_empty() {
        return Err(ScenarioError::Field {
            key: key.into(),
            msg: "empty: expected the path of a file".into(),
        });
    }
    let file = std::fs::File::open(path).map_err(|e| bad(format!("cannot read: {e}")))?;
    let meta = file
        .metadata()
        .map_err(|e| bad(format!("cannot read: {e}")))?;
    if !meta.is_file() {
        return Err(bad(
            "not a regular file (a directory, device or pipe); give a file".into(),
        ));
    }
    let too_big = |len: u64| {
        bad(format!(
            "{len} bytes or more; input files are at most {MAX_INPUT_FILE} bytes (16 MiB)"
        ))
    };
    if meta.len() > MAX_INPUT_FILE {
        return Err(too_big(meta.len()));
    }
    // The file may grow while it is read: read one byte past the limit at most.
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(MAX_INPUT_FILE + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| bad(format!("cannot read: {e}")))?;
    if bytes.len() as u64 > MAX_INPUT_FILE {
        return Err(too_big(bytes.len() as u64));
    }
    String::from_utf8(bytes).map_err(|e| bad(format!("not UTF-8 text: {e}")))
}

/// Reads a TOML file into a table, with a one-line error naming the file and position.
/// `key` names what gave the path (`--scenario`, `scenario_file`, the study file).
pub fn read_table(path: &Path, key: &str) -> Result<toml::Table, ScenarioError> {
    let name = path.display().to_string();
    let text = read_text(path, key)?;
    parse_table(&text, &name)
}

pub fn parse_table(text: &str, name: &str) -> Result<toml::Table, ScenarioError> {
    text.parse::<toml::Table>().map_err(|e| {
        let offset = e.span().map_or(0, |s| s.start).min(text.len());
        let line = text[..offset].matches('\n').count() + 1;
        let col = offset - text[..offset].rfind('\n').map_or(0, |i| i + 1) + 1;
        ScenarioError::Parse {
            path: name.into(),
            line,
            col,
            msg: e.message().trim().replace('\n', " "),
        }
    })
}

/// Parses the value of `--set key=value`: a TOML literal where it is one (`82`, `true`,
/// `"text"`, `[1, 2]`), otherwise the raw text as a string (`5deg`, `nonlinear`).
pub fn parse_value(text: &str) -> toml::Value {
    let text = text.trim();
    match format!("v = {text}").parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(text.into())),
        Err(_) => toml::Value::String(text.into()),
    }
}

/// Splits `key=value`.
pub fn split_assignment(arg: &str) -> Result<(String, String), ScenarioError> {
    match arg.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().into(), v.into())),
        // Named by the flag: the argument may be empty or all value ("=5").
        _ => Err(ScenarioError::Field {
            key: "--set".into(),
            msg: format!(
                "{:?} is not KEY=VALUE: expected such as input.force=82",
                shorten(arg, 100)
            ),
        }),
    }
}

/// Sets a dotted key in a table, creating intermediate tables. A scalar on the path is
/// replaced: `input.force=82` turns a force table into a step.
pub fn set_key(
    table: &mut toml::Table,
    key: &str,
    value: toml::Value,
) -> Result<(), ScenarioError> {
    let depth = key.split('.').count();
    if depth > MAX_KEY_DEPTH || key.len() > MAX_KEY_LEN {
        return Err(ScenarioError::Field {
            key: shorten(key, 60),
            msg: format!(
                "a key of {depth} parts and {} bytes; keys have at most {MAX_KEY_DEPTH} parts and {MAX_KEY_LEN} bytes",
                key.len()
            ),
        });
    }
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(ScenarioError::Field {
            key: key.into(),
            msg: "empty key segment".into(),
        });
    }
    let mut cur = table;
    for (i, part) in parts[..parts.len() - 1].iter().enumerate() {
        let entry = cur
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()));
        cur = match entry {
            toml::Value::Table(t) => t,
            _ => {
                return Err(ScenarioError::Field {
                    key: key.into(),
                    msg: format!(
                        "{} is a value, not a table, so it has no field {}",
                        parts[..=i].join("."),
                        parts[i + 1]
                    ),
                });
            }
        };
    }
    cur.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

/// Deserializes a typed value from a table; errors name the dotted key.
pub fn from_table<T: serde::de::DeserializeOwned>(
    table: toml::Table,
    prefix: &str,
) -> Result<T, ScenarioError> {
    let result: Result<T, _> = serde_path_to_error::deserialize(toml::Value::Table(table));
    result.map_err(|e| {
        let path = e.path().to_string();
        let key = match (prefix.is_empty(), path.as_str()) {
            (_, ".") | (_, "") => {
                if prefix.is_empty() {
                    "scenario".to_string()
                } else {
                    prefix.to_string()
                }
            }
            (true, p) => p.to_string(),
            (false, p) => format!("{prefix}.{p}"),
        };
        let msg = e.into_inner().to_string().replace('\n', " ");
        // toml appends "in `key`"; the key is already in front.
        let msg = match msg.trim_end().rsplit_once(" in `") {
            Some((head, tail)) if tail.ends_with('`') => head.to_string(),
            _ => msg.trim_end().to_string(),
        };
        ScenarioError::Field { key, msg }
    })
}

impl Scenario {
    /// File (optional) + overrides in order → validated scenario.
    pub fn resolve(
        file: Option<&Path>,
        sets: &[(String, String)],
    ) -> Result<Scenario, ScenarioError> {
        let table = match file {
            Some(p) => {
                let mut t = read_table(p, "--scenario")?;
                rebase_components(&mut t, p.parent().unwrap_or(Path::new(".")));
                t
            }
            None => toml::Table::new(),
        };
        Scenario::resolve_table(table, sets)
    }

    /// Scenario text (named `name` in errors, paths in it relative to `dir`) + overrides.
    pub fn resolve_text(
        text: &str,
        name: &str,
        dir: &Path,
        sets: &[(String, String)],
    ) -> Result<Scenario, ScenarioError> {
        let mut table = parse_table(text, name)?;
        rebase_components(&mut table, dir);
        Scenario::resolve_table(table, sets)
    }

    fn resolve_table(
        mut table: toml::Table,
        sets: &[(String, String)],
    ) -> Result<Scenario, ScenarioError> {
        for (k, v) in sets {
            set_key(&mut table, k, parse_value(v))?;
        }
        let s: Scenario = from_table(table.clone(), "")?;
        s.check_model_keys(table.contains_key("vehicle"), "")?;
        s.validate()?;
        Ok(s)
    }

    /// `vehicle.*` describes the analytic models, `parts.*` and `components` the
    /// multibody one: mixing them is a mistake, not something to ignore.
    pub fn check_model_keys(&self, has_vehicle: bool, prefix: &str) -> Result<(), ScenarioError> {
        let key = |k: &str| {
            if prefix.is_empty() {
                k.to_string()
            } else {
                format!("{prefix}.{k}")
            }
        };
        if self.model == ModelKind::Multibody && has_vehicle {
            return Err(ScenarioError::Field {
                key: key("vehicle"),
                msg: "vehicle.* keys describe the analytic models; with model = multibody the parts come from the component file (change them with parts.<body>.<field>, for example parts.wheel1.mass)".into(),
            });
        }
        Ok(())
    }

    pub fn validate(&self) -> Result<(), ScenarioError> {
        const FIN: &str = "finite";
        self.vehicle.validate().map_err(|e| {
            ScenarioError::range(&format!("vehicle.{}", e.field), e.value, e.allowed)
        })?;
        self.input.force.validate().map_err(|e| {
            ScenarioError::range(&format!("input.force.{}", e.field), e.value, e.allowed)
        })?;
        let beta = self.input.beta;
        if !(beta.is_finite() && beta.abs() < FRAC_PI_2) {
            return Err(ScenarioError::range(
                "input.beta",
                beta,
                "finite with |value| < pi/2 rad (90deg)",
            ));
        }
        let i = &self.initial;
        for (k, v) in [
            ("initial.x", i.x),
            ("initial.xdot", i.xdot),
            ("initial.thetadot", i.thetadot),
        ] {
            if !v.is_finite() {
                return Err(ScenarioError::range(k, v, FIN));
            }
        }
        // Built once here: it checks the component file and gives the handlebar angle.
        let tree = match self.model {
            ModelKind::Multibody => Some(self.multibody_tree()?.0),
            _ => None,
        };
        let (lean, what) = match (self.stop.rule, &tree) {
            (StopRule::Theta, _) => (
                i.theta,
                "|value| < pi/2 rad (the theta stop rule would end the run at once)",
            ),
            (StopRule::Handlebar, Some(tree)) => (
                // The handlebar body's own angle (θ + β for the seed's tree).
                tree.handlebar_angle(i.x, i.theta),
                "a handlebar angle |theta + beta| < pi/2 rad (the handlebar stop rule would end the run at once)",
            ),
            (StopRule::Handlebar, None) => (
                i.theta + beta,
                "|value + input.beta| < pi/2 rad (the handlebar stop rule would end the run at once)",
            ),
        };
        if !(i.theta.is_finite() && lean.abs() < FRAC_PI_2) {
            return Err(ScenarioError::range("initial.theta", i.theta, what));
        }
        let t_end = self.stop.t_end;
        if !(t_end.is_finite() && t_end > 0.0) {
            return Err(ScenarioError::range(
                "stop.t_end",
                t_end,
                "positive and finite (0 < value < inf), in s",
            ));
        }
        if let Some(x_max) = self.stop.x_max
            && !(x_max.is_finite() && x_max > i.x)
        {
            return Err(ScenarioError::range(
                "stop.x_max",
                x_max,
                format!("finite and greater than initial.x = {} m", i.x),
            ));
        }
        let rtol = self.solver.rtol;
        if !(1e-14..=0.1).contains(&rtol) {
            return Err(ScenarioError::range("solver.rtol", rtol, "in [1e-14, 0.1]"));
        }
        let atol = self.solver.atol;
        if !(atol > 0.0 && atol <= 1.0) {
            return Err(ScenarioError::range("solver.atol", atol, "in (0, 1]"));
        }
        if let Some(p) = self.input.push {
            if !p.force.is_finite() {
                return Err(ScenarioError::range("input.push.force", p.force, FIN));
            }
            if !(p.t0.is_finite() && p.t0 >= 0.0) {
                return Err(ScenarioError::range(
                    "input.push.t0",
                    p.t0,
                    "non-negative and finite, in s",
                ));
            }
            if !(p.duration.is_finite() && p.duration > 0.0) {
                return Err(ScenarioError::range(
                    "input.push.duration",
                    p.duration,
                    "positive and finite, in s",
                ));
            }
        }
        let c = &self.control;
        if let Some(v) = &c.design_vehicle {
            v.validate().map_err(|e| {
                ScenarioError::range(
                    &format!("control.design_vehicle.{}", e.field),
                    e.value,
                    e.allowed,
                )
            })?;
        }
        if let Some(q) = c.q.iter().find(|q| !(q.is_finite() && **q >= 0.0)) {
            return Err(ScenarioError::range(
                "control.q",
                *q,
                "non-negative and finite in every entry (Q = diag(q) positive semi-definite)",
            ));
        }
        if !(c.r.is_finite() && c.r > 0.0) {
            return Err(ScenarioError::range(
                "control.r",
                c.r,
                "positive and finite (R > 0)",
            ));
        }
        if !(c.force_limit.is_finite() && c.force_limit > 0.0) {
            return Err(ScenarioError::range(
                "control.force_limit",
                c.force_limit,
                "positive and finite, in N",
            ));
        }
        if !(c.rate_limit.is_finite() && c.rate_limit > 0.0) {
            return Err(ScenarioError::range(
                "control.rate_limit",
                c.rate_limit,
                "positive and finite, in m/s^2",
            ));
        }
        if !(c.target_speed.is_finite() && c.target_speed.abs() <= SPEED_LIMIT) {
            return Err(ScenarioError::range(
                "control.target_speed",
                c.target_speed,
                "at most 20 km/h (5.5556 m/s) in magnitude",
            ));
        }
        if self.model == ModelKind::Multibody {
            if self.input.push.is_some() {
                return Err(ScenarioError::Field {
                    key: "input.push".into(),
                    msg: "a push is not supported on model = multibody yet (use nonlinear)".into(),
                });
            }
        } else if let Some(body) = self.parts.keys().next() {
            return Err(ScenarioError::Field {
                key: format!("parts.{body}"),
                msg: format!(
                    "parts.* change the component file of model = multibody; this scenario has model = {}",
                    self.model.name()
                ),
            });
        } else if self.components.is_some() {
            return Err(ScenarioError::Field {
                key: "components".into(),
                msg: format!(
                    "a component file is for model = multibody; this scenario has model = {}",
                    self.model.name()
                ),
            });
        }
        let dt = self.output.dt;
        // A hair over the cap for the rounding of t_end / dt (0.8 / 8e-7).
        if !(dt.is_finite() && dt > 0.0 && t_end / dt <= MAX_SAMPLES * (1.0 + 1e-12)) {
            return Err(ScenarioError::range(
                "output.dt",
                dt,
                format!(
                    "positive with at most {MAX_SAMPLES:e} samples over stop.t_end = {t_end} s (output.dt >= {:.4e} s)",
                    t_end / MAX_SAMPLES
                ),
            ));
        }
        Ok(())
    }

    /// The LQR design for this scenario's `control` settings, on the design vehicle's
    /// linear model: (the design model, its state space, the gains).
    pub fn lqr_design(&self) -> Result<(Planar, StateSpace, lqr::Lqr), ScenarioError> {
        let c = &self.control;
        let planar = match (&c.design_vehicle, self.model) {
            (Some(v), _) => Planar::new(v, self.input.beta),
            (None, ModelKind::Multibody) => self.multibody_tree()?.1,
            (None, _) => Planar::new(&self.vehicle, self.input.beta),
        };
        let ss = StateSpace::new(&planar);
        let q = lqr::M4::from_diagonal(&lqr::V4::from_column_slice(&c.q));
        let design = lqr::design(&ss.a, &ss.b.column(0).into_owned(), &q, c.r).map_err(|e| {
            let (key, msg) = ("control".into(), e.to_string());
            match e.is_input() {
                true => ScenarioError::Field { key, msg },
                false => ScenarioError::Failed { key, msg },
            }
        })?;
        Ok((planar, ss, design))
    }

    /// The solve this scenario describes (assumes [`Scenario::validate`] passed). With
    /// `control.kind = "lqr"` this designs the gains (which can fail: an unstabilisable
    /// vehicle, an undetectable Q) and runs the reference governor.
    pub fn setup(&self) -> Result<Setup, ScenarioError> {
        let i = &self.initial;
        let mut corners = self.input.force.corners();
        if let Some(p) = self.input.push {
            corners.extend([p.t0, p.t0 + p.duration]);
        }
        let (planar, tree) = match self.model {
            ModelKind::Multibody => {
                let (tree, planar) = self.multibody_tree()?;
                (planar, Some(Arc::new(tree)))
            }
            _ => (Planar::new(&self.vehicle, self.input.beta), None),
        };
        let mut setup = Setup {
            model: self.model,
            planar,
            force: self.input.force.clone(),
            corners,
            y0: State::<4>::new(i.x, i.xdot, i.theta, i.thetadot),
            stop: self.stop.rule,
            t_end: self.stop.t_end,
            x_max: self.stop.x_max,
            opts: Options {
                rtol: self.solver.rtol,
                atol: self.solver.atol,
                ..Options::default()
            },
            method: self.solver.method,
            com_distance: self.vehicle.com_distance,
            push: self.input.push,
            control: None,
            multibody: tree,
        };
        if self.control.kind == ControlKind::Lqr {
            let c = &self.control;
            let (design_planar, _, design) = self.lqr_design()?;
            let reference = Reference {
                x0: i.x,
                v0: i.xdot,
                v_target: c.target_speed,
                rate: c.rate_limit,
            };
            let ctrl = Controller {
                k: design.k,
                reference,
                force_limit: c.force_limit,
                mass: design_planar.k.a,
                g: planar.g,
                beta: planar.beta,
                nonlinear: self.model != ModelKind::Linear,
            };
            setup.control = Some(ctrl);
            let governed = crate::control::govern(&setup);
            if let Some(ctrl) = setup.control.as_mut() {
                ctrl.reference.v_target = governed;
            }
            setup.corners.push(reference_corner(&setup));
        }
        setup.corners.sort_by(f64::total_cmp);
        Ok(setup)
    }
}

impl Scenario {
    /// The component file this scenario names (parsed once per process and path).
    pub fn component_file(&self) -> Result<Arc<ComponentFile>, ScenarioError> {
        load_components(self.components.as_deref())
    }

    /// The scenario as JSON, as files and outputs echo it: without `vehicle` on the
    /// multibody model, whose parts come from its component file.
    pub fn to_json(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(self).expect("a scenario is plain data");
        if self.model == ModelKind::Multibody
            && let Some(o) = v.as_object_mut()
        {
            o.remove("vehicle");
        }
        v
    }

    /// The scenario as a TOML file that reproduces it (`--out DIR/scenario.toml`).
    pub fn to_toml(&self) -> Result<String, String> {
        let mut t = toml::Table::try_from(self).map_err(|e| e.to_string())?;
        if self.model == ModelKind::Multibody {
            t.remove("vehicle");
        }
        // The file lands elsewhere: a relative path would be read against its folder.
        if let Some(p) = &self.components
            && let Ok(abs) = std::path::absolute(p)
        {
            t.insert("components".into(), abs.display().to_string().into());
        }
        toml::to_string(&t).map_err(|e| e.to_string())
    }

    /// The planar cart–pendulum of this scenario: the vehicle's, or for the multibody
    /// model its tree's lumped equivalent.
    pub fn planar(&self) -> Result<Planar, ScenarioError> {
        match self.model {
            ModelKind::Multibody => Ok(self.multibody_tree()?.1),
            _ => Ok(Planar::new(&self.vehicle, self.input.beta)),
        }
    }

    /// The multibody tree for this scenario's parts and β, and its lumped planar
    /// equivalent (φ = θ + the pendulum's centre-of-mass angle at θ = 0).
    pub fn multibody_tree(&self) -> Result<(multibody::Model, Planar), ScenarioError> {
        let mut file = (*self.component_file()?).clone();
        file.apply_parts(&self.parts)
            .map_err(|(key, msg)| ScenarioError::Field { key, msg })?;
        let name = self
            .components
            .clone()
            .unwrap_or_else(|| multibody::file::SEED_TRANSPORTER_NAME.into());
        let tree =
            multibody::Model::build(&file, self.input.beta).map_err(|e| ScenarioError::Field {
                key: "components".into(),
                msg: format!("{name}: {e}"),
            })?;
        tree.check_numbers().map_err(|e| ScenarioError::Field {
            key: "components".into(),
            msg: format!("{name}: {e}"),
        })?;
        let l = tree.lumped();
        let planar = Planar {
            k: crate::vehicle::Constants {
                a: l.a,
                b: l.b,
                c: l.c,
            },
            g: tree.gravity,
            beta: l.com_angle,
        };
        Ok((tree, planar))
    }
}

/// Makes a relative `components` path in a file relative to that file's directory.
pub fn rebase_components(table: &mut toml::Table, dir: &Path) {
    if let Some(toml::Value::String(p)) = table.get_mut("components")
        && Path::new(p.as_str()).is_relative()
        && !dir.as_os_str().is_empty()
    {
        *p = dir.join(&*p).display().to_string();
    }
}

/// Parses a component file once per process (sweeps build a tree per variant).
pub fn load_components(path: Option<&str>) -> Result<Arc<ComponentFile>, ScenarioError> {
    static CACHE: OnceLock<Mutex<HashMap<String, Arc<ComponentFile>>>> = OnceLock::new();
    let key = path.unwrap_or("").to_string();
    let cache = CACHE.get_or_init(Default::default);
    if let Some(f) = cache.lock().map_err(|_| poisoned())?.get(&key) {
        return Ok(f.clone());
    }
    let file = match path {
        None => ComponentFile::parse(
            multibody::file::SEED_TRANSPORTER,
            multibody::file::SEED_TRANSPORTER_NAME,
        )?,
        Some(p) => ComponentFile::parse(&read_text(Path::new(p), "components")?, p)?,
    };
    let file = Arc::new(file);
    cache
        .lock()
        .map_err(|_| poisoned())?
        .insert(key, file.clone());
    Ok(file)
}

fn poisoned() -> ScenarioError {
    ScenarioError::Field {
        key: "components".into(),
        msg: "the component file cache is unusable after an earlier failure".into(),
    }
}

fn reference_corner(setup: &Setup) -> f64 {
    setup
        .control
        .as_ref()
        .map_or(0.0, |c| c.reference.ramp_end())
}

/// A number for a message: plain where that is short, else in exponent form
/// (1e300, not 301 digits).
fn short_number(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && a.is_finite() && !(1e-4..1e7).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}
