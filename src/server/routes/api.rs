//! The API handlers. Each parses its parameters strictly (400 for anything
//! malformed or unknown), then does its reading on a blocking thread inside
//! one read transaction ([`AppState::read`]).

use crate::engine::SearchOptions;
use crate::features::Part;
use crate::server::error::ApiError;
use crate::server::frames::{SkeletonKind, motion_frames};
use crate::server::limits;
use crate::server::params::Params;
use crate::server::state::AppState;
use crate::server::timeline::take_timeline;
use crate::store::{MotionSource, failpoint};
use axum::Json;
use axum::extract::{Path, RawQuery, State};
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use std::sync::Arc;

type Shared = State<Arc<AppState>>;
type Answer = Result<Response, ApiError>;

/// A path id: a positive 64-bit integer.
fn id_of(what: &str, raw: &str) -> Result<i64, ApiError> {
    raw.parse::<i64>().ok().filter(|v| *v >= 0).ok_or_else(|| {
        ApiError::bad_request(format!("{what} id must be a whole number, got `{raw}`"))
    })
}

fn part_param(p: &mut Params) -> Result<Part, ApiError> {
    Ok(p.parsed(
        "part",
        "head, right-arm, left-arm, chest, legs or whole",
        Part::from_name,
    )?
    .unwrap_or(Part::Whole))
}

/// What `GET /api/search` asks: words (`q`) or more like a stored motion (`like`).
enum Asked {
    Words(String),
    Like(i64),
}

/// The search options and query of `GET /api/search` (the CLI's defaults).
fn search_request(raw: Option<&str>) -> Result<(Asked, SearchOptions), ApiError> {
    let mut p = Params::parse(raw)?;
    let like = p.one("like")?;
    let q = p.one("q")?;
    let asked = match (q, like) {
        (Some(_), Some(_)) => {
            return Err(ApiError::bad_request(
                "`q` and `like` exclude each other: words, or more like one motion",
            ));
        }
        (None, None) => {
            return Err(ApiError::bad_request(
                "missing `q` (the words to search for) or `like` (a motion id)",
            ));
        }
        (None, Some(id)) => Asked::Like(id_of("`like` motion", &id)?),
        (Some(q), None) => Asked::Words(q),
    };
    if let Asked::Words(q) = &asked {
        check_words(q)?;
    }
    let options = search_options(&mut p)?;
    p.finish()?;
    Ok((asked, options))
}

/// A query text within the limits.
fn check_words(q: &str) -> Result<(), ApiError> {
    if q.len() > limits::MAX_QUERY_BYTES {
        return Err(ApiError::bad_request(format!(
            "`q` is {} bytes; at most {}",
            q.len(),
            limits::MAX_QUERY_BYTES
        )));
    }
    if q.trim().is_empty() {
        return Err(ApiError::bad_request("`q` is empty: give some words"));
    }
    Ok(())
}

/// `part`, `top`, `source`, `in` and `explain` of a search.
fn search_options(p: &mut Params) -> Result<SearchOptions, ApiError> {
    let part = part_param(p)?;
    let what_top = format!("a number of hits from 1 to {}", limits::MAX_TOP);
    let top = p
        .parsed("top", &what_top, |v| {
            v.parse::<usize>()
                .ok()
                .filter(|t| (1..=limits::MAX_TOP).contains(t))
        })?
        .unwrap_or(10);
    let source = p
        .parsed("source", "manual, auto or all", |v| match v {
            "all" => Some(None),
            other => MotionSource::from_name(other).map(Some),
        })?
        .unwrap_or(None);
    let collections: Vec<String> = p.all("in").into_iter().filter(|c| !c.is_empty()).collect();
    if collections.len() > limits::MAX_COLLECTIONS {
        return Err(ApiError::bad_request(format!(
            "{} `in` collections; at most {}",
            collections.len(),
            limits::MAX_COLLECTIONS
        )));
    }
    let explain = p.flag("explain")?;
    Ok(SearchOptions {
        part,
        top,
        collections,
        source,
        explain,
        ..SearchOptions::default()
    })
}

