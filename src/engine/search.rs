//! Word queries over a store: eq 11 (or the baseline), exact top-k, filters,
//! temporal suppression of near-copy candidates, and explanations.

use super::EngineError;
use super::register::{dictionary_motions, motion_features};
use crate::features::{FeatureParams, Part};
use crate::index::baseline::{Baseline, BaselineParams};
use crate::index::duration::DurationPrior;
use crate::index::model::Weighting;
use crate::index::query::{QueryOptions, RowFilter, Weight};
use crate::segment::suppress_overlaps;
use crate::store::{MotionFilter, MotionRecord, MotionSource, Store};
use crate::words::{ClassKey, ClassMode, Correction, Synonyms};
use std::collections::BTreeMap;

/// Ranking method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SearchMethod {
    /// CLAFIC word-pair subspaces (eq 11).
    Clafic,
    /// The authors' earlier method (mean and variance per word).
    Baseline,
}

/// Query options; every default is stated.
#[derive(Debug, Clone)]
pub struct SearchOptions {
    /// Body part (default `whole`).
    pub part: Part,
    /// Hits to return (default 10).
    pub top: usize,
    /// Method (default CLAFIC).
    pub method: SearchMethod,
    /// Only these collections (default: all).
    pub collections: Vec<String>,
    /// Only this source (default: both).
    pub source: Option<MotionSource>,
    /// Classes: words, pairs or direction-aware pairs (default: the model's).
    pub mode: Option<ClassMode>,
    /// -log P weighting (default: the model's, which is on).
    pub weighting: Option<bool>,
    /// ZT-norm (default: the model's, which is on for the default configuration).
    pub zt_norm: Option<bool>,
    /// Temporal suppression of auto candidates: drop a hit whose eq 15 agreement
    /// with a better hit of the same take exceeds this (default 0.5; `None` off).
    pub suppress: Option<f64>,
    /// Add each hit's per-class explanation (default off).
    pub explain: bool,
    /// Baseline variance threshold (default p50).
    pub baseline: BaselineParams,
    /// CLAFIC: strength of the log-duration prior ([`DurationPrior`], fitted on the
    /// training motions whose names hold every query word); each score loses this
    /// times the prior's penalty of the motion's duration (default 0, off; the
    /// candidates protocols of `eval` use 0.4).
    pub duration_prior: f64,
}

impl Default for SearchOptions {
    fn default() -> Self {
        SearchOptions {
            part: Part::Whole,
            top: 10,
            method: SearchMethod::Clafic,
            collections: Vec::new(),
            source: None,
            mode: None,
            weighting: None,
            zt_norm: None,
            suppress: Some(0.5),
            explain: false,
            baseline: BaselineParams::default(),
            duration_prior: 0.0,
        }
    }
}

/// One pair's share of a hit's score.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ExplainItem {
    /// The class: two words (or one for a single-word class).
    pub pair: Vec<String>,
    /// Its weight (-log P, or 1).
    pub weight: f64,
    /// Its similarity S (eq 9).
    pub similarity: f64,
    /// Its normalised value after ZT-norm, when on.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normalised: Option<f64>,
}

/// A hit (the JSON contract of `buyofu search`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SearchHit {
    /// 1-based rank.
    pub rank: usize,
    /// Basic motion id.
    pub motion: i64,
    /// Take id.
    pub take: i64,
    /// Take source path.
    pub take_path: String,
    /// Collection.
    pub collection: String,
    /// Performer.
    pub performer: Option<String>,
    /// First frame.
    pub start_frame: i64,
    /// Last frame, inclusive.
    pub end_frame: i64,
    /// Part of the motion's label.
    pub part: String,
    /// Name (null for auto candidates and unnamed takes).
    pub name: Option<String>,
    /// `manual` or `auto`.
    pub source: String,
    /// What the hit is called in listings: its name, `unnamed take`, `auto candidate`,
    /// or `auto: within NAME` for a candidate overlapping a labelled motion.
    pub label: String,
    /// File stem of the take.
    pub take_stem: String,
    /// Duration in seconds.
    pub seconds: f64,
    /// Score (eq 11, higher is better; the baseline: minus the distance; with
    /// `score_scale` `per-source`, standardised within the hit's source).
    pub score: f64,
    /// Per-class shares, with `--explain`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub explain: Option<Vec<ExplainItem>>,
}

