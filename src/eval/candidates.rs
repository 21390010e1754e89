//! The candidates protocols (Table 7): train on labelled clips or segments,
//! segment held-out long takes automatically, search the candidates.
//!
//! Judging (method.md section 10 and the issue): a candidate is judged by the
//! labelled segment it overlaps most. Walking the ranking, the first candidate
//! to reach a segment is relevant when that segment's name is the query; later
//! candidates reaching the same segment are skipped (neither relevant nor
//! counted). |D| = the test takes' segments of that name. Agreement is eq 15
//! between each relevant hit and its segment.

use super::clips::{Clip, EvalSet};
use super::methods::MethodSpec;
use super::metrics::{evaluate, median};
use super::protocols::{self, Protocol};
use super::report::Report;
use super::run::{EvalParams, FoldMetrics, Ranker, aggregate, class_counts, query_allowed};
use crate::features::{FeatureParams, Part, PartFrames};
use crate::ingest::IngestError;
use crate::segment::{Candidate, SegmentParams, agreement, segment_take};
use crate::skeleton::standard_body::N_POINTS;
use crate::standardise::StandardisedTake;
use crate::synth::rng::Rng;
use glam::{DMat3, DVec3};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// A held-out long take with its true segments.
#[derive(Debug, Clone)]
pub struct LongTake {
    /// Frames.
    pub frames: StandardisedTake,
    /// True segments (start, end inclusive, name), in time order.
    pub segments: Vec<(usize, usize, String)>,
}

/// Clips per joined long take in the concat protocols.
pub const CLIPS_PER_LONG_TAKE: usize = 12;

fn yaw_at(t: &StandardisedTake, f: usize) -> f64 {
    use crate::skeleton::standard_body::Point;
    crate::features::rotation::facing_yaw(t.point(f, Point::LHip), t.point(f, Point::RHip))
}

/// Joins clips end to end; each clip is turned about the vertical and shifted so
/// that its first frame continues the previous clip's last frame's facing and
/// floor position (heights are kept).
pub fn join_clips(set: &EvalSet, clips: &[&Clip]) -> LongTake {
    use crate::skeleton::standard_body::Point;
    let fps = clips
        .first()
        .map(|c| set.takes[c.take].frames.fps)
        .unwrap_or(30.0);
    let mut points: Vec<[f32; 3]> = Vec::new();
    let mut segments = Vec::new();
    let mut prev: Option<(f64, DVec3)> = None;
    for c in clips {
        let t = &set.takes[c.take].frames;
        let yaw0 = yaw_at(t, c.start);
        let w0 = t.point(c.start, Point::Waist);
        let (yaw_target, at) = prev.unwrap_or((yaw0, DVec3::new(w0.x, 0.0, w0.z)));
        let r = DMat3::from_rotation_y(yaw_target - yaw0);
        let start = points.len() / N_POINTS;
        for f in c.start..=c.end {
            for p in Point::ALL {
                let x = t.point(f, p);
                let rel = DVec3::new(x.x - w0.x, x.y, x.z - w0.z);
                let y = r * rel + at;
                points.push([y.x as f32, y.y as f32, y.z as f32]);
            }
        }
        let end = points.len() / N_POINTS - 1;
        segments.push((start, end, c.name.clone()));
        let last = |p: Point| {
            let v = points[end * N_POINTS + p.index()];
            DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64)
        };
        let lw = last(Point::Waist);
        prev = Some((
            crate::features::rotation::facing_yaw(last(Point::LHip), last(Point::RHip)),
            DVec3::new(lw.x, 0.0, lw.z),
        ));
    }
    let first = &set.takes[clips[0].take].frames;
    LongTake {
        frames: StandardisedTake {
            fps,
            n_frames: points.len() / N_POINTS,
            points,
            rest: first.rest.clone(),
            own_leg_m: first.own_leg_m,
            metres_per_unit: first.metres_per_unit,
            body_map: first.body_map.clone(),
        },
        segments,
    }
}

/// What one fold of a candidates protocol searches and trains on.
///
/// Training units: mocap6 trains on the candidates that lie inside a labelled
/// segment and cover at least `EvalParams::inside_min_frac` of it (labelled with
/// it), so that training and search units are alike (a segment holds many
/// repetitions); the concat protocols train on the clips plus those candidates.
struct CandidateFold {
    /// Training units: (take frames, start, end, name); takes by index into `train_takes`.
    train_units: Vec<(usize, usize, usize, String)>,
    train_takes: Vec<StandardisedTake>,
    test: Vec<LongTake>,
}

