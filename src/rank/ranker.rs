//! The ranking itself: scores per row, by source, then best first with suppression.

use super::block_skip::moment_stride;
use super::candidate_scan::{CandidateScorer, FusedPart, Moments};
use super::error::RankError;
use super::names::{RowNames, Tier};
use super::params::{Method, ValidRankParams};
use super::rows::{
    MotionSource, RowIndex, RowInfo, RowSet, intersect_ranges, push_row, ranges_are_valid,
    subtract_ranges, union_ranges,
};
use super::training::TrainingSet;
use crate::features::Part;
use crate::index::baseline::Baseline;
use crate::index::block_bounds::BlockBounds;
use crate::index::dictionary::Dictionary;
use crate::index::duration::DurationPrior;
use crate::index::model::Model;
use crate::index::query::{Hit, QueryOptions, RowFilter, Weight};
use crate::segment::survivors;
use crate::words::Synonyms;
use std::borrow::Cow;
use std::ops::Range;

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
    /// [`consecutive_runs`] of `rows`, when the caller keeps them: lets the
    /// candidates' pass see in one read that a block's rows are consecutive
    /// here too (`None`: it checks the block's map entries).
    pub runs: Option<&'a [u32]>,
    /// Per-block score bounds of `dict` ([`BlockBounds::build`] of this model
    /// and dictionary), when the caller keeps them: the candidates' pass then
    /// turns away blocks that cannot reach the top without scoring them
    /// (`None`: every row is scored; the ranking is the same).
    pub bounds: Option<&'a BlockBounds>,
}

/// For each entry of a row map, how many entries from it on are consecutive
/// rows (`map[i + k] == map[i] + k`); 0 where `map[i]` is `u32::MAX`.
pub fn consecutive_runs(map: &[u32]) -> Vec<u32> {
    let mut runs = vec![0u32; map.len()];
    for i in (0..map.len()).rev() {
        if map[i] == u32::MAX {
            continue;
        }
        let next = map.get(i + 1).copied();
        runs[i] = match (next, runs.get(i + 1)) {
            (Some(x), Some(&r)) if x != u32::MAX && x == map[i].wrapping_add(1) => {
                r.saturating_add(1)
            }
            _ => 1,
        };
    }
    runs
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
    /// Rows that may be returned.
    pub allowed: RowSet<'a>,
    /// `rows` grouped by source, with their log durations, when the caller keeps
    /// them (`None`: worked out per query, in one pass over the allowed rows).
    pub index: Option<&'a RowIndex>,
    /// Scores.
    pub scorer: Scorer<'a>,
    /// The training units (duration prior).
    pub training: &'a TrainingSet,
    /// User synonyms (query normalisation).
    pub synonyms: &'a Synonyms,
    /// The rows' stored names, when the caller knows them: labelled motions
    /// then rank in name tiers ([`super::names`]) and candidates inside them
    /// fold into them (`None`: the scores alone rank every row).
    pub names: Option<&'a RowNames>,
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
    /// Candidate rows the candidates' pass scored, over every pass it made
    /// (the rest were turned away whole by their blocks' score bounds).
    pub scored: usize,
    /// Each hit's name tier, in `hits` order (empty: ranked without names).
    pub tiers: Vec<Tier>,
    /// The best candidate folded into each labelled hit that has one:
    /// (the hit's row, the candidate), scored as a candidate alone.
    pub folded: Vec<(u32, Hit)>,
}

/// Parses `text` for `model` with the ranking's query options over the model's
/// defaults (a caller that loads dictionary columns lazily asks this first).
pub fn parse_query(
    model: &Model,
    text: &str,
    params: &ValidRankParams,
    synonyms: &Synonyms,
) -> Weight {
    parse_with(model, text, params, synonyms, params.rivals)
}

/// [`parse_query`], with sub-query rivals only when `rivals` (candidates are
/// scored without them, so their parts never build the name kernels).
fn parse_with(
    model: &Model,
    text: &str,
    params: &ValidRankParams,
    synonyms: &Synonyms,
    rivals: bool,
) -> Weight {
    let qo = params
        .query
        .apply(QueryOptions::from_config(model.config()));
    if rivals {
        Weight::with_synonyms(model, text, &qo, synonyms)
    } else {
        Weight::with_synonyms_no_rivals(model, text, &qo, synonyms)
    }
}

