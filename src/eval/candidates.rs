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
use super::run::{
    EvalParams, FoldMetrics, Ranker, ResultRow, aggregate, class_counts, query_allowed,
};
use crate::features::{FeatureParams, Part, PartFrames};
use crate::index::duration::DurationPrior;
use crate::index::query::Weight;
use crate::ingest::IngestError;
use crate::segment::{Candidate, SegmentParams, agreement, segment_take};
use crate::skeleton::standard_body::N_POINTS;
use crate::standardise::StandardisedTake;
use crate::synth::rng::Rng;
use glam::{DMat3, DVec3};
use std::collections::BTreeMap;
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
            up_axis: first.up_axis.clone(),
            units: first.units.clone(),
            warnings: Vec::new(),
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

type Judged = Option<(usize, usize, f64)>;

/// One fold's searched units: (test take, start, end) per candidate, the judged
/// (take, segment, agreement) of each, and the number of candidates per take.
fn test_units(
    f: &CandidateFold,
    cands: &[Vec<Candidate>],
) -> (Vec<(usize, usize, usize)>, Vec<Judged>) {
    let mut units = Vec::new();
    let mut judged = Vec::new();
    for (ti, cs) in cands.iter().enumerate() {
        for c in cs {
            units.push((ti, c.start, c.end));
            judged.push(judge(c, &f.test[ti].segments).map(|(s, a)| (ti, s, a)));
        }
    }
    (units, judged)
}

/// The fold's queries (allowed by the training names) with their |D|.
fn fold_queries(
    protocol: Protocol,
    f: &CandidateFold,
    names: &[&str],
    min_pair_count: usize,
) -> BTreeMap<String, usize> {
    let counts = class_counts(names.iter().copied());
    let mut queries: BTreeMap<String, usize> = BTreeMap::new();
    for t in &f.test {
        for s in &t.segments {
            *queries.entry(protocol.query_key(&s.2)).or_insert(0) += 1;
        }
    }
    queries.retain(|q, _| query_allowed(q, &counts, min_pair_count));
    queries
}

/// Walks a ranking of candidate rows: the first candidate to reach a segment
/// is judged, later ones reaching it are skipped. Returns the relevance flags
/// and the agreements of the relevant hits.
fn walk_ranking(
    protocol: Protocol,
    order: &[u32],
    judged: &[Judged],
    test: &[LongTake],
    query: &str,
) -> (Vec<bool>, Vec<f64>) {
    let mut reached = std::collections::HashSet::new();
    let mut flags = Vec::new();
    let mut agreements = Vec::new();
    for &r in order {
        let Some((ti, si, a)) = judged[r as usize] else {
            continue;
        };
        if !reached.insert((ti, si)) {
            continue;
        }
        let rel = protocol.query_key(&test[ti].segments[si].2) == query;
        if rel {
            agreements.push(a);
        }
        flags.push(rel);
    }
    (flags, agreements)
}

fn adapter_error(protocol: Protocol, e: impl std::fmt::Display) -> IngestError {
    IngestError::Adapter {
        file: protocol.name().into(),
        message: e.to_string(),
    }
}

/// Fills a candidates row's agreement, candidates per take and query time.
fn finish_row(
    spec: &MethodSpec,
    part: Part,
    per_fold: &[FoldMetrics],
    agreements: &[f64],
    n_cands: &[f64],
    times: &[f64],
) -> ResultRow {
    let mut row = aggregate(spec, part, per_fold);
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
    row.query_ms = median(times);
    row
}

