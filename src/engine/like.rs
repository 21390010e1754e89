//! "More like this": search a store with a motion instead of words.
//!
//! The example is a stored basic motion (its id) or a clip file read and
//! standardised in memory (never stored). Both are turned into the two views of
//! [`crate::index::like`] with the part's stored model, every indexed motion
//! is ranked through the compact table with the shipped method
//! ([`crate::index::like::DEFAULT_METHOD`], chosen by the query-by-example
//! protocols of `eval`), and hits are built and suppressed exactly as for words.
//! The example itself, and auto candidates of its take that agree with it by
//! more than the suppression threshold, are left out of its hits.

use super::EngineError;
use super::catalogue::Catalogue;
use super::register::{for_each_take, motion_features};
use super::search::{ExplainItem, SearchOptions, SearchOutput, finish_in};
use crate::features::dtw::{BAND, DTW_FPS, PoseSeq, dtw, pose_sequence};
use crate::features::{FeatureParams, PartFrames};
use crate::index::dictionary::Dictionary;
use crate::index::like::{
    CompactTable, FeatureScale, LikeMethod, Views, block_name, joint_differences, profile_classes,
    profile_of, shared_classes,
};
use crate::index::like_rank::{Refining, rank_like_rank};
use crate::index::model::Model;
use crate::index::query::RowFilter;
use crate::index::refine::{DEFAULT_REFINE, REFINE_TOP, Refine};
use crate::ingest::{self, ImportOptions};
use crate::segment::agreement;
use crate::store::{MotionFilter, MotionRecord, MotionSource, Store};
use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::PathBuf;

/// What to find more of.
#[derive(Debug, Clone, PartialEq)]
pub enum LikeExample {
    /// A stored basic motion (any source).
    Motion(i64),
    /// Frames of a BVH or AMC file (AMC with its ASF `skeleton`, else a lone
    /// `.asf` beside it); `frames` is 0-based inclusive, default the whole take.
    File {
        /// The clip file.
        path: PathBuf,
        /// ASF skeleton of an AMC file.
        skeleton: Option<PathBuf>,
        /// First and last frame, inclusive.
        frames: Option<(usize, usize)>,
    },
}

/// The example as reported in JSON: `{"motion":ID}` or
/// `{"file":..,"start_frame":A,"end_frame":B}`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LikeUsed {
    /// The stored motion.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motion: Option<i64>,
    /// The clip file, as given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// First frame of the file's clip.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start_frame: Option<usize>,
    /// Last frame of the file's clip, inclusive.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub end_frame: Option<usize>,
}

/// Explanation items a hit gets (the strongest few of each view).
const EXPLAIN_ITEMS: usize = 3;

/// The example's two views and, for a stored motion, what to leave out.
struct Example {
    profile: Vec<f32>,
    shape: Vec<f32>,
    used: LikeUsed,
    own: Option<MotionRecord>,
    /// The example's poses, for the DTW refinement.
    poses: PoseSeq,
}

/// How a query by example's best hits were re-ordered (`"refine"` in JSON).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RefineUsed {
    /// `sum` (scan score plus minus DTW cost, each standardised over the refined
    /// hits) or `dtw` (DTW cost alone).
    pub how: &'static str,
    /// How many of the scan's best hits were re-ordered.
    pub top: usize,
    /// Milliseconds of the refinement (poses read and DTW), part of `took_ms`.
    pub ms: f64,
    /// The refined hits' DTW costs to the example by motion id (metres per
    /// aligned pose pair, lower is more alike); a hit's `score` is its refined
    /// key (standardised, higher is better).
    pub dtw_costs: BTreeMap<i64, f64>,
}

/// The poses of stored motions' spans, each take's frames read once.
fn stored_poses(store: &Store, motions: &[&MotionRecord]) -> Result<Vec<PoseSeq>, EngineError> {
    let mut out: Vec<Option<PoseSeq>> = vec![None; motions.len()];
    for_each_take(store, motions, |frames, idx| {
        for &i in idx {
            let m = motions[i];
            out[i] = Some(pose_sequence(
                frames,
                m.start_frame.max(0) as usize,
                m.end_frame.max(0) as usize,
                DTW_FPS,
            ));
        }
        Ok(())
    })?;
    Ok(out.into_iter().flatten().collect())
}

