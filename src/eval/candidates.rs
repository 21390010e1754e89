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
    Ok(Report {
        dataset: protocol.name().into(),
        folds: n_folds,
        results,
        seconds: 0.0,
    })
}