/// `GET /api/search?q=..&part=..&top=..&source=..&in=..&explain=1`: the
/// `search --json` object; `like=ID` instead of `q` is "more like this" (the
/// `search --like ID --json` object: the motion itself left out of its hits).
pub async fn search(State(st): Shared, RawQuery(raw): RawQuery) -> Answer {
    let (asked, opts) = search_request(raw.as_deref())?;
    // Word searches of the loaded searcher queue in the search lanes (first
    // come, first served, one core each); "more like this" (a gallery load
    // of about a second after a commit) and the baseline (it re-trains) keep
    // a blocking thread of their own, so they never hold a lane.
    let in_lane =
        matches!(asked, Asked::Words(_)) && opts.rank.method == crate::rank::Method::Clafic;
    let work = move |s: &AppState| {
        // Crash tests of a search lane: `BUYOFU_FAILPOINT=serve-search-panic=TOP`
        // panics every search asking for that `top`.
        if failpoint::armed("serve-search-panic") == Some(opts.top as u64) {
            panic!("failpoint serve-search-panic at top {}", opts.top);
        }
        s.read(|store, _| match &asked {
            Asked::Words(q) => Ok(s.search(store, q, &opts)?),
            Asked::Like(id) => Ok(s.like(store, *id, &opts)?),
        })
    };
    let out = if in_lane {
        st.in_lane(work).await?
    } else {
        st.blocking(work).await?
    };
    Ok(Json(out).into_response())
}

/// `GET /api/motions/{id}`: the `show --json` object.
pub async fn motion(State(st): Shared, Path(id): Path<String>, RawQuery(raw): RawQuery) -> Answer {
    let id = id_of("motion", &id)?;
    Params::parse(raw.as_deref())?.finish()?;
    // Crash tests of the panic layer: `BUYOFU_FAILPOINT=serve-panic=ID`.
    if failpoint::armed("serve-panic") == Some(id as u64) {
        panic!("failpoint serve-panic at motion {id}");
    }
    let d = st
        .blocking(move |s| s.read(|store, _| Ok(crate::engine::show::motion_detail(store, id)?)))
        .await?;
    Ok(Json(d).into_response())
}

/// `GET /api/motions/{id}/frames?skeleton=standard|source&fps=F`.
pub async fn frames(State(st): Shared, Path(id): Path<String>, RawQuery(raw): RawQuery) -> Answer {
    let id = id_of("motion", &id)?;
    let mut p = Params::parse(raw.as_deref())?;
    let kind = skeleton_param(&mut p)?;
    let what_fps = format!("a frame rate from 1 to {}", limits::MAX_FPS);
    let fps = p.parsed("fps", &what_fps, |v| {
        v.parse::<f64>()
            .ok()
            .filter(|f| (1.0..=limits::MAX_FPS).contains(f))
    })?;
    p.finish()?;
    let f = st
        .blocking(move |s| s.read(|store, _| motion_frames(store, id, kind, fps)))
        .await?;
    Ok(Json(f).into_response())
}

fn skeleton_param(p: &mut Params) -> Result<SkeletonKind, ApiError> {
    Ok(p.parsed("skeleton", "standard or source", |v| match v {
        "standard" => Some(SkeletonKind::Standard),
        "source" => Some(SkeletonKind::Source),
        _ => None,
    })?
    .unwrap_or(SkeletonKind::Standard))
}

/// `GET /api/motions/{id}/export.bvh[?skeleton=source]`: the `buyofu export`
/// clip (default skeleton as the CLI's; `source` as `--from-source`).
pub async fn export(State(st): Shared, Path(id): Path<String>, RawQuery(raw): RawQuery) -> Answer {
    let id = id_of("motion", &id)?;
    let mut p = Params::parse(raw.as_deref())?;
    let from_source = p.one("skeleton")?.map(|v| match v.as_str() {
        "source" => Ok(true),
        "default" => Ok(false),
        _ => Err(ApiError::bad_request(format!(
            "`skeleton`: expected source or default, got `{v}`"
        ))),
    });
    let from_source = from_source.transpose()?.unwrap_or(false);
    p.finish()?;
    let (bytes, summary) = st
        .blocking(move |s| {
            s.read(|store, _| Ok(crate::engine::export::export_bytes(store, id, from_source)?))
        })
        .await?;
    let disposition = HeaderValue::from_str(&format!("attachment; filename=\"{}\"", summary.file))
        .map_err(|e| ApiError::internal(e.to_string()))?;
    Ok((
        [
            (
                header::CONTENT_TYPE,
                HeaderValue::from_static("text/plain; charset=utf-8"),
            ),
            (header::CONTENT_DISPOSITION, disposition),
        ],
        bytes,
    )
        .into_response())
}

/// `GET /api/takes/{id}/timeline`.
pub async fn timeline(
    State(st): Shared,
    Path(id): Path<String>,
    RawQuery(raw): RawQuery,
) -> Answer {
    let id = id_of("take", &id)?;
    Params::parse(raw.as_deref())?.finish()?;
    let t = st
        .blocking(move |s| s.read(|store, _| take_timeline(store, id)))
        .await?;
    Ok(Json(t).into_response())
}