/// A query's answer.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SearchOutput {
    /// The query text.
    pub query: String,
    /// Its words.
    pub words: Vec<String>,
    /// The classes used (pairs; single words for a one-word query).
    pub pairs: Vec<Vec<String>>,
    /// Words the model does not know.
    pub unknown_words: Vec<String>,
    /// The classes scored: `{"words":[..],"kind":"pair|word|directed"}`; a known word
    /// in no trained pair counts through its single-word class.
    pub classes: Vec<ClassUsed>,
    /// Changes made to the query text (`{"from","to","reason"}`: synonym,
    /// inflection, joined, split, typo).
    pub corrections: Vec<Correction>,
    /// Unknown word -> close known words ("did you mean").
    pub suggestions: BTreeMap<String, Vec<String>>,
    /// Training names that reordered the ranking (sub-query ranking): the query's own
    /// names and their rivals; null when the query is no part of a training name.
    pub names: Option<NamesUsed>,
    /// With `--source all` over manual and auto motions, scores are standardised
    /// within each source (`"per-source"`); otherwise `"raw"`.
    pub score_scale: String,
    /// Milliseconds spent on the query itself (database opening and column loading excluded).
    pub took_ms: f64,
    /// Milliseconds spent loading the query's columns from the database.
    pub load_ms: f64,
    /// Hits, best first.
    pub hits: Vec<SearchHit>,
    /// Query by example (`search --like`): the example; absent for a word query.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub like: Option<super::like::LikeUsed>,
}

/// One class a query used.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ClassUsed {
    /// Its words.
    pub words: Vec<String>,
    /// `pair`, `word` or `directed`.
    pub kind: String,
}

/// The training names of sub-query ranking.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NamesUsed {
    /// Names holding every query word with the fewest words.
    pub own: usize,
    /// Other names a hit may look more like.
    pub rivals: usize,
}

/// What a motion is called in listings (search hits and `show` alike).
pub fn motion_label(name: Option<&str>, source: &str, within: Option<&str>) -> String {
    match (name, source, within) {
        (Some(n), _, _) => n.to_string(),
        (None, "auto", Some(w)) => format!("auto: within {w}"),
        (None, "auto", None) => "auto candidate".to_string(),
        (None, _, _) => "unnamed take".to_string(),
    }
}

pub(crate) fn key_words(k: &ClassKey) -> Vec<String> {
    match k {
        ClassKey::Word(w) => vec![w.clone()],
        ClassKey::Pair(a, b) => vec![a.clone(), b.clone()],
        ClassKey::DirectedPair(a, b) => vec![
            format!("{}:{:?}", a.word, a.side).to_lowercase(),
            format!("{}:{:?}", b.word, b.side).to_lowercase(),
        ],
    }
}

fn allowed_ids(store: &Store, opts: &SearchOptions) -> Result<Option<Vec<i64>>, EngineError> {
    if opts.collections.is_empty() && opts.source.is_none() {
        return Ok(None);
    }
    let f = MotionFilter {
        collections: opts.collections.clone(),
        source: opts.source,
        take: None,
    };
    Ok(Some(store.motions(&f)?.into_iter().map(|m| m.id).collect()))
}

