//! The one error body of every endpoint (docs/serve.md, "Errors"):
//! `{"error": {"kind": "bad_input" | "limit" | "failure", "key": ..., "message": ...}}`.

use crate::app::{Error, Kind};
use axum::Json;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

/// The inner object of an error body.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ErrorInfo {
    /// `bad_input`, `limit` or `failure`.
    pub kind: &'static str,
    /// The field, key or limit flag at fault (`input.force`, `max-t-end`, `body`).
    pub key: String,
    pub message: String,
}

/// `{"error": ErrorInfo}`.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ErrorBody {
    pub error: ErrorInfo,
}

/// An error answer: its status and body.
#[derive(Debug, Clone)]
pub struct ApiError {
    pub status: StatusCode,
    pub info: ErrorInfo,
}

impl ApiError {
    pub fn bad(key: &str, message: impl Into<String>) -> Self {
        Self::new(StatusCode::BAD_REQUEST, "bad_input", key, message)
    }

    /// A request beyond a limit: `flag` is the `dicycle serve` flag that sets it.
    pub fn limit(status: StatusCode, flag: &str, message: impl Into<String>) -> Self {
        Self::new(status, "limit", flag, message)
    }

    pub fn failure(key: &str, message: impl Into<String>) -> Self {
        Self::new(StatusCode::INTERNAL_SERVER_ERROR, "failure", key, message)
    }

    pub fn not_found(key: &str, message: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, "bad_input", key, message)
    }

    pub fn new(
        status: StatusCode,
        kind: &'static str,
        key: &str,
        message: impl Into<String>,
    ) -> Self {
        ApiError {
            status,
            info: ErrorInfo {
                kind,
                // Every error names something: an empty key from the client is the body's.
                key: if key.is_empty() { "body" } else { key }.into(),
                message: crate::error::one_line(&message.into()),
            },
        }
    }

    pub fn body(&self) -> ErrorBody {
        ErrorBody {
            error: self.info.clone(),
        }
    }
}

/// The key an error names: its field, else the text before the first `:` or ` = `
/// when that reads as a key (`input.force = 9: must be ...`), else `fallback`.
fn key_of(e: &Error, fallback: &str) -> String {
    match e {
        Error::Field { key, .. } | Error::Failed { key, .. } | Error::Range { key, .. } => {
            key.clone()
        }
        Error::Io { path, .. } | Error::Parse { path, .. } => path.clone(),
        _ => {
            let text = e.to_string();
            let head = text.split([':', ' ']).next().unwrap_or("");
            let keyish = !head.is_empty()
                && head.len() < 64
                && head
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "._-[]".contains(c));
            match keyish {
                true => head.trim_start_matches("--").to_string(),
                false => fallback.into(),
            }
        }
    }
}

impl ApiError {
    /// An `app` error: bad input 400, a solver failure on valid input 422, else 500.
    pub fn from_app(e: Error, fallback: &str) -> Self {
        let key = key_of(&e, fallback);
        let solver = std::error::Error::source(&e)
            .is_some_and(|s| s.downcast_ref::<crate::ode::SolveError>().is_some());
        match e.kind() {
            Kind::Input => Self::bad(&key, e.to_string()),
            Kind::Failure if solver => Self::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "failure",
                &key,
                e.to_string(),
            ),
            Kind::Failure => Self::failure(&key, e.to_string()),
        }
    }
}

impl From<Error> for ApiError {
    fn from(e: Error) -> Self {
        ApiError::from_app(e, "scenario")
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (self.status, Json(self.body())).into_response()
    }
}
