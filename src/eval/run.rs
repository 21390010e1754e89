//! Running a clip protocol: per method, part and fold, train on the training
//! clips, rank the held-out clips for every selected query, score the rankings.

use super::EvalError;
use super::clips::{Clip, EvalSet};
use super::methods::{Algo, MethodSpec};
use super::metrics::{QueryMetrics, evaluate, median};
use super::protocols::{Fold, Protocol};
use crate::features::Part;
use crate::index::IndexError;
use crate::index::baseline::Baseline;
use crate::index::dictionary::Dictionary;
use crate::index::model::Model;
use crate::rank::{
    self, Method, MotionSource, PartIndex, RankInput, RankParams, RowInfo, Scorer, TrainingSet,
};
use crate::words::{ClassKey, ClassMode, Synonyms, classes_of, tokenize};
use std::collections::{BTreeMap, BTreeSet, HashMap};

/// Options of an evaluation run; every default is stated.
#[derive(Debug, Clone)]
pub struct EvalParams {
    /// A query's pairs must each occur this often in the training names
    /// (default: the protocol's, [`Protocol::min_pair_count`]).
    pub min_pair_count: Option<usize>,
    /// Which configurations to compare (default [`MethodSet::All`]).
    pub methods: super::evaluate::MethodSet,
    /// The baseline's parameters (default p50 threshold).
    pub baseline: crate::index::baseline::BaselineParams,
    /// Seed of the concat protocols' joins and of synthetic data (default 1).
    pub seed: u64,
    /// Clips shorter than this many frames are neither queries nor searched (default 10).
    pub min_frames: usize,
    /// Parts to evaluate (default: whole only).
    pub parts: Vec<Part>,
    /// Segmentation of the candidates protocols (default [`SegmentParams::default`]).
    pub segment: crate::segment::SegmentParams,
    /// Candidates protocols: also train on the candidates inside a labelled unit
    /// that cover at least this share of it (default 0.9; above 1 turns it off).
    pub inside_min_frac: f64,
    /// Candidates protocols: report the shipped fused ranking of `rank` for the
    /// `default` method as part `fused` (default on).
    pub fused: bool,
    /// The ranking (default [`RankParams::default`], what `search` ships): the
    /// candidates' fusion, duration prior and suppression.
    pub rank: RankParams,
}

impl Default for EvalParams {
    fn default() -> Self {
        EvalParams {
            min_pair_count: None,
            methods: Default::default(),
            baseline: Default::default(),
            seed: 1,
            min_frames: 10,
            parts: vec![Part::Whole],
            segment: Default::default(),
            inside_min_frac: 0.9,
            fused: true,
            rank: RankParams::default(),
        }
    }
}

impl EvalParams {
    /// The minimum pair count in force for `protocol`.
    pub fn pair_count(&self, protocol: Protocol) -> usize {
        self.min_pair_count
            .unwrap_or_else(|| protocol.min_pair_count())
    }
}

/// One row of results.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ResultRow {
    /// `default`, `paper`, `baseline` or `ablation`.
    pub method: String,
    /// Human label.
    pub label: String,
    /// What the configuration changes.
    pub options: serde_json::Value,
    /// Body part.
    pub part: String,
    /// Mean average precision (queries, then folds).
    pub ap: f64,
    /// Mean reciprocal rank.
    pub rr: f64,
    /// Share of queries with a relevant hit first.
    pub r_at_1: f64,
    /// ... in the top 5.
    pub r_at_5: f64,
    /// ... in the top 10.
    pub r_at_10: f64,
    /// Median rank of the first relevant hit over all queries.
    pub median_rank: f64,
    /// Number of queries over all folds.
    pub queries: usize,
    /// Mean number of relevant items per query.
    pub relevant_per_query: f64,
    /// Candidates protocols: mean agreement (eq 15) of the relevant hits.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub agreement: Option<f64>,
    /// Candidates protocols: mean candidates per test take.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub candidates_per_take: Option<f64>,
    /// Candidates protocols: median query time, milliseconds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub query_ms: Option<f64>,
    /// Clip protocols: AP of each query text, averaged over the folds it was asked in.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub per_query_ap: BTreeMap<String, f64>,
    /// The `mixed` protocol: its worst queries by `per_query_ap`, lowest first.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub worst: Vec<QueryAp>,
    /// The `mixed` protocol: queries (over all folds) whose training names come
    /// from at least two collections.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cross_collection_queries: Option<usize>,
}