fn file_example(
    model: &Model,
    params: &FeatureParams,
    scale: &FeatureScale,
    part: crate::features::Part,
    path: &PathBuf,
    skeleton: &Option<PathBuf>,
    frames: Option<(usize, usize)>,
) -> Result<(Vec<f32>, Vec<f32>, LikeUsed, PoseSeq), EngineError> {
    let file = ingest::display(path);
    if !path.is_file() {
        return Err(EngineError::File {
            file,
            message: "not a readable file (expected a .bvh or .amc clip)".into(),
        });
    }
    let opts = ImportOptions {
        skeleton: skeleton.clone(),
        ..Default::default()
    };
    let takes = ingest::prepare(std::slice::from_ref(path), &opts, &|| {}).map_err(Box::new)?;
    let take = takes.into_iter().next().ok_or_else(|| EngineError::File {
        file: file.clone(),
        message: "no motion read (expected a .bvh or .amc clip)".into(),
    })?;
    let n = take.frames.n_frames;
    let (a, b) = frames.unwrap_or((0, n.saturating_sub(1)));
    if n == 0 || a > b || b >= n {
        return Err(EngineError::File {
            file,
            message: format!(
                "frames {a}..{b} out of range: the take has {n} frames (0..{})",
                n.saturating_sub(1)
            ),
        });
    }
    let pf = PartFrames::new(&take.frames, part, params);
    let mut x = vec![0f32; pf.dim()];
    pf.vector_into(a, b, &mut x)
        .map_err(|source| EngineError::Span {
            file: file.clone(),
            source,
        })?;
    let used = LikeUsed {
        motion: None,
        file: Some(file),
        start_frame: Some(a),
        end_frame: Some(b),
    };
    let (profile, shape) = views_of_features(model, &x, scale)?;
    let poses = pose_sequence(&take.frames, a, b, DTW_FPS);
    Ok((profile, shape, used, poses))
}

fn views_of_features(
    model: &Model,
    x: &[f32],
    scale: &FeatureScale,
) -> Result<(Vec<f32>, Vec<f32>), EngineError> {
    let d = Dictionary::compute(model, x, x.len())?;
    let classes = profile_classes(model);
    // A profile-only gallery's scale is one value wide: the example's shape
    // is then that zero value too.
    let shape = if scale.dim() == x.len() {
        scale.shapes(x)
    } else {
        vec![0.0; scale.dim()]
    };
    Ok((profile_of(model, &classes, |j| d.column(j)[0]), shape))
}

/// Answers a query by example with the shipped method and refinement.
pub fn search_like(
    store: &Store,
    example: &LikeExample,
    opts: &SearchOptions,
) -> Result<SearchOutput, EngineError> {
    search_like_with(
        store,
        example,
        opts,
        crate::index::like::DEFAULT_METHOD,
        DEFAULT_REFINE,
    )
}

/// What the filters, the example's exclusion and the pose reads need of a
/// gallery row (a full record of every row cost 1.35 s at 10^6 candidates).
#[derive(Debug, Clone, Copy)]
struct GalleryRow {
    id: i64,
    take: i64,
    start: i64,
    end: i64,
    source: MotionSource,
}

/// What a query by example reads of one part, loaded once: the model, the
/// dictionary, each row's span and the motions' catalogue, the gallery's two
/// views and its compact table. At 10^6 candidates this is the slow part of a
/// query (about 1.1-1.3 s); a server keeps one per committed state
/// ([`crate::store::DataStamp`]) and answers each "more like this" from it.
#[derive(Debug)]
pub struct LikeGallery {
    part: crate::features::Part,
    method: LikeMethod,
    model: Model,
    params: FeatureParams,
    dict: Dictionary,
    ids: Vec<i64>,
    /// The span of each dictionary row.
    rows: Vec<GalleryRow>,
    /// The motions' metadata of the same state, for the hits (loading it
    /// per query costs about 50 ms at 10^6).
    catalogue: Catalogue,
    /// Each take's collection (for `--in`).
    collection_of_take: HashMap<i64, String>,
    scale: FeatureScale,
    views: Views,
    table: CompactTable,
    load_ms: f64,
}