/// The allowed rows of each source: labelled motions listed (they are few and
/// scored one by one), candidates as ascending ranges.
type Split<'b> = (Vec<u32>, Cow<'b, [Range<u32>]>);

fn split<'b>(input: &'b RankInput<'_>) -> Result<Split<'b>, RankError> {
    let n = input.rows.len();
    let bad = || RankError::Input("allowed rows must be ascending row numbers");
    if input.index.is_some_and(|ix| ix.len() != n) {
        return Err(RankError::Input("a row index: one entry per row"));
    }
    let expand = |r: &[Range<u32>]| r.iter().cloned().flatten().collect::<Vec<u32>>();
    // Without an index: one pass over the allowed rows.
    let by_source = |rows: &mut dyn Iterator<Item = u32>| {
        let (mut manual, mut auto) = (Vec::new(), Vec::new());
        for r in rows {
            match input.rows[r as usize].source {
                MotionSource::Manual => manual.push(r),
                MotionSource::Auto => push_row(&mut auto, r),
            }
        }
        (manual, Cow::Owned(auto))
    };
    Ok(match (input.allowed, input.index) {
        (RowSet::All, Some(ix)) => (expand(&ix.manual), Cow::Borrowed(&ix.auto[..])),
        (RowSet::All, None) => by_source(&mut (0..n as u32)),
        (RowSet::Ranges(r), ix) => {
            if !ranges_are_valid(r, n) {
                return Err(bad());
            }
            match ix {
                Some(ix) => (
                    expand(&intersect_ranges(r, &ix.manual)),
                    Cow::Owned(intersect_ranges(r, &ix.auto)),
                ),
                None => by_source(&mut r.iter().cloned().flatten()),
            }
        }
        (RowSet::Rows(a), _) => {
            if a.windows(2).any(|w| w[0] >= w[1]) || a.last().is_some_and(|&r| r as usize >= n) {
                return Err(bad());
            }
            by_source(&mut a.iter().copied())
        }
    })
}

/// Ranks the allowed rows of `input` for `query`, returning at most `top`.
///
/// With the rows' names ([`RankInput::names`]) the rows rank in name tiers,
/// each tier by its scores ([`super::names`]): labelled motions named with
/// every query word first, then the rows without a name, then the other
/// labelled motions; a candidate inside a labelled motion that may be
/// returned is folded into it. A query with no known word returns no hits.
pub fn rank(
    query: &str,
    input: &RankInput<'_>,
    params: &ValidRankParams,
    top: usize,
) -> Result<Ranking, RankError> {
    let (Some(names), Scorer::Clafic(parts)) = (input.names, &input.scorer) else {
        return rank_scores(query, input, params, top, None);
    };
    if names.len() != input.rows.len() {
        return Err(RankError::Input("row names: one entry per row"));
    }
    let Some(primary) = parts.first() else {
        return Err(RankError::Input("no part to score"));
    };
    let weight = parse_query(primary.model, query, params, input.synonyms);
    let (manual_rows, auto_ranges) = split(input)?;
    if weight.classes.is_empty() || !manual_rows.iter().any(|&r| names.is_named(r)) {
        return rank_scores(query, input, params, top, Some(weight));
    }
    let tiers = names.tiers(&manual_rows, &weight.known_words());
    // The unnamed tier: unnamed labelled rows and candidates, less those
    // folded into a labelled motion that may be returned.
    let mut unnamed: Vec<Range<u32>> = Vec::new();
    for &r in manual_rows.iter().filter(|&&r| !names.is_named(r)) {
        push_row(&mut unnamed, r);
    }
    let unnamed = union_ranges(&unnamed, &auto_ranges);
    let folds: Vec<Range<u32>> = names
        .folded()
        .iter()
        .filter(|(_, m)| manual_rows.binary_search(m).is_ok())
        .map(|(r, _)| r.clone())
        .collect();
    let unnamed = subtract_ranges(&unnamed, &folds);
    let mut out = Ranking {
        weight: Some(weight),
        hits: Vec::new(),
        per_source: false,
        fused: Vec::new(),
        prior: None,
        scored: 0,
        tiers: Vec::new(),
        folded: Vec::new(),
    };
    for tier in Tier::ALL {
        if out.hits.len() >= top {
            break;
        }
        let rows: Vec<u32>;
        let allowed = if tier == Tier::Unnamed {
            if unnamed.is_empty() {
                continue;
            }
            RowSet::Ranges(&unnamed)
        } else {
            rows = tiers.iter().filter(|t| t.1 == tier).map(|t| t.0).collect();
            if rows.is_empty() {
                continue;
            }
            RowSet::Rows(&rows)
        };
        let sub = RankInput {
            allowed,
            names: None,
            ..input.clone()
        };
        // Each tier's pass takes the parsed query and hands it back.
        let mut r = rank_scores(query, &sub, params, top - out.hits.len(), out.weight.take())?;
        out.weight = r.weight.take();
        out.per_source |= r.per_source;
        if !r.fused.is_empty() {
            out.fused = r.fused;
            out.prior = r.prior;
        }
        out.scored += r.scored;
        out.tiers.extend(std::iter::repeat_n(tier, r.hits.len()));
        out.hits.extend(r.hits);
    }
    best_folded(query, input, params, names, &manual_rows, &mut out)?;
    Ok(out)
}

