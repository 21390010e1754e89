//! Dictionary rows of stored motions: features from the standardised frames,
//! then similarities with the part's model.

use super::EngineError;
use crate::features::{FeatureParams, Part, PartFrames};
use crate::index::candidate_rows::{Route, candidate_columns};
use crate::index::dictionary::Dictionary;
use crate::index::model::Model;
use crate::index::stored::BlobKey;
use crate::segment::Candidate;
use crate::standardise::StandardisedTake;
use crate::store::{MotionRecord, MotionSource, Store};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Calls `f` once per take of `motions` with its standardised frames (read
/// once) and the indices into `motions` of the motions in it.
pub(crate) fn for_each_take(
    store: &Store,
    motions: &[&MotionRecord],
    mut f: impl FnMut(&StandardisedTake, &[usize]) -> Result<(), EngineError>,
) -> Result<(), EngineError> {
    let mut by_take: BTreeMap<i64, Vec<usize>> = BTreeMap::new();
    for (i, m) in motions.iter().enumerate() {
        by_take.entry(m.take).or_default().push(i);
    }
    for (take, idx) in by_take {
        f(&store.take_frames(take)?, &idx)?;
    }
    Ok(())
}

/// Row-major feature vectors of `motions` for one part, computed from their
/// takes' standardised frames (each take read once).
pub fn motion_features(
    store: &Store,
    motions: &[&MotionRecord],
    part: Part,
    params: &FeatureParams,
) -> Result<(Vec<f32>, usize), EngineError> {
    let dim = part.blocks().len() * params.points * params.channels();
    let mut out = vec![0.0f32; motions.len() * dim];
    for_each_take(store, motions, |frames, idx| {
        let pf = PartFrames::new(frames, part, params);
        for &i in idx {
            let m = motions[i];
            pf.vector_into(
                m.start_frame.max(0) as usize,
                m.end_frame.max(0) as usize,
                &mut out[i * dim..(i + 1) * dim],
            )
            .map_err(|source| EngineError::Motion {
                motion: m.id,
                take: m.take,
                source,
            })?;
        }
        Ok(())
    })?;
    Ok((out, dim))
}

/// The parts whose auto candidates belong in `part`'s dictionary: its own,
/// and the shipped fused ranking's primary part when `part` is one of its parts
/// (the fused ranking scores a whole-body candidate by the legs' model too).
pub fn auto_parts(part: Part) -> Vec<Part> {
    let fusion = crate::rank::Fusion::default();
    let mut parts = vec![part];
    if fusion.parts().contains(&part) && fusion.primary() != part {
        parts.push(fusion.primary());
    }
    parts
}

/// The motions that belong in a part's dictionary: every manual motion and the
/// auto candidates of [`auto_parts`].
pub fn dictionary_motions(all: &[MotionRecord], part: Part) -> Vec<&MotionRecord> {
    let auto = auto_parts(part);
    all.iter()
        .filter(|m| m.source == MotionSource::Manual || auto.contains(&m.part))
        .collect()
}

/// Computes a dictionary over `motions`: manual motions from their cut feature
/// vectors (in chunks, bounded memory), auto candidates through the shared
/// per-frame projections of `index::candidate_rows` (one take at a time).
/// Returns the dictionary and the motion id of each of its rows.
pub fn build_dictionary(
    store: &Store,
    model: &Model,
    motions: &[&MotionRecord],
    part: Part,
    params: &FeatureParams,
) -> Result<(Dictionary, Vec<i64>), EngineError> {
    let manual: Vec<&MotionRecord> = motions
        .iter()
        .copied()
        .filter(|m| m.source != MotionSource::Auto)
        .collect();
    let mut by_take: BTreeMap<i64, Vec<&MotionRecord>> = BTreeMap::new();
    for m in motions
        .iter()
        .copied()
        .filter(|m| m.source == MotionSource::Auto)
    {
        by_take.entry(m.take).or_default().push(m);
    }
    let mut dict = Dictionary::empty(model);
    let mut ids: Vec<i64> = Vec::with_capacity(motions.len());
    const CHUNK: usize = 4096;
    for chunk in manual.chunks(CHUNK) {
        let (f, dim) = motion_features(store, chunk, part, params)?;
        dict.append(model, &f, dim)?;
        ids.extend(chunk.iter().map(|m| m.id));
    }
    if by_take.is_empty() {
        return Ok((dict, ids));
    }
    let (_, mut columns, _) = dict.into_columns();
    for (take, ms) in by_take {
        let frames = store.take_frames(take)?;
        let pf = PartFrames::new(&frames, part, params);
        let cands: Vec<Candidate> = ms
            .iter()
            .map(|m| Candidate {
                start: m.start_frame.max(0) as usize,
                end: m.end_frame.max(0) as usize,
            })
            .collect();
        let cols = candidate_columns(model, &[(&pf, cands.as_slice())], Route::Auto)?;
        for (c, add) in columns.iter_mut().zip(cols) {
            c.extend(add);
        }
        ids.extend(ms.iter().map(|m| m.id));
    }
    Ok((Dictionary::from_columns(model, columns)?, ids))
}

/// Rows of a part's dictionary computed at once while indexing into the store:
/// the bound on indexing memory (about `BATCH_ROWS x classes x 4` bytes, twice,
/// plus one batch of takes' frames), whatever the number of candidates.
pub const BATCH_ROWS: usize = 65_536;

/// Candidates a batch holds when not [`BATCH_ROWS`] (0: [`BATCH_ROWS`]).
static BATCH_ROWS_SET: AtomicUsize = AtomicUsize::new(0);

/// Sets the candidates an indexing batch holds in this process (at least 1): tests
/// make batches small to index a small library in many pieces.
pub fn set_batch_rows(rows: usize) {
    BATCH_ROWS_SET.store(rows.max(1), Ordering::Relaxed);
}

/// [`BATCH_ROWS`], or what [`set_batch_rows`] chose.
fn batch_rows() -> usize {
    match BATCH_ROWS_SET.load(Ordering::Relaxed) {
        0 => BATCH_ROWS,
        n => n,
    }
}

/// Labelled motions whose features are computed at once (as [`build_dictionary`]).
const MANUAL_CHUNK: usize = 4096;

/// Which rows of a part's stored dictionary an indexing may copy instead of
/// recomputing them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reuse {
    /// Recompute every row (a new model, or takes that were replaced).
    Nothing,
    /// Copy the labelled motions' rows when the stored dictionary starts with
    /// exactly those motions: a segmentation changes only candidates, and a row
    /// depends only on its motion's frames and the model (both unchanged).
    ManualRows,
}