fn fold_sets(
    protocol: Protocol,
    set: &EvalSet,
    seed: u64,
    seg: &SegmentParams,
    part: Part,
    inside_min_frac: f64,
) -> Vec<CandidateFold> {
    let mut out = Vec::new();
    if protocol == Protocol::Mocap6 {
        let mut performers: Vec<String> = set.takes.iter().map(|t| t.performer.clone()).collect();
        performers.sort();
        performers.dedup();
        for held in &performers {
            let mut f = CandidateFold {
                train_units: Vec::new(),
                train_takes: Vec::new(),
                test: Vec::new(),
            };
            for (ti, t) in set.takes.iter().enumerate() {
                let segs: Vec<&Clip> = set.clips.iter().filter(|c| c.take == ti).collect();
                if &t.performer == held {
                    f.test.push(LongTake {
                        frames: t.frames.clone(),
                        segments: segs
                            .iter()
                            .map(|c| (c.start, c.end, c.name.clone()))
                            .collect(),
                    });
                } else {
                    // Train on the candidates inside each labelled segment (like the search units).
                    let k = f.train_takes.len();
                    f.train_takes.push(t.frames.clone());
                    let cands = segment_take(&t.frames, part, seg);
                    let min_frac = inside_min_frac;
                    for c in segs {
                        let len = (c.end - c.start) as f64;
                        for cand in cands.iter().filter(|x| {
                            x.start >= c.start
                                && x.end <= c.end
                                && (x.end - x.start) as f64 >= min_frac * len
                        }) {
                            f.train_units
                                .push((k, cand.start, cand.end, c.name.clone()));
                        }
                    }
                }
            }
            out.push(f);
        }
        return out;
    }
    let base = protocol.clip_base();
    for (fi, fold) in protocols::folds(base, set).into_iter().enumerate() {
        let mut f = CandidateFold {
            train_units: Vec::new(),
            train_takes: Vec::new(),
            test: Vec::new(),
        };
        let mut take_index = BTreeMap::new();
        for &i in &fold.train {
            let c = &set.clips[i];
            let k = *take_index.entry(c.take).or_insert_with(|| {
                f.train_takes.push(set.takes[c.take].frames.clone());
                f.train_takes.len() - 1
            });
            f.train_units.push((k, c.start, c.end, c.name.clone()));
        }
        let min_frac = inside_min_frac;
        if min_frac <= 1.0 {
            let mut extra = Vec::new();
            for &i in &fold.train {
                let c = &set.clips[i];
                let k = take_index[&c.take];
                let cands = segment_take(&set.takes[c.take].frames, part, seg);
                let len = (c.end - c.start) as f64;
                for cand in cands.iter().filter(|x| {
                    x.start >= c.start
                        && x.end <= c.end
                        && (x.end - x.start) as f64 >= min_frac * len
                }) {
                    extra.push((k, cand.start, cand.end, c.name.clone()));
                }
            }
            f.train_units.extend(extra);
        }
        let mut test: Vec<&Clip> = fold.test.iter().map(|&i| &set.clips[i]).collect();
        let mut rng = Rng::derive(seed, &[fi as u64]);
        for i in (1..test.len()).rev() {
            let j = rng.index(i + 1);
            test.swap(i, j);
        }
        for chunk in test.chunks(CLIPS_PER_LONG_TAKE) {
            f.test.push(join_clips(set, chunk));
        }
        out.push(f);
    }
    out
}

fn features_of(
    takes: &[&StandardisedTake],
    units: &[(usize, usize, usize)],
    part: Part,
    params: &FeatureParams,
) -> (Vec<f32>, usize) {
    let frames: Vec<PartFrames> = takes
        .iter()
        .map(|t| PartFrames::new(t, part, params))
        .collect();
    let dim = frames.first().map(|f| f.dim()).unwrap_or(0);
    let mut out = vec![0.0f32; units.len() * dim];
    for (u, &(t, s, e)) in units.iter().enumerate() {
        if frames[t]
            .vector_into(s, e, &mut out[u * dim..(u + 1) * dim])
            .is_err()
        {
            out[u * dim..(u + 1) * dim].fill(0.0);
        }
    }
    (out, dim)
}

