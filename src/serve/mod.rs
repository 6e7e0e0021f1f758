//! `dicycle serve`: the web lab's HTTP server, a thin front-end over [`crate::app`]
//! (docs/serve.md is the API; docs/decisions.md, "The web server", why axum, tokio and
//! utoipa). Built with the `serve` feature only.
//!
//! ```text
//! request ─ApiJson (≤ --max-body)─▶ request::scenario/study (no paths, limits) ─▶ app::* ─▶ output ─▶ JSON
//! POST /api/jobs ─thread: app::sweep_until ─▶ DATA/jobs/<id>/sweep/variants.csv ─tail─▶ SSE
//! GET /api/ride ─WebSocket─▶ app::ride::Ride stepped by the wall clock ─▶ frames at 60 Hz
//! ```

mod api;
mod assets;
pub mod error;
mod jobs;
mod request;
mod ride_ws;

use crate::app::Error;
use axum::Router;
use axum::extract::rejection::JsonRejection;
use axum::extract::{DefaultBodyLimit, FromRequest, Request};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use error::ApiError;
use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use utoipa::OpenApi;

/// The work one request may ask for; each a `dicycle serve` flag (docs/serve.md, "Limits").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// `--max-body`: request body bytes.
    pub max_body: usize,
    /// `--max-t-end`: `stop.t_end` \[s\].
    pub max_t_end: f64,
    /// `--max-samples`: output samples of one simulate.
    pub max_samples: u64,
    /// `--max-variants`: variants of one sweep job.
    pub max_variants: u64,
    /// `--max-jobs`: sweep or optimize jobs at once (rides: 4 × this).
    pub max_jobs: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_body: 1 << 20,
            max_t_end: 120.0,
            max_samples: 200_000,
            max_variants: 100_000,
            max_jobs: 2,
        }
    }
}

/// How to serve.
#[derive(Debug, Clone)]
pub struct Config {
    pub bind: IpAddr,
    pub port: u16,
    pub open: bool,
    /// Jobs and the generated report; none: the user's data folder.
    pub data_dir: Option<PathBuf>,
    pub limits: Limits,
}

/// What every handler shares.
pub struct AppState {
    pub limits: Limits,
    pub data_dir: PathBuf,
    jobs: Mutex<Vec<Arc<jobs::Job>>>,
    running: Arc<AtomicUsize>,
    rides: Arc<AtomicUsize>,
    report_lock: tokio::sync::Mutex<()>,
}

pub type Shared = Arc<AppState>;

/// One of the counted places (a job or a ride), given back when dropped.
pub struct Slot(Arc<AtomicUsize>);

impl Drop for Slot {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

fn take(counter: &Arc<AtomicUsize>, max: usize) -> Option<Slot> {
    counter
        .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |n| {
            (n < max).then_some(n + 1)
        })
        .ok()
        .map(|_| Slot(counter.clone()))
}

impl AppState {
    /// A job slot, or 429 naming `max-jobs`.
    pub fn job_slot(&self) -> Result<Slot, ApiError> {
        take(&self.running, self.limits.max_jobs).ok_or_else(|| {
            ApiError::limit(
                StatusCode::TOO_MANY_REQUESTS,
                "max-jobs",
                format!(
                    "{} jobs are running: this server runs at most {} at once (dicycle serve --max-jobs)",
                    self.limits.max_jobs, self.limits.max_jobs
                ),
            )
        })
    }

    fn ride_slot(&self) -> Result<Slot, ApiError> {
        take(&self.rides, 4 * self.limits.max_jobs).ok_or_else(|| {
            ApiError::limit(StatusCode::TOO_MANY_REQUESTS, "max-jobs", "too many rides")
        })
    }
}

/// A JSON body whose rejections are error bodies: too large 413 naming `max-body`,
/// malformed 400 naming `body`.
pub struct ApiJson<T>(pub T);

impl<S: Send + Sync, T: serde::de::DeserializeOwned> FromRequest<S> for ApiJson<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        match axum::Json::<T>::from_request(req, state).await {
            Ok(axum::Json(v)) => Ok(ApiJson(v)),
            Err(e) => Err(rejection(e)),
        }
    }
}

fn rejection(e: JsonRejection) -> ApiError {
    let status = e.status();
    let text = e.body_text();
    match status {
        StatusCode::PAYLOAD_TOO_LARGE => ApiError::limit(
            status,
            "max-body",
            "request body: larger than this server takes (dicycle serve --max-body)",
        ),
        StatusCode::UNSUPPORTED_MEDIA_TYPE => ApiError::new(
            status,
            "bad_input",
            "content-type",
            format!("content-type: {text}"),
        ),
        _ => ApiError::new(
            StatusCode::BAD_REQUEST,
            "bad_input",
            "body",
            format!("body: {text}"),
        ),
    }
}

#[derive(OpenApi)]
#[openapi(
    info(
        title = "dicycle serve",
        description = "The web lab's API (docs/serve.md)."
    ),
    paths(
        api::keys,
        api::bundled_list,
        api::bundled_file,
        api::simulate,
        api::simulate_files,
        api::linearize,
        api::inspect,
        api::design,
        api::optimize,
        jobs::create,
        jobs::list,
        jobs::status,
        jobs::cancel,
        jobs::variants,
        jobs::summary,
        jobs::events,
        ride_ws::upgrade
    ),
    components(schemas(error::ErrorBody, error::ErrorInfo, jobs::JobStatus, jobs::JobState))
)]
struct ApiDoc;