/// Sets `out.folded`: the best candidate folded into each labelled hit of
/// `out.hits`, scored among candidates (with the parsed query of
/// `out.weight`, handed back there).
fn best_folded(
    query: &str,
    input: &RankInput<'_>,
    params: &ValidRankParams,
    names: &RowNames,
    manual_rows: &[u32],
    out: &mut Ranking,
) -> Result<(), RankError> {
    let mut hit_rows: Vec<u32> = out
        .hits
        .iter()
        .map(|h| h.row)
        .filter(|r| names.is_named(*r))
        .collect();
    hit_rows.sort_unstable();
    // The folded runs of the labelled hits, each candidate row with its motion.
    let mut rows: Vec<(u32, u32)> = names
        .folded()
        .iter()
        .filter(|(_, m)| hit_rows.binary_search(m).is_ok() && manual_rows.binary_search(m).is_ok())
        .flat_map(|(r, m)| r.clone().map(move |x| (x, *m)))
        .collect();
    if rows.is_empty() {
        return Ok(());
    }
    rows.sort_unstable();
    let only: Vec<u32> = rows.iter().map(|r| r.0).collect();
    let sub = RankInput {
        allowed: RowSet::Rows(&only),
        names: None,
        ..input.clone()
    };
    let mut ranked = rank_scores(query, &sub, params, only.len(), out.weight.take())?;
    out.weight = ranked.weight.take();
    let mut best: Vec<(u32, Hit)> = Vec::new();
    for h in ranked.hits {
        let m = rows[only.partition_point(|&x| x < h.row)].1;
        if !best.iter().any(|b| b.0 == m) {
            best.push((m, h));
        }
    }
    out.folded = best;
    Ok(())
}

