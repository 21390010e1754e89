//! Query-by-example protocols: a motion is the query, motions like it are the answer.
//!
//! - `hdm05-qbe`: each clip of the held-out performer is a query; the gallery is
//!   the other performers' clips; relevant = same class. 5 folds.
//! - `bandai-qbe`: queries from one performer group, the gallery the other groups;
//!   relevant = same content. 3 folds. (The issue asked for same content *and
//!   style*, but in dataset-2 every style belongs to one performer group only:
//!   g1 active/elderly/exhausted, g2 feminine/youthful, g3 masculine/normal, so
//!   no query would have a relevant clip; the content is what the groups share,
//!   as in `bandai-performer`.)
//! - `mocap6-qbe`: a labelled segment of one subject is the query; the gallery is
//!   the automatic candidates of the other subject's takes. A candidate is judged
//!   by the labelled segment it agrees with most when that agreement (eq 15)
//!   exceeds 0.5, else it is a miss; walking the ranking, the first candidate to
//!   reach a segment counts (relevant when the segment's class is the query's),
//!   later ones reaching the same segment are skipped. |D| = the gallery segments
//!   of the query's class that some candidate reaches. 2 folds.
//!
//! The model (configuration V) is trained on the labelled motions of the
//! archive side of each fold: the gallery clips (hdm05, bandai), or, for mocap6
//! where the gallery is unlabelled, the query subject's segments plus the
//! candidates that agree with them by more than 0.5.
//!
//! Methods: the three similarities of [`crate::index::like`] exact, the same
//! through the compact table that `buyofu search --like` uses, DTW
//! ([`crate::features::dtw`]), and the compact scans' best hits re-ordered by
//! DTW ([`crate::index::refine`]); and, measured after the default was chosen,
//! pose statistics ([`crate::features::pose_stats`]) as a view of their own,
//! the union of the profile's and their best hits under fused keys, and DTW
//! fused with each exact view over the whole gallery (the rows' list:
//! `like_rows`). The shipped default is chosen by a rule fixed before any
//! measurement: the method with the highest mean AP over the three protocols
//! among the shipped-speed ones ([`DEFAULT_METHOD`] and
//! [`DEFAULT_REFINE`](crate::index::refine::DEFAULT_REFINE) record the
//! outcome; docs/query-by-example.md gives the tables).

use super::EvalError;
use super::clips::{Clip, EvalSet};
use super::like_rows::{DTW_FUSIONS, Term, fusion_rows, pose_rows, refines, row_specs};
use super::methods::{Algo, MethodSpec};
use super::metrics::evaluate;
use super::protocols::{self, Protocol};
use super::report::Report;
use super::run::{FoldMetrics, ResultRow, aggregate};
use crate::features::dtw::{BAND, DTW_FPS, PoseSeq, dtw, pose_sequence};
use crate::features::pose_stats::{POSE_STATS, pose_stats};
use crate::features::{FeatureParams, Part};
use crate::index::IndexError;
use crate::index::dictionary::Dictionary;
use crate::index::like::{CompactTable, FeatureScale, LikeMethod, Views, dot, standardised};
use crate::index::like_rank::{Refining, rank_like_rank};
use crate::index::model::{Config, Model};
use crate::index::query::{Hit, RowFilter};
use crate::index::refine::{REFINE_TOP, Refine, refine};
use crate::segment::{SegmentParams, agreement, segment_take};
use rayon::prelude::*;
use std::collections::{BTreeMap, BTreeSet, HashSet};
use std::path::Path;
use std::time::Instant;

pub use crate::index::like::DEFAULT_METHOD;

/// Whether the shipped query by example also compares the example's pieces
/// (its candidates) and keeps each gallery row's best score.
pub const DEFAULT_PIECES: bool = false;

/// Best hits of each piece of the example added to the refined set, in the
/// `... and pieces' top` rows (fixed before measuring them).
pub(super) const PIECE_TOP: usize = 20;

/// Agreement (eq 15) above which a candidate belongs to a labelled segment.
pub const AGREE: f64 = 0.5;

