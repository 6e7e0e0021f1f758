//! The JSON endpoints over `app` that answer at once: the key registry, the bundled
//! files, simulate, linearize, inspect, control design, optimize (docs/serve.md).

use super::error::{ApiError, ErrorBody};
use super::request::{self, ScenarioReq, StudyReq};
use super::{ApiJson, Shared};
use crate::app;
use crate::bundled;
use crate::output;
use crate::scenario::keys::{self, KEYS};
use axum::Json;
use axum::extract::{Path, State};
use axum::http::header;
use axum::response::IntoResponse;
use serde::Deserialize;
use serde_json::{Map, Value, json};
use utoipa::ToSchema;

/// Runs `f` on the blocking pool: a solve must not stall the server's event loop.
pub async fn blocking<T: Send + 'static>(
    f: impl FnOnce() -> Result<T, ApiError> + Send + 'static,
) -> Result<T, ApiError> {
    tokio::task::spawn_blocking(f)
        .await
        .map_err(|e| ApiError::failure("server", format!("server: the task failed: {e}")))?
}

fn unit_of(k: &keys::Key) -> Option<&'static str> {
    k.dim.map(|d| d.si_unit())
}

fn bound(v: f64) -> Value {
    match v.is_finite() {
        true => json!(v),
        false => Value::Null,
    }
}

/// The key registry: every scenario key with its group, unit, doc, default and range
/// (plain text; the docs' Markdown under `markdown`) and a name key's `choices`.
#[utoipa::path(get, path = "/api/keys", responses((status = 200, description = "the key registry", body = Object)))]
pub async fn keys() -> Json<Value> {
    let keys: Vec<Value> = KEYS
        .iter()
        .map(|k| {
            let range = k.allowed.range.map(|r| {
                json!({"lo": bound(r.lo), "lo_closed": r.lo_closed, "hi": bound(r.hi), "hi_closed": r.hi_closed})
            });
            json!({
                "name": k.name,
                "group": format!("{:?}", k.group).to_lowercase(),
                "unit": unit_of(k),
                "quantity": k.dim.map(crate::units::kind_name),
                "doc": keys::plain(k.doc),
                "default": keys::plain(&k.default_text()),
                "number": k.is_number(),
                "range": range,
                "allowed": keys::plain(k.allowed.text),
                "choices": keys::choices(k),
                "markdown": {"doc": k.doc, "default": k.default_text(), "allowed": k.allowed.text},
            })
        })
        .collect();
    let mut groups: Vec<String> = vec![];
    for k in KEYS {
        let g = format!("{:?}", k.group).to_lowercase();
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    Json(json!({"groups": groups, "keys": keys}))
}

/// A bundled file's first comment line, as its title.
fn title(text: &str) -> String {
    text.lines()
        .next()
        .and_then(|l| l.strip_prefix('#'))
        .unwrap_or("")
        .trim()
        .to_string()
}

fn listing(files: &[bundled::Bundled]) -> Value {
    files
        .iter()
        .map(|b| json!({"name": b.path, "title": title(b.text)}))
        .collect()
}

/// The bundled scenarios, studies and component files.
#[utoipa::path(get, path = "/api/bundled", responses((status = 200, body = Object)))]
pub async fn bundled_list() -> Json<Value> {
    Json(json!({
        "scenarios": listing(bundled::SCENARIOS),
        "studies": listing(bundled::STUDIES),
        "components": listing(bundled::MODELS),
    }))
}

/// A bundled file's text.
#[utoipa::path(get, path = "/api/bundled/{path}", params(("path" = String, Path, description = "a name from GET /api/bundled")),
    responses((status = 200, body = String, content_type = "text/plain"), (status = 404, body = ErrorBody)))]
pub async fn bundled_file(Path(path): Path<String>) -> Result<impl IntoResponse, ApiError> {
    let b = bundled::SCENARIOS
        .iter()
        .chain(bundled::STUDIES)
        .chain(bundled::MODELS)
        .find(|b| b.path == path)
        .ok_or_else(|| ApiError::not_found("path", format!("{path:?}: not a bundled file")))?;
    Ok((
        [(header::CONTENT_TYPE, "text/plain; charset=utf-8")],
        b.text,
    ))
}

/// A request to simulate.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SimulateRequest {
    #[serde(default)]
    pub scenario: ScenarioReq,
    /// Return the trajectory every `output.dt` (default true).
    pub samples: Option<bool>,
    /// Only these trajectory columns (names without units).
    pub channels: Option<Vec<String>>,
    /// Also return `player`: the 3D viewer's run data, as `dicycle simulate --animate`
    /// embeds it (default false).
    pub player: Option<bool>,
}

