//! What a request names, resolved with no file system path from the client: a bundled
//! file by its listed name or TOML content, overrides, and a component file as content or
//! a bundled name (docs/serve.md, "A scenario in a request"). The limits on the work one
//! request may ask for are checked here too.

use super::Limits;
use super::error::ApiError;
use crate::app::{self, ScenarioSpec};
use crate::bundled;
use crate::scenario::{Scenario, ValidScenario};
use crate::study::Study;
use axum::http::StatusCode;
use serde::Deserialize;
use serde_json::{Map, Value};
use utoipa::ToSchema;

/// A scenario: the defaults, a bundled file or TOML text, then overrides in order.
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ScenarioReq {
    /// A bundled scenario's name (`GET /api/bundled`): `scenarios/cruise-limit.toml`.
    pub bundled: Option<String>,
    /// Scenario TOML text.
    pub toml: Option<String>,
    /// Overrides `key: value` in order, as `--set KEY=VALUE` (values with units as text).
    #[serde(default)]
    #[schema(value_type = Object)]
    pub set: Map<String, Value>,
    /// The component file, for `model = "multibody"` or `"spatial"`.
    pub components: Option<ComponentsReq>,
}

/// A component file: bundled (`models/analytic-equivalent.toml`) or uploaded content.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ComponentsReq {
    pub bundled: Option<String>,
    pub toml: Option<String>,
}

/// A study: a bundled file or TOML text.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct StudySource {
    pub bundled: Option<String>,
    pub toml: Option<String>,
}

/// A study and overrides (study keys, axes or base-scenario keys), as `dicycle sweep --set`.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct StudyReq {
    pub study: StudySource,
    #[serde(default)]
    #[schema(value_type = Object)]
    pub set: Map<String, Value>,
    /// The component file of the study's base scenario (bundled or uploaded content),
    /// in place of one its `components` key names.
    pub components: Option<ComponentsReq>,
}

/// The keys that name files: never taken from a client.
const FILE_KEYS: &[&str] = &["components", "scenario_file"];

/// A value of `set` as the text `--set` takes.
fn value_text(key: &str, v: &Value) -> Result<String, ApiError> {
    match v {
        Value::String(s) => Ok(s.clone()),
        Value::Number(n) => Ok(n.to_string()),
        Value::Bool(b) => Ok(b.to_string()),
        _ => Err(ApiError::bad(
            &format!("set.{key}"),
            format!("set.{key}: expected a string or a number"),
        )),
    }
}

fn sets(set: &Map<String, Value>) -> Result<Vec<(String, String)>, ApiError> {
    let mut out = Vec::with_capacity(set.len());
    for (k, v) in set {
        if k.is_empty() {
            return Err(ApiError::bad("set", "set: an empty key"));
        }
        if FILE_KEYS
            .iter()
            .any(|f| k == f || k.ends_with(&format!(".{f}")))
        {
            return Err(ApiError::bad(
                k,
                format!(
                    "{k}: a file is never named by a client; give \"components\": {{\"bundled\": NAME}} or {{\"toml\": CONTENT}}"
                ),
            ));
        }
        out.push((k.clone(), value_text(k, v)?));
    }
    Ok(out)
}

/// A bundled file's text by its listed name; anything else (`../x`) is refused.
fn bundled_text(
    key: &str,
    name: &str,
    list: &[bundled::Bundled],
) -> Result<&'static str, ApiError> {
    list.iter()
        .find(|b| b.path == name)
        .map(|b| b.text)
        .ok_or_else(|| {
            ApiError::bad(
                key,
                format!("{key} = {name:?}: not a bundled file (GET /api/bundled lists them)"),
            )
        })
}

fn parse_toml(key: &str, text: &str) -> Result<toml::Table, ApiError> {
    text.parse::<toml::Table>()
        .map_err(|e| ApiError::bad(key, format!("{key}: TOML parse error: {}", e.message())))
}

/// Takes `components` out of `table` (at its top): a bundled model's name, written
/// relative to the bundled file (`../models/x.toml`); any other file key anywhere in
/// it is refused.
fn take_components(table: &mut toml::Table, key: &str) -> Result<Option<String>, ApiError> {
    let named = match table.remove("components") {
        None => None,
        Some(toml::Value::String(p)) => {
            let name = p.trim_start_matches("../").to_string();
            bundled_text("components", &name, bundled::MODELS)?;
            Some(name)
        }
        Some(_) => {
            return Err(ApiError::bad(
                "components",
                "components: expected a bundled model's name",
            ));
        }
    };
    refuse_file_keys(table, key)?;
    Ok(named)
}

fn refuse_file_keys(table: &toml::Table, at: &str) -> Result<(), ApiError> {
    for (k, v) in table {
        let path = format!("{at}.{k}");
        if FILE_KEYS.contains(&k.as_str()) {
            return Err(ApiError::bad(
                k,
                format!("{path}: a file is never named by a client; give its content instead"),
            ));
        }
        if let toml::Value::Table(t) = v {
            refuse_file_keys(t, &path)?;
        }
    }
    Ok(())
}

