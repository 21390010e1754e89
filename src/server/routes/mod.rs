//! Paths to handlers, and the limits around every request: body size, time,
//! gzip compression, and a panic caught as a 500 (the server goes on).

pub mod api;
pub mod assets;
pub mod labels;

use super::limits;
use super::state::AppState;
use axum::Router;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use std::sync::Arc;
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::compression::CompressionLayer;
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::timeout::TimeoutLayer;

/// A handler's panic, answered as a JSON 500.
fn panic_response(_: Box<dyn std::any::Any + Send + 'static>) -> Response {
    super::error::ApiError::internal(
        "the request failed inside the server (a panic); the server goes on",
    )
    .into_response()
}

/// The whole application behind its [`Guard`](super::guard::Guard). The
/// writes are outside the time limit: a write is answered only once it has
/// committed or failed.
pub fn router(state: Arc<AppState>, guard: Arc<super::guard::Guard>) -> Router {
    let timeout = state_timeout(&state);
    let writes = Router::new()
        .route("/api/labels", post(labels::add))
        .route(
            "/api/labels/{id}",
            axum::routing::patch(labels::change).delete(labels::remove),
        )
        .route("/api/train", post(labels::train).get(labels::train_status))
        .with_state(Arc::clone(&state));
    Router::new()
        .route("/", get(assets::index))
        .route("/app.js", get(assets::js))
        .route("/app.css", get(assets::css))
        .route("/api/status", get(api::status))
        .route("/api/search", get(api::search))
        .route("/api/motions/{id}", get(api::motion))
        .route("/api/motions/{id}/frames", get(api::frames))
        .route("/api/motions/{id}/export.bvh", get(api::export))
        .route("/api/takes/{id}/timeline", get(api::timeline))
        .route("/api/takes/{id}/suggest", get(api::suggest))
        .route("/api/collections", get(api::collections))
        .route("/api/vocabulary", get(api::vocabulary))
        .with_state(state)
        .layer(TimeoutLayer::with_status_code(
            StatusCode::SERVICE_UNAVAILABLE,
            timeout,
        ))
        .merge(writes)
        .fallback(api::no_route)
        .layer(axum::middleware::from_fn_with_state(
            guard,
            super::guard::check,
        ))
        .layer(CompressionLayer::new())
        .layer(RequestBodyLimitLayer::new(limits::MAX_BODY_BYTES))
        .layer(CatchPanicLayer::custom(panic_response))
}

/// The outer time limit: the handlers' own limit plus a second, so that a
/// handler's JSON 503 normally answers first.
fn state_timeout(state: &AppState) -> std::time::Duration {
    state.request_timeout() + std::time::Duration::from_secs(1)
}