pub(crate) fn finish(
    store: &Store,
    ranked: Vec<(i64, f64, Option<Vec<ExplainItem>>)>,
    opts: &SearchOptions,
) -> Result<Vec<SearchHit>, EngineError> {
    let mut recs: Vec<(MotionRecord, f64, Option<Vec<ExplainItem>>)> = Vec::new();
    for (id, score, ex) in ranked {
        if let Some(m) = store.motion(id)? {
            recs.push((m, score, ex));
        }
    }
    // Near-copy suppression among auto candidates; manual motions always stay.
    let keep: Vec<usize> = match opts.suppress {
        Some(t) => {
            let spans: Vec<(i64, usize, usize)> = recs
                .iter()
                .map(|(m, _, _)| {
                    if m.source == "auto" {
                        (m.take, m.start_frame as usize, m.end_frame as usize)
                    } else {
                        (-m.id - 1, 0, 0)
                    }
                })
                .collect();
            suppress_overlaps(&spans, t, opts.top)
        }
        None => (0..recs.len().min(opts.top)).collect(),
    };
    let mut out = Vec::with_capacity(keep.len());
    for (r, i) in keep.into_iter().enumerate() {
        let (m, score, ex) = recs[i].clone();
        let take = store.take(m.take)?;
        let within = if m.source == "auto" {
            overlapping_label(store, &m)?
        } else {
            None
        };
        out.push({
            SearchHit {
                label: motion_label(m.name.as_deref(), &m.source, within.as_deref()),
                take_stem: take.as_ref().map(|t| t.stem.clone()).unwrap_or_default(),
                seconds: (m.end_frame + 1 - m.start_frame).max(0) as f64
                    / take
                        .as_ref()
                        .map(|t| t.fps)
                        .filter(|f| *f > 0.0)
                        .unwrap_or(30.0),
                rank: r + 1,
                motion: m.id,
                take: m.take,
                take_path: m.take_path,
                collection: m.collection,
                performer: m.performer,
                start_frame: m.start_frame,
                end_frame: m.end_frame,
                part: m.part,
                name: m.name,
                source: m.source,
                score,
                explain: ex,
            }
        });
    }
    Ok(out)
}

/// The name of the labelled motion of the same take that overlaps an auto
/// candidate most (at least half of the candidate), if any.
fn overlapping_label(store: &Store, m: &MotionRecord) -> Result<Option<String>, EngineError> {
    let f = MotionFilter {
        collections: Vec::new(),
        source: Some(MotionSource::Manual),
        take: Some(m.take),
    };
    let len = (m.end_frame + 1 - m.start_frame).max(1);
    let best = store
        .motions(&f)?
        .into_iter()
        .filter_map(|l| {
            let o = l.end_frame.min(m.end_frame) + 1 - l.start_frame.max(m.start_frame);
            Some((o, l.name?))
        })
        .filter(|(o, _)| 2 * o >= len)
        .max_by_key(|(o, _)| *o);
    Ok(best.map(|b| b.1))
}

/// How many of `hits` survive suppression (cheap: only auto spans are looked up).
fn surviving(
    store: &Store,
    hits: &[crate::index::query::Hit],
    ids: &[i64],
    opts: &SearchOptions,
) -> Result<usize, EngineError> {
    let mut spans = Vec::with_capacity(hits.len());
    for h in hits {
        let id = ids[h.row as usize];
        let m = store.motion(id)?;
        spans.push(match m {
            Some(m) if m.source == "auto" => (m.take, m.start_frame as usize, m.end_frame as usize),
            _ => (-id - 1, 0, 0),
        });
    }
    Ok(suppress_overlaps(&spans, opts.suppress.unwrap_or(1.0), opts.top).len())
}