impl LikeGallery {
    /// Loads part `part`'s gallery for `method` (call inside the read
    /// snapshot the searches will use, or keep it with the snapshot's
    /// [`Store::data_stamp`]).
    pub fn load(
        store: &Store,
        part: crate::features::Part,
        method: LikeMethod,
    ) -> Result<LikeGallery, EngineError> {
        let t_load = std::time::Instant::now();
        let Some((model, info)) = store.model(part)? else {
            return Err(EngineError::NoModel(part));
        };
        let params: FeatureParams = info.features.clone();
        let (dict, ids) = store.dictionary(part, &model, None)?;
        let catalogue = Catalogue::load(store)?;
        let not_stored = |id: i64| {
            EngineError::Store(crate::store::StoreError::Corrupt(format!(
                "dictionary row of motion {id}, which is not stored"
            )))
        };
        let rows: Vec<GalleryRow> = ids
            .iter()
            .map(|&id| {
                catalogue.index_of(id).ok_or_else(|| not_stored(id))?;
                let r = catalogue.row(id);
                Ok(GalleryRow {
                    id,
                    take: r.take,
                    start: r.start as i64,
                    end: r.end as i64,
                    source: r.source,
                })
            })
            .collect::<Result<_, EngineError>>()?;
        let collection_of_take: HashMap<i64, String> = store
            .takes(&[])?
            .into_iter()
            .map(|t| (t.id, t.collection))
            .collect();
        // The profile method ranks by dictionary rows alone: the gallery's
        // feature vectors (1,755 values a motion, every take read) are computed
        // only for a method that reads them. A profile-only gallery carries one
        // zero shape value a row, which the profile's scores never read.
        let (feats, dim) = if method == LikeMethod::Profile {
            (vec![0f32; rows.len()], 1)
        } else {
            let mut by_id: BTreeMap<i64, MotionRecord> = store
                .motions(&MotionFilter::default())?
                .into_iter()
                .map(|m| (m.id, m))
                .collect();
            let recs: Vec<MotionRecord> = ids
                .iter()
                .map(|&id| by_id.remove(&id).ok_or_else(|| not_stored(id)))
                .collect::<Result<_, _>>()?;
            let refs: Vec<&MotionRecord> = recs.iter().collect();
            motion_features(store, &refs, part, &params)?
        };
        let scale = FeatureScale::fit(&feats, dim);
        let views = Views::new(&model, &dict, &feats, dim, &scale)?;
        drop(feats);
        let table = CompactTable::build(&views)?;
        Ok(LikeGallery {
            part,
            method,
            model,
            params,
            dict,
            ids,
            rows,
            catalogue,
            collection_of_take,
            scale,
            views,
            table,
            load_ms: t_load.elapsed().as_secs_f64() * 1e3,
        })
    }

    /// The part it ranks.
    pub fn part(&self) -> crate::features::Part {
        self.part
    }

    /// The similarity it was loaded for.
    pub fn method(&self) -> LikeMethod {
        self.method
    }

    /// Milliseconds the load took.
    pub fn load_ms(&self) -> f64 {
        self.load_ms
    }
}

/// Answers a query by example with a chosen similarity and refinement (`None`:
/// the compact scan's order).
pub fn search_like_with(
    store: &Store,
    example: &LikeExample,
    opts: &SearchOptions,
    method: LikeMethod,
    refine_how: Option<Refine>,
) -> Result<SearchOutput, EngineError> {
    super::check_collections(store, &opts.collections)?;
    opts.check()?;
    let gallery = LikeGallery::load(store, opts.part, method)?;
    search_like_in(
        store,
        &gallery,
        example,
        opts,
        refine_how,
        gallery.load_ms(),
    )
}

