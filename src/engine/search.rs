//! Word queries over a store: load what the query needs, rank it through the
//! one ranking path ([`crate::rank`]), and describe the hits.

use super::EngineError;
use super::register::{dictionary_motions, motion_features};
use super::train::training_motions;
use crate::features::{FeatureParams, Part};
use crate::index::baseline::Baseline;
use crate::index::query::Weight;
use crate::rank::{
    self, Method, MotionSource, PartIndex, RankInput, RankParams, RowInfo, Scorer, ValidRankParams,
};
use crate::store::{MotionFilter, MotionRecord, Store};
use crate::words::{ClassKey, ClassMode, Correction, Synonyms};
use std::collections::{BTreeMap, HashMap};

/// Ranking method (the ranking path's [`Method`]).
pub type SearchMethod = Method;

/// Query options; every default is stated.
#[derive(Debug, Clone)]
pub struct SearchOptions {
    /// Body part (default `whole`).
    pub part: Part,
    /// Hits to return, at least 1 (default 10).
    pub top: usize,
    /// Only these collections (default: all).
    pub collections: Vec<String>,
    /// Only this source (default: both).
    pub source: Option<MotionSource>,
    /// Add each hit's per-class explanation (default off).
    pub explain: bool,
    /// The ranking: method, query options, candidates' fusion and duration prior,
    /// suppression (default [`RankParams::default`], the measured configuration).
    pub rank: RankParams,
}

impl Default for SearchOptions {
    fn default() -> Self {
        SearchOptions {
            part: Part::Whole,
            top: 10,
            collections: Vec::new(),
            source: None,
            explain: false,
            rank: RankParams::default(),
        }
    }
}