/// The segment a candidate overlaps most, with its eq 15 agreement.
fn judge(c: &Candidate, segs: &[(usize, usize, String)]) -> Option<(usize, f64)> {
    let mut best: Option<(usize, usize)> = None;
    for (i, s) in segs.iter().enumerate() {
        let lo = c.start.max(s.0);
        let hi = c.end.min(s.1);
        if hi >= lo {
            let ov = hi - lo + 1;
            if best.is_none_or(|b| ov > b.1) {
                best = Some((i, ov));
            }
        }
    }
    best.map(|(i, _)| (i, agreement((c.start, c.end), (segs[i].0, segs[i].1))))
}

/// Runs a candidates protocol for every method and part.
pub fn run(
    protocol: Protocol,
    data: &Path,
    specs: &[MethodSpec],
    params: &EvalParams,
    seed: u64,
) -> Result<Report, IngestError> {
    let set = protocols::load(protocol, data)?;
    let seg = params.segment.clone();
    let mut results = Vec::new();
    let mut n_folds = 0;
    for &part in &params.parts {
        let folds = fold_sets(protocol, &set, seed, &seg, part, params.inside_min_frac);
        n_folds = folds.len();
        // Candidates of every test take, judged once.
        let cands: Vec<Vec<Vec<Candidate>>> = folds
            .iter()
            .map(|f| {
                f.test
                    .iter()
                    .map(|t| segment_take(&t.frames, part, &seg))
                    .collect()
            })
            .collect();
        for spec in specs {
            let mut per_fold = Vec::new();
            let mut agreements = Vec::new();
            let mut times = Vec::new();
            let mut n_cands = Vec::new();
            for (f, fc) in folds.iter().zip(&cands) {
                let mut fm = FoldMetrics::default();
                let names: Vec<&str> = f.train_units.iter().map(|u| u.3.as_str()).collect();
                let train_takes: Vec<&StandardisedTake> = f.train_takes.iter().collect();
                let units: Vec<(usize, usize, usize)> =
                    f.train_units.iter().map(|u| (u.0, u.1, u.2)).collect();
                let (train, dim) = features_of(&train_takes, &units, part, &spec.features);
                let test_takes: Vec<&StandardisedTake> = f.test.iter().map(|t| &t.frames).collect();
                let mut test_units = Vec::new();
                let mut judged = Vec::new();
                for (ti, cs) in fc.iter().enumerate() {
                    n_cands.push(cs.len() as f64);
                    for c in cs {
                        test_units.push((ti, c.start, c.end));
                        judged.push(judge(c, &f.test[ti].segments).map(|(s, a)| (ti, s, a)));
                    }
                }
                let (test, tdim) = features_of(&test_takes, &test_units, part, &spec.features);
                let counts = class_counts(names.iter().copied());
                let mut queries: BTreeMap<String, usize> = BTreeMap::new();
                for t in &f.test {
                    for s in &t.segments {
                        *queries.entry(protocol.query_key(&s.2)).or_insert(0) += 1;
                    }
                }
                queries.retain(|q, _| query_allowed(q, &counts, params.min_pair_count));
                if queries.is_empty() || test_units.is_empty() || train.is_empty() || dim != tdim {
                    per_fold.push(fm);
                    continue;
                }
                let ranker = Ranker::train(&spec.algo, &names, &train, dim).map_err(|e| {
                    IngestError::Adapter {
                        file: protocol.name().into(),
                        message: e.to_string(),
                    }
                })?;
                let dict = ranker.index(&test, dim).map_err(|e| IngestError::Adapter {
                    file: protocol.name().into(),
                    message: e.to_string(),
                })?;
                for (q, n_rel) in &queries {
                    let t0 = std::time::Instant::now();
                    let order = ranker
                        .rank(q, dict.as_ref(), &test, dim, test_units.len())
                        .map_err(|e| IngestError::Adapter {
                            file: protocol.name().into(),
                            message: e.to_string(),
                        })?;
                    times.push(t0.elapsed().as_secs_f64() * 1e3);
                    let mut reached = std::collections::HashSet::new();
                    let mut flags = Vec::new();
                    for &r in &order {
                        let Some((ti, si, a)) = judged[r as usize] else {
                            continue;
                        };
                        if !reached.insert((ti, si)) {
                            continue;
                        }
                        let rel = protocol.query_key(&f.test[ti].segments[si].2) == *q;
                        if rel {
                            agreements.push(a);
                        }
                        flags.push(rel);
                    }
                    if let Some(m) = evaluate(&flags, *n_rel) {
                        fm.queries.push(m);
                        fm.relevant.push(*n_rel);
                    }
                }
                per_fold.push(fm);
            }
            let mut row = aggregate(spec, part, &per_fold);
            row.agreement = Some(if agreements.is_empty() {
                f64::NAN
            } else {
                agreements.iter().sum::<f64>() / agreements.len() as f64
            });
            row.candidates_per_take = Some(if n_cands.is_empty() {
                0.0
            } else {
                n_cands.iter().sum::<f64>() / n_cands.len() as f64
            });
            row.query_ms = median(&times);
            results.push(row);
        }
    }
    if let Ok(env) = std::env::var("BUYOFU_FUSE") {
        let fusions: Vec<Fusion> = env.split(';').filter_map(Fusion::parse).collect();
        for spec in specs.iter().filter(|s| s.method == "default") {
            results.extend(run_fused(protocol, &set, spec, &fusions, params, seed)?);
        }
    }
    Ok(Report {
        dataset: protocol.name().into(),
        folds: n_folds,
        results,
        seconds: 0.0,
    })
}

