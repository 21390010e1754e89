//! The write endpoints (`serve --allow-writes`; [`crate::server::guard`]
//! lets only the token's holder reach them): labels added, changed and
//! deleted, each one store transaction on a connection of its own, and
//! training started and watched.

use crate::engine::EngineError;
use crate::engine::labels::{self, LabelChange, NewLabel};
use crate::features::Part;
use crate::server::error::ApiError;
use crate::server::params::Params;
use crate::server::state::AppState;
use crate::store::{OpenMode, Store, StoreError};
use axum::Json;
use axum::body::Bytes;
use axum::extract::{Path, RawQuery, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde_json::{Map, Value};
use std::sync::Arc;

type Shared = State<Arc<AppState>>;
type Answer = Result<Response, ApiError>;

/// A JSON object body, its fields taken by name; any field left over is a 400.
struct Body(Map<String, Value>);

impl Body {
    fn parse(bytes: &[u8], empty_ok: bool) -> Result<Body, ApiError> {
        if empty_ok && bytes.iter().all(|b| b.is_ascii_whitespace()) {
            return Ok(Body(Map::new()));
        }
        match serde_json::from_slice::<Value>(bytes) {
            Ok(Value::Object(m)) => Ok(Body(m)),
            Ok(_) => Err(ApiError::bad_request("the body must be a JSON object")),
            Err(e) => Err(ApiError::bad_request(format!("the body is not JSON: {e}"))),
        }
    }

    fn int(&mut self, field: &'static str) -> Result<Option<i64>, ApiError> {
        match self.0.remove(field) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::Number(n)) if n.as_i64().is_some() => Ok(n.as_i64()),
            Some(v) => Err(ApiError::bad_request(format!(
                "`{field}`: expected a whole number, got {v}"
            ))),
        }
    }

    fn text(&mut self, field: &'static str) -> Result<Option<String>, ApiError> {
        match self.0.remove(field) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::String(s)) => Ok(Some(s)),
            Some(v) => Err(ApiError::bad_request(format!(
                "`{field}`: expected text, got {v}"
            ))),
        }
    }

    fn part(&mut self) -> Result<Option<Part>, ApiError> {
        self.text("part")?
            .map(|p| {
                Part::from_name(&p).ok_or_else(|| {
                    ApiError::bad_request(format!(
                        "`part`: expected whole, head, right-arm, left-arm, chest or legs, got `{p}`"
                    ))
                })
            })
            .transpose()
    }

    fn finish(self) -> Result<(), ApiError> {
        match self.0.keys().next() {
            None => Ok(()),
            Some(k) => Err(ApiError::bad_request(format!("unknown field `{k}`"))),
        }
    }
}

fn required<T>(v: Option<T>, field: &str) -> Result<T, ApiError> {
    v.ok_or_else(|| ApiError::bad_request(format!("missing field `{field}`")))
}

/// A write's error as the API says it: a field out of its limits is a 400
/// naming it, a conflict 409, another process's write lock 409 (nothing
/// changed).
fn write_error(e: EngineError) -> ApiError {
    match e {
        EngineError::Store(StoreError::Busy) => ApiError::new(
            StatusCode::CONFLICT,
            "another process (an import, train or segment) is writing the database; nothing was changed: try again when it finishes",
        ),
        EngineError::Label { field, message } => {
            ApiError::bad_request(format!("`{field}`: {message}"))
        }
        other => other.into(),
    }
}

/// Runs a write on a read-write connection of its own, on a blocking thread
/// awaited to the end (a write is never answered before it commits or fails).
/// The connection waits at most half the request time limit for another
/// process's write lock, then the write is refused whole.
async fn write<T: Send + 'static>(
    st: &Arc<AppState>,
    work: impl FnOnce(&mut Store) -> Result<T, EngineError> + Send + 'static,
) -> Result<T, ApiError> {
    let db = st.db().to_path_buf();
    let wait = st.request_timeout() / 2;
    let task = tokio::task::spawn_blocking(move || {
        let mut store = Store::open_with(&db, OpenMode::Existing)?;
        store.set_busy_timeout(wait)?;
        work(&mut store)
    });
    match task.await {
        Ok(r) => r.map_err(write_error),
        Err(_) => Err(ApiError::internal(
            "the write failed inside the server (a panic); nothing was changed",
        )),
    }
}