/// The OpenAPI document, as `GET /api/openapi.json` serves it.
pub fn openapi_json() -> String {
    ApiDoc::openapi()
        .to_pretty_json()
        .expect("the document serialises")
}

async fn openapi() -> Response {
    (
        [(axum::http::header::CONTENT_TYPE, "application/json")],
        openapi_json(),
    )
        .into_response()
}

async fn no_route() -> ApiError {
    ApiError::not_found(
        "path",
        "no such endpoint (GET /api/openapi.json lists them)",
    )
}

async fn no_method() -> ApiError {
    ApiError::new(
        StatusCode::METHOD_NOT_ALLOWED,
        "bad_input",
        "method",
        "method not allowed on this endpoint",
    )
}

/// A panic in a handler (a bug) answered as a 500 error body, not a dropped connection.
fn panicked(_: Box<dyn std::any::Any + Send + 'static>) -> Response {
    ApiError::failure("server", "internal error (a bug: please report it)").into_response()
}

/// The server's routes over `state`.
pub fn router(state: Shared) -> Router {
    use axum::routing::{delete, post};
    let max_body = state.limits.max_body;
    Router::new()
        .route("/", get(assets::index))
        .route("/api/openapi.json", get(openapi))
        .route("/api/keys", get(api::keys))
        .route("/api/bundled", get(api::bundled_list))
        .route("/api/bundled/{*path}", get(api::bundled_file))
        .route("/api/simulate", post(api::simulate))
        .route("/api/simulate/files", post(api::simulate_files))
        .route("/api/linearize", post(api::linearize))
        .route("/api/inspect", post(api::inspect))
        .route("/api/control/design", post(api::design))
        .route("/api/optimize", post(api::optimize))
        .route("/api/jobs", post(jobs::create).get(jobs::list))
        .route(
            "/api/jobs/{id}",
            get(jobs::status).merge(delete(jobs::cancel)),
        )
        .route("/api/jobs/{id}/events", get(jobs::events))
        .route("/api/jobs/{id}/variants.csv", get(jobs::variants))
        .route("/api/jobs/{id}/summary", get(jobs::summary))
        .route("/api/ride", get(ride_ws::upgrade))
        .route("/api/{*rest}", axum::routing::any(no_route))
        .route("/report", get(assets::report_root))
        .route("/report/", get(assets::report))
        .route("/report/{*path}", get(assets::report))
        .route("/{*path}", get(assets::asset))
        .fallback(no_route)
        .method_not_allowed_fallback(no_method)
        .layer(DefaultBodyLimit::max(max_body))
        .layer(tower_http::catch_panic::CatchPanicLayer::custom(panicked))
        .with_state(state)
}

/// The user's data folder for dicycle: `$XDG_DATA_HOME/dicycle` and the like.
fn default_data_dir() -> Result<PathBuf, Error> {
    dirs::data_dir()
        .map(|d| d.join("dicycle"))
        .ok_or_else(|| Error::input("--data-dir: no user data folder here; give one"))
}

/// The state for `config`: the data folder made, earlier jobs listed and unfinished ones
/// carried on.
pub fn state(config: &Config) -> Result<Shared, Error> {
    let data_dir = match &config.data_dir {
        Some(d) => d.clone(),
        None => default_data_dir()?,
    };
    std::fs::create_dir_all(data_dir.join("jobs"))
        .map_err(|e| Error::failure(format!("--data-dir {}: {e}", data_dir.display())))?;
    Ok(Arc::new(AppState {
        limits: config.limits,
        data_dir,
        jobs: Mutex::new(vec![]),
        running: Arc::new(AtomicUsize::new(0)),
        rides: Arc::new(AtomicUsize::new(0)),
        report_lock: tokio::sync::Mutex::new(()),
    }))
}

/// Resolves on SIGINT or SIGTERM.
async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! { _ = ctrl_c => {}, _ = term => {} }
}

/// Serves until SIGINT or SIGTERM; then running jobs stop after their current block
/// (every finished row is on disk) and it returns.
pub fn run(config: Config) -> Result<(), Error> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| Error::failure(format!("serve: cannot start the runtime: {e}")))?;
    rt.block_on(serve(config))
}

async fn serve(config: Config) -> Result<(), Error> {
    let addr = SocketAddr::new(config.bind, config.port);
    let listener = tokio::net::TcpListener::bind(addr)
        .await
        .map_err(|e| Error::failure(format!("serve: cannot listen on {addr}: {e}")))?;
    let addr = listener.local_addr().unwrap_or(addr);
    let state = state(&config)?;
    jobs::restore(&state);
    let url = format!("http://{addr}/");
    println!("dicycle serve: {url}");
    if !config.bind.is_loopback() {
        eprintln!(
            "warning: bound to {} — anyone who can reach this address can use the server (and start jobs on this machine)",
            config.bind
        );
    }
    eprintln!("data in {}", state.data_dir.display());
    if config.open {
        open_browser(&url);
    }
    let app = router(state.clone());
    axum::serve(listener, app)
        .with_graceful_shutdown(shutdown_signal())
        .await
        .map_err(|e| Error::failure(format!("serve: {e}")))?;
    jobs::stop_all(&state);
    Ok(())
}

/// Opens `url` in the default browser, best effort.
fn open_browser(url: &str) {
    let cmd = if cfg!(target_os = "macos") {
        "open"
    } else {
        "xdg-open"
    };
    if let Err(e) = std::process::Command::new(cmd).arg(url).spawn() {
        eprintln!("warning: --open: {cmd}: {e}");
    }
}