/// A fused ranking: candidates cut by the whole body, each scored by every
/// listed part's model (trained on the same units), score = sum of weight x that
/// part's ZT-normed score.
#[derive(Debug, Clone, PartialEq)]
pub struct Fusion {
    /// Row label suffix and JSON `part` name.
    pub name: String,
    /// (part, weight).
    pub weights: Vec<(Part, f32)>,
    /// Standardise each part's scores over the searched rows before weighting.
    pub standardise: bool,
    /// Add this times the smallest per-pair value to each part's score.
    pub min_mix: f32,
    /// Subtract this times max(0, mirrored score - score) (or the mirrored score when `mirror_lin`).
    pub mirror: f32,
    /// See `mirror`.
    pub mirror_lin: bool,
    /// Subtract this times the best score of a training name that lacks a query word.
    pub contrast: f32,
    /// Subtract this times half the squared z of the candidate's log duration
    /// against the query's training units.
    pub duration: f32,
    /// Only penalise candidates shorter than the mean duration.
    pub duration_short_only: bool,
}

impl Fusion {
    /// Parses `part:w,part:w[,std]`.
    pub fn parse(s: &str) -> Option<Fusion> {
        let mut weights = Vec::new();
        let mut standardise = false;
        let mut min_mix = 0.0;
        let mut mirror = 0.0;
        let mut mirror_lin = false;
        let mut contrast = 0.0;
        let mut duration = 0.0;
        let mut duration_short_only = false;
        for item in s.split(',') {
            let item = item.trim();
            if item == "std" {
                standardise = true;
                continue;
            }
            if let Some(v) = item.strip_prefix("min=") {
                min_mix = v.parse().ok()?;
                continue;
            }
            if let Some(v) = item.strip_prefix("mirror=") {
                mirror = v.parse().ok()?;
                continue;
            }
            if let Some(v) = item.strip_prefix("dur=") {
                duration = v.parse().ok()?;
                continue;
            }
            if let Some(v) = item.strip_prefix("durshort=") {
                duration = v.parse().ok()?;
                duration_short_only = true;
                continue;
            }
            if let Some(v) = item.strip_prefix("contrast=") {
                contrast = v.parse().ok()?;
                continue;
            }
            if let Some(v) = item.strip_prefix("mirrorlin=") {
                mirror = v.parse().ok()?;
                mirror_lin = true;
                continue;
            }
            let (p, w) = item.split_once(':')?;
            weights.push((Part::from_name(p)?, w.parse().ok()?));
        }
        Some(Fusion {
            name: format!("fused[{s}]"),
            weights,
            standardise,
            min_mix,
            mirror,
            mirror_lin,
            contrast,
            duration,
            duration_short_only,
        })
    }
}

fn adapter(protocol: Protocol, e: impl std::fmt::Display) -> IngestError {
    IngestError::Adapter {
        file: protocol.name().into(),
        message: e.to_string(),
    }
}

