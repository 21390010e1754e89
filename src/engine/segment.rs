//! Segmenting stored takes into candidate basic motions (source `auto`).

use super::EngineError;
use crate::features::Part;
use crate::segment::{SegmentParams, segment_take};
use crate::store::Store;
use rayon::prelude::*;

/// Takes cut at once (in parallel) before their candidates are written.
const TAKE_BATCH: usize = 64;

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
    let ids: Vec<i64> = takes.iter().map(|t| t.id).collect();
    let mut per_take = Vec::with_capacity(takes.len());
    let mut total = 0;
    // Candidates and the dictionary rows that index them commit together. Takes
    // are cut a batch at a time (in parallel) and their candidates written at
    // once, so memory holds one batch, never every candidate.
    store.atomically(|store| {
        store.delete_auto_motions(&ids)?;
        for (b, batch) in takes.chunks(TAKE_BATCH).enumerate() {
            progress(b * TAKE_BATCH, takes.len());
            let frames = batch
                .iter()
                .map(|t| store.take_frames(t.id))
                .collect::<Result<Vec<_>, _>>()?;
            let cut: Vec<Vec<(i64, usize, usize, Part)>> = frames
                .par_iter()
                .zip(batch)
                .map(|(f, t)| {
                    let mut rows = Vec::new();
                    for &part in &opts.parts {
                        for c in segment_take(f, part, &opts.params) {
                            rows.push((t.id, c.start, c.end, part));
                        }
                    }
                    rows
                })
                .collect();
            for (rows, t) in cut.iter().zip(batch) {
                store.insert_auto_motions(rows)?;
                total += rows.len();
                per_take.push(TakeCandidates {
                    take: t.id,
                    path: t.source_path.clone(),
                    candidates: rows.len(),
                });
            }
        }
        progress(takes.len(), takes.len());
        super::register::reindex_with(store, super::register::Reuse::ManualRows)
    })?;
    Ok(SegmentSummary {
        takes: takes.len(),
        candidates: total,
        took_ms: t0.elapsed().as_secs_f64() * 1e3,
        per_take,
    })
}