/// One query's AP.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct QueryAp {
    /// The query text.
    pub query: String,
    /// Its AP.
    pub ap: f64,
}

/// Per-fold metrics of one configuration, before averaging.
#[derive(Debug, Clone, Default)]
pub struct FoldMetrics {
    /// Per-query metrics.
    pub queries: Vec<QueryMetrics>,
    /// |D| per query.
    pub relevant: Vec<usize>,
    /// Query texts, when known (parallel to `queries`).
    pub names: Vec<String>,
}

/// Averages per query, then per fold (the paper's order).
pub fn aggregate(spec: &MethodSpec, part: Part, folds: &[FoldMetrics]) -> ResultRow {
    let used: Vec<&FoldMetrics> = folds.iter().filter(|f| !f.queries.is_empty()).collect();
    let nf = used.len().max(1) as f64;
    let fold_mean = |g: &dyn Fn(&QueryMetrics) -> f64| {
        used.iter()
            .map(|f| f.queries.iter().map(g).sum::<f64>() / f.queries.len() as f64)
            .sum::<f64>()
            / nf
    };
    let all: Vec<&QueryMetrics> = used.iter().flat_map(|f| f.queries.iter()).collect();
    let ranks: Vec<f64> = all
        .iter()
        .map(|q| q.first_rank.map(|r| r as f64).unwrap_or(f64::INFINITY))
        .collect();
    let rel: Vec<usize> = used
        .iter()
        .flat_map(|f| f.relevant.iter().copied())
        .collect();
    ResultRow {
        method: spec.method.clone(),
        label: spec.label.clone(),
        options: spec.options.clone(),
        part: part.name().to_string(),
        ap: fold_mean(&|q| q.ap),
        rr: fold_mean(&|q| q.rr),
        r_at_1: fold_mean(&|q| q.r1 as u8 as f64),
        r_at_5: fold_mean(&|q| q.r5 as u8 as f64),
        r_at_10: fold_mean(&|q| q.r10 as u8 as f64),
        median_rank: median(&ranks).unwrap_or(f64::NAN),
        queries: all.len(),
        relevant_per_query: if rel.is_empty() {
            0.0
        } else {
            rel.iter().sum::<usize>() as f64 / rel.len() as f64
        },
        agreement: None,
        candidates_per_take: None,
        query_ms: None,
        per_query_ap: {
            let mut m: BTreeMap<String, (f64, usize)> = BTreeMap::new();
            for f in &used {
                for (n, q) in f.names.iter().zip(&f.queries) {
                    let e = m.entry(n.clone()).or_insert((0.0, 0));
                    e.0 += q.ap;
                    e.1 += 1;
                }
            }
            m.into_iter().map(|(n, (s, c))| (n, s / c as f64)).collect()
        },
        worst: Vec::new(),
        cross_collection_queries: None,
    }
}

/// How often each word and word pair occurs in a list of names (each name counts once).
pub fn class_counts<'a>(names: impl Iterator<Item = &'a str>) -> HashMap<ClassKey, usize> {
    let mut counts = HashMap::new();
    for n in names {
        let words = tokenize(n);
        let mut seen = BTreeSet::new();
        for mode in [ClassMode::Words, ClassMode::Pairs] {
            for k in classes_of(&words, mode) {
                seen.insert(k);
            }
        }
        for k in seen {
            *counts.entry(k).or_insert(0) += 1;
        }
    }
    counts
}