/// Runs a candidates protocol for every method and part, then (when
/// `params.fusion` is set and `whole` is among the parts) the fused ranking of
/// each `default` method as an extra row with part `fused`.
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
                n_cands.extend(fc.iter().map(|cs| cs.len() as f64));
                let (test_units, judged) = test_units(f, fc);
                let (test, tdim) = features_of(&test_takes, &test_units, part, &spec.features);
                let queries = fold_queries(protocol, f, &names, params.min_pair_count);
                if queries.is_empty() || test_units.is_empty() || train.is_empty() || dim != tdim {
                    per_fold.push(fm);
                    continue;
                }
                let ranker = Ranker::train(&spec.algo, &names, &train, dim)
                    .map_err(|e| adapter_error(protocol, e))?;
                let dict = ranker
                    .index(&test, dim)
                    .map_err(|e| adapter_error(protocol, e))?;
                for (q, n_rel) in &queries {
                    let t0 = std::time::Instant::now();
                    let order = ranker
                        .rank_candidates(q, dict.as_ref(), &test, dim, test_units.len())
                        .map_err(|e| adapter_error(protocol, e))?;
                    times.push(t0.elapsed().as_secs_f64() * 1e3);
                    let (flags, agr) = walk_ranking(protocol, &order, &judged, &f.test, q);
                    agreements.extend(agr);
                    if let Some(m) = evaluate(&flags, *n_rel) {
                        fm.queries.push(m);
                        fm.relevant.push(*n_rel);
                    }
                }
                per_fold.push(fm);
            }
            results.push(finish_row(
                spec,
                part,
                &per_fold,
                &agreements,
                &n_cands,
                &times,
            ));
        }
    }
    if let Some(fusion) = params
        .fusion
        .as_ref()
        .filter(|_| params.parts.contains(&Part::Whole))
    {
        for spec in specs.iter().filter(|s| s.method == "default") {
            results.push(run_fused(protocol, &set, spec, fusion, params, seed)?);
        }
    }
    Ok(Report {
        dataset: protocol.name().into(),
        folds: n_folds,
        results,
        seconds: 0.0,
    })
}

/// The candidates protocols' shipped ranking: candidates cut by the whole body's
/// segmentation; each scored by every listed part's model (all trained on the
/// same units, scores ZT-normed), score = sum of weight x part score, minus
/// `duration_prior` x the query's [`DurationPrior`] penalty.
#[derive(Debug, Clone, PartialEq)]
pub struct Fusion {
    /// (part, weight), in order.
    pub weights: Vec<(Part, f32)>,
    /// Strength of the log-duration prior (0 turns it off).
    pub duration_prior: f32,
}

impl Default for Fusion {
    /// whole x 1 + legs x 0.5, duration prior 0.4.
    fn default() -> Self {
        Fusion {
            weights: vec![(Part::Whole, 1.0), (Part::Legs, 0.5)],
            duration_prior: 0.4,
        }
    }
}

impl std::str::FromStr for Fusion {
    type Err = String;

    /// `PART:W[,PART:W]...[,duration=S]`, e.g. `whole:1,legs:0.5,duration=0.4`.
    fn from_str(s: &str) -> Result<Fusion, String> {
        let mut weights: Vec<(Part, f32)> = Vec::new();
        let mut duration_prior: f32 = 0.0;
        for item in s.split(',').map(str::trim).filter(|i| !i.is_empty()) {
            if let Some(v) = item.strip_prefix("duration=") {
                duration_prior = v
                    .parse()
                    .map_err(|_| format!("`{item}`: the duration prior is not a number"))?;
                continue;
            }
            let (p, w) = item
                .split_once(':')
                .ok_or_else(|| format!("`{item}`: expected PART:WEIGHT or duration=S"))?;
            let part = Part::from_name(p).ok_or_else(|| format!("`{p}`: unknown part"))?;
            let w: f32 = w
                .parse()
                .map_err(|_| format!("`{item}`: the weight is not a number"))?;
            if weights.iter().any(|x| x.0 == part) {
                return Err(format!("`{p}` is listed twice"));
            }
            weights.push((part, w));
        }
        if weights.is_empty() {
            return Err("no PART:WEIGHT".into());
        }
        if weights.iter().any(|w| !w.1.is_finite()) || !duration_prior.is_finite() {
            return Err("weights and the duration prior must be finite".into());
        }
        Ok(Fusion {
            weights,
            duration_prior,
        })
    }
}

impl Fusion {
    /// The JSON `options` entry.
    pub fn options(&self) -> serde_json::Value {
        let w: serde_json::Map<String, serde_json::Value> = self
            .weights
            .iter()
            .map(|(p, w)| (p.name().to_string(), serde_json::json!(w)))
            .collect();
        serde_json::json!({"fusion": w, "duration_prior": self.duration_prior, "candidates": "whole"})
    }