/// Options of a query-by-example run; every default is stated.
#[derive(Debug, Clone)]
pub struct LikeParams {
    /// Clips shorter than this many frames are neither queries nor gallery (default 10).
    pub min_frames: usize,
    /// DTW: at most this many queries per fold, evenly strided (default: all).
    pub dtw_queries: Option<usize>,
    /// Segmentation of mocap6 takes (default [`SegmentParams::default`]).
    pub segment: SegmentParams,
    /// Part whose features and model are compared (default whole).
    pub part: Part,
}

impl Default for LikeParams {
    fn default() -> Self {
        LikeParams {
            min_frames: 10,
            dtw_queries: None,
            segment: SegmentParams::default(),
            part: Part::Whole,
        }
    }
}

/// A span of a take: (take index, first frame, last frame inclusive).
type Span = (usize, usize, usize);

/// One fold: training units (span, name), queries (span, key), gallery
/// (span, judged (group, key) or a miss).
struct LikeFold {
    train: Vec<(Span, String)>,
    queries: Vec<(Span, String)>,
    gallery: Vec<(Span, Option<(usize, String)>)>,
}

/// Each take's automatic candidates (the segmenter of `p`), as frame spans.
fn take_candidates(set: &EvalSet, p: &LikeParams) -> Vec<Vec<(usize, usize)>> {
    set.takes
        .par_iter()
        .map(|t| {
            segment_take(&t.frames, p.part, &p.segment)
                .into_iter()
                .map(|c| (c.start, c.end))
                .collect()
        })
        .collect()
}

/// The pieces of an example: its take's candidates that lie inside it (the
/// example itself left out). A long example of many repetitions has one
/// piece per repetition; a short one has few or none.
fn pieces_of(cands: &[Vec<(usize, usize)>], q: Span) -> Vec<Span> {
    let (t, s, e) = q;
    cands[t]
        .iter()
        .filter(|&&(a, b)| a >= s && b <= e && (a, b) != (s, e))
        .map(|&(a, b)| (t, a, b))
        .collect()
}

fn clip_folds(protocol: Protocol, set: &EvalSet, p: &LikeParams) -> Vec<LikeFold> {
    protocols::folds(protocol.clip_base(), set)
        .into_iter()
        .map(|f| {
            let keep = |i: &usize| set.clips[*i].frames() >= p.min_frames;
            let span = |c: &Clip| (c.take, c.start, c.end);
            let key = |i: usize| protocol.clip_base().query_key(&set.clips[i].name);
            let gallery: Vec<usize> = f.train.iter().copied().filter(keep).collect();
            LikeFold {
                train: gallery
                    .iter()
                    .map(|&i| (span(&set.clips[i]), set.clips[i].name.clone()))
                    .collect(),
                gallery: gallery
                    .iter()
                    .map(|&i| (span(&set.clips[i]), Some((i, key(i)))))
                    .collect(),
                queries: f
                    .test
                    .iter()
                    .copied()
                    .filter(keep)
                    .map(|i| (span(&set.clips[i]), key(i)))
                    .collect(),
            }
        })
        .collect()
}

/// The labelled segment a candidate agrees with most, when above [`AGREE`].
fn judge(set: &EvalSet, take: usize, s: usize, e: usize) -> Option<(usize, String)> {
    set.clips
        .iter()
        .enumerate()
        .filter(|(_, c)| c.take == take)
        .map(|(i, c)| (i, agreement((s, e), (c.start, c.end))))
        .filter(|(_, a)| *a > AGREE)
        .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
        .map(|(i, _)| (i, set.clips[i].name.clone()))
}

fn mocap6_folds(set: &EvalSet, cands: &[Vec<(usize, usize)>]) -> Vec<LikeFold> {
    let subjects: BTreeSet<&str> = set.takes.iter().map(|t| t.performer.as_str()).collect();
    subjects
        .iter()
        .map(|&subject| {
            let mut f = LikeFold {
                train: Vec::new(),
                queries: Vec::new(),
                gallery: Vec::new(),
            };
            for (ti, t) in set.takes.iter().enumerate() {
                let own = t.performer == subject;
                for c in set.clips.iter().filter(|c| c.take == ti && own) {
                    f.queries.push(((ti, c.start, c.end), c.name.clone()));
                    f.train.push(((ti, c.start, c.end), c.name.clone()));
                }
                for &(s, e) in &cands[ti] {
                    let judged = judge(set, ti, s, e);
                    if own {
                        if let Some((_, name)) = judged {
                            f.train.push(((ti, s, e), name));
                        }
                    } else {
                        f.gallery.push(((ti, s, e), judged));
                    }
                }
            }
            f
        })
        .filter(|f| !f.queries.is_empty() && !f.gallery.is_empty())
        .collect()
}

