//! Word queries over a store: load what the query needs, rank it through the
//! one ranking path ([`crate::rank`]), and describe the hits.

use super::EngineError;
use super::catalogue::Catalogue;
use super::register::{dictionary_motions, motion_features};
use super::searcher::{Answer, Searcher, output};
use super::train::training_motions;
use crate::features::{FeatureParams, Part};
use crate::index::baseline::Baseline;
use crate::rank::{
    self, Method, MotionSource, RankInput, RankParams, RowInfo, Scorer, ValidRankParams,
};
use crate::store::{MotionFilter, Store};
use crate::words::{ClassKey, ClassMode, Correction, Synonyms};
use std::collections::BTreeMap;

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
    /// Match strength, 0 to 100, comparable across queries
    /// ([`super::reading`]); absent when the library has no labelled motion
    /// on either side of the query's words (and for query by example).
    pub strength: Option<f64>,
    /// Its name tier (`specific`, `holds`, `unnamed`, `other`), when the
    /// ranking knew the rows' names (null otherwise).
    pub tier: Option<crate::rank::Tier>,
    /// The best automatic candidate inside this labelled motion, folded into
    /// it instead of listed on its own (null: none, or not a labelled motion).
    pub candidate: Option<FoldedCandidate>,
}

/// An automatic candidate folded into the labelled motion it lies within.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FoldedCandidate {
    /// Its motion id.
    pub motion: i64,
    /// First frame.
    pub start_frame: i64,
    /// Last frame, inclusive.
    pub end_frame: i64,
    /// Its score among candidates (fused parts, duration prior).
    pub score: f64,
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
    /// Unknown word -> known words it is plausibly a typo of ("did you mean").
    pub suggestions: BTreeMap<String, Vec<String>>,
    /// Unknown word -> known words of the same meaning ("no motion is named
    /// `jump`; closest in meaning: hop"), from the built-in motion synonyms.
    pub related: BTreeMap<String, Vec<String>>,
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
    /// The stored names the query's known words matched (every word a word
    /// of the name), most motions first, at most 10, with their collections:
    /// what `--in` can narrow to.
    pub matched_names: Vec<super::reading::MatchedName>,
    /// How many distinct stored names matched in all.
    pub matched_names_total: usize,
    /// Hits, best first.
    pub hits: Vec<SearchHit>,
    /// Query by example (`search --like`): the example; absent for a word query.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub like: Option<super::like::LikeUsed>,
    /// Query by example: how its best hits were re-ordered by DTW; absent for a
    /// word query (and for an unrefined ranking).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refine: Option<super::like::RefineUsed>,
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
    /// Names holding every query word and no other such name (the most specific).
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
pub(crate) type Ranked = (i64, f64, Option<Vec<ExplainItem>>);

/// Answers a word query: loads the columns the query reads into a
/// [`Searcher`] and ranks there (a long-lived reader keeps a
/// [`Searcher::load`] instead and calls [`Searcher::search`]).
pub fn search(
    store: &Store,
    query: &str,
    opts: &SearchOptions,
) -> Result<SearchOutput, EngineError> {
    let params = opts.check()?;
    match params.method {
        Method::Clafic => {
            let s = Searcher::load_for_query(store, query, opts, &params)?;
            s.search_checked(query, opts, &params, s.load_ms())
        }
        Method::Baseline => baseline(store, query, opts, &params),
    }
}

/// The baseline method: trained from the training motions' frames at every
/// query (it has no stored dictionary).
fn baseline(
    store: &Store,
    query: &str,
    opts: &SearchOptions,
    params: &ValidRankParams,
) -> Result<SearchOutput, EngineError> {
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
    let weight = rank::parse_query(&model, query, params, &synonyms);
    let params_f = FeatureParams {
        normalise: false,
        ..FeatureParams::paper()
    };
    let mut all = store.motions(&MotionFilter::default())?;
    all.sort_by_key(|m| m.id);
    let training = training_motions(&all, &info.from);
    let names: Vec<&str> = training
        .iter()
        .map(|m| m.name.as_deref().unwrap_or(""))
        .collect();
    let (tf, dim) = motion_features(store, &training, opts.part, &params_f)?;
    let mut cands = dictionary_motions(&all, opts.part);
    let colls = cat.collection_indices(&opts.collections);
    if !(opts.collections.is_empty() && opts.source.is_none()) {
        cands.retain(|m| cat.passes(m.id, opts.source, &colls));
    }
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
        allowed: rank::RowSet::All,
        index: None,
        scorer: Scorer::Baseline {
            baseline: &b,
            features: &cf,
            dim,
        },
        training: &info.units,
        synonyms: &synonyms,
        names: None,
    };
    let ranking = rank::rank(query, &input, params, opts.top)?;
    let took_ms = t0.elapsed().as_secs_f64() * 1e3;
    let ranked = ranking
        .hits
        .iter()
        .map(|h| (cands[h.row as usize].id, h.score as f64, None))
        .collect();
    Ok(output(
        query,
        &weight,
        Answer {
            hits: cat.hits(ranked),
            per_source: false,
            fused_parts: Vec::new(),
            prior: None,
            took_ms,
            load_ms,
        },
    ))
}

/// Ranked (motion id, score, explanation), best first, as at most `opts.top`
/// hits, near-copy auto candidates suppressed by the rule every ranking uses
/// ([`crate::segment::survivors`]; query by example ranks outside
/// [`crate::rank`]). `cat` is the motions' metadata of the state the ranking read.
pub(crate) fn finish_in(
    cat: &Catalogue,
    ranked: Vec<Ranked>,
    opts: &SearchOptions,
) -> Vec<SearchHit> {
    let spans: Vec<Option<(i64, usize, usize)>> =
        ranked.iter().map(|(id, _, _)| cat.span(*id)).collect();
    let keep = crate::segment::survivors(&spans, opts.rank.suppress, opts.top);
    let mut slots: Vec<Option<Ranked>> = ranked.into_iter().map(Some).collect();
    let kept: Vec<Ranked> = keep.into_iter().filter_map(|i| slots[i].take()).collect();
    cat.hits(kept)
}
