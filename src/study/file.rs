//! The study file's schema (docs/studies.md), read with serde: unknown keys are refused,
//! and each error names the dotted key, the value and what is allowed.
//!
//! ```text
//! study.toml ─parse_table─▶ toml::Table ─--set─▶ StudyFile (serde) ─▶ Study
//!                                        scenario_file + [scenario] + --set ─▶ base Scenario
//! ```

use super::axis::{axis_override, flatten, parse_axis};
use super::select::{Constraint, Objective};
use super::{Classify, DEFAULT_MAX_VARIANTS, Mode, Refine, Study, StudyError, bad};
use crate::scenario::{self, Scenario};
use serde::Deserialize;
use std::path::Path;

/// The study-file schema versions this build reads. A file without `schema` is version 1.
pub const SCHEMAS: [i64; 1] = [1];

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    #[allow(dead_code)] // checked before the rest is read (check_schema)
    schema: Option<toml::Value>,
    #[serde(default)]
    name: String,
    #[allow(dead_code)] // for people; not in any output
    description: Option<String>,
    #[serde(default)]
    mode: Mode,
    max_variants: Option<MaxVariants>,
    scenario: Option<toml::Table>,
    scenario_file: Option<String>,
    vary: Option<toml::Table>,
    #[serde(default)]
    constraints: Vec<String>,
    objective: Option<String>,
    refine: Option<RefineFile>,
    classify: Option<ClassifyFile>,
}

/// The keys of a study file, as the unknown-key message lists them.
const STUDY_KEYS: [&str; 12] = [
    "schema",
    "name",
    "description",
    "mode",
    "max_variants",
    "scenario",
    "scenario_file",
    "vary",
    "constraints",
    "objective",
    "refine",
    "classify",
];

#[derive(Deserialize)]
#[serde(try_from = "toml::Value")]
struct MaxVariants(u64);

impl TryFrom<toml::Value> for MaxVariants {
    type Error = String;
    fn try_from(v: toml::Value) -> Result<Self, String> {
        match v {
            toml::Value::Integer(n) if n > 0 => Ok(MaxVariants(n as u64)),
            v => Err(format!("{v}: expected a positive integer")),
        }
    }
}

/// `refine.rounds`, `.zoom`, `.span`: an integer in [1, 1000].
#[derive(Deserialize)]
#[serde(try_from = "toml::Value")]
struct Small(u32);

