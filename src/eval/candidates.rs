//! The candidates protocols (Table 7): train on labelled clips or segments,
//! segment held-out long takes automatically, search the candidates.
//!
//! Judging (method.md section 10): a candidate is judged by the
//! labelled segment it overlaps most. Walking the ranking, the first candidate
//! to reach a segment is relevant when that segment's name is the query; later
//! candidates reaching the same segment are skipped (neither relevant nor
//! counted). |D| = the test takes' segments of that name. Agreement is eq 15
//! between each relevant hit and its segment.

use super::EvalError;
use super::clips::{Clip, EvalSet};
use super::methods::MethodSpec;
use super::metrics::{evaluate, median};
use super::protocols::{self, Protocol};
use super::report::Report;
use super::run::{
    EvalParams, FoldMetrics, ResultRow, Trained, aggregate, class_counts, query_allowed,
    rank_params,
};
use crate::features::{FeatureParams, Part, PartFrames};
use crate::index::candidate_rows::{Route, candidate_columns};
use crate::index::dictionary::Dictionary;
use crate::rank::{
    self, Fusion, MotionSource, PartIndex, RankError, RankInput, RankParams, RowInfo, Scorer,
    TrainingSet, ValidRankParams,
};
use crate::segment::{Candidate, SegmentParams, agreement, segment_take};
use crate::skeleton::standard_body::N_POINTS;
use crate::standardise::StandardisedTake;
use crate::synth::rng::Rng;
use crate::words::Synonyms;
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
pub struct CandidateFold {
    /// Training units: (take, start, end, name); takes by index into `train_takes`.
    pub train_units: Vec<(usize, usize, usize, String)>,
    /// The takes the training units lie in.
    pub train_takes: Vec<StandardisedTake>,
    /// Held-out long takes.
    pub test: Vec<LongTake>,
}

