//! Sweep jobs: a study run in the background into `DATA/jobs/<id>/sweep/` (the folder
//! `dicycle sweep --out` writes), its progress and rows streamed as Server-Sent Events,
//! cancellable, and carried on with the sweep's own resume after a restart (docs/serve.md,
//! "Sweep jobs").

use super::error::{ApiError, ErrorBody, ErrorInfo};
use super::request::{self, StudyReq};
use super::{ApiJson, Shared, Slot};
use crate::app;
use crate::output;
use axum::Json;
use axum::extract::{Path, State};
use axum::http::{StatusCode, header};
use axum::response::IntoResponse;
use axum::response::sse::{Event, KeepAlive, Sse};
use serde::Serialize;
use serde_json::{Value, json};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use utoipa::ToSchema;

/// A job's state, as `JobStatus.state` names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum JobState {
    Running,
    Done,
    Cancelled,
    Failed,
}

/// A job as `GET /api/jobs/{id}` shows it.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct JobStatus {
    pub id: String,
    pub study: String,
    pub state: JobState,
    /// Rows finished in the current round, of `total`.
    pub done: u64,
    pub total: u64,
    /// "grid", "refine 1", ...
    pub round: String,
    pub error: Option<ErrorInfo>,
    /// The study's varied keys: the columns of a `row` event that are inputs; the
    /// others are its outputs (metrics).
    pub varied: Vec<String>,
}

pub struct Job {
    pub id: String,
    study: String,
    varied: Vec<String>,
    dir: PathBuf,
    done: AtomicU64,
    total: AtomicU64,
    cancel: AtomicBool,
    /// The server is stopping: a cancelled run is left to resume, not marked cancelled.
    stopping: AtomicBool,
    inner: Mutex<(JobState, String, Option<ErrorInfo>, Option<Value>)>,
    /// Bumped after each block of rows and at the end: the event streams wait on it.
    tick: tokio::sync::watch::Sender<u64>,
}

impl Job {
    pub fn status(&self) -> JobStatus {
        let g = self.inner.lock().expect("job lock");
        JobStatus {
            id: self.id.clone(),
            study: self.study.clone(),
            state: g.0,
            done: self.done.load(Ordering::Relaxed),
            total: self.total.load(Ordering::Relaxed),
            round: g.1.clone(),
            error: g.2.clone(),
            varied: self.varied.clone(),
        }
    }

    fn sweep_dir(&self) -> PathBuf {
        self.dir.join("sweep")
    }

    fn bump(&self) {
        self.tick.send_modify(|t| *t += 1);
    }
}

fn new_id() -> String {
    use std::time::{SystemTime, UNIX_EPOCH};
    static N: AtomicU64 = AtomicU64::new(0);
    let ms = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_millis());
    format!("j{ms}-{}", N.fetch_add(1, Ordering::Relaxed))
}

/// Starts (or, with `resume`, carries on) the job of `req` in `dir` on its own thread.
pub fn start(
    s: &Shared,
    id: String,
    dir: PathBuf,
    req: StudyReq,
    slot: Slot,
    resume: bool,
) -> Result<Arc<Job>, ApiError> {
    let study = request::study(&req, &s.limits)?;
    std::fs::create_dir_all(&dir)
        .map_err(|e| ApiError::failure("data-dir", format!("{}: {e}", dir.display())))?;
    let saved = serde_json::to_vec_pretty(&request_json(&req)).expect("plain data");
    output::files::write_file(&dir.join("request.json"), &saved)
        .map_err(|e| ApiError::failure("data-dir", e))?;
    let job = Arc::new(Job {
        id,
        study: study.name.clone(),
        varied: study.axes.iter().map(|a| a.key().to_string()).collect(),
        dir,
        done: AtomicU64::new(0),
        total: AtomicU64::new(study.count()),
        cancel: AtomicBool::new(false),
        stopping: AtomicBool::new(false),
        inner: Mutex::new((JobState::Running, "grid".into(), None, None)),
        tick: tokio::sync::watch::channel(0).0,
    });
    let j = job.clone();
    std::thread::spawn(move || {
        let _slot = slot;
        run(&j, &study, resume);
    });
    Ok(job)
}

