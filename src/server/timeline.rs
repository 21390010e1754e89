//! A take's timeline: every basic motion of the take (labelled motions, the
//! unnamed whole take, auto candidates) with its frames, so the page can show
//! where a hit sits among the others and jump to one.

use super::error::ApiError;
use crate::engine::motion_label;
use crate::features::Part;
use crate::store::{MotionFilter, MotionSource, Store, StoreError, TakeRecord};

/// One motion on the timeline.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TimelineMotion {
    /// Basic motion id.
    pub motion: i64,
    /// First frame, 0-based.
    pub start_frame: i64,
    /// Last frame, inclusive.
    pub end_frame: i64,
    /// `manual` or `auto`.
    pub source: MotionSource,
    /// Name (null for candidates and unnamed takes).
    pub name: Option<String>,
    /// What listings call it.
    pub label: String,
    /// Part of its label.
    pub part: Part,
}

/// The timeline answer.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Timeline {
    /// The take (frames, fps, collection, path).
    pub take: TakeRecord,
    /// Its motions by start frame (labelled first at equal starts).
    pub motions: Vec<TimelineMotion>,
}

/// Take `id`'s timeline; 404 when there is no such take.
pub fn take_timeline(store: &Store, id: i64) -> Result<Timeline, ApiError> {
    let take = store.take(id)?.ok_or(StoreError::NoSuchTake(id))?;
    let mut motions: Vec<TimelineMotion> = store
        .motions(&MotionFilter {
            take: Some(id),
            ..Default::default()
        })?
        .into_iter()
        .map(|m| TimelineMotion {
            label: motion_label(m.name.as_deref(), m.source, None),
            motion: m.id,
            start_frame: m.start_frame,
            end_frame: m.end_frame,
            source: m.source,
            name: m.name,
            part: m.part,
        })
        .collect();
    motions.sort_by(|a, b| {
        (a.start_frame, a.source != MotionSource::Manual, a.motion).cmp(&(
            b.start_frame,
            b.source != MotionSource::Manual,
            b.motion,
        ))
    });
    Ok(Timeline { take, motions })
}