    /// Fused scores of every row: `scores[i][row]` is part i's score.
    pub fn combine(&self, scores: &[Vec<f32>], penalty: Option<&[f32]>) -> Vec<f32> {
        let n = scores.first().map_or(0, |s| s.len());
        let mut total = vec![0.0f32; n];
        for ((_, w), s) in self.weights.iter().zip(scores) {
            for (t, &x) in total.iter_mut().zip(s) {
                *t += w * x;
            }
        }
        if let Some(p) = penalty {
            for (t, &x) in total.iter_mut().zip(p) {
                *t -= self.duration_prior * x;
            }
        }
        total
    }
}

/// Rows best first by score; ties by lower row (as [`crate::index::TopK`]).
pub fn order_by_score(scores: &[f32]) -> Vec<u32> {
    let mut order: Vec<u32> = (0..scores.len() as u32).collect();
    order.sort_by(|&a, &b| {
        scores[b as usize]
            .total_cmp(&scores[a as usize])
            .then(a.cmp(&b))
    });
    order
}

/// The fused ranking of one CLAFIC method ([`Fusion`]), as a row with part `fused`.
pub fn run_fused(
    protocol: Protocol,
    set: &EvalSet,
    spec: &MethodSpec,
    fusion: &Fusion,
    params: &EvalParams,
    seed: u64,
) -> Result<ResultRow, IngestError> {
    let seg = params.segment.clone();
    let folds = fold_sets(
        protocol,
        set,
        seed,
        &seg,
        Part::Whole,
        params.inside_min_frac,
    );
    let mut per_fold = Vec::new();
    let mut agreements = Vec::new();
    let mut times = Vec::new();
    let mut n_cands = Vec::new();
    for f in &folds {
        let cands: Vec<Vec<Candidate>> = f
            .test
            .iter()
            .map(|t| segment_take(&t.frames, Part::Whole, &seg))
            .collect();
        n_cands.extend(cands.iter().map(|cs| cs.len() as f64));
        let names: Vec<&str> = f.train_units.iter().map(|u| u.3.as_str()).collect();
        let train_takes: Vec<&StandardisedTake> = f.train_takes.iter().collect();
        let units: Vec<(usize, usize, usize)> =
            f.train_units.iter().map(|u| (u.0, u.1, u.2)).collect();
        let test_takes: Vec<&StandardisedTake> = f.test.iter().map(|t| &t.frames).collect();
        let (test_units, judged) = test_units(f, &cands);
        let queries = fold_queries(protocol, f, &names, params.min_pair_count);
        let mut fm = FoldMetrics::default();
        if queries.is_empty() || test_units.is_empty() || units.is_empty() {
            per_fold.push(fm);
            continue;
        }
        // scores[query][part] = one score per candidate.
        let mut scores: Vec<Vec<Vec<f32>>> = vec![Vec::new(); queries.len()];
        let mut score_ms = vec![0.0; queries.len()];
        for &(part, _) in &fusion.weights {
            let (train, dim) = features_of(&train_takes, &units, part, &spec.features);
            let (test, _) = features_of(&test_takes, &test_units, part, &spec.features);
            let ranker = Ranker::train(&spec.algo, &names, &train, dim)
                .map_err(|e| adapter_error(protocol, e))?;
            let (Ranker::Clafic(model, options), Some(dict)) = (
                &ranker,
                ranker
                    .index(&test, dim)
                    .map_err(|e| adapter_error(protocol, e))?,
            ) else {
                return Err(adapter_error(protocol, "fusion needs a CLAFIC method"));
            };
            for (qi, q) in queries.keys().enumerate() {
                let t0 = std::time::Instant::now();
                let s = Weight::new(model, q, options)
                    .without_rivals()
                    .score_all(&dict)
                    .map_err(|e| adapter_error(protocol, e))?;
                score_ms[qi] += t0.elapsed().as_secs_f64() * 1e3;
                scores[qi].push(s);
            }
        }
        let train_secs: Vec<f64> = f
            .train_units
            .iter()
            .map(|u| (u.2 + 1 - u.1) as f64 / f.train_takes[u.0].fps)
            .collect();
        let test_secs: Vec<f64> = test_units
            .iter()
            .map(|&(ti, s, e)| (e + 1 - s) as f64 / f.test[ti].frames.fps)
            .collect();
        for (qi, (q, n_rel)) in queries.iter().enumerate() {
            let t0 = std::time::Instant::now();
            let prior = (fusion.duration_prior != 0.0)
                .then(|| DurationPrior::fit(q, &names, &train_secs))
                .flatten();
            let penalty: Option<Vec<f32>> =
                prior.map(|p| test_secs.iter().map(|&s| p.penalty(s) as f32).collect());
            let total = fusion.combine(&scores[qi], penalty.as_deref());
            let order = order_by_score(&total);
            times.push(score_ms[qi] + t0.elapsed().as_secs_f64() * 1e3);
            let (flags, agr) = walk_ranking(protocol, &order, &judged, &f.test, q);
            agreements.extend(agr);
            if let Some(m) = evaluate(&flags, *n_rel) {
                fm.queries.push(m);
                fm.relevant.push(*n_rel);
            }
        }
        per_fold.push(fm);
    }
    let mut opts = spec.options.clone();
    if let (Some(o), serde_json::Value::Object(extra)) = (opts.as_object_mut(), fusion.options()) {
        o.extend(extra);
    }
    let fused_spec = MethodSpec {
        label: format!("{}, fused", spec.label),
        options: opts,
        ..spec.clone()
    };
    let mut row = finish_row(
        &fused_spec,
        Part::Whole,
        &per_fold,
        &agreements,
        &n_cands,
        &times,
    );
    row.part = FUSED_PART.into();
    Ok(row)
}