fn request_json(req: &StudyReq) -> Value {
    let components = req
        .components
        .as_ref()
        .map(|c| json!({"bundled": c.bundled, "toml": c.toml}));
    json!({"study": {"bundled": req.study.bundled, "toml": req.study.toml}, "set": req.set, "components": components})
}

fn run(job: &Job, study: &crate::study::Study, resume: bool) {
    let tell = |p: crate::study::Progress<'_>| {
        job.done.store(p.done, Ordering::Relaxed);
        job.total.store(p.total, Ordering::Relaxed);
        job.inner.lock().expect("job lock").1 = p.label.to_string();
        job.bump();
    };
    let out = app::sweep_until(
        app::Sweep {
            study,
            out: Some(job.sweep_dir()),
            resume,
            progress: Some(&tell),
            keep_rows: false,
            shard: None,
            parquet: false,
        },
        &job.cancel,
    );
    let (state, error, summary) = match out {
        Ok(swept) => {
            let json = output::sweep_json(&swept);
            let text = format!("{json:#}\n");
            let written =
                output::files::write_file(&job.sweep_dir().join("summary.json"), text.as_bytes());
            match written {
                Ok(()) => (JobState::Done, None, Some(json)),
                Err(e) => (
                    JobState::Failed,
                    Some(ApiError::failure("data-dir", e).info),
                    None,
                ),
            }
        }
        Err(_) if job.cancel.load(Ordering::Relaxed) => (JobState::Cancelled, None, None),
        Err(e) => (
            JobState::Failed,
            Some(ApiError::from_app(e, "study").info),
            None,
        ),
    };
    if !job.stopping.load(Ordering::Relaxed) {
        let marker = serde_json::to_vec(&json!({"state": state})).expect("plain data");
        let _ = output::files::write_file(&job.dir.join("state.json"), &marker);
    }
    *job.inner.lock().expect("job lock") = (state, "grid".into(), error, summary);
    job.bump();
}

/// Starts a sweep job.
#[utoipa::path(post, path = "/api/jobs", request_body = StudyReq,
    responses((status = 201, body = JobStatus), (status = 400, body = ErrorBody), (status = 413, body = ErrorBody), (status = 415, body = ErrorBody), (status = 422, body = ErrorBody), (status = 429, body = ErrorBody), (status = 500, body = ErrorBody)))]
pub async fn create(
    State(s): State<Shared>,
    ApiJson(req): ApiJson<StudyReq>,
) -> Result<impl IntoResponse, ApiError> {
    let slot = s.job_slot()?;
    let st = s.clone();
    let job = super::api::blocking(move || {
        let id = new_id();
        let dir = st.data_dir.join("jobs").join(&id);
        start(&st, id, dir, req, slot, false)
    })
    .await?;
    s.jobs.lock().expect("jobs lock").push(job.clone());
    Ok((StatusCode::CREATED, Json(job.status())))
}

/// Every job, newest first.
#[utoipa::path(get, path = "/api/jobs", responses((status = 200, body = Vec<JobStatus>)))]
pub async fn list(State(s): State<Shared>) -> Json<Vec<JobStatus>> {
    let jobs = s.jobs.lock().expect("jobs lock");
    Json(jobs.iter().rev().map(|j| j.status()).collect())
}

fn find(s: &Shared, id: &str) -> Result<Arc<Job>, ApiError> {
    s.jobs
        .lock()
        .expect("jobs lock")
        .iter()
        .find(|j| j.id == id)
        .cloned()
        .ok_or_else(|| ApiError::not_found("id", format!("job {id:?}: no such job")))
}

/// One job's status.
#[utoipa::path(get, path = "/api/jobs/{id}", params(("id" = String, Path)),
    responses((status = 200, body = JobStatus), (status = 404, body = ErrorBody)))]
pub async fn status(
    State(s): State<Shared>,
    Path(id): Path<String>,
) -> Result<Json<JobStatus>, ApiError> {
    Ok(Json(find(&s, &id)?.status()))
}