/// Every allowed row scored with the duration prior, best first (ties by lower
/// row); `None` when the query has no training motion to fit the prior on.
#[allow(clippy::too_many_arguments)]
fn duration_ranked(
    store: &Store,
    weight: &Weight,
    dict: &crate::index::Dictionary,
    ids: &[i64],
    rows: Option<&[u32]>,
    query: &str,
    info: &serde_json::Value,
    opts: &SearchOptions,
) -> Result<Option<Vec<crate::index::query::Hit>>, EngineError> {
    let all = store.motions(&MotionFilter::default())?;
    let mut fps: std::collections::HashMap<i64, f64> = std::collections::HashMap::new();
    let mut seconds = |m: &MotionRecord| -> Result<f64, EngineError> {
        let f = match fps.get(&m.take) {
            Some(&f) => f,
            None => {
                let f = store.take(m.take)?.map(|t| t.fps).unwrap_or(30.0);
                fps.insert(m.take, f);
                f
            }
        };
        Ok((m.end_frame + 1 - m.start_frame).max(1) as f64 / f)
    };
    let from: Vec<String> = serde_json::from_value(info["from"].clone()).unwrap_or_default();
    let mut names = Vec::new();
    let mut secs = Vec::new();
    for m in &all {
        let training = m.source == "manual" && (from.is_empty() || from.contains(&m.collection));
        if let (true, Some(n)) = (training, &m.name) {
            names.push(n.as_str());
            secs.push(seconds(m)?);
        }
    }
    let Some(prior) = DurationPrior::fit(query, &names, &secs) else {
        return Ok(None);
    };
    let by_id: std::collections::HashMap<i64, &MotionRecord> =
        all.iter().map(|m| (m.id, m)).collect();
    let scores = weight.score_all(dict)?;
    let mut hits = Vec::new();
    for &r in rows_or_all(rows, dict).iter() {
        let pen = match by_id.get(&ids[r as usize]) {
            Some(m) => prior.penalty(seconds(m)?),
            None => 0.0,
        };
        hits.push(crate::index::query::Hit {
            row: r,
            score: (scores[r as usize] as f64 - opts.duration_prior * pen) as f32,
        });
    }
    hits.sort_by(|a, b| b.score.total_cmp(&a.score).then(a.row.cmp(&b.row)));
    Ok(Some(hits))
}

/// The allowed rows, or every row of `dict`.
fn rows_or_all<'a>(
    rows: Option<&'a [u32]>,
    dict: &crate::index::Dictionary,
) -> std::borrow::Cow<'a, [u32]> {
    match rows {
        Some(r) => std::borrow::Cow::Borrowed(r),
        None => std::borrow::Cow::Owned((0..dict.rows() as u32).collect()),
    }
}

/// With `--source all` (no source filter) over a store holding both labelled
/// motions and auto candidates: the auto ids. Otherwise `None`.
fn mixed_sources(
    store: &Store,
    opts: &SearchOptions,
) -> Result<Option<std::collections::HashSet<i64>>, EngineError> {
    if opts.source.is_some() {
        return Ok(None);
    }
    let f = |source| MotionFilter {
        collections: opts.collections.clone(),
        source: Some(source),
        take: None,
    };
    let auto: std::collections::HashSet<i64> = store
        .motions(&f(MotionSource::Auto))?
        .into_iter()
        .map(|m| m.id)
        .collect();
    if auto.is_empty() || store.motions(&f(MotionSource::Manual))?.is_empty() {
        return Ok(None);
    }
    Ok(Some(auto))
}

/// Every allowed row, its score standardised within its source (labelled motions,
/// auto candidates): thousands of candidate fragments no longer outrank the labelled
/// motions merely by being many; a candidate comes first only when it stands out
/// among the candidates more than the labelled motion does among its own.
fn per_source(
    weight: &Weight,
    dict: &crate::index::Dictionary,
    ids: &[i64],
    rows: Option<&[u32]>,
    sorted: Option<Vec<crate::index::query::Hit>>,
    auto: &std::collections::HashSet<i64>,
) -> Result<Vec<crate::index::query::Hit>, EngineError> {
    // Candidates are scored without sub-query ranking, labelled motions with it.
    let plain = match (&sorted, &weight.specific) {
        (None, Some(_)) => Some(weight.clone().without_rivals().score_all(dict)?),
        _ => None,
    };
    let mut hits = match sorted {
        Some(h) => h,
        None => {
            let scores = weight.score_all(dict)?;
            rows_or_all(rows, dict)
                .iter()
                .map(|&r| crate::index::query::Hit {
                    row: r,
                    score: scores[r as usize],
                })
                .collect()
        }
    };
    let is_auto = |h: &crate::index::query::Hit| auto.contains(&ids[h.row as usize]);
    if let Some(plain) = &plain {
        for h in hits.iter_mut().filter(|h| is_auto(h)) {
            h.score = plain[h.row as usize];
        }
    }
    let mut stats = [(0.0f64, 0.0f64, 0usize); 2];
    for h in &hits {
        let s = &mut stats[is_auto(h) as usize];
        s.0 += h.score as f64;
        s.1 += (h.score as f64).powi(2);
        s.2 += 1;
    }
    let norm: Vec<(f64, f64)> = stats
        .iter()
        .map(|&(sum, sq, n)| {
            let n = n.max(1) as f64;
            let mean = sum / n;
            let sd = (sq / n - mean * mean).max(0.0).sqrt().max(1e-6);
            (mean, sd)
        })
        .collect();
    for h in &mut hits {
        let (m, sd) = norm[is_auto(h) as usize];
        h.score = ((h.score as f64 - m) / sd) as f32;
    }
    hits.sort_by(|a, b| b.score.total_cmp(&a.score).then(a.row.cmp(&b.row)));
    Ok(hits)
}