/// [`rank`] by the scores alone (no name tiers).
///
/// Labelled motions score by the primary part's eq 11 (with sub-query ranking
/// when `params.rivals`); candidates by the fused parts without it, minus the
/// duration prior; when both are ranked, each score is standardised within its
/// source. Ties go to the lower row.
///
/// `parsed`: the primary part's parsed query when the caller has it (else it
/// is parsed here); the ranking hands it back in [`Ranking::weight`].
fn rank_scores(
    query: &str,
    input: &RankInput<'_>,
    params: &ValidRankParams,
    top: usize,
    parsed: Option<Weight>,
) -> Result<Ranking, RankError> {
    let n = input.rows.len();
    let (manual_rows, auto_ranges) = split(input)?;
    let n_auto: usize = auto_ranges.iter().map(|r| r.len()).sum();
    let (manual, auto) = (!manual_rows.is_empty(), n_auto > 0);
    let mut out = Ranking {
        weight: None,
        hits: Vec::new(),
        per_source: manual && auto,
        fused: Vec::new(),
        prior: None,
        scored: 0,
        tiers: Vec::new(),
        folded: Vec::new(),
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
            let mut hits: Vec<Hit> = manual_rows
                .iter()
                .copied()
                .chain(auto_ranges.iter().cloned().flatten())
                .map(|r| Hit {
                    row: r,
                    score: -s[r as usize],
                })
                .collect();
            let total = hits.len();
            out.hits = finish(input, params, top, total, |k, _| {
                Ok((select_top(&mut hits, k), None))
            })?;
            Ok(out)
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
            let weight = match parsed {
                Some(w) => w,
                None => parse_query(primary.model, query, params, input.synonyms),
            };
            if weight.classes.is_empty() {
                // No query word is known: nothing matches it.
                out.weight = Some(weight);
                return Ok(out);
            }
            if !auto && manual_rows.is_empty() && !matches!(input.allowed, RowSet::All) {
                // Nothing allowed: nothing scored (a caller may have loaded
                // no column of this query's rival names).
                out.weight = Some(weight);
                return Ok(out);
            }
            if !auto {
                // Labelled motions only: the exact top-k scan, nothing suppressed.
                let filter = match input.allowed {
                    RowSet::All => RowFilter::All,
                    _ => RowFilter::Sorted(&manual_rows),
                };
                out.hits = weight.search(primary.dict, top, &filter)?;
                out.weight = Some(weight);
                return Ok(out);
            }
            // Labelled motions scored one by one (a few among a million
            // candidates), candidates in one fused pass over their ranges.
            // (No labelled motion allowed: their rival names' columns are
            // never read, and may not be loaded.)
            let cs = candidate_scorer(query, parts, input, params, &mut out)?;
            let per_source = out.per_source;
            let total = manual_rows.len() + n_auto;
            let mut scored = 0;
            let score_manual = || -> Result<Vec<Hit>, RankError> {
                let mut ms: Vec<Hit> = manual_rows
                    .iter()
                    .zip(weight.score_rows(primary.dict, &manual_rows)?)
                    .map(|(&row, score)| Hit { row, score })
                    .collect();
                if per_source {
                    standardise(&mut ms);
                }
                Ok(ms)
            };
            // The two sources are independent until they merge: the labelled
            // motions are scored while the candidates' first pass runs.
            let first_k = first_fetch(params, top, total);
            // With suppression, the pass may leave out rows below the floor
            // its first `top` survivors cannot fall under ([`Diverse`]).
            let survivors = |prune: bool| params.suppress.and(prune.then_some(top));
            let (ms, mut first) = if manual_rows.is_empty() {
                (Vec::new(), None)
            } else {
                let mut n = 0;
                let (ms, first) = rayon::join(score_manual, || {
                    best_candidates(
                        &cs,
                        &auto_ranges,
                        first_k,
                        per_source,
                        survivors(true),
                        &mut n,
                    )
                });
                scored += n;
                (ms?, Some(first?))
            };
            out.hits = finish(input, params, top, total, |k, prune| {
                let (auto, pruned) = match first.take() {
                    Some(found) if k == first_k && prune => found,
                    _ => best_candidates(
                        &cs,
                        &auto_ranges,
                        k,
                        per_source,
                        survivors(prune),
                        &mut scored,
                    )?,
                };
                if ms.is_empty() {
                    return Ok((auto, pruned));
                }
                let mut union = ms.clone();
                union.extend(auto);
                Ok((select_top(&mut union, k), pruned))
            })?;
            out.scored = scored;
            out.weight = Some(weight);
            Ok(out)
        }
    }
}