impl SearchOptions {
    /// Checks every option; returns the checked ranking parameters.
    pub fn check(&self) -> Result<ValidRankParams, EngineError> {
        if self.top == 0 {
            return Err(EngineError::Param {
                name: "top",
                expected: "at least 1".into(),
            });
        }
        Ok(self.rank.checked()?)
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
    pub part: Part,
    /// Name (null for auto candidates and unnamed takes).
    pub name: Option<String>,
    /// `manual` or `auto`.
    pub source: MotionSource,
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
    /// The parts whose scores were fused for auto candidates (empty when no
    /// candidate was ranked).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub fused_parts: Vec<Part>,
    /// The duration prior applied to candidates, as the Gaussian on ln(seconds).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duration_prior: Option<PriorUsed>,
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

/// The duration prior a query used: a Gaussian on ln(seconds) of its training units.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PriorUsed {
    /// Strength.
    pub strength: f32,
    /// Mean of ln(seconds).
    pub mean_ln_s: f64,
    /// Standard deviation of ln(seconds).
    pub sd_ln_s: f64,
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
pub fn motion_label(name: Option<&str>, source: MotionSource, within: Option<&str>) -> String {
    match (name, source, within) {
        (Some(n), _, _) => n.to_string(),
        (None, MotionSource::Auto, Some(w)) => format!("auto: within {w}"),
        (None, MotionSource::Auto, None) => "auto candidate".to_string(),
        (None, MotionSource::Manual, _) => "unnamed take".to_string(),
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

/// A ranked motion: id, score, explanation.
type Ranked = (i64, f64, Option<Vec<ExplainItem>>);

/// Motion metadata of the whole store, read once per query.
struct Catalogue {
    by_id: HashMap<i64, MotionRecord>,
    fps: HashMap<i64, f64>,
    stems: HashMap<i64, String>,
}

impl Catalogue {
    fn load(store: &Store) -> Result<Catalogue, EngineError> {
        let mut fps = HashMap::new();
        let mut stems = HashMap::new();
        for t in store.takes(&[])? {
            fps.insert(t.id, if t.fps > 0.0 { t.fps } else { 30.0 });
            stems.insert(t.id, t.stem);
        }
        let by_id = store
            .motions(&MotionFilter::default())?
            .into_iter()
            .map(|m| (m.id, m))
            .collect();
        Ok(Catalogue { by_id, fps, stems })
    }

    fn seconds(&self, m: &MotionRecord) -> f64 {
        (m.end_frame + 1 - m.start_frame).max(1) as f64
            / self.fps.get(&m.take).copied().unwrap_or(30.0)
    }

    fn row(&self, id: i64) -> RowInfo {
        match self.by_id.get(&id) {
            Some(m) => RowInfo {
                source: m.source,
                take: m.take,
                start: m.start_frame.max(0) as usize,
                end: m.end_frame.max(0) as usize,
                seconds: self.seconds(m),
            },
            // A dictionary row without a motion (never after a committed write).
            None => RowInfo {
                source: MotionSource::Manual,
                take: -1,
                start: 0,
                end: 0,
                seconds: 1.0,
            },
        }
    }

    fn passes(&self, id: i64, opts: &SearchOptions) -> bool {
        self.by_id.get(&id).is_some_and(|m| {
            opts.source.is_none_or(|s| m.source == s)
                && (opts.collections.is_empty() || opts.collections.contains(&m.collection))
        })
    }

    /// The name of the labelled motion of the same take that overlaps an auto
    /// candidate most (at least half of the candidate), if any.
    fn within(&self, m: &MotionRecord) -> Option<String> {
        let len = (m.end_frame + 1 - m.start_frame).max(1);
        self.by_id
            .values()
            .filter(|l| l.take == m.take && l.source == MotionSource::Manual)
            .filter_map(|l| {
                let o = l.end_frame.min(m.end_frame) + 1 - l.start_frame.max(m.start_frame);
                Some((o, l.id, l.name.clone()?))
            })
            .filter(|(o, _, _)| 2 * o >= len)
            .max_by_key(|(o, id, _)| (*o, *id))
            .map(|b| b.2)
    }
}

/// Allowed rows of `ids` under the filters, ascending; `None` when nothing is filtered.
fn allowed_rows(cat: &Catalogue, ids: &[i64], opts: &SearchOptions) -> Option<Vec<u32>> {
    if opts.collections.is_empty() && opts.source.is_none() {
        return None;
    }
    Some(
        ids.iter()
            .enumerate()
            .filter(|(_, id)| cat.passes(**id, opts))
            .map(|(r, _)| r as u32)
            .collect(),
    )
}

/// Answers a word query.
pub fn search(
    store: &Store,
    query: &str,
    opts: &SearchOptions,
) -> Result<SearchOutput, EngineError> {
    let params = opts.check()?;
    super::check_collections(store, &opts.collections)?;
    let (model, info) = store
        .model(opts.part)?
        .ok_or(EngineError::NoModel(opts.part))?;
    let synonyms = Synonyms::from_pairs(
        store
            .synonyms()?
            .iter()
            .map(|(k, v)| (k.as_str(), v.as_str())),
    )?;
    let t_load = std::time::Instant::now();
    let cat = Catalogue::load(store)?;
    // The primary part's parse names the query's classes (also for the baseline).
    let weight = rank::parse_query(&model, query, &params, &synonyms);
    let mut fused_parts = Vec::new();
    let mut prior_used = None;
    let (ranked, load_ms, took_ms, per_source): (Vec<Ranked>, f64, f64, bool) = match params.method
    {
        Method::Clafic => {
            let (dict, ids) = store.dictionary(opts.part, &model, Some(&weight.columns()))?;
            let rows: Vec<RowInfo> = ids.iter().map(|&id| cat.row(id)).collect();
            let allowed = allowed_rows(&cat, &ids, opts);
            let any_auto = match &allowed {
                Some(a) => a
                    .iter()
                    .any(|&r| rows[r as usize].source == MotionSource::Auto),
                None => rows.iter().any(|r| r.source == MotionSource::Auto),
            };
            // The fused parts' models and dictionaries, rows mapped by motion id.
            let mut others = Vec::new();
            if any_auto && params.fusion.primary() == opts.part {
                for p in params
                    .fusion
                    .parts()
                    .into_iter()
                    .filter(|&p| p != opts.part)
                {
                    let Some((m, _)) = store.model(p)? else {
                        continue;
                    };
                    let w = rank::parse_query(&m, query, &params, &synonyms);
                    let (d, pids) = store.dictionary(p, &m, Some(&w.columns()))?;
                    let at: HashMap<i64, u32> = pids
                        .iter()
                        .enumerate()
                        .map(|(r, &id)| (id, r as u32))
                        .collect();
                    let map: Vec<u32> = ids
                        .iter()
                        .map(|id| at.get(id).copied().unwrap_or(u32::MAX))
                        .collect();
                    others.push((p, m, d, map));
                }
            }
            let load_ms = t_load.elapsed().as_secs_f64() * 1e3;
            let t0 = std::time::Instant::now();
            let mut parts = vec![PartIndex {
                part: opts.part,
                model: &model,
                dict: &dict,
                rows: None,
            }];
            parts.extend(others.iter().map(|(p, m, d, map)| PartIndex {
                part: *p,
                model: m,
                dict: d,
                rows: Some(map.as_slice()),
            }));
            let input = RankInput {
                rows: &rows,
                allowed: allowed.as_deref(),
                scorer: Scorer::Clafic(parts),
                training: &info.units,
                synonyms: &synonyms,
            };
            let ranking = rank::rank(query, &input, &params, opts.top)?;
            let took = t0.elapsed().as_secs_f64() * 1e3;
            fused_parts = ranking.fused.clone();
            prior_used = ranking.prior.map(|p| PriorUsed {
                strength: params.fusion.duration_prior,
                mean_ln_s: p.mean,
                sd_ln_s: p.sd,
            });
            let mut ranked = Vec::with_capacity(ranking.hits.len());
            for h in &ranking.hits {
                let ex = if opts.explain {
                    Some(explain(&weight, &dict, h.row as usize)?)
                } else {
                    None
                };
                ranked.push((ids[h.row as usize], h.score as f64, ex));
            }
            (ranked, load_ms, took, ranking.per_source)
        }
        Method::Baseline => {
            let params_f = FeatureParams {
                normalise: false,
                ..FeatureParams::paper()
            };
            let all: Vec<MotionRecord> = {
                let mut v: Vec<MotionRecord> = cat.by_id.values().cloned().collect();
                v.sort_by_key(|m| m.id);
                v
            };
            let training = training_motions(&all, &info.from);
            let names: Vec<&str> = training
                .iter()
                .map(|m| m.name.as_deref().unwrap_or(""))
                .collect();
            let (tf, dim) = motion_features(store, &training, opts.part, &params_f)?;
            let mut cands = dictionary_motions(&all, opts.part);
            cands.retain(|m| {
                cat.passes(m.id, opts) || (opts.collections.is_empty() && opts.source.is_none())
            });
            let (cf, _) = motion_features(store, &cands, opts.part, &params_f)?;
            let rows: Vec<RowInfo> = cands.iter().map(|m| cat.row(m.id)).collect();
            let load_ms = t_load.elapsed().as_secs_f64() * 1e3;
            let t0 = std::time::Instant::now();
            let b = Baseline::train(
                &crate::index::baseline::BaselineParams {
                    pairs: weight.options.mode != ClassMode::Words,
                    ..params.baseline
                },
                &names,
                &tf,
                dim,
            )?;
            let input = RankInput {
                rows: &rows,
                allowed: None,
                scorer: Scorer::Baseline {
                    baseline: &b,
                    features: &cf,
                    dim,
                },
                training: &info.units,
                synonyms: &synonyms,
            };
            let ranking = rank::rank(query, &input, &params, opts.top)?;
            let took = t0.elapsed().as_secs_f64() * 1e3;
            (
                ranking
                    .hits
                    .iter()
                    .map(|h| (cands[h.row as usize].id, h.score as f64, None))
                    .collect(),
                load_ms,
                took,
                false,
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
        words: weight.words.iter().map(|w| w.text.clone()).collect(),
        pairs: weight.classes.iter().map(|c| key_words(&c.key)).collect(),
        unknown_words: weight.unknown_words.clone(),
        classes,
        corrections: weight.corrections.clone(),
        suggestions: weight.suggestions.clone(),
        names: weight.specific.as_ref().map(|s| NamesUsed {
            own: s.own.len(),
            rivals: s.rivals.len(),
        }),
        score_scale: if per_source { "per-source" } else { "raw" }.to_string(),
        fused_parts,
        duration_prior: prior_used,
        took_ms,
        load_ms,
        hits: hits(&cat, ranked),
        like: None,
    })
}

/// One row's per-class shares.
fn explain(
    weight: &Weight,
    dict: &crate::index::Dictionary,
    row: usize,
) -> Result<Vec<ExplainItem>, EngineError> {
    let e = weight.explain(dict, row)?;
    Ok(e.parts
        .iter()
        .map(|p| ExplainItem {
            pair: key_words(&p.key),
            weight: p.weight,
            similarity: p.similarity,
            normalised: p.z.map(|_| p.value),
        })
        .collect())
}

fn hits(cat: &Catalogue, ranked: Vec<Ranked>) -> Vec<SearchHit> {
    let mut out = Vec::with_capacity(ranked.len());
    for (id, score, explain) in ranked {
        let Some(m) = cat.by_id.get(&id) else {
            continue;
        };
        let within = match m.source {
            MotionSource::Auto => cat.within(m),
            MotionSource::Manual => None,
        };
        out.push(SearchHit {
            rank: out.len() + 1,
            label: motion_label(m.name.as_deref(), m.source, within.as_deref()),
            take_stem: cat.stems.get(&m.take).cloned().unwrap_or_default(),
            seconds: cat.seconds(m),
            motion: m.id,
            take: m.take,
            take_path: m.take_path.clone(),
            collection: m.collection.clone(),
            performer: m.performer.clone(),
            start_frame: m.start_frame,
            end_frame: m.end_frame,
            part: m.part,
            name: m.name.clone(),
            source: m.source,
            score,
            explain,
        });
    }
    out
}

/// Ranked (motion id, score, explanation), best first, as at most `opts.top`
/// hits, near-copy auto candidates suppressed as the ranking path does (query
/// by example ranks outside [`crate::rank`]).
pub(crate) fn finish(
    store: &Store,
    ranked: Vec<Ranked>,
    opts: &SearchOptions,
) -> Result<Vec<SearchHit>, EngineError> {
    let cat = Catalogue::load(store)?;
    let spans: Vec<(i64, usize, usize)> = ranked
        .iter()
        .enumerate()
        .map(|(i, (id, _, _))| match cat.by_id.get(id) {
            Some(m) if m.source == MotionSource::Auto => (
                m.take,
                m.start_frame.max(0) as usize,
                m.end_frame.max(0) as usize,
            ),
            _ => (i64::MIN + i as i64, 0, 0),
        })
        .collect();
    let keep = match opts.rank.suppress {
        Some(t) => crate::segment::suppress_overlaps(&spans, t, opts.top),
        None => (0..ranked.len().min(opts.top)).collect(),
    };
    let mut slots: Vec<Option<Ranked>> = ranked.into_iter().map(Some).collect();
    let kept: Vec<Ranked> = keep.into_iter().filter_map(|i| slots[i].take()).collect();
    Ok(hits(&cat, kept))
}
