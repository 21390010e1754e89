//! Segmenting stored takes into candidate basic motions (source `auto`).

use super::EngineError;
use crate::features::Part;
use crate::segment::{SegmentParams, segment_take};
use crate::store::Store;

/// Segmentation options; every default is stated.
#[derive(Debug, Clone)]
pub struct SegmentOptions {
    /// Collections to segment (default: all).
    pub collections: Vec<String>,
    /// Parts whose focus joints cut candidates (default: `whole`).
    pub parts: Vec<Part>,
    /// Segmentation parameters (default [`SegmentParams::default`]).
    pub params: SegmentParams,
}

impl Default for SegmentOptions {
    fn default() -> Self {
        SegmentOptions {
            collections: Vec::new(),
            parts: vec![Part::Whole],
            params: SegmentParams::default(),
        }
    }
}

/// What a segmentation produced (the JSON contract of `buyofu segment`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SegmentSummary {
    /// Takes segmented.
    pub takes: usize,
    /// Candidates registered.
    pub candidates: usize,
    /// Wall time, milliseconds (segmentation, storing and indexing).
    pub took_ms: f64,
    /// Candidates per take: (take id, source path, candidates).
    pub per_take: Vec<TakeCandidates>,
}

/// One take's candidate count.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TakeCandidates {
    /// Take id.
    pub take: i64,
    /// Source path.
    pub path: String,
    /// Candidates over the requested parts.
    pub candidates: usize,
}

/// Replaces the auto candidates of the collections' takes, then re-indexes
/// every trained part, in one transaction for the candidates.
pub fn segment(store: &mut Store, opts: &SegmentOptions) -> Result<SegmentSummary, EngineError> {
    segment_with_progress(store, opts, &|_, _| {})
}

/// [`segment`], calling `progress(done, total)` after each take (progress bars).
pub fn segment_with_progress(
    store: &mut Store,
    opts: &SegmentOptions,
    progress: &dyn Fn(usize, usize),
) -> Result<SegmentSummary, EngineError> {
    let t0 = std::time::Instant::now();
    opts.params.check()?;
    super::check_collections(store, &opts.collections)?;
    let takes = store.takes(&opts.collections)?;
    let mut rows = Vec::new();
    let mut per_take = Vec::new();
    for (done, t) in takes.iter().enumerate() {
        progress(done, takes.len());
        let frames = store.take_frames(t.id)?;
        let mut n = 0;
        for &part in &opts.parts {
            for c in segment_take(&frames, part, &opts.params) {
                rows.push((t.id, c.start, c.end, part));
                n += 1;
            }
        }
        per_take.push(TakeCandidates {
            take: t.id,
            path: t.source_path.clone(),
            candidates: n,
        });
    }
    let ids: Vec<i64> = takes.iter().map(|t| t.id).collect();
    // Candidates and the dictionary rows that index them commit together.
    store.atomically(|store| {
        store.replace_auto_motions(&ids, &rows)?;
        super::register::reindex(store)
    })?;
    Ok(SegmentSummary {
        takes: takes.len(),
        candidates: rows.len(),
        took_ms: t0.elapsed().as_secs_f64() * 1e3,
        per_take,
    })
}