/// The paper's query rule: every pair of the query (its word when it has one
/// word) occurs at least `min` times in the training names.
pub fn query_allowed(query: &str, counts: &HashMap<ClassKey, usize>, min: usize) -> bool {
    let words = tokenize(query);
    let mut keys = classes_of(&words, ClassMode::Pairs);
    if keys.is_empty() {
        keys = classes_of(&words, ClassMode::Words);
    }
    !keys.is_empty()
        && keys
            .iter()
            .all(|k| counts.get(k).copied().unwrap_or(0) >= min)
}

/// A fold's trained ranker: a CLAFIC model or the baseline.
pub enum Trained {
    /// CLAFIC model.
    Clafic(Box<Model>),
    /// Baseline.
    Baseline(Box<Baseline>),
}

impl Trained {
    /// Trains on row-major features of named units.
    pub fn train(
        algo: &Algo,
        names: &[&str],
        feats: &[f32],
        dim: usize,
    ) -> Result<Trained, IndexError> {
        Ok(match algo {
            Algo::Clafic(cfg) => Trained::Clafic(Box::new(Model::train(cfg, names, feats, dim)?)),
            Algo::Baseline(p) => {
                Trained::Baseline(Box::new(Baseline::train(p, names, feats, dim)?))
            }
        })
    }

    /// The CLAFIC dictionary of row-major features (`None` for the baseline,
    /// which scores the features themselves).
    pub fn index(&self, feats: &[f32], dim: usize) -> Result<Option<Dictionary>, IndexError> {
        match self {
            Trained::Clafic(m) => Ok(Some(Dictionary::compute(m, feats, dim)?)),
            Trained::Baseline(_) => Ok(None),
        }
    }

    /// The scorer of the ranking path over `dict` (CLAFIC) or `feats` (baseline).
    pub fn scorer<'a>(
        &'a self,
        part: Part,
        dict: Option<&'a Dictionary>,
        feats: &'a [f32],
        dim: usize,
    ) -> Option<Scorer<'a>> {
        match (self, dict) {
            (Trained::Clafic(m), Some(d)) => Some(Scorer::Clafic(vec![PartIndex {
                part,
                model: m,
                dict: d,
                rows: None,
                runs: None,
                bounds: None,
            }])),
            (Trained::Baseline(b), _) => Some(Scorer::Baseline {
                baseline: b,
                features: feats,
                dim,
            }),
            (Trained::Clafic(_), None) => None,
        }
    }
}

/// The ranking parameters of one evaluated method: the shipped ones, with the
/// method's algorithm.
pub fn rank_params(spec: &MethodSpec, base: &RankParams) -> RankParams {
    match &spec.algo {
        Algo::Clafic(_) => RankParams {
            method: Method::Clafic,
            ..base.clone()
        },
        Algo::Baseline(b) => RankParams {
            method: Method::Baseline,
            baseline: *b,
            ..base.clone()
        },
    }
}

/// A fold's training names and feature rows, and its held-out clips (those
/// of at least `min_frames` frames) with theirs.
pub(super) struct FoldRows<'a> {
    /// Training clips' names.
    pub names: Vec<&'a str>,
    /// Training clips' features, row-major.
    pub train: Vec<f32>,
    /// Held-out clips searched.
    pub test_idx: Vec<usize>,
    /// Their features, row-major.
    pub test: Vec<f32>,
}

impl<'a> FoldRows<'a> {
    /// The rows of `fold` from `all` (`dim` per clip of `set`).
    pub fn of(set: &'a EvalSet, fold: &Fold, all: &[f32], dim: usize, min_frames: usize) -> Self {
        let rows = |idx: &[usize]| -> Vec<f32> {
            idx.iter()
                .flat_map(|&i| all[i * dim..(i + 1) * dim].iter().copied())
                .collect()
        };
        let test_idx: Vec<usize> = fold
            .test
            .iter()
            .copied()
            .filter(|&i| set.clips[i].frames() >= min_frames)
            .collect();
        FoldRows {
            names: fold
                .train
                .iter()
                .map(|&i| set.clips[i].name.as_str())
                .collect(),
            train: rows(&fold.train),
            test: rows(&test_idx),
            test_idx,
        }
    }
}