/// The `k` best candidates of `ranges` in rank order, their scores
/// standardised among all of `ranges` when `per_source`. Exact: when the
/// standardisation could tie the k-th kept candidate with a better one left
/// out (they map to the same f32), the pass keeps more and looks again.
///
/// `survivors`: the pass may leave out rows below the suppression floor of
/// that many survivors ([`Diverse`]); then the hits are the exact best among
/// the rows at or above it, and the second value bounds the scores (in the
/// hits' scale) of the rows left out.
fn best_candidates(
    cs: &CandidateScorer<'_>,
    ranges: &[Range<u32>],
    k: usize,
    per_source: bool,
    survivors: Option<usize>,
    scored: &mut usize,
) -> Result<(Vec<Hit>, Option<f32>), RankError> {
    let bad = |_| RankError::Input("a part's row map points past its dictionary");
    let n: usize = ranges.iter().map(|r| r.len()).sum();
    // The moments' sample (every row up to 2 x MOMENT_SAMPLE candidates);
    // outside it, blocks that cannot reach the top may go unscored.
    let mut stride = per_source.then(|| moment_stride(n));
    let mut want = k;
    loop {
        let pass = cs.pass(ranges, want, stride, survivors).map_err(bad)?;
        *scored += pass.scored;
        if let Some(st) = stride.filter(|&st| st > 1)
            && pass.moments.count() * 4 < n / st
        {
            // A filter that mostly misses the sampled blocks: every row.
            stride = Some(1);
            continue;
        }
        if !per_source {
            return Ok((pass.top, pass.pruned));
        }
        let (mean, sd) = pass.moments.mean_sd();
        let f = |x: f32| ((x as f64 - mean) / sd) as f32;
        let exact = match (pass.best_rejected, pass.top.last()) {
            (Some(b), Some(last)) => f(last.score).total_cmp(&f(b)).is_gt(),
            (None, _) => true,
            (Some(_), None) => k == 0,
        };
        if exact {
            let mut hits: Vec<Hit> = pass
                .top
                .iter()
                .map(|h| Hit {
                    row: h.row,
                    score: f(h.score),
                })
                .collect();
            hits.sort_by(rank_order);
            hits.truncate(k);
            return Ok((hits, pass.pruned.map(f)));
        }
        want = want.saturating_mul(4).max(want + 1);
    }
}

/// How candidates score for `query`: the fused parts (when the fusion starts
/// with the primary part) minus the duration prior, else the primary part
/// alone; records the fused parts and the prior in `out`.
fn candidate_scorer<'a>(
    query: &str,
    parts: &[PartIndex<'a>],
    input: &RankInput<'a>,
    params: &ValidRankParams,
    out: &mut Ranking,
) -> Result<CandidateScorer<'a>, RankError> {
    let n = input.rows.len();
    let primary = parts[0];
    let fusion = &params.fusion;
    let find = |p: Part| parts.iter().find(|x| x.part == p);
    let plain = |pi: &PartIndex<'a>, weight: f32| -> Result<FusedPart<'a>, RankError> {
        let w = parse_with(pi.model, query, params, input.synonyms, false);
        if pi.rows.is_some_and(|m| m.len() != n) {
            return Err(RankError::Input("a part's row map: one entry per row"));
        }
        if pi
            .runs
            .is_some_and(|r| Some(r.len()) != pi.rows.map(<[u32]>::len))
        {
            return Err(RankError::Input(
                "a part's map runs: one entry per map entry",
            ));
        }
        let scorer = w.scorer(pi.dict)?;
        let bound = pi.bounds.and_then(|b| b.scan_bound(&scorer));
        Ok(FusedPart {
            weight,
            scorer,
            map: pi.rows,
            runs: pi.runs,
            bound,
        })
    };
    let mut cs = CandidateScorer {
        parts: Vec::new(),
        fused: false,
        prior: None,
        rows: input.rows,
        ln_seconds: input.index.map(|ix| &ix.ln_seconds[..]),
        index: input.index,
    };
    if fusion.primary() != primary.part {
        cs.parts.push(plain(&primary, 1.0)?);
        return Ok(cs);
    }
    // The fusion's parts that are indexed (a part never trained drops out; the
    // primary part is always there).
    for &(p, w) in &fusion.weights {
        if let Some(pi) = find(p) {
            cs.parts.push(plain(pi, w)?);
            out.fused.push(p);
        }
    }
    cs.fused = true;
    if fusion.duration_prior != 0.0 {
        let groups = input.training.name_groups();
        if let Some(p) = DurationPrior::fit_grouped(query, groups, &input.training.seconds) {
            out.prior = Some(p);
            cs.prior = Some((fusion.duration_prior, p));
        }
    }
    Ok(cs)
}

/// Scores of one source's rows (ascending) standardised among themselves:
/// thousands of candidate fragments do not outrank the labelled motions
/// merely by being many; a candidate comes first only when it stands out among
/// the candidates more than the labelled motion does among its own. The
/// moments are those of the candidates' pass ([`Moments`]).
fn standardise(hits: &mut [Hit]) {
    let mut m = Moments::default();
    for h in hits.iter() {
        m.add(h.row as usize, &[h.score]);
    }
    let (mean, sd) = m.mean_sd();
    for h in hits.iter_mut() {
        h.score = ((h.score as f64 - mean) / sd) as f32;
    }
}