/// The folds of a candidates protocol: training units (cut for `part`) and the
/// held-out long takes.
pub fn fold_sets(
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

/// One part of a fold: the part, its trained model or baseline, the CLAFIC
/// dictionary (or the baseline's features) of the candidates, and the dimension.
type TrainedPart = (Part, Trained, Option<Dictionary>, Vec<f32>, usize);

/// One fold of a candidates protocol, trained and indexed: the rows the
/// ranking path ranks (every candidate of every held-out take), each part's
/// model and dictionary over them, and the training units.
pub struct FoldIndex {
    /// One row per candidate, in take order then time order.
    pub rows: Vec<RowInfo>,
    /// The segment each row is judged by: (take, segment, agreement).
    judged: Vec<Judged>,
    /// (part, trained model or baseline, CLAFIC dictionary or baseline features, dim).
    parts: Vec<TrainedPart>,
    /// The training units' names and durations.
    pub training: TrainingSet,
}

impl FoldIndex {
    /// Trains every part of `parts` on the fold's units and indexes the
    /// candidates `cands` (per held-out take) the way the engine indexes stored
    /// candidates ([`candidate_columns`], the shared per-frame projections).
    pub fn build(
        f: &CandidateFold,
        cands: &[Vec<Candidate>],
        spec: &MethodSpec,
        parts: &[Part],
    ) -> Result<FoldIndex, EvalError> {
        let mut rows = Vec::new();
        let mut judged = Vec::new();
        for (ti, cs) in cands.iter().enumerate() {
            let fps = f.test[ti].frames.fps;
            for c in cs {
                rows.push(RowInfo {
                    source: MotionSource::Auto,
                    take: ti as i64,
                    start: c.start,
                    end: c.end,
                    seconds: (c.end + 1 - c.start) as f64 / fps,
                });
                judged.push(judge(c, &f.test[ti].segments).map(|(s, a)| (ti, s, a)));
            }
        }
        let mut training = TrainingSet::default();
        for u in &f.train_units {
            training.push(&u.3, (u.2 + 1 - u.1) as f64 / f.train_takes[u.0].fps);
        }
        let names = training.name_refs();
        let train_takes: Vec<&StandardisedTake> = f.train_takes.iter().collect();
        let units: Vec<(usize, usize, usize)> =
            f.train_units.iter().map(|u| (u.0, u.1, u.2)).collect();
        let mut out = Vec::new();
        for &part in parts {
            let (train, dim) = features_of(&train_takes, &units, part, &spec.features);
            if units.is_empty() || rows.is_empty() {
                continue;
            }
            let trained = Trained::train(&spec.algo, &names, &train, dim)?;
            let frames: Vec<PartFrames> = f
                .test
                .iter()
                .map(|t| PartFrames::new(&t.frames, part, &spec.features))
                .collect();
            let (dict, feats) = match &trained {
                Trained::Clafic(model) => {
                    // Take by take, as the engine indexes stored candidates.
                    let mut cols: Vec<Vec<f32>> = vec![Vec::new(); model.classes().len()];
                    for (pf, cs) in frames.iter().zip(cands) {
                        let add = candidate_columns(model, &[(pf, cs.as_slice())], Route::Auto)?;
                        for (c, a) in cols.iter_mut().zip(add) {
                            c.extend(a);
                        }
                    }
                    (Some(Dictionary::from_columns(model, cols)?), Vec::new())
                }
                Trained::Baseline(_) => {
                    let test_takes: Vec<&StandardisedTake> =
                        f.test.iter().map(|t| &t.frames).collect();
                    let test_units: Vec<(usize, usize, usize)> = rows
                        .iter()
                        .map(|r| (r.take as usize, r.start, r.end))
                        .collect();
                    (
                        None,
                        features_of(&test_takes, &test_units, part, &spec.features).0,
                    )
                }
            };
            out.push((part, trained, dict, feats, dim));
        }
        Ok(FoldIndex {
            rows,
            judged,
            parts: out,
            training,
        })
    }

    /// True when the fold has rows and a trained model to rank them.
    pub fn is_ready(&self) -> bool {
        !self.rows.is_empty() && !self.parts.is_empty()
    }

    /// Every row ranked for `query` by the ranking path (at most `top`).
    pub fn rank(
        &self,
        query: &str,
        params: &ValidRankParams,
        top: usize,
    ) -> Result<Vec<u32>, EvalError> {
        let Some(first) = self.parts.first() else {
            return Ok(Vec::new());
        };
        let scorer = match &first.1 {
            Trained::Baseline(_) => first
                .1
                .scorer(first.0, None, &first.3, first.4)
                .ok_or(RankError::Input("baseline scorer"))?,
            Trained::Clafic(_) => Scorer::Clafic(
                self.parts
                    .iter()
                    .filter_map(|(part, t, d, _, _)| match (t, d) {
                        (Trained::Clafic(m), Some(d)) => Some(PartIndex {
                            part: *part,
                            model: m,
                            dict: d,
                            rows: None,
                            runs: None,
                            bounds: None,
                        }),
                        _ => None,
                    })
                    .collect(),
            ),
        };
        let synonyms = Synonyms::default();
        let input = RankInput {
            rows: &self.rows,
            allowed: rank::RowSet::All,
            index: None,
            scorer,
            training: &self.training,
            synonyms: &synonyms,
            names: None,
        };
        Ok(rank::rank(query, &input, params, top)?
            .hits
            .iter()
            .map(|h| h.row)
            .collect())
    }

    /// The trained CLAFIC models, by part.
    pub fn models(&self) -> Vec<(Part, &crate::index::model::Model)> {
        self.parts
            .iter()
            .filter_map(|(p, t, _, _, _)| match t {
                Trained::Clafic(m) => Some((*p, m.as_ref())),
                Trained::Baseline(_) => None,
            })
            .collect()
    }

    /// Every row as (held-out take, start, end).
    pub fn spans(&self) -> Vec<(usize, usize, usize)> {
        self.rows
            .iter()
            .map(|r| (r.take as usize, r.start, r.end))
            .collect()
    }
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

/// The ranking parameters of a candidates protocol's per-part row: the part
/// alone, no prior, no suppression (how those rows were always measured).
fn per_part_params(spec: &MethodSpec, base: &RankParams, part: Part) -> RankParams {
    RankParams {
        fusion: Fusion::single(part),
        suppress: None,
        ..rank_params(spec, base)
    }
}

/// Runs a candidates protocol for every method and part, then (when
/// `params.fused` is set and `whole` is among the parts) the shipped ranking
/// ([`RankParams`]: fused parts, duration prior, suppression) of each `default`
/// method as an extra row with part `fused`.
pub fn run(
    protocol: Protocol,
    data: &Path,
    specs: &[MethodSpec],
    params: &EvalParams,
    seed: u64,
) -> Result<Report, EvalError> {
    let set = protocols::load(protocol, data).map_err(|source| EvalError::Load {
        protocol: protocol.name(),
        source: Box::new(source),
    })?;
    let mut results = Vec::new();
    let mut n_folds = 0;
    for &part in &params.parts {
        let folds = fold_sets(
            protocol,
            &set,
            seed,
            &params.segment,
            part,
            params.inside_min_frac,
        );
        n_folds = folds.len();
        let cands = fold_candidates(&folds, part, &params.segment);
        for spec in specs {
            let rp = per_part_params(spec, &params.rank, part).check()?;
            results.push(run_method(
                protocol,
                &folds,
                &cands,
                spec,
                &[part],
                &rp,
                params,
                part,
            )?);
        }
    }
    if params.fused && params.parts.contains(&Part::Whole) {
        let fusion = &params.rank.fusion;
        let primary = fusion.primary();
        let folds = fold_sets(
            protocol,
            &set,
            seed,
            &params.segment,
            primary,
            params.inside_min_frac,
        );
        let cands = fold_candidates(&folds, primary, &params.segment);
        for spec in specs.iter().filter(|s| s.method == "default") {
            let rp = rank_params(spec, &params.rank).check()?;
            let mut opts = spec.options.clone();
            let mut extra = fusion.options();
            if let serde_json::Value::Object(e) = &mut extra {
                e.insert("suppress".into(), serde_json::json!(params.rank.suppress));
            }
            if let (Some(o), serde_json::Value::Object(extra)) = (opts.as_object_mut(), extra) {
                o.extend(extra);
            }
            let fused_spec = MethodSpec {
                label: format!("{}, fused", spec.label),
                options: opts,
                ..spec.clone()
            };
            let mut row = run_method(
                protocol,
                &folds,
                &cands,
                &fused_spec,
                &fusion.parts(),
                &rp,
                params,
                primary,
            )?;
            row.part = FUSED_PART.into();
            results.push(row);
        }
    }
    Ok(Report {
        dataset: protocol.name().into(),
        folds: n_folds,
        results,
        seconds: 0.0,
    })
}

/// Candidates of every held-out take of every fold, cut for `part`.
pub fn fold_candidates(
    folds: &[CandidateFold],
    part: Part,
    seg: &SegmentParams,
) -> Vec<Vec<Vec<Candidate>>> {
    folds
        .iter()
        .map(|f| {
            f.test
                .iter()
                .map(|t| segment_take(&t.frames, part, seg))
                .collect()
        })
        .collect()
}

/// One method over every fold: train, index, rank each query, judge.
#[allow(clippy::too_many_arguments)]
fn run_method(
    protocol: Protocol,
    folds: &[CandidateFold],
    cands: &[Vec<Vec<Candidate>>],
    spec: &MethodSpec,
    parts: &[Part],
    rp: &ValidRankParams,
    params: &EvalParams,
    row_part: Part,
) -> Result<ResultRow, EvalError> {
    let mut per_fold = Vec::new();
    let mut agreements = Vec::new();
    let mut times = Vec::new();
    let mut n_cands = Vec::new();
    for (f, fc) in folds.iter().zip(cands) {
        n_cands.extend(fc.iter().map(|cs| cs.len() as f64));
        let mut fm = FoldMetrics::default();
        let names: Vec<&str> = f.train_units.iter().map(|u| u.3.as_str()).collect();
        let queries = fold_queries(protocol, f, &names, params.pair_count(protocol));
        if queries.is_empty() {
            per_fold.push(fm);
            continue;
        }
        let index = FoldIndex::build(f, fc, spec, parts)?;
        if !index.is_ready() {
            per_fold.push(fm);
            continue;
        }
        for (q, n_rel) in &queries {
            let t0 = std::time::Instant::now();
            let order = index.rank(q, rp, index.rows.len())?;
            times.push(t0.elapsed().as_secs_f64() * 1e3);
            let (flags, agr) = walk_ranking(protocol, &order, &index.judged, &f.test, q);
            agreements.extend(agr);
            if let Some(m) = evaluate(&flags, *n_rel) {
                fm.queries.push(m);
                fm.relevant.push(*n_rel);
            }
        }
        per_fold.push(fm);
    }
    Ok(finish_row(
        spec,
        row_part,
        &per_fold,
        &agreements,
        &n_cands,
        &times,
    ))
}

/// The JSON `part` of fused rows.
pub const FUSED_PART: &str = "fused";

#[cfg(test)]
mod tests {
    use super::*;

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