/// The component file a request gives (`given`), else the bundled one its TOML names:
/// (its name, its text).
fn component_file(
    given: Option<&ComponentsReq>,
    named: Option<String>,
) -> Result<Option<(String, String)>, ApiError> {
    Ok(match (given, named) {
        (Some(c), _) => Some(components_text(c)?),
        (None, Some(name)) => {
            let text = bundled_text("components", &name, bundled::MODELS)?.to_string();
            Some((name, text))
        }
        (None, None) => None,
    })
}

fn components_text(req: &ComponentsReq) -> Result<(String, String), ApiError> {
    match (&req.bundled, &req.toml) {
        (Some(name), None) => {
            let text = bundled_text("components.bundled", name, bundled::MODELS)?;
            Ok((name.clone(), text.to_string()))
        }
        (None, Some(text)) => Ok(("components.toml".into(), text.clone())),
        _ => Err(ApiError::bad(
            "components",
            "components: give exactly one of bundled and toml",
        )),
    }
}

/// The scenario of a request that runs it, validated, within the limits.
pub fn scenario(req: &ScenarioReq, limits: &Limits) -> Result<ValidScenario, ApiError> {
    let valid = scenario_only(req)?;
    within(&valid, limits)?;
    Ok(valid)
}

/// The scenario of a request that does not run it (linearize, inspect, design): no limit
/// on its t_end.
pub fn scenario_only(req: &ScenarioReq) -> Result<ValidScenario, ApiError> {
    let text = match (&req.bundled, &req.toml) {
        (Some(name), None) => bundled_text("bundled", name, bundled::SCENARIOS)?.to_string(),
        (None, Some(t)) => t.clone(),
        (None, None) => String::new(),
        _ => {
            return Err(ApiError::bad(
                "toml",
                "toml: give bundled or toml, not both",
            ));
        }
    };
    let mut table = parse_toml("toml", &text)?;
    let named = take_components(&mut table, "scenario")?;
    let sets = sets(&req.set)?;
    let text = toml::to_string(&table).map_err(|e| ApiError::failure("toml", e.to_string()))?;
    let mut valid = ScenarioSpec::new().text(text).resolve_with(&sets)?;
    if let Some((name, text)) = component_file(req.components.as_ref(), named)? {
        let s: Scenario = valid.into_scenario();
        valid = s.with_components_text(&name, &text)?.validated()?;
    }
    Ok(valid)
}

/// `stop.t_end` and the samples it asks for, against the limits.
pub fn within(s: &Scenario, limits: &Limits) -> Result<(), ApiError> {
    let t_end = s.stop.t_end;
    // A valid scenario's t_end and dt are finite and positive.
    if t_end > limits.max_t_end {
        return Err(ApiError::limit(
            StatusCode::UNPROCESSABLE_ENTITY,
            "max-t-end",
            format!(
                "stop.t_end = {t_end} s: this server runs at most {} s (dicycle serve --max-t-end)",
                limits.max_t_end
            ),
        ));
    }
    let samples = t_end / s.output.dt;
    if samples > limits.max_samples as f64 {
        return Err(ApiError::limit(
            StatusCode::UNPROCESSABLE_ENTITY,
            "max-samples",
            format!(
                "stop.t_end / output.dt = {samples:.0} samples: this server returns at most {} (dicycle serve --max-samples)",
                limits.max_samples
            ),
        ));
    }
    Ok(())
}

/// The study of a request, within the limits: the grid's variants and its base's t_end.
pub fn study(req: &StudyReq, limits: &Limits) -> Result<Study, ApiError> {
    let (text, name) = match (&req.study.bundled, &req.study.toml) {
        (Some(n), None) => (
            bundled_text("study.bundled", n, bundled::STUDIES)?.to_string(),
            bundled::stem(n).to_string(),
        ),
        (None, Some(t)) => (t.clone(), "study".to_string()),
        _ => {
            return Err(ApiError::bad(
                "study",
                "study: give exactly one of bundled and toml",
            ));
        }
    };
    let mut table = parse_toml("study.toml", &text)?;
    let mut named = None;
    for base in ["scenario", "base"] {
        if let Some(toml::Value::Table(t)) = table.get_mut(base) {
            named = named.or(take_components(t, base)?);
        }
    }
    refuse_file_keys(&table, "study")?;
    let sets: Vec<String> = sets(&req.set)?
        .into_iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect();
    let text = toml::to_string(&table).map_err(|e| ApiError::failure("study", e.to_string()))?;
    let mut study = app::study_from_text(&text, &name, &sets)?;
    if let Some((name, text)) = component_file(req.components.as_ref(), named)? {
        study.base = study.base.clone().with_components_text(&name, &text)?;
    }
    within(&study.base, limits)?;
    let variants = study.count();
    if variants > limits.max_variants {
        return Err(ApiError::limit(
            StatusCode::UNPROCESSABLE_ENTITY,
            "max-variants",
            format!(
                "the study has {variants} variants: this server runs at most {} in one job (dicycle serve --max-variants)",
                limits.max_variants
            ),
        ));
    }
    Ok(study)
}
