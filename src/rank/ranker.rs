//! The ranking itself: scores per row, by source, then best first with suppression.

use super::error::RankError;
use super::params::{Method, ValidRankParams};
use super::rows::{MotionSource, RowInfo};
use super::training::TrainingSet;
use crate::features::Part;
use crate::index::baseline::Baseline;
use crate::index::dictionary::Dictionary;
use crate::index::duration::DurationPrior;
use crate::index::model::Model;
use crate::index::query::{Hit, QueryOptions, RowFilter, Weight};
use crate::segment::suppress_overlaps;
use crate::words::Synonyms;

/// One part's model and dictionary.
#[derive(Debug, Clone, Copy)]
pub struct PartIndex<'a> {
    /// The part.
    pub part: Part,
    /// Its model.
    pub model: &'a Model,
    /// Its dictionary.
    pub dict: &'a Dictionary,
    /// This dictionary's row of each ranked row (`u32::MAX`: not indexed here).
    /// `None`: the same row numbers. The primary part (the first) must be `None`.
    pub rows: Option<&'a [u32]>,
}

/// Where the scores come from.
#[derive(Debug, Clone)]
pub enum Scorer<'a> {
    /// CLAFIC: the primary part first, then any other part the fusion may use.
    Clafic(Vec<PartIndex<'a>>),
    /// The baseline over row-major feature vectors (one per ranked row).
    Baseline {
        /// The trained baseline.
        baseline: &'a Baseline,
        /// Features, `rows x dim`.
        features: &'a [f32],
        /// Feature dimension.
        dim: usize,
    },
}

/// Everything a ranking reads.
#[derive(Debug, Clone)]
pub struct RankInput<'a> {
    /// One entry per ranked row.
    pub rows: &'a [RowInfo],
    /// Rows that may be returned, strictly ascending (`None`: every row).
    pub allowed: Option<&'a [u32]>,
    /// Scores.
    pub scorer: Scorer<'a>,
    /// The training units (duration prior).
    pub training: &'a TrainingSet,
    /// User synonyms (query normalisation).
    pub synonyms: &'a Synonyms,
}

/// A query's ranking.
#[derive(Debug, Clone)]
pub struct Ranking {
    /// The primary part's parsed query (CLAFIC only): words, classes, corrections.
    pub weight: Option<Weight>,
    /// Rows best first (after suppression), at most the requested number.
    pub hits: Vec<Hit>,
    /// Scores were standardised within each source (both were ranked together).
    pub per_source: bool,
    /// The parts whose scores were fused for candidates (empty: none ranked).
    pub fused: Vec<Part>,
    /// The duration prior applied to candidates, when one was.
    pub prior: Option<DurationPrior>,
}

/// Parses `text` for `model` with the ranking's query options over the model's
/// defaults (a caller that loads dictionary columns lazily asks this first).
pub fn parse_query(
    model: &Model,
    text: &str,
    params: &ValidRankParams,
    synonyms: &Synonyms,
) -> Weight {
    let qo = params
        .query
        .apply(QueryOptions::from_config(model.config()));
    let w = Weight::with_synonyms(model, text, &qo, synonyms);
    if params.rivals { w } else { w.without_rivals() }
}

/// Ranks the allowed rows of `input` for `query`, returning at most `top`.
///
/// Labelled motions score by the primary part's eq 11 (with sub-query ranking
/// when `params.rivals`); candidates by the fused parts without it, minus the
/// duration prior; when both are ranked, each score is standardised within its
/// source. Ties go to the lower row.
pub fn rank(
    query: &str,
    input: &RankInput<'_>,
    params: &ValidRankParams,
    top: usize,
) -> Result<Ranking, RankError> {
    let n = input.rows.len();
    if let Some(a) = input.allowed
        && (a.windows(2).any(|w| w[0] >= w[1]) || a.last().is_some_and(|&r| r as usize >= n))
    {
        return Err(RankError::Input(
            "allowed rows must be ascending row numbers",
        ));
    }
    // The allowed rows of each source, ascending.
    let is_manual = |r: &u32| input.rows[*r as usize].source == MotionSource::Manual;
    let (manual_rows, auto_rows): (Vec<u32>, Vec<u32>) = match input.allowed {
        Some(a) => a.iter().partition(|r| is_manual(r)),
        None => (0..n as u32).partition(is_manual),
    };
    let (manual, auto) = (!manual_rows.is_empty(), !auto_rows.is_empty());
    let mut out = Ranking {
        weight: None,
        hits: Vec::new(),
        per_source: manual && auto,
        fused: Vec::new(),
        prior: None,
    };
    match &input.scorer {
        Scorer::Baseline {
            baseline,
            features,
            dim,
        } => {
            if params.method != Method::Baseline {
                return Err(RankError::Input(
                    "a baseline scorer needs the baseline method",
                ));
            }
            if features.len() != n * dim {
                return Err(RankError::Input("baseline features: one vector per row"));
            }
            out.per_source = false;
            let ranked = baseline.rank(query, features, *dim, n)?;
            if ranked.is_empty() {
                // No query word the baseline knows: nothing matches.
                return Ok(out);
            }
            let mut s = vec![f32::INFINITY; n];
            for h in ranked {
                s[h.row as usize] = h.score;
            }
            let hits = manual_rows
                .iter()
                .chain(&auto_rows)
                .map(|&r| Hit {
                    row: r,
                    score: -s[r as usize],
                })
                .collect();
            finish(out, hits, input, params, top)
        }
        Scorer::Clafic(parts) => {
            let Some(primary) = parts.first() else {
                return Err(RankError::Input("no part to score"));
            };
            if primary.rows.is_some() || primary.dict.rows() != n {
                return Err(RankError::Input(
                    "the primary part's dictionary rows are the ranked rows",
                ));
            }
            let weight = parse_query(primary.model, query, params, input.synonyms);
            if !auto {
                // Labelled motions only: the exact top-k scan, nothing suppressed.
                let filter = match input.allowed {
                    Some(a) => RowFilter::Sorted(a),
                    None => RowFilter::All,
                };
                out.hits = weight.search(primary.dict, top, &filter)?;
                out.weight = Some(weight);
                return Ok(out);
            }
            // Each source's allowed rows, scored by its own rule (only those rows
            // are read: a few labelled motions among a million candidates).
            let ms = if manual {
                weight.score_rows(primary.dict, &manual_rows)?
            } else {
                Vec::new()
            };
            let cs = candidate_scores(query, parts, input, params, &mut out, &auto_rows)?;
            let hit = |(&row, score): (&u32, f32)| Hit { row, score };
            let mut hits: Vec<Hit> = Vec::with_capacity(manual_rows.len() + auto_rows.len());
            hits.extend(manual_rows.iter().zip(ms).map(hit));
            hits.extend(auto_rows.iter().zip(cs).map(hit));
            if out.per_source {
                let (m, a) = hits.split_at_mut(manual_rows.len());
                standardise(m);
                standardise(a);
            }
            out.weight = Some(weight);
            finish(out, hits, input, params, top)
        }
    }
}