/// Cancels a running job after its current block of rows (they stay on disk).
#[utoipa::path(delete, path = "/api/jobs/{id}", params(("id" = String, Path)),
    responses((status = 200, body = JobStatus), (status = 404, body = ErrorBody)))]
pub async fn cancel(
    State(s): State<Shared>,
    Path(id): Path<String>,
) -> Result<Json<JobStatus>, ApiError> {
    let job = find(&s, &id)?;
    job.cancel.store(true, Ordering::Relaxed);
    Ok(Json(job.status()))
}

/// The grid's variants.csv, byte for byte what `dicycle sweep --out` writes (the rows
/// so far while the job runs).
#[utoipa::path(get, path = "/api/jobs/{id}/variants.csv", params(("id" = String, Path)),
    responses((status = 200, body = String, content_type = "text/csv"), (status = 404, body = ErrorBody)))]
pub async fn variants(
    State(s): State<Shared>,
    Path(id): Path<String>,
) -> Result<impl IntoResponse, ApiError> {
    let job = find(&s, &id)?;
    let bytes = std::fs::read(job.sweep_dir().join("variants.csv")).unwrap_or_default();
    Ok(([(header::CONTENT_TYPE, "text/csv; charset=utf-8")], bytes))
}

/// The finished sweep's summary, as `dicycle sweep --format json`.
#[utoipa::path(get, path = "/api/jobs/{id}/summary", params(("id" = String, Path)),
    responses((status = 200, body = Object), (status = 404, body = ErrorBody), (status = 409, body = ErrorBody)))]
pub async fn summary(
    State(s): State<Shared>,
    Path(id): Path<String>,
) -> Result<Json<Value>, ApiError> {
    let job = find(&s, &id)?;
    if let Some(v) = &job.inner.lock().expect("job lock").3 {
        return Ok(Json(v.clone()));
    }
    let path = job.sweep_dir().join("summary.json");
    match std::fs::read(&path)
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok())
    {
        Some(v) => Ok(Json(v)),
        None => Err(ApiError::new(
            StatusCode::CONFLICT,
            "bad_input",
            "id",
            format!("job {id}: not done"),
        )),
    }
}

/// The complete rows of variants.csv after the first `skip` bytes, as JSON objects keyed
/// by its columns; returns how many bytes they took.
fn new_rows(path: &std::path::Path, header: &mut Vec<String>, skip: usize) -> (Vec<Value>, usize) {
    let Ok(bytes) = std::fs::read(path) else {
        return (vec![], skip);
    };
    let Some(end) = bytes.iter().rposition(|b| *b == b'\n') else {
        return (vec![], skip);
    };
    if end < skip {
        return (vec![], skip);
    }
    let text = String::from_utf8_lossy(&bytes[skip..=end]);
    let mut rows = vec![];
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(text.as_bytes());
    for rec in r.records().flatten() {
        if header.is_empty() {
            *header = rec.iter().map(str::to_string).collect();
            continue;
        }
        let obj: serde_json::Map<String, Value> = header
            .iter()
            .zip(rec.iter())
            .map(|(h, v)| {
                (
                    h.clone(),
                    v.parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .map_or(json!(v), |x| json!(x)),
                )
            })
            .collect();
        rows.push(Value::Object(obj));
    }
    (rows, end + 1)
}

/// The job's events: every row so far, then `progress` and `row` events as they come,
/// and `done` with the final status (and the summary).
#[utoipa::path(get, path = "/api/jobs/{id}/events", params(("id" = String, Path)),
    responses((status = 200, description = "text/event-stream: progress, row, done"), (status = 404, body = ErrorBody)))]