/// The JSON `part` of fused rows.
pub const FUSED_PART: &str = "fused";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fusion_parses_and_the_cli_default_is_the_library_default() {
        let f: Fusion = "whole:1,legs:0.5,duration=0.4".parse().unwrap();
        assert_eq!(f, Fusion::default());
        let g: Fusion = " left_arm:2 , whole:1 ".parse().unwrap();
        assert_eq!(g.weights, vec![(Part::LeftArm, 2.0), (Part::Whole, 1.0)]);
        assert_eq!(g.duration_prior, 0.0);
        for bad in [
            "",
            "duration=0.4",
            "whole",
            "whole:x",
            "knee:1",
            "whole:1,whole:2",
            "whole:1,duration=y",
            "whole:inf",
        ] {
            assert!(bad.parse::<Fusion>().is_err(), "`{bad}` parsed");
        }
        let o = Fusion::default().options();
        assert_eq!(o["fusion"]["whole"], 1.0);
        assert_eq!(o["fusion"]["legs"], 0.5);
        assert!((o["duration_prior"].as_f64().unwrap() - 0.4).abs() < 1e-6);
    }

    #[test]
    fn combine_weights_parts_and_subtracts_the_prior() {
        let f = Fusion {
            weights: vec![(Part::Whole, 1.0), (Part::Legs, 0.5)],
            duration_prior: 2.0,
        };
        let scores = vec![vec![1.0, 2.0, 3.0], vec![4.0, 0.0, -2.0]];
        assert_eq!(f.combine(&scores, None), vec![3.0, 2.0, 2.0]);
        assert_eq!(
            f.combine(&scores, Some(&[0.0, 0.25, 1.0])),
            vec![3.0, 1.5, 0.0]
        );
        // Best first, ties by lower row.
        assert_eq!(order_by_score(&[2.0, 3.0, 2.0, -1.0]), vec![1, 0, 2, 3]);
    }

    #[test]
    fn walking_a_ranking_judges_each_segment_once() {
        let take = LongTake {
            frames: StandardisedTake {
                fps: 30.0,
                n_frames: 0,
                points: Vec::new(),
                rest: Vec::new(),
                own_leg_m: 1.0,
                metres_per_unit: 1.0,
                body_map: String::new(),
                up_axis: "+y".into(),
                units: "m".into(),
                warnings: Vec::new(),
            },
            segments: vec![(0, 9, "wave".into()), (10, 19, "sit".into())],
        };
        let judged = vec![
            Some((0, 0, 0.5)),
            Some((0, 0, 0.9)),
            None,
            Some((0, 1, 1.0)),
        ];
        let (flags, agr) = walk_ranking(Protocol::Mocap6, &[1, 2, 0, 3], &judged, &[take], "wave");
        assert_eq!(flags, vec![true, false]);
        assert_eq!(agr, vec![0.9]);
    }
}
