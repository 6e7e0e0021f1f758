//! The static files: the lab's page and assets, embedded from `web/` at build time, and
//! the static report, generated into `DATA/report/` on its first request. A request path
//! is looked up, never joined onto a folder unchecked, so it cannot leave its folder.

use super::Shared;
use super::error::ApiError;
use axum::extract::{Path, State};
use axum::http::header;
use axum::response::{IntoResponse, Redirect, Response};
use include_dir::{Dir, include_dir};

static WEB: Dir<'_> = include_dir!("$CARGO_MANIFEST_DIR/web");

fn content_type(path: &str) -> &'static str {
    let ext = path.rsplit('.').next().unwrap_or("");
    match ext {
        "html" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "css" => "text/css; charset=utf-8",
        "json" => "application/json",
        "svg" => "image/svg+xml",
        "png" => "image/png",
        "csv" => "text/csv; charset=utf-8",
        "txt" | "md" | "toml" => "text/plain; charset=utf-8",
        "wasm" => "application/wasm",
        _ => "application/octet-stream",
    }
}

/// Whether `path` names a file inside its folder: plain names only, no `..`, no root,
/// no backslash or drive.
fn inside(path: &str) -> bool {
    !path.contains('\\')
        && !path.contains(':')
        && path
            .split('/')
            .all(|p| !p.is_empty() && p != "." && p != ".." && !p.starts_with('.'))
}

fn not_found(path: &str) -> ApiError {
    ApiError::not_found("path", format!("/{path}: no such file"))
}

fn embedded(path: &str) -> Result<Response, ApiError> {
    let path = if path.is_empty() { "index.html" } else { path };
    if !inside(path) {
        return Err(not_found(path));
    }
    let file = WEB.get_file(path).ok_or_else(|| not_found(path))?;
    Ok((
        [(header::CONTENT_TYPE, content_type(path))],
        file.contents(),
    )
        .into_response())
}

/// `GET /`: the lab's page.
pub async fn index() -> Result<Response, ApiError> {
    embedded("")
}

/// `GET /<file>`: an embedded asset of the page.
pub async fn asset(Path(path): Path<String>) -> Result<Response, ApiError> {
    embedded(&path)
}

/// `GET /report`: to the report's folder.
pub async fn report_root() -> Redirect {
    Redirect::permanent("/report/")
}

/// `GET /report/` and `GET /report/<file>`: the static report, generated on the first
/// request (one at a time: later requests wait for it).
pub async fn report(
    State(s): State<Shared>,
    path: Option<Path<String>>,
) -> Result<Response, ApiError> {
    let path = path.map(|Path(p)| p).unwrap_or_default();
    let path = if path.is_empty() || path.ends_with('/') {
        format!("{path}index.html")
    } else {
        path
    };
    if !inside(&path) {
        return Err(not_found(&path));
    }
    let dir = s.data_dir.join("report");
    {
        let _once = s.report_lock.lock().await;
        if !dir.join("index.html").exists() {
            let d = dir.clone();
            super::api::blocking(move || {
                crate::report::report(&d, &mut |_, _| {})
                    .map(|_| ())
                    .map_err(|e| ApiError::from_app(e, "report"))
            })
            .await?;
        }
    }
    let bytes = tokio::fs::read(dir.join(&path))
        .await
        .map_err(|_| not_found(&path))?;
    Ok(([(header::CONTENT_TYPE, content_type(&path))], bytes).into_response())
}