pub async fn events(
    State(s): State<Shared>,
    Path(id): Path<String>,
) -> Result<impl IntoResponse, ApiError> {
    let job = find(&s, &id)?;
    let mut tick = job.tick.subscribe();
    let stream = async_stream(move |tx: tokio::sync::mpsc::Sender<Event>| async move {
        let (mut header, mut skip) = (vec![], 0usize);
        let path = job.sweep_dir().join("variants.csv");
        loop {
            let status = job.status();
            let (rows, next) = new_rows(&path, &mut header, skip);
            skip = next;
            for r in rows {
                if tx
                    .send(Event::default().event("row").data(r.to_string()))
                    .await
                    .is_err()
                {
                    return;
                }
            }
            let p = json!({"done": status.done, "total": status.total, "round": status.round});
            if tx
                .send(Event::default().event("progress").data(p.to_string()))
                .await
                .is_err()
            {
                return;
            }
            if status.state != JobState::Running {
                let summary = job.inner.lock().expect("job lock").3.clone();
                let mut done = serde_json::to_value(&status).expect("plain data");
                done["summary"] = summary.unwrap_or(Value::Null);
                let _ = tx
                    .send(Event::default().event("done").data(done.to_string()))
                    .await;
                return;
            }
            let _ = tokio::time::timeout(Duration::from_secs(1), tick.changed()).await;
        }
    });
    Ok(Sse::new(stream).keep_alive(KeepAlive::new().interval(Duration::from_secs(15))))
}

/// A stream of events fed by `f` through a channel.
fn async_stream<F, Fut>(
    f: F,
) -> impl futures_util::Stream<Item = Result<Event, std::convert::Infallible>>
where
    F: FnOnce(tokio::sync::mpsc::Sender<Event>) -> Fut,
    Fut: std::future::Future<Output = ()> + Send + 'static,
{
    let (tx, rx) = tokio::sync::mpsc::channel(64);
    tokio::spawn(f(tx));
    futures_util::StreamExt::map(tokio_stream::wrappers::ReceiverStream::new(rx), Ok)
}

/// Jobs found in `DATA/jobs` at start: finished ones listed, unfinished ones carried on
/// with the sweep's resume (each takes a job slot; beyond `--max-jobs` they wait for the
/// next start).
pub fn restore(s: &Shared) {
    let Ok(entries) = std::fs::read_dir(s.data_dir.join("jobs")) else {
        return;
    };
    let mut dirs: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
    dirs.sort();
    for dir in dirs {
        let Some(id) = dir.file_name().map(|n| n.to_string_lossy().to_string()) else {
            continue;
        };
        let Some(req) = std::fs::read(dir.join("request.json"))
            .ok()
            .and_then(|b| serde_json::from_slice::<StudyReq>(&b).ok())
        else {
            continue;
        };
        let finished = std::fs::read(dir.join("state.json"))
            .ok()
            .and_then(|b| serde_json::from_slice::<Value>(&b).ok());
        if let Some(state) = finished {
            restore_finished(s, id, dir, &state);
            continue;
        }
        match s.job_slot() {
            Ok(slot) => match start(s, id.clone(), dir, req, slot, true) {
                Ok(job) => s.jobs.lock().expect("jobs lock").push(job),
                Err(e) => eprintln!("warning: job {id}: not resumed: {}", e.info.message),
            },
            Err(_) => {
                eprintln!("warning: job {id}: not resumed now (--max-jobs); restart to carry it on")
            }
        }
    }
}

fn restore_finished(s: &Shared, id: String, dir: PathBuf, state: &Value) {
    let state = match state["state"].as_str() {
        Some("done") => JobState::Done,
        Some("cancelled") => JobState::Cancelled,
        _ => JobState::Failed,
    };
    let job = Arc::new(Job {
        id,
        study: String::new(),
        varied: vec![],
        dir,
        done: AtomicU64::new(0),
        total: AtomicU64::new(0),
        cancel: AtomicBool::new(false),
        stopping: AtomicBool::new(false),
        inner: Mutex::new((state, "grid".into(), None, None)),
        tick: tokio::sync::watch::channel(0).0,
    });
    s.jobs.lock().expect("jobs lock").push(job);
}

/// At shutdown: every running job stops after its current block and is left to resume
/// at the next start (no state.json is written for it).
pub fn stop_all(s: &Shared) {
    let jobs: Vec<Arc<Job>> = s.jobs.lock().expect("jobs lock").clone();
    for j in &jobs {
        j.stopping.store(true, Ordering::Relaxed);
        j.cancel.store(true, Ordering::Relaxed);
    }
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    while jobs.iter().any(|j| j.status().state == JobState::Running)
        && std::time::Instant::now() < deadline
    {
        std::thread::sleep(Duration::from_millis(20));
    }
}