/// A request that runs one scenario.
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ScenarioRequest {
    #[serde(default)]
    pub scenario: ScenarioReq,
}

/// trajectory.csv as columns: `name [unit]` headers split into names and units.
fn columns(csv: &str, only: Option<&[String]>) -> (Map<String, Value>, Map<String, Value>) {
    let mut lines = csv.lines();
    let header: Vec<(String, String)> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(|h| match h.split_once(" [") {
            Some((n, u)) => (n.to_string(), u.trim_end_matches(']').to_string()),
            None => (h.to_string(), String::new()),
        })
        .collect();
    let keep: Vec<bool> = header
        .iter()
        .map(|(n, _)| n == "t" || only.is_none_or(|o| o.iter().any(|c| c == n)))
        .collect();
    let mut cols: Vec<Vec<Value>> = vec![vec![]; header.len()];
    for line in lines {
        for (i, v) in line.split(',').enumerate() {
            if i < cols.len() && keep[i] {
                cols[i].push(v.parse::<f64>().map_or(Value::Null, |x| json!(x)));
            }
        }
    }
    let (mut traj, mut units) = (Map::new(), Map::new());
    for (((n, u), c), k) in header.into_iter().zip(cols).zip(keep) {
        if k {
            units.insert(n.clone(), u.into());
            traj.insert(n, c.into());
        }
    }
    (traj, units)
}

struct Sim {
    sim: app::Simulated,
    csv: Option<String>,
}

fn run_sim(s: &Shared, req: &ScenarioReq, sampled: bool) -> Result<Sim, ApiError> {
    let scenario = request::scenario(req, &s.limits)?;
    let sim = app::simulate(app::Simulate::new(scenario).sampled(sampled))?;
    let csv = sim
        .samples
        .as_deref()
        .map(|samples| output::trajectory_csv(&sim.run, samples));
    Ok(Sim { sim, csv })
}

/// Simulates a scenario: the summary `dicycle simulate --format json` prints, the
/// trajectory as columns with units, and the resolved scenario.
#[utoipa::path(post, path = "/api/simulate", request_body = SimulateRequest,
    responses((status = 415, body = ErrorBody), (status = 200, body = Object), (status = 400, body = ErrorBody), (status = 413, body = ErrorBody),
        (status = 422, body = ErrorBody), (status = 500, body = ErrorBody)))]
pub async fn simulate(
    State(s): State<Shared>,
    ApiJson(req): ApiJson<SimulateRequest>,
) -> Result<Json<Value>, ApiError> {
    blocking(move || {
        let (samples, player) = (req.samples.unwrap_or(true), req.player.unwrap_or(false));
        let Sim { sim, csv } = run_sim(&s, &req.scenario, samples || player)?;
        let (sc, run) = (&sim.scenario, &sim.run);
        let toml = sc.to_toml().map_err(|e| ApiError::failure("scenario", e))?;
        let mut v = json!({
            "title": output::run_title(sc),
            "summary": output::run_json(sc, run),
            "scenario_toml": toml,
        });
        if player {
            let (_, data) = output::simulation::write_simulation(&sim, None, false, true)?;
            v["player"] = data.into();
        }
        if let Some(csv) = csv.filter(|_| samples) {
            let (traj, units) = columns(&csv, req.channels.as_deref());
            v["trajectory"] = traj.into();
            v["units"] = units.into();
        }
        Ok(Json(v))
    })
    .await
}

/// The exact trajectory.csv and scenario.toml `dicycle simulate --out` writes.
#[utoipa::path(post, path = "/api/simulate/files", request_body = ScenarioRequest,
    responses((status = 500, body = ErrorBody), (status = 415, body = ErrorBody), (status = 413, body = ErrorBody), (status = 200, body = Object), (status = 400, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub async fn simulate_files(
    State(s): State<Shared>,
    ApiJson(req): ApiJson<ScenarioRequest>,
) -> Result<Json<Value>, ApiError> {
    blocking(move || {
        let Sim { sim, csv } = run_sim(&s, &req.scenario, true)?;
        let toml = sim
            .scenario
            .to_toml()
            .map_err(|e| ApiError::failure("scenario", e))?;
        Ok(Json(json!({"trajectory_csv": csv, "scenario_toml": toml})))
    })
    .await
}

/// A, B, eigenvalues and trim, as `dicycle linearize --format json`.
#[utoipa::path(post, path = "/api/linearize", request_body = ScenarioRequest,
    responses((status = 500, body = ErrorBody), (status = 422, body = ErrorBody), (status = 415, body = ErrorBody), (status = 413, body = ErrorBody), (status = 200, body = Object), (status = 400, body = ErrorBody)))]