/// Writes `part`'s dictionary over the stored motions (`manual`: every manual
/// motion, by id; then the auto candidates of [`auto_parts`], by take, then id:
/// the rows of [`build_dictionary`], bit for bit) into the store, one batch of
/// rows at a time. `counts` is [`Store::auto_counts`] (read once for every
/// part). Inside [`Store::atomically`]. Returns the rows written.
pub fn index_part(
    store: &mut Store,
    part: Part,
    model: &Model,
    params: &FeatureParams,
    manual: &[&MotionRecord],
    counts: &[(i64, Part, usize)],
    reuse: Reuse,
) -> Result<usize, EngineError> {
    use rayon::prelude::*;
    let auto = auto_parts(part);
    let mut takes: Vec<(i64, usize)> = Vec::new();
    for &(t, _, c) in counts.iter().filter(|c| auto.contains(&c.1)) {
        match takes.last_mut() {
            Some(last) if last.0 == t => last.1 += c,
            _ => takes.push((t, c)),
        }
    }
    let n_auto: usize = takes.iter().map(|t| t.1).sum();
    let rows = manual.len() + n_auto;
    let sizes = Dictionary::row_blob_sizes(model);
    let manual_ids: Vec<i64> = manual.iter().map(|m| m.id).collect();
    // Rows kept from the stored dictionary (which stays as it is until the
    // new one is finished).
    let kept: Option<Vec<(BlobKey, Vec<u8>)>> = if reuse == Reuse::ManualRows
        && !manual.is_empty()
        && store.dictionary_ids_prefix(part, manual.len())?.as_deref() == Some(&manual_ids[..])
    {
        let mut pieces = Vec::with_capacity(sizes.len());
        for &(key, per_row) in &sizes {
            let bytes = store
                .dictionary_bytes(part, key, 0, manual.len(), per_row)?
                .ok_or_else(|| {
                    crate::store::StoreError::Corrupt(format!(
                        "dictionary of part {part}: blob {key:?} shorter than its row map"
                    ))
                })?;
            pieces.push((key, bytes));
        }
        Some(pieces)
    } else {
        None
    };
    let mut sink = store.begin_dictionary(part, rows, &sizes, &Dictionary::fixed_blobs(model))?;
    if let Some(pieces) = kept {
        sink.write_rows(0, &manual_ids, &pieces)?;
    } else {
        for (c, chunk) in manual.chunks(MANUAL_CHUNK).enumerate() {
            let (f, dim) = motion_features(store, chunk, part, params)?;
            let d = Dictionary::compute(model, &f, dim)?;
            let start = c * MANUAL_CHUNK;
            sink.write_rows(
                start,
                &manual_ids[start..start + chunk.len()],
                &d.row_pieces(),
            )?;
        }
    }
    let mut row = manual.len();
    let mut i = 0;
    let batch_rows = batch_rows();
    let fail = crate::store::failpoint::armed("index-batch");
    let mut batches = 0;
    while i < takes.len() {
        // One batch: takes until `batch_rows` candidates (at least one take).
        let mut j = i;
        let mut n = 0;
        while j < takes.len() && (j == i || n + takes[j].1 <= batch_rows) {
            n += takes[j].1;
            j += 1;
        }
        let batch: Vec<i64> = takes[i..j].iter().map(|t| t.0).collect();
        i = j;
        let spans = store.auto_spans(&auto, &batch)?;
        let frames = batch
            .iter()
            .map(|&t| store.take_frames(t))
            .collect::<Result<Vec<_>, _>>()?;
        let pfs: Vec<PartFrames> = frames
            .par_iter()
            .map(|f| PartFrames::new(f, part, params))
            .collect();
        let mut cands: Vec<Vec<Candidate>> = vec![Vec::new(); batch.len()];
        let mut ids = Vec::with_capacity(spans.len());
        for &(id, take, start, end) in &spans {
            let k = batch.binary_search(&take).map_err(|_| {
                crate::store::StoreError::Corrupt(format!("candidate {id}: take {take} moved"))
            })?;
            cands[k].push(Candidate { start, end });
            ids.push(id);
        }
        let inputs: Vec<(&PartFrames, &[Candidate])> = pfs
            .iter()
            .zip(&cands)
            .filter(|(_, c)| !c.is_empty())
            .map(|(p, c)| (p, c.as_slice()))
            .collect();
        let cols = candidate_columns(model, &inputs, Route::Auto)?;
        let d = Dictionary::from_columns(model, cols)?;
        sink.write_rows(row, &ids, &d.row_pieces())?;
        row += ids.len();
        batches += 1;
        crate::store::failpoint::hit(fail, batches);
    }
    // Refuses a dictionary with rows left unwritten.
    store.finish_dictionary(sink)?;
    Ok(rows)
}