/// Relevance flags of a ranking (gallery indices, best first) and |D|.
fn judge_ranking(
    order: &[usize],
    gallery: &[(Span, Option<(usize, String)>)],
    key: &str,
) -> (Vec<bool>, usize) {
    let n_rel = gallery
        .iter()
        .filter_map(|g| g.1.as_ref())
        .filter(|(_, k)| k == key)
        .map(|(grp, _)| *grp)
        .collect::<HashSet<usize>>()
        .len();
    let mut reached = HashSet::new();
    let mut flags = Vec::with_capacity(order.len());
    for &i in order {
        match &gallery[i].1 {
            None => flags.push(false),
            Some((grp, k)) => {
                if reached.insert(*grp) {
                    flags.push(k == key);
                }
            }
        }
    }
    (flags, n_rel)
}

fn order_of(scores: &[f32]) -> Vec<usize> {
    let mut o: Vec<usize> = (0..scores.len()).collect();
    o.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]).then(a.cmp(&b)));
    o
}

/// Gallery rows, best first: the `chosen` hits (in scan order) re-ordered by
/// `how` with their DTW cost to `example` (gallery poses `gseq`), then `rest`.
fn refined_order(
    chosen: &[&Hit],
    rest: impl Iterator<Item = usize>,
    example: &PoseSeq,
    gseq: &[PoseSeq],
    how: Refine,
) -> Vec<usize> {
    let scored: Vec<(f32, f64)> = chosen
        .iter()
        .map(|h| (h.score, dtw(example, &gseq[h.row as usize], BAND)))
        .collect();
    let mut order: Vec<usize> = refine(&scored, how)
        .into_iter()
        .map(|(i, _)| chosen[i].row as usize)
        .collect();
    order.extend(rest);
    order
}

/// Every gallery row, best first, as `search --like` ranks them
/// ([`rank_like_rank`]): `table`'s scan for `w`, its first `refining.top` hits
/// re-ordered with their DTW cost to `example` (gallery poses `gseq`).
fn ranked_rows(
    table: &CompactTable,
    w: &[f32],
    refining: Refining,
    example: &PoseSeq,
    gseq: &[PoseSeq],
) -> Result<Vec<usize>, IndexError> {
    let ranked = rank_like_rank(
        table,
        w,
        table.rows(),
        &RowFilter::All,
        Some(refining),
        |rows: &[usize]| -> Result<Vec<f64>, IndexError> {
            Ok(rows.iter().map(|&r| dtw(example, &gseq[r], BAND)).collect())
        },
    )?;
    Ok(ranked.into_iter().map(|(r, _)| r).collect())
}

/// Each [`Term`]'s standardised score (mean 0, sd 1) of a set of gallery
/// rows: the members of a union of first stages (f64), or the whole gallery
/// (f32, the DTW fusions).
struct TermScores<T> {
    profile: Vec<T>,
    poses: Vec<T>,
    dtw: Vec<T>,
    features: Vec<T>,
}

impl<T> TermScores<T> {
    fn of(&self, t: Term) -> &[T] {
        match t {
            Term::Profile => &self.profile,
            Term::Poses => &self.poses,
            Term::Dtw => &self.dtw,
            Term::Features => &self.features,
        }
    }
}

/// Gallery rows, best first: the `union`'s rows by the sum of `terms`'
/// standardised scores (ties by union position), then the other rows in
/// `scan_order`.
fn fused_order(
    union: &[usize],
    scores: &TermScores<f64>,
    terms: &[Term],
    scan_order: &[usize],
) -> Vec<usize> {
    let key: Vec<f64> = (0..union.len())
        .map(|u| terms.iter().map(|&t| scores.of(t)[u]).sum())
        .collect();
    let mut idx: Vec<usize> = (0..union.len()).collect();
    idx.sort_by(|&a, &b| key[b].total_cmp(&key[a]).then(a.cmp(&b)));
    let inside: HashSet<usize> = union.iter().copied().collect();
    idx.iter()
        .map(|&u| union[u])
        .chain(scan_order.iter().copied().filter(|i| !inside.contains(i)))
        .collect()
}