/// Answers a query by example from a loaded gallery (of `opts.part`, loaded
/// from the same committed state as `store`'s snapshot), with the gallery's
/// similarity and refinement `refine_how`. Its `load_ms` is
/// `gallery_load_ms` (the gallery's [`LikeGallery::load_ms`] when it was
/// loaded for this query, 0 for one kept from an earlier query) plus the
/// example's preparation.
pub fn search_like_in(
    store: &Store,
    gallery: &LikeGallery,
    example: &LikeExample,
    opts: &SearchOptions,
    refine_how: Option<Refine>,
    gallery_load_ms: f64,
) -> Result<SearchOutput, EngineError> {
    super::check_collections(store, &opts.collections)?;
    opts.check()?;
    if gallery.part != opts.part {
        return Err(EngineError::Param {
            name: "part",
            expected: format!("{} (the part the gallery was loaded for)", gallery.part),
        });
    }
    let LikeGallery {
        method,
        model,
        params,
        dict,
        ids,
        rows: spans,
        catalogue,
        collection_of_take,
        scale,
        views,
        table,
        ..
    } = gallery;
    let (method, gallery) = (*method, views);
    let t_load = std::time::Instant::now();
    let ex = match example {
        LikeExample::Motion(id) => {
            let m = store.motion(*id)?.ok_or(EngineError::Store(
                crate::store::StoreError::NoSuchMotion(*id),
            ))?;
            let (profile, shape) = match ids.iter().position(|x| x == id) {
                Some(r) => (gallery.profile(r).to_vec(), gallery.shape(r).to_vec()),
                None => {
                    let (x, _) = motion_features(store, &[&m], opts.part, params)?;
                    views_of_features(model, &x, scale)?
                }
            };
            let poses = stored_poses(store, &[&m])?.remove(0);
            Example {
                profile,
                shape,
                used: LikeUsed {
                    motion: Some(*id),
                    file: None,
                    start_frame: None,
                    end_frame: None,
                },
                own: Some(m),
                poses,
            }
        }
        LikeExample::File {
            path,
            skeleton,
            frames,
        } => {
            let (profile, shape, used, poses) =
                file_example(model, params, scale, opts.part, path, skeleton, *frames)?;
            Example {
                profile,
                shape,
                used,
                own: None,
                poses,
            }
        }
    };
    let load_ms = gallery_load_ms + t_load.elapsed().as_secs_f64() * 1e3;
    let t0 = std::time::Instant::now();
    let allowed = |g: &GalleryRow| {
        opts.source.is_none_or(|src| g.source == src)
            && (opts.collections.is_empty()
                || collection_of_take
                    .get(&g.take)
                    .is_some_and(|c| opts.collections.contains(c)))
    };
    let threshold = opts.rank.suppress.unwrap_or(1.0);
    let excluded = |g: &GalleryRow| match &ex.own {
        Some(o) if o.id == g.id => true,
        Some(o) => {
            o.take == g.take
                && g.source == MotionSource::Auto
                && agreement(
                    (o.start_frame.max(0) as usize, o.end_frame.max(0) as usize),
                    (g.start.max(0) as usize, g.end.max(0) as usize),
                ) > threshold
        }
        None => false,
    };
    let rows: Vec<u32> = spans
        .iter()
        .enumerate()
        .filter(|(_, g)| allowed(g) && !excluded(g))
        .map(|(r, _)| r as u32)
        .collect();
    let w = table.query(&ex.profile, &ex.shape, method);
    let top_refined = if refine_how.is_some() { REFINE_TOP } else { 0 };
    let mut fetch = if opts.rank.suppress.is_some() {
        opts.top.saturating_mul(20).max(100)
    } else {
        opts.top
    }
    .max(top_refined);
    let classes = profile_classes(model);
    // DTW costs of the refined rows, kept across fetches (row -> cost).
    let mut costs: BTreeMap<usize, f64> = BTreeMap::new();
    let mut refine_ms = 0.0;
    let refining = refine_how.map(|how| Refining {
        how,
        top: top_refined,
    });
    let hits = loop {
        // The DTW costs of the refined rows, from the stored poses of the rows
        // not costed by an earlier fetch (only their records are read).
        let refined_costs = |asked: &[usize]| -> Result<Vec<f64>, EngineError> {
            let t_refine = std::time::Instant::now();
            let missing: Vec<usize> = asked
                .iter()
                .copied()
                .filter(|r| !costs.contains_key(r))
                .collect();
            let records: Vec<MotionRecord> = missing
                .iter()
                .map(|&r| {
                    let id = spans[r].id;
                    store.motion(id)?.ok_or(EngineError::Store(
                        crate::store::StoreError::NoSuchMotion(id),
                    ))
                })
                .collect::<Result<_, _>>()?;
            let motions: Vec<&MotionRecord> = records.iter().collect();
            for (r, poses) in missing.iter().zip(stored_poses(store, &motions)?) {
                costs.insert(*r, dtw(&ex.poses, &poses, BAND));
            }
            refine_ms += t_refine.elapsed().as_secs_f64() * 1e3;
            Ok(asked.iter().map(|r| costs[r]).collect())
        };
        let keyed = rank_like_rank(
            table,
            &w,
            fetch,
            &RowFilter::Sorted(&rows),
            refining,
            refined_costs,
        )?;
        let ranked: Vec<(i64, f64, Option<Vec<ExplainItem>>)> = keyed
            .iter()
            .map(|&(r, key)| {
                let ex_items = opts
                    .explain
                    .then(|| explain(method, model, &classes, dict, gallery, &ex, r, opts.part));
                (ids[r], key, ex_items)
            })
            .collect();
        let hits = finish_in(catalogue, ranked, opts);
        if hits.len() >= opts.top || fetch >= rows.len() {
            break hits;
        }
        fetch = fetch.saturating_mul(4).min(rows.len());
    };
    let took_ms = t0.elapsed().as_secs_f64() * 1e3;
    let query = match &ex.used {
        LikeUsed {
            motion: Some(id), ..
        } => format!("like motion {id}"),
        LikeUsed {
            file: Some(f),
            start_frame,
            end_frame,
            ..
        } => format!(
            "like {f} frames {}..{}",
            start_frame.unwrap_or(0),
            end_frame.unwrap_or(0)
        ),
        _ => "like".to_string(),
    };
    Ok(SearchOutput {
        query,
        words: Vec::new(),
        pairs: Vec::new(),
        unknown_words: Vec::new(),
        classes: Vec::new(),
        corrections: Vec::new(),
        suggestions: BTreeMap::new(),
        related: BTreeMap::new(),
        names: None,
        score_scale: "raw".to_string(),
        fused_parts: Vec::new(),
        duration_prior: None,
        took_ms,
        load_ms,
        matched_names: Vec::new(),
        matched_names_total: 0,
        like: Some(ex.used),
        refine: refine_how.map(|how| RefineUsed {
            how: how.name(),
            top: top_refined,
            ms: refine_ms,
            dtw_costs: {
                let shown: HashSet<i64> = hits.iter().map(|h| h.motion).collect();
                costs
                    .iter()
                    .map(|(&r, &c)| (ids[r], c))
                    .filter(|(id, _)| shown.contains(id))
                    .collect()
            },
        }),
        hits,
    })
}