/// How many rows [`finish`] asks for first: `top`, or with suppression 20 x
/// `top` (at least 100), at most `total`.
fn first_fetch(params: &ValidRankParams, top: usize, total: usize) -> usize {
    match params.suppress {
        None => top.min(total),
        Some(_) => top.saturating_mul(20).max(100).min(total),
    }
}

/// Best first (ties by lower row), then suppression of near-copy candidates,
/// widening the best prefix until `top` survive or all `total` rows are in it.
/// `best(k, prune)` gives the `k` best of the rows in rank order; with
/// `prune` it may instead give the best of the rows at or above a floor the
/// first `top` survivors cannot fall under, and a bound of the rows it left
/// out, which is then checked against the last survivor.
fn finish(
    input: &RankInput<'_>,
    params: &ValidRankParams,
    top: usize,
    total: usize,
    mut best: impl FnMut(usize, bool) -> Result<(Vec<Hit>, Option<f32>), RankError>,
) -> Result<Vec<Hit>, RankError> {
    let Some(t) = params.suppress else {
        return Ok(best(first_fetch(params, top, total), false)?.0);
    };
    let mut fetch = first_fetch(params, top, total);
    let mut prune = true;
    loop {
        let (sorted, pruned) = best(fetch, prune)?;
        let spans: Vec<Option<(i64, usize, usize)>> = sorted
            .iter()
            .map(|h| {
                let r = &input.rows[h.row as usize];
                (r.source == MotionSource::Auto).then_some((r.take, r.start, r.end))
            })
            .collect();
        let keep = survivors(&spans, Some(t), top);
        if let Some(p) = pruned {
            // Rows below the suppression floor were left out: the survivors
            // stand when there are `top` of them and the last ranks strictly
            // above every row left out.
            let above = |s: f32| s.total_cmp(&p).is_gt();
            let last = keep.last().map(|&i| sorted[i].score);
            if keep.len() >= top && (top == 0 || last.is_some_and(above)) {
                return Ok(keep.into_iter().map(|i| sorted[i]).collect());
            }
            // A full list wholly above them is the exact best `fetch` (a take's
            // near-copies filled it): look further, with the floor.
            if sorted.len() >= fetch
                && fetch < total
                && sorted.last().is_some_and(|h| above(h.score))
            {
                fetch = fetch.saturating_mul(4).min(total);
                continue;
            }
            // Else the same fetch without a floor.
            prune = false;
            continue;
        }
        if keep.len() >= top || fetch >= total {
            return Ok(keep.into_iter().map(|i| sorted[i]).collect());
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
pub(super) fn rank_key(h: &Hit) -> u64 {
    ((!ordered_score(h.score) as u64) << 32) | h.row as u64
}

/// A score as an unsigned number in `f32::total_cmp` order (bigger is better).
#[inline(always)]
pub(super) fn ordered_score(x: f32) -> u32 {
    crate::linalg::simd::ordered_f32(x)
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

/// `n` scores with ties, zeros of both signs, infinities and NaN among them
/// (the selection tests' input), from a xorshift generator seeded `seed`.
#[cfg(test)]
pub(super) fn awkward_scores(n: usize, seed: u64) -> Vec<f32> {
    let mut x = seed;
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            match x % 11 {
                0 => 1.0,
                1 => -0.0,
                2 => 0.0,
                3 => f32::INFINITY,
                4 => f32::NEG_INFINITY,
                5 => f32::NAN,
                _ => (x >> 40) as f32 / 1e4 - 500.0,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn consecutive_runs_count_the_rows_that_follow_on() {
        let m = 5u32;
        let map = [3, 4, 5, 9, u32::MAX, 10, 11, m];
        assert_eq!(super::consecutive_runs(&map), vec![3, 2, 1, 1, 0, 2, 1, 1]);
        assert!(super::consecutive_runs(&[]).is_empty());
    }
    use super::*;

    /// The heap selection and the partial selection give the same hits in the
    /// same order, with ties, negative zero, infinities and NaN among the scores.
    #[test]
    fn heap_top_equals_partial_selection() {
        for n in [1usize, 2, 17, 100, 1000] {
            let hits: Vec<Hit> = awkward_scores(n, 0x9E37_79B9_7F4A_7C15)
                .into_iter()
                .enumerate()
                .map(|(row, score)| Hit {
                    row: row as u32,
                    score,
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