/// Per-row metrics and query times of one fold.
struct FoldOut {
    metrics: Vec<FoldMetrics>,
    times: Vec<Vec<f64>>,
}

fn run_fold(
    set: &EvalSet,
    f: &LikeFold,
    cands: &[Vec<(usize, usize)>],
    p: &LikeParams,
) -> Result<FoldOut, IndexError> {
    let params = FeatureParams::default();
    let clips = |spans: &mut dyn Iterator<Item = Span>| -> Vec<Clip> {
        spans
            .map(|(take, start, end)| Clip {
                take,
                start,
                end,
                name: String::new(),
            })
            .collect()
    };
    let (train_x, dim) = set.features(&clips(&mut f.train.iter().map(|u| u.0)), p.part, &params);
    let names: Vec<&str> = f.train.iter().map(|u| u.1.as_str()).collect();
    let model = Model::train(&Config::default_v(), &names, &train_x, dim)?;
    let (gx, _) = set.features(&clips(&mut f.gallery.iter().map(|u| u.0)), p.part, &params);
    let (qx, _) = set.features(&clips(&mut f.queries.iter().map(|u| u.0)), p.part, &params);
    let scale = FeatureScale::fit(&gx, dim);
    let views = |x: &[f32]| -> Result<Views, IndexError> {
        Views::new(
            &model,
            &Dictionary::compute(&model, x, dim)?,
            x,
            dim,
            &scale,
        )
    };
    let (gallery, queries) = (views(&gx)?, views(&qx)?);
    // Every query's pieces, in one list (first piece of query q at offsets[q]).
    let pieces: Vec<Vec<Span>> = f.queries.iter().map(|q| pieces_of(cands, q.0)).collect();
    let mut offsets = Vec::with_capacity(pieces.len() + 1);
    offsets.push(0usize);
    for ps in &pieces {
        offsets.push(offsets.last().copied().unwrap_or(0) + ps.len());
    }
    let all_pieces: Vec<Span> = pieces.iter().flatten().copied().collect();
    let piece_views = if all_pieces.is_empty() {
        None
    } else {
        let (px, _) = set.features(&clips(&mut all_pieces.iter().copied()), p.part, &params);
        Some(views(&px)?)
    };
    let table = CompactTable::build(&gallery)?;
    let methods = [
        LikeMethod::Profile,
        LikeMethod::Features,
        LikeMethod::Combined,
    ];
    let n_rows = row_specs().len();
    let mut out = FoldOut {
        metrics: (0..n_rows).map(|_| FoldMetrics::default()).collect(),
        times: vec![Vec::new(); n_rows],
    };
    let mut record = |row: usize, order: &[usize], key: &str, ms: f64| {
        let (flags, n_rel) = judge_ranking(order, &f.gallery, key);
        if let Some(m) = evaluate(&flags, n_rel) {
            out.metrics[row].queries.push(m);
            out.metrics[row].relevant.push(n_rel);
            out.metrics[row].names.push(key.to_string());
            out.times[row].push(ms);
        }
    };
    let take = |s: &Span| pose_sequence(&set.takes[s.0].frames, s.1, s.2, DTW_FPS);
    let gseq: Vec<PoseSeq> = f.gallery.iter().map(|g| take(&g.0)).collect();
    // The pose-statistics views: the same profiles, the feature half holding
    // each motion's pose statistics standardised by the gallery's.
    let stats = |seqs: &[PoseSeq]| -> Vec<f32> { seqs.iter().flat_map(pose_stats).collect() };
    let qseq: Vec<PoseSeq> = f.queries.iter().map(|q| take(&q.0)).collect();
    let (gp, qp) = (stats(&gseq), stats(&qseq));
    let pscale = FeatureScale::fit(&gp, POSE_STATS);
    let pose_views = |v: &Views, x: &[f32]| Views {
        n: v.n,
        profiles: v.profiles.clone(),
        c: v.c,
        shapes: pscale.shapes(x),
        dim: POSE_STATS,
    };
    let (gpose, qpose) = (pose_views(&gallery, &gp), pose_views(&queries, &qp));
    let ptable = CompactTable::build(&gpose)?;
    let dtw_base = n_rows - 1 - DTW_FUSIONS.len();
    let fusion_base = dtw_base - fusion_rows().len();
    let pose_base = fusion_base - pose_rows().len();
    for (q, (span, key)) in f.queries.iter().enumerate() {
        // The shipped scan, its best hits re-ordered by DTW: the ranking of
        // `search --like` itself.
        for (k, (m, how, top)) in refines().into_iter().enumerate() {
            let t0 = Instant::now();
            let w = table.query(queries.profile(q), queries.shape(q), m);
            let qs = take(span);
            let order = ranked_rows(&table, &w, Refining { how, top }, &qs, &gseq)?;
            record(9 + k, &order, key, t0.elapsed().as_secs_f64() * 1e3);
        }
        // The example's best hits and each of its pieces' best, re-ordered by
        // DTW against the whole example (measured after the default was
        // chosen; docs/query-by-example.md).
        for (k, how) in [Refine::Dtw, Refine::Sum].into_iter().enumerate() {
            let t0 = Instant::now();
            let w = table.query(queries.profile(q), queries.shape(q), DEFAULT_METHOD);
            let qs = take(span);
            let hits = table.search(&w, gallery.n, &RowFilter::All)?;
            let mut pick: HashSet<u32> = hits.iter().take(REFINE_TOP).map(|h| h.row).collect();
            if let Some(pv) = &piece_views {
                for i in offsets[q]..offsets[q + 1] {
                    let wp = table.query(pv.profile(i), pv.shape(i), DEFAULT_METHOD);
                    for h in table.search(&wp, PIECE_TOP, &RowFilter::All)? {
                        pick.insert(h.row);
                    }
                }
            }
            let chosen: Vec<&Hit> = hits.iter().filter(|h| pick.contains(&h.row)).collect();
            let rest = hits
                .iter()
                .filter(|h| !pick.contains(&h.row))
                .map(|h| h.row as usize);
            let order = refined_order(&chosen, rest, &qs, &gseq, how);
            record(
                pose_base - 2 + k,
                &order,
                key,
                t0.elapsed().as_secs_f64() * 1e3,
            );
        }
        // The union of two first stages, refined by a fused key.
        {
            let t0 = Instant::now();
            let wp = table.query(queries.profile(q), queries.shape(q), LikeMethod::Profile);
            let wo = ptable.query(qpose.profile(q), qpose.shape(q), LikeMethod::Features);
            // Every row's scores once; the scans' orders are theirs sorted
            // (`search` ranks by the same bits, ties by row).
            let sp = table.score_all(&wp)?;
            let so = ptable.score_all(&wo)?;
            let scan_order = order_of(&sp);
            let mut union: Vec<usize> = scan_order.iter().take(REFINE_TOP).copied().collect();
            for &i in order_of(&so).iter().take(REFINE_TOP) {
                if !union.contains(&i) {
                    union.push(i);
                }
            }
            let cost: Vec<f64> = union
                .iter()
                .map(|&i| -dtw(&qseq[q], &gseq[i], BAND))
                .collect();
            let feat: Vec<f64> = union
                .iter()
                .map(|&i| dot(queries.shape(q), gallery.shape(i)) as f64)
                .collect();
            let z = |v: Vec<f64>| crate::index::refine::standardised(&v);
            let scores = TermScores {
                profile: z(union.iter().map(|&i| sp[i] as f64).collect()),
                poses: z(union.iter().map(|&i| so[i] as f64).collect()),
                dtw: z(cost),
                features: z(feat),
            };
            let base_ms = t0.elapsed().as_secs_f64() * 1e3;
            for (k, terms) in fusion_rows().into_iter().enumerate() {
                let order = fused_order(&union, &scores, &terms, &scan_order);
                record(fusion_base + k, &order, key, base_ms);
            }
        }
        for (k, (m, compact, kind)) in pose_rows().into_iter().enumerate() {
            let t0 = Instant::now();
            let order = if !compact {
                order_of(&gpose.scores(&qpose, q, m))
            } else {
                let w = ptable.query(qpose.profile(q), qpose.shape(q), m);
                let hits = ptable.search(&w, gallery.n, &RowFilter::All)?;
                match kind {
                    None => hits.iter().map(|h| h.row as usize).collect(),
                    Some((how, top)) => {
                        ranked_rows(&ptable, &w, Refining { how, top }, &qseq[q], &gseq)?
                    }
                }
            };
            record(pose_base + k, &order, key, t0.elapsed().as_secs_f64() * 1e3);
        }
        for (k, &m) in methods.iter().enumerate() {
            let t0 = Instant::now();
            let order = order_of(&gallery.scores(&queries, q, m));
            record(k, &order, key, t0.elapsed().as_secs_f64() * 1e3);
            let t0 = Instant::now();
            let w = table.query(queries.profile(q), queries.shape(q), m);
            let hits = table.search(&w, gallery.n, &RowFilter::All)?;
            let order: Vec<usize> = hits.iter().map(|h| h.row as usize).collect();
            record(3 + k, &order, key, t0.elapsed().as_secs_f64() * 1e3);
            // The best of the example and its pieces, per gallery row.
            let t0 = Instant::now();
            let mut best = table.score_all(&w)?;
            if let Some(pv) = &piece_views {
                for i in offsets[q]..offsets[q + 1] {
                    let wp = table.query(pv.profile(i), pv.shape(i), m);
                    for (b, s) in best.iter_mut().zip(table.score_all(&wp)?) {
                        *b = b.max(s);
                    }
                }
            }
            let order = order_of(&best);
            record(6 + k, &order, key, t0.elapsed().as_secs_f64() * 1e3);
        }
    }
    // DTW, on an evenly strided subset of the queries when asked.
    let nq = f.queries.len();
    let stride = p
        .dtw_queries
        .map(|m| nq.div_ceil(m.max(1)).max(1))
        .unwrap_or(1);
    let picked: Vec<usize> = (0..nq).step_by(stride).collect();
    // (query, DTW's order, ms, the fused orders).
    type Ranked = (usize, Vec<usize>, f64, Vec<Vec<usize>>);
    let ranked: Vec<Ranked> = picked
        .par_iter()
        .map(|&q| {
            let t0 = Instant::now();
            let qs = take(&f.queries[q].0);
            let cost: Vec<f32> = gseq.iter().map(|g| -(dtw(&qs, g, BAND) as f32)).collect();
            let order = order_of(&cost);
            let ms = t0.elapsed().as_secs_f64() * 1e3;
            // DTW fused with each exact view over the whole gallery.
            let views = TermScores {
                profile: standardised(&gallery.scores(&queries, q, LikeMethod::Profile)),
                poses: standardised(&gpose.scores(&qpose, q, LikeMethod::Features)),
                dtw: standardised(&cost),
                features: standardised(&gallery.scores(&queries, q, LikeMethod::Features)),
            };
            let fused: Vec<Vec<usize>> = DTW_FUSIONS
                .iter()
                .map(|terms| {
                    let key: Vec<f32> = (0..cost.len())
                        .map(|i| views.dtw[i] + terms.iter().map(|&t| views.of(t)[i]).sum::<f32>())
                        .collect();
                    order_of(&key)
                })
                .collect();
            (q, order, ms, fused)
        })
        .collect();
    for (q, order, ms, fused) in ranked {
        record(n_rows - 1, &order, &f.queries[q].1, ms);
        for (k, o) in fused.iter().enumerate() {
            record(dtw_base + k, o, &f.queries[q].1, ms);
        }
    }
    Ok(out)
}

