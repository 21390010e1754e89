//! The API's errors: a status and a message, answered as `{"error": MESSAGE}`.

use crate::engine::EngineError;
use crate::store::StoreError;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};

/// An error answer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ApiError {
    /// 400 bad parameters, 401 no token, 403 a foreign Host or Origin, 404
    /// unknown id, 409 a conflicting write, 429 too many writes, 503 no
    /// database or not trained, 500 anything else.
    pub status: StatusCode,
    /// What went wrong, for a person.
    pub message: String,
}

impl ApiError {
    /// A 400: the request's parameters are wrong.
    pub fn bad_request(message: impl Into<String>) -> Self {
        Self::new(StatusCode::BAD_REQUEST, message)
    }

    /// A 404: no such thing.
    pub fn not_found(message: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, message)
    }

    /// A 503: the database cannot answer yet (missing, empty, untrained, busy).
    pub fn unavailable(message: impl Into<String>) -> Self {
        Self::new(StatusCode::SERVICE_UNAVAILABLE, message)
    }

    /// A 500.
    pub fn internal(message: impl Into<String>) -> Self {
        Self::new(StatusCode::INTERNAL_SERVER_ERROR, message)
    }

    /// Any status.
    pub fn new(status: StatusCode, message: impl Into<String>) -> Self {
        ApiError {
            status,
            message: message.into(),
        }
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        let status = match &e {
            StoreError::NoSuchMotion(_) | StoreError::NoSuchTake(_) => StatusCode::NOT_FOUND,
            StoreError::Missing { .. }
            | StoreError::Schema { .. }
            | StoreError::File { .. }
            | StoreError::Busy => StatusCode::SERVICE_UNAVAILABLE,
            _ => StatusCode::INTERNAL_SERVER_ERROR,
        };
        ApiError::new(status, e.to_string())
    }
}

impl From<EngineError> for ApiError {
    fn from(e: EngineError) -> Self {
        match e {
            EngineError::Store(s) => s.into(),
            EngineError::NoModel(_) | EngineError::NoTraining(_) => {
                ApiError::unavailable(format!("{e} (run `buyofu train` on this database)"))
            }
            EngineError::UnknownCollection { .. }
            | EngineError::Param { .. }
            | EngineError::Rank(_)
            | EngineError::Label { .. } => ApiError::bad_request(e.to_string()),
            EngineError::Conflict(m) => ApiError::new(StatusCode::CONFLICT, m),
            other => ApiError::internal(other.to_string()),
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (
            self.status,
            axum::Json(serde_json::json!({ "error": self.message })),
        )
            .into_response()
    }
}