/// Runs fused rankings of one CLAFIC method over the whole-body candidates.
pub fn run_fused(
    protocol: Protocol,
    set: &EvalSet,
    spec: &MethodSpec,
    fusions: &[Fusion],
    params: &EvalParams,
    seed: u64,
) -> Result<Vec<super::run::ResultRow>, IngestError> {
    let seg = params.segment.clone();
    let folds = fold_sets(
        protocol,
        set,
        seed,
        &seg,
        Part::Whole,
        params.inside_min_frac,
    );
    let mut parts: Vec<Part> = fusions
        .iter()
        .flat_map(|f| f.weights.iter().map(|w| w.0))
        .collect();
    parts.sort();
    parts.dedup();
    let nf = fusions.len();
    let mut per_fold: Vec<Vec<FoldMetrics>> = vec![Vec::new(); nf];
    let mut agreements: Vec<Vec<f64>> = vec![Vec::new(); nf];
    let mut n_cands = Vec::new();
    for f in &folds {
        let cands: Vec<Vec<Candidate>> = f
            .test
            .iter()
            .map(|t| segment_take(&t.frames, Part::Whole, &seg))
            .collect();
        let names: Vec<&str> = f.train_units.iter().map(|u| u.3.as_str()).collect();
        let train_takes: Vec<&StandardisedTake> = f.train_takes.iter().collect();
        let units: Vec<(usize, usize, usize)> =
            f.train_units.iter().map(|u| (u.0, u.1, u.2)).collect();
        let test_takes: Vec<&StandardisedTake> = f.test.iter().map(|t| &t.frames).collect();
        let mut test_units = Vec::new();
        let mut judged = Vec::new();
        for (ti, cs) in cands.iter().enumerate() {
            n_cands.push(cs.len() as f64);
            for c in cs {
                test_units.push((ti, c.start, c.end));
                judged.push(judge(c, &f.test[ti].segments).map(|(s, a)| (ti, s, a)));
            }
        }
        let counts = class_counts(names.iter().copied());
        let mut queries: BTreeMap<String, usize> = BTreeMap::new();
        for t in &f.test {
            for s in &t.segments {
                *queries.entry(protocol.query_key(&s.2)).or_insert(0) += 1;
            }
        }
        queries.retain(|q, _| query_allowed(q, &counts, params.min_pair_count));
        if queries.is_empty() || test_units.is_empty() {
            for pf in per_fold.iter_mut() {
                pf.push(FoldMetrics::default());
            }
            continue;
        }
        // scores[part][query] = one score per test unit.
        let mut scores: BTreeMap<Part, Vec<Vec<f32>>> = BTreeMap::new();
        let mut mins: BTreeMap<Part, Vec<Vec<f32>>> = BTreeMap::new();
        let need_min = fusions.iter().any(|f| f.min_mix != 0.0);
        let need_mirror = fusions.iter().any(|f| f.mirror != 0.0);
        let mirrored: Vec<StandardisedTake> = if need_mirror {
            f.test.iter().map(|t| t.frames.mirrored()).collect()
        } else {
            Vec::new()
        };
        let mirrored_refs: Vec<&StandardisedTake> = mirrored.iter().collect();
        let mut mscores: BTreeMap<Part, Vec<Vec<f32>>> = BTreeMap::new();
        let need_contrast = fusions.iter().any(|f| f.contrast != 0.0);
        let mut cscores: BTreeMap<Part, Vec<Vec<f32>>> = BTreeMap::new();
        let mut train_names: Vec<&str> = names.clone();
        train_names.sort();
        train_names.dedup();
        for &part in &parts {
            let (train, dim) = features_of(&train_takes, &units, part, &spec.features);
            let (test, _) = features_of(&test_takes, &test_units, part, &spec.features);
            let ranker =
                Ranker::train(&spec.algo, &names, &train, dim).map_err(|e| adapter(protocol, e))?;
            let dict = ranker.index(&test, dim).map_err(|e| adapter(protocol, e))?;
            let mut per_q = Vec::new();
            let mut min_q = Vec::new();
            for q in queries.keys() {
                let (Ranker::Clafic(m, o), Some(d)) = (&ranker, dict.as_ref()) else {
                    return Err(adapter(protocol, "fusion needs a CLAFIC method"));
                };
                let w = crate::index::query::Weight::new(m, q, o);
                per_q.push(w.score_all(d).map_err(|e| adapter(protocol, e))?);
                if need_min {
                    let mut v = Vec::with_capacity(d.rows());
                    for r in 0..d.rows() {
                        let e = w.explain(d, r).map_err(|e| adapter(protocol, e))?;
                        v.push(
                            e.parts
                                .iter()
                                .map(|p| p.value)
                                .fold(f64::INFINITY, f64::min) as f32,
                        );
                    }
                    min_q.push(v);
                }
            }
            if need_contrast {
                let (Ranker::Clafic(m, o), Some(d)) = (&ranker, dict.as_ref()) else {
                    return Err(adapter(protocol, "fusion needs a CLAFIC method"));
                };
                let mut per_q = Vec::new();
                for q in queries.keys() {
                    let qw: BTreeSet<String> = crate::words::tokenize(q)
                        .into_iter()
                        .map(|w| w.text)
                        .collect();
                    let mut best = vec![f32::NEG_INFINITY; d.rows()];
                    for n in &train_names {
                        let nw: BTreeSet<String> = crate::words::tokenize(n)
                            .into_iter()
                            .map(|w| w.text)
                            .collect();
                        if qw.is_subset(&nw) {
                            continue;
                        }
                        let w = crate::index::query::Weight::new(m, n, o);
                        let sc = w.score_all(d).map_err(|e| adapter(protocol, e))?;
                        for (b, x) in best.iter_mut().zip(sc) {
                            *b = b.max(x);
                        }
                    }
                    per_q.push(best);
                }
                cscores.insert(part, per_q);
            }
            scores.insert(part, per_q);
            mins.insert(part, min_q);
            if need_mirror {
                drop(dict);
                let (mtest, _) = features_of(&mirrored_refs, &test_units, part, &spec.features);
                let mdict = ranker
                    .index(&mtest, dim)
                    .map_err(|e| adapter(protocol, e))?;
                let mut per_q = Vec::new();
                for q in queries.keys() {
                    let (Ranker::Clafic(m, o), Some(d)) = (&ranker, mdict.as_ref()) else {
                        return Err(adapter(protocol, "fusion needs a CLAFIC method"));
                    };
                    let w = crate::index::query::Weight::new(m, q, o);
                    per_q.push(w.score_all(d).map_err(|e| adapter(protocol, e))?);
                }
                mscores.insert(part, per_q);
            }
        }
        if need_mirror && std::env::var("BUYOFU_MIRROR_DEBUG").is_ok() {
            for (qi, q) in queries.keys().enumerate() {
                let s = &scores[&Part::Whole][qi];
                let ms = &mscores[&Part::Whole][qi];
                let mut g: BTreeMap<String, (f64, f64, f64, usize)> = BTreeMap::new();
                for (r, j) in judged.iter().enumerate() {
                    if let Some((ti, si, _)) = j {
                        let k = protocol.query_key(&f.test[*ti].segments[*si].2);
                        let e = g.entry(k).or_default();
                        e.0 += s[r] as f64;
                        e.1 += ms[r] as f64;
                        e.2 += (ms[r] - s[r]).max(0.0) as f64;
                        e.3 += 1;
                    }
                }
                for (k, e) in g {
                    let n = e.3 as f64;
                    eprintln!(
                        "MD\t{q}\t{k}\t{:.3}\t{:.3}\t{:.3}",
                        e.0 / n,
                        e.1 / n,
                        e.2 / n
                    );
                }
            }
        }
        // Log-duration (seconds) mean and sd of each query's training units.
        let dur_stats: Vec<(f32, f32)> = queries
            .keys()
            .map(|q| {
                let qw: BTreeSet<String> = crate::words::tokenize(q)
                    .into_iter()
                    .map(|w| w.text)
                    .collect();
                let v: Vec<f64> = f
                    .train_units
                    .iter()
                    .filter(|u| {
                        let nw: BTreeSet<String> = crate::words::tokenize(&u.3)
                            .into_iter()
                            .map(|w| w.text)
                            .collect();
                        qw.is_subset(&nw)
                    })
                    .map(|u| (((u.2 - u.1 + 1) as f64) / f.train_takes[u.0].fps).ln())
                    .collect();
                let n = v.len().max(1) as f64;
                let mu = v.iter().sum::<f64>() / n;
                let var = v.iter().map(|x| (x - mu).powi(2)).sum::<f64>() / n;
                (mu as f32, var.sqrt().max(0.1) as f32)
            })
            .collect();
        let test_logdur: Vec<f32> = test_units
            .iter()
            .map(|&(ti, s, e)| (((e - s + 1) as f64) / f.test[ti].frames.fps).ln() as f32)
            .collect();
        for (fi, fu) in fusions.iter().enumerate() {
            let mut fm = FoldMetrics::default();
            for (qi, (q, n_rel)) in queries.iter().enumerate() {
                let mut total = vec![0.0f32; test_units.len()];
                for &(part, w) in &fu.weights {
                    let s = &scores[&part][qi];
                    let (mu, sd) = if fu.standardise {
                        let n = s.len() as f64;
                        let mu = s.iter().map(|&x| x as f64).sum::<f64>() / n;
                        let var = s.iter().map(|&x| (x as f64 - mu).powi(2)).sum::<f64>() / n;
                        (mu as f32, (var.sqrt() as f32).max(1e-9))
                    } else {
                        (0.0, 1.0)
                    };
                    for (t, &x) in total.iter_mut().zip(s) {
                        *t += w * (x - mu) / sd;
                    }
                    if fu.mirror != 0.0 {
                        for ((t, &x), &mx) in total.iter_mut().zip(s).zip(&mscores[&part][qi]) {
                            let pen = if fu.mirror_lin { mx } else { (mx - x).max(0.0) };
                            *t -= w * fu.mirror * pen / sd;
                        }
                    }
                    if fu.contrast != 0.0 {
                        for (t, &c) in total.iter_mut().zip(&cscores[&part][qi]) {
                            *t -= w * fu.contrast * c / sd;
                        }
                    }
                    if fu.min_mix != 0.0 {
                        for (t, &x) in total.iter_mut().zip(&mins[&part][qi]) {
                            *t += w * fu.min_mix * x;
                        }
                    }
                }
                if fu.duration != 0.0 {
                    let (mu, sd) = dur_stats[qi];
                    for (t, &ld) in total.iter_mut().zip(&test_logdur) {
                        let z = (ld - mu) / sd;
                        if !fu.duration_short_only || z < 0.0 {
                            *t -= fu.duration * 0.5 * z * z;
                        }
                    }
                }
                let mut order: Vec<u32> = (0..total.len() as u32).collect();
                order.sort_by(|&a, &b| {
                    total[b as usize]
                        .total_cmp(&total[a as usize])
                        .then(a.cmp(&b))
                });
                let mut reached = std::collections::HashSet::new();
                let mut flags = Vec::new();
                for &r in &order {
                    let Some((ti, si, a)) = judged[r as usize] else {
                        continue;
                    };
                    if !reached.insert((ti, si)) {
                        continue;
                    }
                    let rel = protocol.query_key(&f.test[ti].segments[si].2) == *q;
                    if rel {
                        agreements[fi].push(a);
                    }
                    if std::env::var("BUYOFU_RANK_DEBUG").is_ok_and(|v| *q == v) && flags.len() < 40
                    {
                        let (s0, e0, _) = &f.test[ti].segments[si];
                        let (_, cs, ce) = test_units[r as usize];
                        eprintln!(
                            "RK\t{}\t{}\t{}\t{:.2}\t{:.3}\tseg {}-{} cand {}-{}",
                            fu.name,
                            flags.len(),
                            f.test[ti].segments[si].2,
                            a,
                            total[r as usize],
                            s0,
                            e0,
                            cs,
                            ce
                        );
                    }
                    flags.push(rel);
                }
                if let Some(m) = evaluate(&flags, *n_rel) {
                    if std::env::var("BUYOFU_FUSE_DEBUG").is_ok() {
                        eprintln!("FQ\t{}\t{}\t{:.3}", fu.name, q, m.ap);
                    }
                    fm.queries.push(m);
                    fm.relevant.push(*n_rel);
                }
            }
            per_fold[fi].push(fm);
        }
    }
    let mut rows = Vec::new();
    for (fi, fu) in fusions.iter().enumerate() {
        let mut row = aggregate(spec, Part::Whole, &per_fold[fi]);
        row.part = fu.name.clone();
        row.agreement = Some(if agreements[fi].is_empty() {
            f64::NAN
        } else {
            agreements[fi].iter().sum::<f64>() / agreements[fi].len() as f64
        });
        row.candidates_per_take = Some(if n_cands.is_empty() {
            0.0
        } else {
            n_cands.iter().sum::<f64>() / n_cands.len() as f64
        });
        rows.push(row);
    }
    Ok(rows)
}