/// Runs a query-by-example protocol on a data folder.
pub fn run(protocol: Protocol, data: &Path, p: &LikeParams) -> Result<Report, EvalError> {
    let t0 = Instant::now();
    let set = protocols::load(protocol, data).map_err(|e| EvalError::Load {
        protocol: protocol.name(),
        source: Box::new(e),
    })?;
    run_on(protocol, &set, p).map(|mut r| {
        r.seconds = t0.elapsed().as_secs_f64();
        r
    })
}

/// Runs a query-by-example protocol on loaded data.
pub fn run_on(protocol: Protocol, set: &EvalSet, p: &LikeParams) -> Result<Report, EvalError> {
    let t0 = Instant::now();
    let cands = take_candidates(set, p);
    let folds = match protocol {
        Protocol::Mocap6Qbe => mocap6_folds(set, &cands),
        Protocol::Hdm05Qbe | Protocol::BandaiQbe => clip_folds(protocol, set, p),
        other => {
            return Err(EvalError::Unsupported {
                protocol: other.name(),
                message: "not a query-by-example protocol (hdm05-qbe, bandai-qbe, mocap6-qbe)",
            });
        }
    };
    let specs = row_specs();
    let mut per_row: Vec<Vec<FoldMetrics>> = vec![Vec::new(); specs.len()];
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); specs.len()];
    for f in &folds {
        let out = run_fold(set, f, &cands, p)?;
        for (k, (m, t)) in out.metrics.into_iter().zip(out.times).enumerate() {
            per_row[k].push(m);
            times[k].extend(t);
        }
    }
    let mut results = Vec::new();
    for ((method, label, options), (fm, t)) in specs.into_iter().zip(per_row.iter().zip(&times)) {
        let spec = MethodSpec {
            method,
            label,
            options,
            features: FeatureParams::default(),
            algo: Algo::Clafic(Config::default_v()),
        };
        let mut row = aggregate(&spec, p.part, fm);
        row.query_ms = super::metrics::median(t);
        row.per_query_ap = BTreeMap::new();
        results.push(row);
    }
    Ok(Report {
        dataset: protocol.name().into(),
        folds: folds.len(),
        results,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// Markdown of a query-by-example report: every method with its query time.
pub fn markdown(r: &Report) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "### {} ({} folds, {:.1} s)\n",
        r.dataset, r.folds, r.seconds
    );
    let _ = writeln!(
        s,
        "| method | AP | RR | R@1 | R@5 | R@10 | median rank | queries | relevant/query | query ms |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for x in &r.results {
        let _ = writeln!(
            s,
            "| {}{} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {} | {} | {:.1} | {:.3} |",
            x.label,
            if x.method == "default" {
                " = default"
            } else {
                ""
            },
            x.ap,
            x.rr,
            x.r_at_1,
            x.r_at_5,
            x.r_at_10,
            x.median_rank,
            x.queries,
            x.relevant_per_query,
            x.query_ms.unwrap_or(f64::NAN)
        );
    }
    s
}