pub async fn linearize(ApiJson(req): ApiJson<ScenarioRequest>) -> Result<Json<Value>, ApiError> {
    blocking(move || {
        let sc = request::scenario_only(&req.scenario)?;
        if sc.model == crate::model::ModelKind::Spatial {
            let (p, l) = app::linearize_spatial(&sc)?;
            return Ok(Json(output::spatial::linearize_json(&p, &l)));
        }
        let p = app::linearize(&sc)?;
        Ok(Json(output::linearize_json(&sc, &p)))
    })
    .await
}

/// A request to inspect a component model.
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct InspectRequest {
    pub components: Option<request::ComponentsReq>,
    /// `parts.<body>.<field>` and `input.beta` overrides.
    #[serde(default)]
    #[schema(value_type = Object)]
    pub set: Map<String, Value>,
    /// The spatial model's parameters instead of the tree's.
    #[serde(default)]
    pub spatial: bool,
}

/// Every body, the merged links and the lumped planar equivalent, as `dicycle inspect --format json`.
#[utoipa::path(post, path = "/api/inspect", request_body = InspectRequest,
    responses((status = 500, body = ErrorBody), (status = 422, body = ErrorBody), (status = 415, body = ErrorBody), (status = 413, body = ErrorBody), (status = 200, body = Object), (status = 400, body = ErrorBody)))]
pub async fn inspect(ApiJson(req): ApiJson<InspectRequest>) -> Result<Json<Value>, ApiError> {
    blocking(move || {
        for k in req.set.keys() {
            if !(k.starts_with("parts.") || k == "input.beta") {
                return Err(ApiError::bad(
                    k,
                    format!("{k}: inspect takes parts.<body>.<field> and input.beta"),
                ));
            }
        }
        let mut set = Map::new();
        set.insert(
            "model".into(),
            if req.spatial { "spatial" } else { "multibody" }.into(),
        );
        set.extend(req.set.clone());
        let sreq = ScenarioReq {
            set,
            components: req.components.clone(),
            ..Default::default()
        };
        let sc = request::scenario_only(&sreq)?;
        let source = sc
            .components
            .clone()
            .unwrap_or_else(|| "models/seed-transporter.toml (built in)".into());
        if let Some(p) = sc.spatial() {
            return Ok(Json(output::spatial::inspect_json(&source, &p.params)));
        }
        let tree = sc
            .tree()
            .ok_or_else(|| ApiError::failure("components", "inspect: no multibody tree"))?;
        Ok(Json(output::multibody::inspect_json(&source, tree)))
    })
    .await
}

/// K, P and the closed-loop poles, as `dicycle control design --format json`.
#[utoipa::path(post, path = "/api/control/design", request_body = ScenarioRequest,
    responses((status = 500, body = ErrorBody), (status = 422, body = ErrorBody), (status = 415, body = ErrorBody), (status = 413, body = ErrorBody), (status = 200, body = Object), (status = 400, body = ErrorBody)))]
pub async fn design(ApiJson(req): ApiJson<ScenarioRequest>) -> Result<Json<Value>, ApiError> {
    blocking(move || {
        let sc = request::scenario_only(&req.scenario)?;
        Ok(Json(output::control::design_json(&app::design(&sc)?)))
    })
    .await
}

/// A study and the optimiser's tolerance.
#[derive(Debug, Clone, Deserialize, ToSchema)]
pub struct OptimizeRequest {
    #[serde(flatten)]
    pub study: StudyReq,
    /// The final mesh as a fraction of each range, in (0, 1) (default 1e-10, as the CLI).
    pub tol: Option<f64>,
}

/// A pattern search from the grid's best, as `dicycle optimize --format json`; one of
/// the `--max-jobs` slots while it runs.
#[utoipa::path(post, path = "/api/optimize", request_body = OptimizeRequest,
    responses((status = 500, body = ErrorBody), (status = 422, body = ErrorBody), (status = 415, body = ErrorBody), (status = 413, body = ErrorBody), (status = 200, body = Object), (status = 400, body = ErrorBody), (status = 429, body = ErrorBody)))]
pub async fn optimize(
    State(s): State<Shared>,
    ApiJson(req): ApiJson<OptimizeRequest>,
) -> Result<Json<Value>, ApiError> {
    let slot = s.job_slot()?;
    blocking(move || {
        let _slot = slot;
        let study = request::study(&req.study, &s.limits)?;
        let opt = app::optimize(app::Optimize {
            study: &study,
            tol: req.tol.unwrap_or(1e-10),
        })?;
        Ok(Json(output::optimize_json(&study, &opt)))
    })
    .await
}