/// Answers a word query.
pub fn search(
    store: &Store,
    query: &str,
    opts: &SearchOptions,
) -> Result<SearchOutput, EngineError> {
    if opts.top == 0 {
        return Err(EngineError::Params("top must be at least 1".into()));
    }
    super::check_collections(store, &opts.collections)?;
    let (model, info) = store
        .model(opts.part)?
        .ok_or_else(|| EngineError::NoModel(opts.part.name().into()))?;
    let mut qo = QueryOptions::from_config(model.config());
    if let Some(m) = opts.mode {
        qo = qo.mode(m);
    }
    if let Some(w) = opts.weighting {
        qo = qo.weighting(if w {
            Weighting::NegLogP
        } else {
            Weighting::None
        });
    }
    if let Some(z) = opts.zt_norm {
        qo = qo.zt_norm(z);
    }
    let synonyms = Synonyms::from_pairs(
        store
            .synonyms()?
            .iter()
            .map(|(k, v)| (k.as_str(), v.as_str())),
    )
    .map_err(|e| EngineError::Params(format!("stored synonyms: {e}")))?;
    let mut weight = Weight::with_synonyms(&model, query, &qo, &synonyms);
    if opts.source == Some(MotionSource::Auto) {
        weight = weight.without_rivals();
    }
    let words: Vec<String> = weight.words.iter().map(|w| w.text.clone()).collect();
    let pairs: Vec<Vec<String>> = weight.classes.iter().map(|c| key_words(&c.key)).collect();
    let fetch = if opts.suppress.is_some() {
        opts.top.saturating_mul(20).max(100)
    } else {
        opts.top
    };
    let t_load = std::time::Instant::now();
    let allowed = allowed_ids(store, opts)?;
    let mut per_source_scale = false;
    let (ranked, load_ms, took_ms) = match opts.method {
        SearchMethod::Clafic => {
            let cols = weight.columns();
            let (dict, ids) = store.dictionary(opts.part, &model, Some(&cols))?;
            let rows: Option<Vec<u32>> = allowed.map(|a| {
                let set: std::collections::HashSet<i64> = a.into_iter().collect();
                ids.iter()
                    .enumerate()
                    .filter(|(_, id)| set.contains(id))
                    .map(|(r, _)| r as u32)
                    .collect()
            });
            let load_ms = t_load.elapsed().as_secs_f64() * 1e3;
            let t0 = std::time::Instant::now();
            let filter = match &rows {
                Some(r) => RowFilter::Sorted(r),
                None => RowFilter::All,
            };
            // Suppression may drop many near-copies: widen the fetch until enough survive.
            let total = rows.as_ref().map(|r| r.len()).unwrap_or(dict.rows());
            let mut fetch = fetch;
            let prior_sorted = if opts.duration_prior != 0.0 {
                duration_ranked(
                    store,
                    &weight,
                    &dict,
                    &ids,
                    rows.as_deref(),
                    query,
                    &info,
                    opts,
                )?
            } else {
                None
            };
            let prior_sorted = match mixed_sources(store, opts)? {
                Some(auto) => Some(per_source(
                    &weight,
                    &dict,
                    &ids,
                    rows.as_deref(),
                    prior_sorted,
                    &auto,
                )?),
                None => prior_sorted,
            };
            per_source_scale = opts.source.is_none()
                && prior_sorted.is_some()
                && mixed_sources(store, opts)?.is_some();
            let hits = loop {
                let hits = match &prior_sorted {
                    Some(all) => all[..fetch.min(all.len())].to_vec(),
                    None => weight.search(&dict, fetch, &filter)?,
                };
                if opts.suppress.is_none()
                    || fetch >= total
                    || surviving(store, &hits, &ids, opts)? >= opts.top
                {
                    break hits;
                }
                fetch = fetch.saturating_mul(4).min(total);
            };
            let took = t0.elapsed().as_secs_f64() * 1e3;
            let mut ranked = Vec::with_capacity(hits.len());
            for h in hits {
                let ex = if opts.explain {
                    let e = weight.explain(&dict, h.row as usize)?;
                    Some(
                        e.parts
                            .iter()
                            .map(|p| ExplainItem {
                                pair: key_words(&p.key),
                                weight: p.weight,
                                similarity: p.similarity,
                                normalised: p.z.map(|_| p.value),
                            })
                            .collect(),
                    )
                } else {
                    None
                };
                ranked.push((ids[h.row as usize], h.score as f64, ex));
            }
            (ranked, load_ms, took)
        }
        SearchMethod::Baseline => {
            let params: FeatureParams = FeatureParams {
                normalise: false,
                ..FeatureParams::paper()
            };
            let from: Vec<String> =
                serde_json::from_value(info["from"].clone()).unwrap_or_default();
            let all = store.motions(&MotionFilter::default())?;
            let training: Vec<&MotionRecord> = all
                .iter()
                .filter(|m| {
                    m.source == "manual"
                        && m.name.is_some()
                        && (from.is_empty() || from.contains(&m.collection))
                })
                .collect();
            let names: Vec<&str> = training
                .iter()
                .map(|m| m.name.as_deref().unwrap_or(""))
                .collect();
            let (tf, dim) = motion_features(store, &training, opts.part, &params)?;
            let mut cands = dictionary_motions(&all, opts.part);
            if let Some(a) = &allowed {
                let set: std::collections::HashSet<&i64> = a.iter().collect();
                cands.retain(|m| set.contains(&m.id));
            }
            let (cf, _) = motion_features(store, &cands, opts.part, &params)?;
            let load_ms = t_load.elapsed().as_secs_f64() * 1e3;
            let t0 = std::time::Instant::now();
            let b = Baseline::train(
                &BaselineParams {
                    pairs: qo.mode != ClassMode::Words,
                    ..opts.baseline
                },
                &names,
                &tf,
                dim,
            )?;
            let hits = b.rank(query, &cf, dim, fetch)?;
            let took = t0.elapsed().as_secs_f64() * 1e3;
            (
                hits.into_iter()
                    .map(|h| (cands[h.row as usize].id, -(h.score as f64), None))
                    .collect(),
                load_ms,
                took,
            )
        }
    };
    let classes = weight
        .classes
        .iter()
        .map(|c| ClassUsed {
            words: key_words(&c.key),
            kind: match c.key.mode() {
                ClassMode::Words => "word",
                ClassMode::Pairs => "pair",
                ClassMode::DirectedPairs => "directed",
            }
            .to_string(),
        })
        .collect();
    Ok(SearchOutput {
        query: query.to_string(),
        words,
        pairs,
        unknown_words: weight.unknown_words.clone(),
        classes,
        corrections: weight.corrections.clone(),
        suggestions: weight.suggestions.clone(),
        names: weight.specific.as_ref().map(|s| NamesUsed {
            own: s.own.len(),
            rivals: s.rivals.len(),
        }),
        score_scale: if per_source_scale {
            "per-source"
        } else {
            "raw"
        }
        .to_string(),
        took_ms,
        load_ms,
        hits: finish(store, ranked, opts)?,
        like: None,
    })
}