/// Rows of a report by label, for checks.
pub fn row<'a>(r: &'a Report, label: &str) -> Option<&'a ResultRow> {
    r.results.iter().find(|x| x.label == label)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fused_key_orders_the_union_then_the_scan_continues() {
        // Union rows 5, 2, 9 (profile's first, then the poses'); the scan's
        // order over the whole gallery is 2, 5, 0, 9, 1.
        let union = [5, 2, 9];
        let scores = TermScores {
            profile: vec![1.0, 0.0, -1.0],
            poses: vec![-1.0, 0.0, 1.0],
            dtw: vec![0.0, 2.0, 0.5],
            features: vec![0.0, 0.0, 0.0],
        };
        let scan = [2, 5, 0, 9, 1];
        assert_eq!(
            fused_order(&union, &scores, &[Term::Profile], &scan),
            vec![5, 2, 9, 0, 1]
        );
        assert_eq!(
            fused_order(&union, &scores, &[Term::Poses, Term::Dtw], &scan),
            vec![2, 9, 5, 0, 1]
        );
        // Profile + poses ties all three: the union's order decides.
        assert_eq!(
            fused_order(&union, &scores, &[Term::Profile, Term::Poses], &scan),
            vec![5, 2, 9, 0, 1]
        );
    }

    #[test]
    fn ranking_judges_each_segment_once() {
        let g: Vec<(Span, Option<(usize, String)>)> = vec![
            ((0, 0, 9), Some((1, "jump".into()))),
            ((0, 1, 9), Some((1, "jump".into()))),
            ((0, 20, 29), None),
            ((0, 40, 49), Some((2, "jump".into()))),
            ((0, 60, 69), Some((3, "squat".into()))),
        ];
        let (flags, n) = judge_ranking(&[1, 0, 2, 4, 3], &g, "jump");
        assert_eq!(n, 2);
        assert_eq!(flags, vec![true, false, false, true]);
    }
}