/// `GET /api/collections`: the `list --json` object.
pub async fn collections(State(st): Shared, RawQuery(raw): RawQuery) -> Answer {
    Params::parse(raw.as_deref())?.finish()?;
    let cols = st
        .blocking(|s| s.read(|store, _| Ok(store.collections(None)?)))
        .await?;
    Ok(Json(serde_json::json!({ "collections": cols })).into_response())
}

/// `GET /api/vocabulary?part=..`: the `words --json` object.
pub async fn vocabulary(State(st): Shared, RawQuery(raw): RawQuery) -> Answer {
    let mut p = Params::parse(raw.as_deref())?;
    let part = part_param(&mut p)?;
    p.finish()?;
    let v = st
        .blocking(move |s| s.read(|store, cache| Ok(s.vocabulary(store, cache, part)?)))
        .await?;
    Ok(Json(&*v).into_response())
}

/// `GET /api/status`: what the database holds and, when it cannot answer
/// searches yet, what to run (the page shows it). Always 200.
pub async fn status(State(st): Shared, RawQuery(raw): RawQuery) -> Answer {
    Params::parse(raw.as_deref())?.finish()?;
    let db = st.db().display().to_string();
    let read = st
        .blocking(|s| {
            s.read(|store, _| {
                let cols = store.collections(None)?;
                let parts: Vec<&str> = store.indexed_parts()?.iter().map(|p| p.name()).collect();
                Ok((cols, parts))
            })
        })
        .await;
    let v = match read {
        Ok((cols, parts)) => {
            let motions: u64 = cols.iter().map(|c| c.basic_motions).sum();
            let takes: u64 = cols.iter().map(|c| c.takes).sum();
            let message = if takes == 0 {
                Some(format!(
                    "{db} holds no takes yet: run `buyofu import --db {db} --labels LABELS.tsv FOLDER` (or `buyofu demo`), then `buyofu train --db {db}`"
                ))
            } else if parts.is_empty() {
                Some(format!(
                    "{db} is not trained yet: run `buyofu train --db {db}` (and `buyofu segment --db {db}` for candidates in long takes)"
                ))
            } else {
                None
            };
            serde_json::json!({
                "database": db, "ready": message.is_none(), "message": message,
                "collections": cols.len(), "takes": takes, "motions": motions,
                "trained_parts": parts, "like_galleries_loaded": st.like_loads(),
                "search_lanes": st.search_lanes(),
            })
        }
        Err(e) => serde_json::json!({
            "database": db, "ready": false, "message": e.message,
            "collections": 0, "takes": 0, "motions": 0, "trained_parts": [],
            "like_galleries_loaded": st.like_loads(),
            "search_lanes": st.search_lanes(),
        }),
    };
    Ok(Json(v).into_response())
}

/// Any other path: a JSON 404.
pub async fn no_route(uri: axum::http::Uri) -> ApiError {
    ApiError::not_found(format!("no such page or endpoint: {}", uri.path()))
}

/// `GET /api/takes/{id}/suggest?start_frame=A&end_frame=B[&part=P][&top=N]`: the
/// trained names that fit frames `A..=B` best, best first (`buyofu suggest
/// --json`; `top` 1 to 1000, default 3).
pub async fn suggest(State(st): Shared, Path(id): Path<String>, RawQuery(raw): RawQuery) -> Answer {
    let id = id_of("take", &id)?;
    let mut p = Params::parse(raw.as_deref())?;
    let frame = |p: &mut Params, key: &str| -> Result<usize, ApiError> {
        p.parsed(key, "a frame number (0-based)", |v| v.parse::<usize>().ok())?
            .ok_or_else(|| ApiError::bad_request(format!("`{key}` is required")))
    };
    let start = frame(&mut p, "start_frame")?;
    let end = frame(&mut p, "end_frame")?;
    let part = part_param(&mut p)?;
    let top = p
        .parsed("top", "a number of names from 1 to 1000", |v| {
            v.parse::<usize>().ok().filter(|n| (1..=1000).contains(n))
        })?
        .unwrap_or(3);
    p.finish()?;
    let s = st
        .blocking(move |s| {
            s.read(|store, _| {
                Ok(crate::engine::suggest::suggest_names(
                    store, id, start, end, part, top,
                )?)
            })
        })
        .await?;
    Ok(Json(s).into_response())
}