/// The ranking's view of clips `idx` of `set`: labelled motions of their takes.
pub(super) fn clip_rows(set: &EvalSet, idx: &[usize]) -> Vec<RowInfo> {
    idx.iter()
        .map(|&i| {
            let c = &set.clips[i];
            RowInfo {
                source: MotionSource::Manual,
                take: c.take as i64,
                start: c.start,
                end: c.end,
                seconds: c.frames() as f64 / set.takes[c.take].frames.fps,
            }
        })
        .collect()
}

/// The ranking's input over clip rows: every row allowed, no names.
pub(super) fn clip_input<'a>(
    rows: &'a [RowInfo],
    scorer: Scorer<'a>,
    training: &'a TrainingSet,
    synonyms: &'a Synonyms,
) -> RankInput<'a> {
    RankInput {
        rows,
        allowed: rank::RowSet::All,
        index: None,
        scorer,
        training,
        synonyms,
        names: None,
    }
}

/// Runs one method and part of a clip protocol.
pub fn run_clip_protocol(
    protocol: Protocol,
    set: &EvalSet,
    folds: &[Fold],
    spec: &MethodSpec,
    part: Part,
    params: &EvalParams,
    cache: &mut FeatureCache,
) -> Result<ResultRow, EvalError> {
    let rp = rank_params(spec, &params.rank).check()?;
    let (all, dim) = cache.get(set, part, spec);
    let mut per_fold = Vec::new();
    for fold in folds {
        let FoldRows {
            names,
            train,
            test_idx,
            test,
        } = FoldRows::of(set, fold, all, dim, params.min_frames);
        let counts = class_counts(names.iter().copied());
        let mut queries: BTreeMap<String, usize> = BTreeMap::new();
        for &i in &test_idx {
            *queries
                .entry(protocol.query_key(&set.clips[i].name))
                .or_insert(0) += 1;
        }
        queries.retain(|q, _| query_allowed(q, &counts, params.pair_count(protocol)));
        let mut fm = FoldMetrics::default();
        if queries.is_empty() || test_idx.is_empty() {
            per_fold.push(fm);
            continue;
        }
        let trained = Trained::train(&spec.algo, &names, &train, dim)?;
        let dict = trained.index(&test, dim)?;
        let Some(scorer) = trained.scorer(part, dict.as_ref(), &test, dim) else {
            per_fold.push(fm);
            continue;
        };
        let rows = clip_rows(set, &test_idx);
        let training = TrainingSet::default();
        let synonyms = Synonyms::default();
        let input = clip_input(&rows, scorer, &training, &synonyms);
        for (q, n_rel) in &queries {
            let order: Vec<u32> = rank::rank(q, &input, &rp, test_idx.len())?
                .hits
                .iter()
                .map(|h| h.row)
                .collect();
            let flags: Vec<bool> = order
                .iter()
                .map(|&r| protocol.query_key(&set.clips[test_idx[r as usize]].name) == *q)
                .collect();
            if let Some(m) = evaluate(&flags, *n_rel) {
                fm.queries.push(m);
                fm.relevant.push(*n_rel);
                fm.names.push(q.clone());
            }
        }
        per_fold.push(fm);
    }
    Ok(aggregate(spec, part, &per_fold))
}

/// Feature matrices of every clip, per part and feature parameters.
#[derive(Default)]
pub struct FeatureCache {
    map: HashMap<(String, Part), (Vec<f32>, usize)>,
}

impl FeatureCache {
    /// Features of all clips of `set` for `part` under `spec`'s parameters.
    pub fn get(&mut self, set: &EvalSet, part: Part, spec: &MethodSpec) -> (&[f32], usize) {
        let key = (
            serde_json::to_string(&spec.features).unwrap_or_default(),
            part,
        );
        let e = self
            .map
            .entry(key)
            .or_insert_with(|| set.features(&set.clips, part, &spec.features));
        (&e.0, e.1)
    }
}

/// Clips of a set, by index.
pub fn clips_of<'a>(set: &'a EvalSet, idx: &[usize]) -> Vec<&'a Clip> {
    idx.iter().map(|&i| &set.clips[i]).collect()
}