/// Candidates' scores of `rows` (auto candidates), in list order.
fn candidate_scores(
    query: &str,
    parts: &[PartIndex<'_>],
    input: &RankInput<'_>,
    params: &ValidRankParams,
    out: &mut Ranking,
    rows: &[u32],
) -> Result<Vec<f32>, RankError> {
    let n = input.rows.len();
    let primary = parts[0];
    let fusion = &params.fusion;
    let find = |p: Part| parts.iter().find(|x| x.part == p);
    let plain = |pi: &PartIndex<'_>| -> Result<Vec<f32>, RankError> {
        let w = parse_query(pi.model, query, params, input.synonyms).without_rivals();
        Ok(match pi.rows {
            None => w.score_rows(pi.dict, rows)?,
            Some(map) => {
                if map.len() != n {
                    return Err(RankError::Input("a part's row map: one entry per row"));
                }
                // Rows not indexed in this part score 0 here.
                let there: Vec<u32> = rows
                    .iter()
                    .map(|&r| map[r as usize])
                    .filter(|&m| m != u32::MAX)
                    .collect();
                let mut s = w.score_rows(pi.dict, &there)?.into_iter();
                rows.iter()
                    .map(|&r| match map[r as usize] {
                        u32::MAX => 0.0,
                        _ => s.next().unwrap_or(0.0),
                    })
                    .collect()
            }
        })
    };
    if fusion.primary() != primary.part {
        return plain(&primary);
    }
    // The fusion's parts that are indexed (a part never trained drops out; the
    // primary part is always there).
    let used: Vec<(Part, f32, &PartIndex<'_>)> = fusion
        .weights
        .iter()
        .filter_map(|&(p, w)| find(p).map(|pi| (p, w, pi)))
        .collect();
    let mut per_part = Vec::with_capacity(used.len());
    for (_, _, pi) in &used {
        per_part.push(plain(pi)?);
    }
    out.fused = used.iter().map(|w| w.0).collect();
    let used: Vec<(Part, f32)> = used.iter().map(|&(p, w, _)| (p, w)).collect();
    let fusion = &super::Fusion {
        weights: used,
        duration_prior: fusion.duration_prior,
    };
    let penalty: Option<Vec<f32>> = if fusion.duration_prior != 0.0 {
        let names = input.training.name_refs();
        DurationPrior::fit(query, &names, &input.training.seconds).map(|p| {
            out.prior = Some(p);
            rows.iter()
                .map(|&r| p.penalty(input.rows[r as usize].seconds) as f32)
                .collect()
        })
    } else {
        None
    };
    Ok(fusion.combine(&per_part, penalty.as_deref()))
}

/// Scores of one source's rows (ascending) standardised among themselves:
/// thousands of candidate fragments no longer outrank the labelled motions
/// merely by being many; a candidate comes first only when it stands out among
/// the candidates more than the labelled motion does among its own.
fn standardise(hits: &mut [Hit]) {
    let (mut sum, mut sq) = (0.0f64, 0.0f64);
    for h in hits.iter() {
        let x = h.score as f64;
        sum += x;
        sq += x * x;
    }
    let n = hits.len().max(1) as f64;
    let mean = sum / n;
    let sd = (sq / n - mean * mean).max(0.0).sqrt().max(1e-6);
    for h in hits.iter_mut() {
        h.score = ((h.score as f64 - mean) / sd) as f32;
    }
}

/// Best first (ties by lower row), then suppression of near-copy candidates,
/// widening the sorted prefix until `top` survive or every row is sorted.
fn finish(
    mut out: Ranking,
    mut hits: Vec<Hit>,
    input: &RankInput<'_>,
    params: &ValidRankParams,
    top: usize,
) -> Result<Ranking, RankError> {
    let total = hits.len();
    let Some(t) = params.suppress else {
        out.hits = select_top(&mut hits, top.min(total));
        return Ok(out);
    };
    let mut fetch = top.saturating_mul(20).max(100).min(total);
    loop {
        // Selection only permutes `hits`, and the order is total (score, then
        // row), so selecting again from the permuted rows gives the same prefix.
        let sorted = select_top(&mut hits, fetch);
        let spans: Vec<(i64, usize, usize)> = sorted
            .iter()
            .map(|h| {
                let r = &input.rows[h.row as usize];
                match r.source {
                    MotionSource::Auto => (r.take, r.start, r.end),
                    // A group of its own (no take number is this low): never suppressed.
                    MotionSource::Manual => (i64::MIN + h.row as i64, 0, 0),
                }
            })
            .collect();
        let keep = suppress_overlaps(&spans, t, top);
        if keep.len() >= top || fetch >= total {
            out.hits = keep.into_iter().map(|i| sorted[i]).collect();
            return Ok(out);
        }
        fetch = fetch.saturating_mul(4).min(total);
    }
}

/// The `k` best of `hits` in order (best score first, ties by lower row):
/// for a few of many, one pass with a bounded heap; otherwise a partial
/// selection, then a sort of the prefix. Both give the same hits (the order is
/// total); the partial selection permutes `hits`.
fn select_top(hits: &mut [Hit], k: usize) -> Vec<Hit> {
    if k == 0 {
        return Vec::new();
    }
    if k.saturating_mul(16) < hits.len() {
        return heap_top(hits, k);
    }
    if k < hits.len() {
        hits.select_nth_unstable_by(k - 1, rank_order);
    }
    let mut head = hits[..k.min(hits.len())].to_vec();
    head.sort_by(rank_order);
    head
}

/// The ranking order: best score first by `f32::total_cmp` (so a NaN ranks
/// above every number, unlike `index::topk`, which counts it as -inf), ties
/// by lower row. Total, so any selection gives the same prefix.
fn rank_order(a: &Hit, b: &Hit) -> std::cmp::Ordering {
    b.score.total_cmp(&a.score).then(a.row.cmp(&b.row))
}

/// A hit's place in [`rank_order`] as one integer, smaller first (the heap
/// compares keys, not hits; `index::topk::TopK` is not used because its NaN
/// rule differs and it needs rows in ascending order, which the two sources'
/// hits are not).
fn rank_key(h: &Hit) -> u64 {
    let b = h.score.to_bits() as i32;
    // Monotone in total_cmp order, as an unsigned number.
    let ordered = (b ^ ((((b >> 31) as u32) >> 1) as i32)) as u32 ^ 0x8000_0000;
    ((!ordered as u64) << 32) | h.row as u64
}

/// The `k` best of `hits` (k >= 1), sorted, by a bounded max-heap of keys.
fn heap_top(hits: &[Hit], k: usize) -> Vec<Hit> {
    let mut heap = std::collections::BinaryHeap::with_capacity(k + 1);
    for h in hits {
        let key = rank_key(h);
        if heap.len() < k {
            heap.push((key, h.score.to_bits()));
        } else if heap.peek().is_some_and(|&(worst, _)| key < worst) {
            heap.pop();
            heap.push((key, h.score.to_bits()));
        }
    }
    heap.into_sorted_vec()
        .into_iter()
        .map(|(key, score)| Hit {
            row: key as u32,
            score: f32::from_bits(score),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The heap selection and the partial selection give the same hits in the
    /// same order, with ties, negative zero, infinities and NaN among the scores.
    #[test]
    fn heap_top_equals_partial_selection() {
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        for n in [1usize, 2, 17, 100, 1000] {
            let hits: Vec<Hit> = (0..n as u32)
                .map(|row| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    let score = match x % 11 {
                        0 => 1.0,
                        1 => -0.0,
                        2 => 0.0,
                        3 => f32::INFINITY,
                        4 => f32::NEG_INFINITY,
                        5 => f32::NAN,
                        _ => (x >> 40) as f32 / 1e4 - 500.0,
                    };
                    Hit { row, score }
                })
                .collect();
            for k in [1usize, 2, 5, 10, n] {
                let mut a = hits.clone();
                a.sort_by(rank_order);
                a.truncate(k);
                let b = heap_top(&hits, k.min(n));
                let key = |v: &[Hit]| {
                    v.iter()
                        .map(|h| (h.row, h.score.to_bits()))
                        .collect::<Vec<_>>()
                };
                assert_eq!(key(&a), key(&b), "n {n} k {k}");
            }
        }
    }
}