fn motion_id(raw: &str) -> Result<i64, ApiError> {
    raw.parse::<i64>().ok().filter(|v| *v >= 0).ok_or_else(|| {
        ApiError::bad_request(format!("motion id must be a whole number, got `{raw}`"))
    })
}

/// `POST /api/labels` with `{take, start_frame, end_frame, name[, part]}`:
/// 201 with `{"motion":{..}}`.
pub async fn add(State(st): Shared, RawQuery(raw): RawQuery, body: Bytes) -> Answer {
    Params::parse(raw.as_deref())?.finish()?;
    let mut b = Body::parse(&body, false)?;
    let take = b.int("take")?;
    let start_frame = b.int("start_frame")?;
    let end_frame = b.int("end_frame")?;
    let name = b.text("name")?;
    let part = b.part()?;
    b.finish()?;
    let l = NewLabel {
        take: required(take, "take")?,
        start_frame: required(start_frame, "start_frame")?,
        end_frame: required(end_frame, "end_frame")?,
        name: required(name, "name")?,
        part: part.unwrap_or(Part::Whole),
    };
    labels::check_name(&l.name).map_err(write_error)?;
    let m = write(&st, move |store| labels::add_label(store, &l)).await?;
    Ok((
        StatusCode::CREATED,
        Json(serde_json::json!({ "motion": m })),
    )
        .into_response())
}

/// `PATCH /api/labels/{motion}` with any of `{name, start_frame, end_frame,
/// part}`: 200 with `{"motion":{..}}`.
pub async fn change(
    State(st): Shared,
    Path(id): Path<String>,
    RawQuery(raw): RawQuery,
    body: Bytes,
) -> Answer {
    let id = motion_id(&id)?;
    Params::parse(raw.as_deref())?.finish()?;
    let mut b = Body::parse(&body, false)?;
    let c = LabelChange {
        name: b.text("name")?,
        start_frame: b.int("start_frame")?,
        end_frame: b.int("end_frame")?,
        part: b.part()?,
    };
    b.finish()?;
    if c == LabelChange::default() {
        return Err(ApiError::bad_request(
            "nothing to change: give `name`, `start_frame`, `end_frame` or `part`",
        ));
    }
    if let Some(n) = &c.name {
        labels::check_name(n).map_err(write_error)?;
    }
    let m = write(&st, move |store| labels::change_label(store, id, &c)).await?;
    Ok(Json(serde_json::json!({ "motion": m })).into_response())
}

/// `DELETE /api/labels/{motion}`: 200 with `{"removed":{..}}`.
pub async fn remove(State(st): Shared, Path(id): Path<String>, RawQuery(raw): RawQuery) -> Answer {
    let id = motion_id(&id)?;
    Params::parse(raw.as_deref())?.finish()?;
    let m = write(&st, move |store| labels::remove_label(store, id)).await?;
    Ok(Json(serde_json::json!({ "removed": m })).into_response())
}

/// `POST /api/train` (an empty body or `{}`): 202 with the job's state; 409
/// when a training already runs.
pub async fn train(State(st): Shared, RawQuery(raw): RawQuery, body: Bytes) -> Answer {
    Params::parse(raw.as_deref())?.finish()?;
    Body::parse(&body, true)?.finish()?;
    if !st.db().exists() {
        return Err(StoreError::Missing {
            path: st.db().to_path_buf(),
        }
        .into());
    }
    if !st.training().start(st.db().to_path_buf()) {
        return Err(ApiError::new(
            StatusCode::CONFLICT,
            "a training is already running; watch it with GET /api/train",
        ));
    }
    Ok((StatusCode::ACCEPTED, Json(train_json(&st).await)).into_response())
}

/// The job's state with `labels_since_training` (labels added, changed or
/// removed since the last training; null when unknown).
async fn train_json(st: &Arc<AppState>) -> Value {
    let status = st.training().status();
    let since = st
        .blocking(|s| s.read(|store, _| Ok(labels::labels_since_training(store)?)))
        .await
        .ok()
        .flatten();
    let mut v = serde_json::to_value(status).unwrap_or_default();
    v["labels_since_training"] = serde_json::json!(since);
    v
}

/// `GET /api/train`: `{"state":"idle|running|done|failed","phase","percent","error",..}`.
pub async fn train_status(State(st): Shared, RawQuery(raw): RawQuery) -> Answer {
    Params::parse(raw.as_deref())?.finish()?;
    Ok(Json(train_json(&st).await).into_response())
}