/// Rebuilds the dictionary of every trained part over all current motions (after
/// an import or a removal), keeping the models; batch by batch, in the store.
/// Inside [`Store::atomically`].
pub fn reindex(store: &mut Store) -> Result<usize, EngineError> {
    reindex_with(store, Reuse::Nothing)
}

/// [`reindex`], copying the rows `reuse` allows from the stored dictionaries.
pub fn reindex_with(store: &mut Store, reuse: Reuse) -> Result<usize, EngineError> {
    let manual = store.motions(&crate::store::MotionFilter {
        source: Some(MotionSource::Manual),
        ..Default::default()
    })?;
    let manual: Vec<&MotionRecord> = manual.iter().collect();
    let counts = store.auto_counts()?;
    let mut n = 0;
    for part in store.indexed_parts()? {
        let Some((model, info)) = store.model(part)? else {
            continue;
        };
        n += index_part(store, part, &model, &info.features, &manual, &counts, reuse)?;
    }
    Ok(n)
}

/// Imports files (see [`crate::ingest::import`]) and adds the new motions to
/// every trained part's dictionary, so that they are searchable at once. The
/// takes, their motions and features and the dictionary rows commit in ONE
/// transaction: any failure (or a kill) leaves the database as it was.
pub fn import_and_index(
    store: &mut Store,
    paths: &[std::path::PathBuf],
    opts: &crate::ingest::ImportOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<crate::store::ImportSummary, crate::ingest::IngestError> {
    let mut opts = opts.clone();
    if let Some(stored) = store.feature_params()? {
        opts.features = stored;
    }
    // Reading and standardising needs no lock: only the writes are serialised.
    let mut prepared = crate::ingest::prepare_report(paths, &opts, progress)?;
    crate::ingest::leave_out_existing(store, &mut prepared, &opts)?;
    let mut summary = import_prepared_and_index(store, &prepared.takes, &opts)?;
    crate::ingest::annotate(&mut summary, prepared);
    Ok(summary)
}

/// Writes prepared takes and re-indexes every trained part in one transaction
/// (see [`import_and_index`]).
pub fn import_prepared_and_index(
    store: &mut Store,
    takes: &[crate::store::NewTake],
    opts: &crate::ingest::ImportOptions,
) -> Result<crate::store::ImportSummary, crate::ingest::IngestError> {
    store.atomically(|store| {
        let summary = crate::ingest::store_takes(store, takes, opts)?;
        if !store.indexed_parts()?.is_empty() {
            reindex(store).map_err(|e| index_error(store, &summary, e))?;
        }
        Ok(summary)
    })
}

/// Imports sensor sessions (see [`crate::ingest::sensors::import_sessions`])
/// and re-builds every trained part's dictionary in the same transaction, so
/// that sensor takes are searchable at once, as skeletal ones are.
pub fn import_sensor_sessions(
    store: &mut Store,
    paths: &[std::path::PathBuf],
    opts: &crate::ingest::ImportOptions,
    session: &crate::ingest::sensors::SessionOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<crate::ingest::sensors::SensorImportSummary, crate::ingest::IngestError> {
    crate::ingest::sensors::import_sessions_with(
        store,
        paths,
        opts,
        session,
        progress,
        &|store, takes, opts| import_prepared_and_index(store, takes, opts),
    )
}

/// An indexing failure after an import, naming the imported file that caused it
/// when the failure points at one motion's take.
fn index_error(
    store: &Store,
    summary: &crate::store::ImportSummary,
    e: EngineError,
) -> crate::ingest::IngestError {
    let file = match &e {
        EngineError::Motion { take, .. } => store
            .take(*take)
            .ok()
            .flatten()
            .map(|t| t.source_path)
            .unwrap_or_else(|| format!("take {take}")),
        _ => summary
            .take_ids
            .first()
            .and_then(|t| store.take(*t).ok().flatten())
            .map(|t| t.source_path)
            .unwrap_or_else(|| store.path().display().to_string()),
    };
    crate::ingest::IngestError::Adapter {
        file,
        message: format!("indexing the new motions: {e}"),
    }
}
