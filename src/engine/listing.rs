//! The motions of a database as a user lists them (`buyofu motions`, the
//! Python package's `db.motions()`): ids, names, takes, spans and durations.

use super::EngineError;
use super::search::motion_label;
use crate::features::Part;
use crate::store::{MotionFilter, MotionSource, Store, TakeRecord};
use std::collections::HashMap;

/// Which motions to list; every default is stated.
#[derive(Debug, Clone, Default)]
pub struct ListOptions {
    /// Only these collections (default: all).
    pub collections: Vec<String>,
    /// Only motions whose name contains this text, case-insensitive (default: all).
    pub name: Option<String>,
    /// Only the motions of this take (default: all).
    pub take: Option<i64>,
    /// Also automatic candidates (default: labelled motions and takes only).
    pub auto: bool,
}

/// One listed motion (the JSON contract of `buyofu motions --json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MotionListing {
    /// Basic motion id.
    pub motion: i64,
    /// Take id.
    pub take: i64,
    /// Collection.
    pub collection: String,
    /// File stem of the take.
    pub take_stem: String,
    /// Take source path.
    pub take_path: String,
    /// Name (null for candidates and unnamed takes).
    pub name: Option<String>,
    /// `manual` or `auto`.
    pub source: MotionSource,
    /// What it is called in listings.
    pub label: String,
    /// First frame.
    pub start_frame: i64,
    /// Last frame, inclusive.
    pub end_frame: i64,
    /// Number of frames.
    pub frames: i64,
    /// Duration in seconds.
    pub seconds: f64,
    /// Part of its label.
    pub part: Part,
}

/// The motions `opts` selects, by id.
/// An unknown collection is [`EngineError::UnknownCollection`] (a typo would
/// otherwise list nothing).
pub fn list_motions(store: &Store, opts: &ListOptions) -> Result<Vec<MotionListing>, EngineError> {
    super::check_collections(store, &opts.collections)?;
    let f = MotionFilter {
        collections: opts.collections.clone(),
        source: (!opts.auto).then_some(MotionSource::Manual),
        take: opts.take,
    };
    let needle = opts.name.as_ref().map(|n| n.to_lowercase());
    let mut takes: HashMap<i64, Option<TakeRecord>> = HashMap::new();
    let mut rows = Vec::new();
    for m in store.motions(&f)? {
        if let Some(n) = &needle
            && !m
                .name
                .as_deref()
                .is_some_and(|x| x.to_lowercase().contains(n))
        {
            continue;
        }
        if let std::collections::hash_map::Entry::Vacant(e) = takes.entry(m.take) {
            e.insert(store.take(m.take)?);
        }
        let t = takes[&m.take].as_ref();
        let fps = t.map(|t| t.fps).filter(|f| *f > 0.0).unwrap_or(30.0);
        let frames = m.end_frame + 1 - m.start_frame;
        rows.push(MotionListing {
            motion: m.id,
            take: m.take,
            collection: m.collection,
            take_stem: t.map(|t| t.stem.clone()).unwrap_or_default(),
            take_path: m.take_path,
            label: motion_label(m.name.as_deref(), m.source, None),
            name: m.name,
            source: m.source,
            start_frame: m.start_frame,
            end_frame: m.end_frame,
            frames,
            seconds: frames as f64 / fps,
            part: m.part,
        });
    }
    Ok(rows)
}