/// A hit's explanation: for the profile view the classes the example and the
/// hit share most (`pair` = the class words, `weight` = the class's share of the
/// correlation, `similarity` = the hit's similarity S to the class,
/// `normalised` = its Z-value); for the feature view the joints that differ most
/// (`pair` = one joint name, `weight` = its share of the squared distance,
/// `similarity` = the cosine of the joint's channels).
#[allow(clippy::too_many_arguments)]
fn explain(
    method: LikeMethod,
    model: &Model,
    classes: &[usize],
    dict: &Dictionary,
    gallery: &Views,
    ex: &Example,
    row: usize,
    part: crate::features::Part,
) -> Vec<ExplainItem> {
    let mut out = Vec::new();
    if method != LikeMethod::Features {
        for (i, share) in shared_classes(&ex.profile, gallery.profile(row))
            .into_iter()
            .take(EXPLAIN_ITEMS)
        {
            let j = classes[i];
            let c = &model.classes()[j];
            let s = dict.column(j)[row];
            out.push(ExplainItem {
                pair: super::search::key_words(&c.key),
                weight: share,
                similarity: s as f64,
                normalised: Some(crate::index::znorm::znorm(s, c.z_mean, c.z_std)),
            });
        }
    }
    if method != LikeMethod::Profile {
        for (b, share, cos) in joint_differences(part, &ex.shape, gallery.shape(row))
            .into_iter()
            .take(EXPLAIN_ITEMS)
        {
            out.push(ExplainItem {
                pair: vec![block_name(part, b)],
                weight: share,
                similarity: cos,
                normalised: None,
            });
        }
    }
    out
}