impl TryFrom<toml::Value> for Small {
    type Error = String;
    fn try_from(v: toml::Value) -> Result<Self, String> {
        match v {
            toml::Value::Integer(n) if (1..=1000).contains(&n) => Ok(Small(n as u32)),
            v => Err(format!("{v}: expected an integer in [1, 1000]")),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RefineFile {
    rounds: Option<Small>,
    zoom: Option<Small>,
    span: Option<Small>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ClassifyFile {
    scheme: Option<Scheme>,
    #[serde(default)]
    boundaries: bool,
}

#[derive(Deserialize)]
#[serde(try_from = "toml::Value")]
struct Scheme;

impl TryFrom<toml::Value> for Scheme {
    type Error = String;
    fn try_from(v: toml::Value) -> Result<Self, String> {
        match v.as_str() {
            Some("table4") => Ok(Scheme),
            _ => Err(format!("{v}: the only scheme is \"table4\"")),
        }
    }
}

impl TryFrom<String> for Mode {
    type Error = String;
    fn try_from(m: String) -> Result<Self, String> {
        match m.as_str() {
            "grid" => Ok(Mode::Grid),
            "zip" => Ok(Mode::Zip),
            _ => Err(format!("{m:?}: expected \"grid\" or \"zip\"")),
        }
    }
}

/// `schema = N`: refused unless this build reads version N.
fn check_schema(table: &toml::Table) -> Result<(), StudyError> {
    match table.get("schema") {
        None => Ok(()),
        Some(toml::Value::Integer(n)) if SCHEMAS.contains(n) => Ok(()),
        Some(v) => Err(bad(
            "schema",
            format!(
                "{v}: unknown study schema version; this dicycle reads schema {}",
                SCHEMAS.map(|s| s.to_string()).join(", ")
            ),
        )),
    }
}

/// serde's messages as this project says them: "unknown field `k`, expected one of `a`"
/// names the keys; the schema's own type names become what a person writes.
fn plain_message(e: StudyError) -> StudyError {
    let StudyError::Field { key, msg } = e else {
        return e;
    };
    if msg.starts_with("unknown field") {
        let allowed = match key.split_once('.') {
            None => STUDY_KEYS.join(", "),
            Some(_) => msg
                .split_once("expected ")
                .map_or(String::new(), |(_, t)| t.replace('`', "")),
        };
        let msg = format!("unknown key; expected {allowed}");
        return StudyError::Field { key, msg };
    }
    let msg = msg
        .replace("struct RefineFile", "a table { rounds, zoom, span }")
        .replace(
            "struct ClassifyFile",
            "a table { scheme = \"table4\", boundaries = true }",
        )
        .replace("expected a map", "expected a table")
        .replace(
            "expected a sequence",
            "expected a list of strings such as [\"max_speed.v <= 20 km/h\"]",
        );
    StudyError::Field { key, msg }
}

/// The base scenario: `scenario_file`, then `[scenario]` over it, then the `--set`s.
fn base_scenario(
    file: Option<String>,
    inline: Option<toml::Table>,
    dir: &Path,
    sets: &[(&str, &str)],
) -> Result<Scenario, StudyError> {
    let mut base = match file {
        Some(p) if p.is_empty() => {
            return Err(bad(
                "scenario_file",
                "empty: expected the path of a scenario file (relative to the study file)",
            ));
        }
        Some(p) => {
            let path = dir.join(p);
            let mut t = scenario::read_table(&path, "scenario_file")?;
            scenario::rebase_components(&mut t, path.parent().unwrap_or(dir));
            t
        }
        None => toml::Table::new(),
    };
    if let Some(mut inline) = inline {
        scenario::rebase_components(&mut inline, dir);
        base.extend(inline);
    }
    scenario::version::migrate(&mut base, "scenario")?;
    for (k, v) in sets {
        scenario::set_key(&mut base, k, scenario::parse_value(v))?;
    }
    let has_vehicle = base.contains_key("vehicle");
    let base: Scenario = scenario::from_table(base, "scenario")?;
    base.check_model_keys(has_vehicle, "scenario")?;
    base.validate()?;
    Ok(base)
}

fn refine_of(r: RefineFile) -> Result<Refine, StudyError> {
    let get = |v: Option<Small>, default: u32| v.map_or(default, |s| s.0);
    let r = Refine {
        rounds: get(r.rounds, 1),
        zoom: get(r.zoom, 10),
        span: get(r.span, 1),
    };
    if 1_000_000 % r.zoom != 0 {
        return Err(bad(
            "refine.zoom",
            format!(
                "{}: must divide a power of ten (2, 4, 5, 10, 20, 25, 50, 100, ...) so the zoomed grid stays an exact decimal",
                r.zoom
            ),
        ));
    }
    Ok(r)
}

impl Study {
    /// Reads a study file; `sets` apply to the study's own keys (`max_variants=…`) or,
    /// for any other key, to its base scenario (`model=…`, `solver.rtol=…`).
    pub fn load(path: &Path, sets: &[(String, String)]) -> Result<Study, StudyError> {
        let table = scenario::read_table(path, "study file")?;
        Study::from_table(table, path.parent().unwrap_or(Path::new(".")), sets)
    }

    /// Study text, named `name` in errors; a `scenario_file` in it is relative to `dir`.
    pub fn parse(
        text: &str,
        name: &str,
        dir: &Path,
        sets: &[(String, String)],
    ) -> Result<Study, StudyError> {
        Study::from_table(scenario::parse_table(text, name)?, dir, sets)
    }

    /// A parsed study file; a `scenario_file` in it is relative to `dir`.
    pub fn from_table(
        mut table: toml::Table,
        dir: &Path,
        sets: &[(String, String)],
    ) -> Result<Study, StudyError> {
        let mut vary_sets = vec![];
        let mut base_sets = vec![];
        for (k, v) in sets {
            if let Some(axis) = k.strip_prefix("vary.") {
                vary_sets.push((axis.to_string(), axis_override(k, v)?));
            } else if STUDY_KEYS.contains(&k.split('.').next().unwrap_or("")) {
                scenario::set_key(&mut table, k, scenario::parse_value(v))?;
            } else {
                base_sets.push((k.as_str(), v.as_str()));
            }
        }
        check_schema(&table)?;
        let f: StudyFile = crate::text::from_table(table, "").map_err(plain_message)?;
        let base = base_scenario(f.scenario_file, f.scenario, dir, &base_sets)?;
        let constraints = (f.constraints.iter().enumerate())
            .map(|(i, c)| Constraint::parse(c).map_err(|e| bad(&format!("constraints[{i}]"), e)))
            .collect::<Result<_, _>>()?;
        let objective = (f.objective.as_deref())
            .map(|t| Objective::parse(t).map_err(|e| bad("objective", e)))
            .transpose()?;
        let refine = f.refine.map(refine_of).transpose()?;
        let classify = match f.classify {
            Some(ClassifyFile { scheme: None, .. }) => {
                return Err(bad(
                    "classify.scheme",
                    "missing; the only scheme is \"table4\"",
                ));
            }
            Some(c) => Some(Classify {
                boundaries: c.boundaries,
            }),
            None => None,
        };
        let vary = f
            .vary
            .ok_or_else(|| bad("vary", "missing: a study varies at least one key"))?;
        let mut leaves = Vec::new();
        flatten("", vary, &mut leaves);
        // `--set vary.KEY=…` replaces that axis, or adds one.
        for (k, v) in vary_sets {
            match leaves.iter_mut().find(|(lk, _)| *lk == k) {
                Some(leaf) => leaf.1 = v,
                None => leaves.push((k, v)),
            }
        }
        let axes = leaves
            .into_iter()
            .map(|(k, v)| parse_axis(&k, v))
            .collect::<Result<Vec<_>, _>>()?;
        if axes.is_empty() {
            return Err(bad("vary", "empty: a study varies at least one key"));
        }
        let multibody = base.model.uses_tree()
            || axes
                .iter()
                .any(|a| matches!(a, super::Axis::Model(m) if m.iter().any(|k| k.uses_tree())));
        if let Some(a) = axes
            .iter()
            .find(|a| multibody && a.param().is_some_and(|p| p.is_vehicle()))
        {
            return Err(bad(
                &format!("vary.{}", a.key()),
                "vehicle.* keys describe the analytic models and do nothing on model = multibody or spatial; vary parts.<body>.<field> instead (for example parts.wheel1.mass)",
            ));
        }
        let study = Study {
            name: f.name,
            base,
            mode: f.mode,
            axes,
            constraints,
            objective,
            refine,
            classify,
            max_variants: f.max_variants.map_or(DEFAULT_MAX_VARIANTS, |m| m.0),
        };
        study.check()?;
        Ok(study)
    }
}
