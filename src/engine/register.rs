//! Dictionary rows of stored motions: features from the standardised frames,
//! then similarities with the part's model.

use super::EngineError;
use crate::features::{FeatureParams, Part, PartFrames};
use crate::index::candidate_rows::{Route, candidate_columns};
use crate::index::dictionary::Dictionary;
use crate::index::model::Model;
use crate::segment::Candidate;
use crate::store::{MotionRecord, MotionSource, Store};
use std::collections::BTreeMap;

/// Row-major feature vectors of `motions` for one part, computed from their
/// takes' standardised frames (each take read once).
pub fn motion_features(
    store: &Store,
    motions: &[&MotionRecord],
    part: Part,
    params: &FeatureParams,
) -> Result<(Vec<f32>, usize), EngineError> {
    let mut by_take: BTreeMap<i64, Vec<usize>> = BTreeMap::new();
    for (i, m) in motions.iter().enumerate() {
        by_take.entry(m.take).or_default().push(i);
    }
    let dim = part.blocks().len() * params.points * params.channels();
    let mut out = vec![0.0f32; motions.len() * dim];
    for (take, idx) in by_take {
        let frames = store.take_frames(take)?;
        let pf = PartFrames::new(&frames, part, params);
        for i in idx {
            let m = motions[i];
            pf.vector_into(
                m.start_frame.max(0) as usize,
                m.end_frame.max(0) as usize,
                &mut out[i * dim..(i + 1) * dim],
            )
            .map_err(|e| EngineError::Motion {
                motion: m.id,
                take: m.take,
                message: e.to_string(),
            })?;
        }
    }
    Ok((out, dim))
}

/// The motions that belong in a part's dictionary: every manual motion, the
/// auto candidates found for that part, and the candidates of the shipped
/// fused ranking's primary part when `part` is one of its parts (the fused
/// ranking scores a whole-body candidate by the legs' model too).
pub fn dictionary_motions(all: &[MotionRecord], part: Part) -> Vec<&MotionRecord> {
    let fusion = crate::rank::Fusion::default();
    let fused = fusion.parts().contains(&part);
    all.iter()
        .filter(|m| {
            m.source == MotionSource::Manual
                || m.part == part
                || (fused && m.part == fusion.primary())
        })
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

/// Rebuilds the dictionary of every trained part over all current motions (after
/// an import or a segmentation), keeping the models.
pub fn reindex(store: &mut Store) -> Result<usize, EngineError> {
    let all = store.motions(&Default::default())?;
    let mut n = 0;
    let mut indexes = Vec::new();
    for part in store.indexed_parts()? {
        let Some((model, info)) = store.model(part)? else {
            continue;
        };
        let params = info.features.clone();
        let motions = dictionary_motions(&all, part);
        let (dictionary, ids) = build_dictionary(store, &model, &motions, part, &params)?;
        n += motions.len();
        indexes.push(crate::store::StoredIndex {
            part,
            info,
            model,
            ids,
            dictionary,
        });
    }
    if !indexes.is_empty() {
        store.replace_indexes(&indexes)?;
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
    let prepared = crate::ingest::prepare_report(paths, &opts, progress)?;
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
