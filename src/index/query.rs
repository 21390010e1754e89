//! Word queries (paper eq 11), tantivy style: text -> [`Weight`] (classes, weights,
//! normalisation constants) -> a fused scan over the query's columns -> exact top-k.
//!
//! Score of motion i: `Q_i = (1/|W|) sum_{j in W} w_j v_ij` where W are the query's known
//! classes, `w_j = -ln P(w_j)` (or 1) and `v_ij` is `S_ij`, or with ZT-norm the T-normed
//! Z-value (see [`super::znorm`]). Unknown words and pairs are reported, not fatal.
//!
//! The scan reads only the |W| columns (plus two per-row statistics with ZT-norm) once,
//! in chunks of [`LANES`] rows with fixed-size arrays so the loops vectorise; the scan
//! is a kernel of [`crate::linalg::simd`] (one version per instruction set, picked at
//! run time or by `Isa::set_active`). Arithmetic is plain f32 without fused multiply-add, so
//! the vector, scalar and filtered paths give identical scores.
//! Memory beyond the dictionary: O(|W| + k).

use super::IndexError;
use super::dictionary::Dictionary;
use super::model::{Config, Model, Weighting};
use super::sub_query::{SPECIFIC_WEIGHT, Specific};
use super::topk::TopK;
use super::znorm::{T_STD_FLOOR, tnorm_excluding, znorm};
use crate::linalg::simd::{ColumnScan, TNorm, scan};
use crate::words::{
    ClassKey, ClassMode, Correction, Synonyms, Word, distinct_words, parse_query, query_classes,
};
use std::collections::BTreeMap;

/// Rows per chunk of the scan.
pub use crate::linalg::simd::LANES;

/// Query-time options; defaults come from the model's [`Config`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QueryOptions {
    /// Pairs, single words or direction-aware pairs.
    pub mode: ClassMode,
    /// `-ln P(w)` or no weighting.
    pub weighting: Weighting,
    /// ZT-normalise.
    pub zt_norm: bool,
}

impl QueryOptions {
    /// The model's defaults.
    pub fn from_config(c: &Config) -> Self {
        Self {
            mode: c.mode,
            weighting: c.weighting,
            zt_norm: c.zt_norm,
        }
    }
    /// Set the mode.
    pub fn mode(mut self, mode: ClassMode) -> Self {
        self.mode = mode;
        self
    }
    /// Set the weighting.
    pub fn weighting(mut self, w: Weighting) -> Self {
        self.weighting = w;
        self
    }
    /// Switch ZT-norm.
    pub fn zt_norm(mut self, on: bool) -> Self {
        self.zt_norm = on;
        self
    }
}

/// One ranked motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Dictionary row.
    pub row: u32,
    /// Q_i (eq 11).
    pub score: f32,
}

/// Rows a search may return.
#[derive(Debug, Clone, Copy)]
pub enum RowFilter<'a> {
    /// Every row.
    All,
    /// Only these rows; strictly ascending.
    Sorted(&'a [u32]),
    /// Bit i of word i/64 set = row i allowed (rows past the bitmap are excluded).
    Bitmap(&'a [u64]),
}

/// One class of a parsed query.
#[derive(Debug, Clone, PartialEq)]
pub struct QueryClass {
    /// Dictionary column.
    pub column: usize,
    /// The class.
    pub key: ClassKey,
    /// w_j: `-ln P(w_j)` or 1.
    pub weight: f32,
    /// Member of the T-norm cohort (then removed from the row's cohort statistics).
    pub in_cohort: bool,
    z_mean: f32,
    z_std: f32,
}

/// How one class contributed to a hit.
#[derive(Debug, Clone, PartialEq)]
pub struct ExplainPart {
    /// The class.
    pub key: ClassKey,
    /// Its weight w_j.
    pub weight: f64,
    /// Raw similarity S_ij (eq 9).
    pub similarity: f64,
    /// Z-normed similarity (ZT-norm only).
    pub z: Option<f64>,
    /// T-normed value (ZT-norm only); the score averages `weight * value`.
    pub value: f64,
}

/// Why a row scored what it did.
#[derive(Debug, Clone, PartialEq)]
pub struct Explanation {
    /// Row.
    pub row: u32,
    /// Score recomputed in f64 (the sub-query penalty of [`super::sub_query`]
    /// included, in f32).
    pub score: f64,
    /// Per class.
    pub parts: Vec<ExplainPart>,
    /// T-norm mean and standard deviation used for this row (ZT-norm only).
    pub tnorm: Option<(f64, f64)>,
}

/// Hits plus what the query could not use.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchResult {
    /// Best first.
    pub hits: Vec<Hit>,
    /// Query words with no single-word class in the model.
    pub unknown_words: Vec<String>,
    /// Query classes (pairs) not in the model; skipped.
    pub unknown_classes: Vec<ClassKey>,
}

/// A parsed query, ready to score a dictionary of the same model.
#[derive(Debug, Clone, PartialEq)]
pub struct Weight {
    /// Options used.
    pub options: QueryOptions,
    /// Words of the query text.
    pub words: Vec<Word>,
    /// Known classes W.
    pub classes: Vec<QueryClass>,
    /// Words not known to the model.
    pub unknown_words: Vec<String>,
    /// Classes not known to the model.
    pub unknown_classes: Vec<ClassKey>,
    /// What normalisation changed in the query text (inflections, typos, synonyms).
    pub corrections: Vec<Correction>,
    /// Unknown word -> known words close to it (plausible typos only).
    pub suggestions: BTreeMap<String, Vec<String>>,
    /// Unknown word -> known words of the same meaning (the built-in motion
    /// synonyms, [`crate::words::related`]); offered, never substituted.
    pub related: BTreeMap<String, Vec<String>>,
    /// Sub-query ranking: the query's own and rival training names.
    pub specific: Option<Box<Specific>>,
    cohort_mode: ClassMode,
    cohort_n: usize,
    n_cols: usize,
}

impl Weight {
    /// Parse `text` against `model` (no user synonyms).
    pub fn new(model: &Model, text: &str, options: &QueryOptions) -> Self {
        Self::with_synonyms(model, text, options, &Synonyms::default())
    }

    /// Parse `text` against `model` with user `synonyms`: normalisation
    /// ([`parse_query`]), classes with the single-word fallback, sub-query ranking
    /// ([`super::sub_query`]).
    pub fn with_synonyms(
        model: &Model,
        text: &str,
        options: &QueryOptions,
        synonyms: &Synonyms,
    ) -> Self {
        Self::parsed(model, text, options, synonyms, true)
    }

    /// [`Weight::with_synonyms`] without sub-query rivals: the same as
    /// `with_synonyms(..).without_rivals()`, without building the name kernels
    /// first (the candidates' parts parse every query this way).
    pub fn with_synonyms_no_rivals(
        model: &Model,
        text: &str,
        options: &QueryOptions,
        synonyms: &Synonyms,
    ) -> Self {
        Self::parsed(model, text, options, synonyms, false)
    }

    fn parsed(
        model: &Model,
        text: &str,
        options: &QueryOptions,
        synonyms: &Synonyms,
        rivals: bool,
    ) -> Self {
        let parsed = parse_query(text, model.vocabulary(), synonyms);
        let mut w = Self::from_words(model, parsed.words, options);
        w.corrections = parsed.corrections;
        w.suggestions = parsed.suggestions;
        w.related = parsed.related;
        let known: Vec<String> = distinct_words(&w.words)
            .into_iter()
            .filter(|x| !w.unknown_words.contains(x))
            .collect();
        if rivals && !w.classes.is_empty() {
            w.specific = super::sub_query::build(model, &known, options).map(Box::new);
        }
        w
    }

    /// The query of already normalised `words`: their classes in `options.mode`
    /// where trained, plus the single-word class of every known word that no known
    /// class covers (so `kick right` with no `kick+right` pair still uses both words).
    pub fn from_words(model: &Model, words: Vec<Word>, options: &QueryOptions) -> Self {
        let mut unknown_words: Vec<String> = words
            .iter()
            .filter(|w| model.class_index(&ClassKey::Word(w.text.clone())).is_none())
            .map(|w| w.text.clone())
            .collect();
        unknown_words.sort();
        unknown_words.dedup();
        // Classes come from the known words only: a pair with an unknown word
        // is never trained, and pairing every word of a long query with every
        // other would make its cost quadratic in the query's length.
        let known: Vec<Word> = words
            .iter()
            .filter(|w| unknown_words.binary_search(&w.text).is_err())
            .cloned()
            .collect();
        let mut keys = query_classes(&known, options.mode);
        if options.mode != ClassMode::Words {
            let mut covered = std::collections::HashSet::new();
            for k in keys.iter().filter(|k| model.class_index(k).is_some()) {
                match k {
                    ClassKey::Word(_) => {}
                    ClassKey::Pair(a, b) => {
                        covered.insert(a.clone());
                        covered.insert(b.clone());
                    }
                    ClassKey::DirectedPair(a, b) => {
                        covered.insert(a.word.clone());
                        covered.insert(b.word.clone());
                    }
                }
            }
            for w in distinct_words(&words) {
                let key = ClassKey::Word(w.clone());
                if !covered.contains(&w)
                    && !keys.contains(&key)
                    && model.class_index(&key).is_some()
                {
                    keys.push(key);
                }
            }
        }
        // The T-norm cohort is the query mode's (method.md 12: "every other training
        // pair with at least 5 members"), also when the query falls back to single-word
        // classes: a one-word query such as `walk` T-normed against the other single
        // words instead ranked every walking clip alike (bandai-performer `walk` AP 0.171
        // without sub-query ranking, against 0.846 with the pairs' cohort and 0.705 in
        // the numpy reference; docs/experiments.md, "Parity with the numpy reference").
        // A mode without a cohort falls back to the first known class's mode.
        let cohort_mode = if !model.cohort(options.mode).is_empty() {
            options.mode
        } else {
            keys.iter()
                .find(|k| k.mode() != ClassMode::Words && model.class_index(k).is_some())
                .map_or(ClassMode::Words, |k| k.mode())
        };
        let cohort = model.cohort(cohort_mode);
        let mut classes = Vec::new();
        let mut unknown_classes = Vec::new();
        for key in keys {
            match model.class_index(&key) {
                Some(j) => {
                    let c = &model.classes()[j];
                    let weight = match options.weighting {
                        Weighting::None => 1.0,
                        Weighting::NegLogP => -(c.prob.ln()) as f32,
                    };
                    classes.push(QueryClass {
                        column: j,
                        key,
                        weight,
                        in_cohort: cohort.binary_search(&(j as u32)).is_ok(),
                        z_mean: c.z_mean,
                        z_std: c.z_std,
                    });
                }
                None => unknown_classes.push(key),
            }
        }
        Weight {
            options: *options,
            words,
            classes,
            unknown_words,
            unknown_classes,
            corrections: Vec::new(),
            suggestions: BTreeMap::new(),
            related: BTreeMap::new(),
            specific: None,
            cohort_mode,
            cohort_n: cohort.len(),
            n_cols: model.classes().len(),
        }
    }

    /// The query's known words: its distinct words the model has a class of
    /// (sorted).
    pub fn known_words(&self) -> Vec<String> {
        distinct_words(&self.words)
            .into_iter()
            .filter(|x| !self.unknown_words.contains(x))
            .collect()
    }

    /// The same query without sub-query ranking: for automatic candidates, whose
    /// arbitrary cuts match no training name's length (the rival-name penalty lowered
    /// concat-bandai's AP from 0.653 to 0.594).
    pub fn without_rivals(mut self) -> Self {
        self.specific = None;
        self
    }

    /// Every dictionary column the score reads (the query's and its name queries').
    pub fn columns(&self) -> Vec<usize> {
        let mut c: Vec<usize> = self.classes.iter().map(|c| c.column).collect();
        if let Some(s) = &self.specific {
            for w in s.own.iter().chain(&s.rivals) {
                c.extend(w.classes.iter().map(|c| c.column));
            }
        }
        c.sort_unstable();
        c.dedup();
        c
    }

    /// Every class mode whose T-norm statistics the score reads (the query's
    /// cohort mode and its name queries').
    pub fn modes(&self) -> Vec<ClassMode> {
        let mut m = vec![self.cohort_mode];
        if let Some(s) = &self.specific {
            m.extend(s.own.iter().chain(&s.rivals).map(|w| w.cohort_mode));
        }
        m.sort_by_key(|c| c.code());
        m.dedup();
        m
    }

    /// Kernels of the name queries, checked against `dict`.
    fn specific_kernels<'a>(
        &self,
        dict: &'a Dictionary,
    ) -> Result<Option<(NameKernels<'a>, NameKernels<'a>)>, IndexError> {
        let Some(s) = &self.specific else {
            return Ok(None);
        };
        // Each name's score as a weighted mean (eq 11 times |W| / sum w), so names of
        // different lengths and rarities compare on one scale.
        let ks = |ws: &[Weight]| -> Result<NameKernels<'a>, IndexError> {
            ws.iter()
                .map(|w| {
                    w.check(dict)?;
                    let sw: f32 = w.classes.iter().map(|c| c.weight).sum();
                    let scale = if sw > 0.0 {
                        w.classes.len() as f32 / sw
                    } else {
                        1.0
                    };
                    Ok((w.kernel(dict), scale))
                })
                .collect()
        };
        Ok(Some((ks(&s.own)?, ks(&s.rivals)?)))
    }

    fn check(&self, dict: &Dictionary) -> Result<(), IndexError> {
        if dict.cols() != self.n_cols {
            return Err(IndexError::Columns {
                expected: self.n_cols,
                got: dict.cols(),
            });
        }
        if self.options.zt_norm && self.cohort_n > 0 {
            let s = dict.stats(self.cohort_mode);
            if s.cohort != self.cohort_n || s.mean.len() != dict.rows() || s.m2.len() != dict.rows()
            {
                return Err(IndexError::Config("dictionary lacks T-norm statistics"));
            }
        }
        Ok(())
    }

    /// The classes in the column scan's order: cohort members first, so the scan's
    /// cohort loop needs no 0/1 factor.
    fn kernel_order(&self) -> Vec<&QueryClass> {
        let mut order: Vec<&QueryClass> = self.classes.iter().collect();
        order.sort_by_key(|c| !c.in_cohort);
        order
    }

    fn kernel<'a>(&self, dict: &'a Dictionary) -> ColumnScan<'a> {
        let zt = self.options.zt_norm;
        let classes = self.kernel_order();
        let mut k = ColumnScan {
            n_cohort: classes.iter().filter(|c| c.in_cohort).count(),
            cols: classes.iter().map(|c| dict.column(c.column)).collect(),
            w: classes.iter().map(|c| c.weight).collect(),
            alpha: classes
                .iter()
                .map(|c| if zt { 1.0 / c.z_std } else { 1.0 })
                .collect(),
            beta: classes
                .iter()
                .map(|c| if zt { -c.z_mean / c.z_std } else { 0.0 })
                .collect(),
            inv_nw: 1.0 / self.classes.len().max(1) as f32,
            lw: classes.iter().map(|c| c.weight).collect(),
            loff: 0.0,
            zt: None,
        };
        let o = classes.iter().filter(|c| c.in_cohort).count();
        if zt && o < self.cohort_n {
            let s = dict.stats(self.cohort_mode);
            let np = (self.cohort_n - o) as f32;
            k.zt = Some(TNorm {
                mean: &s.mean,
                m2: &s.m2,
                n: self.cohort_n as f32,
                np,
                inv_np: 1.0 / np,
                sum_w: k.w.iter().sum(),
                std_floor: T_STD_FLOOR,
            });
        } else if zt {
            // No cohort class left: Z-norm only, which is linear in S.
            k.lw = k.w.iter().zip(&k.alpha).map(|(w, a)| w * a).collect();
            k.loff = k.w.iter().zip(&k.beta).map(|(w, b)| w * b).sum::<f32>() * k.inv_nw;
        }
        k
    }

    /// Exact top-k rows by Q (eq 11), best first; ties by lower row.
    pub fn search(
        &self,
        dict: &Dictionary,
        k: usize,
        filter: &RowFilter<'_>,
    ) -> Result<Vec<Hit>, IndexError> {
        self.check(dict)?;
        let rows = dict.rows();
        let mut top = TopK::new(k);
        if self.classes.is_empty() || k == 0 {
            return Ok(Vec::new());
        }
        if self.specific.is_some() {
            // Sub-query ranking: every name kernel scored a block of rows at a time.
            let scorer = self.scorer(dict)?;
            let mut buf = vec![0.0f32; SPECIFIC_BLOCK];
            let mut push_run = |from: usize, to: usize, top: &mut TopK| {
                let mut s = from;
                while s < to {
                    let e = (s + SPECIFIC_BLOCK).min(to);
                    let out = &mut buf[..e - s];
                    scorer.score_into(s, out);
                    for (i, &x) in out.iter().enumerate() {
                        top.push((s + i) as u32, x);
                    }
                    s = e;
                }
            };
            match *filter {
                RowFilter::All => push_run(0, rows, &mut top),
                RowFilter::Sorted(ids) => {
                    if ids.windows(2).any(|w| w[0] >= w[1]) {
                        return Err(IndexError::Filter("row ids not strictly ascending"));
                    }
                    if ids.last().is_some_and(|&r| r as usize >= rows) {
                        return Err(IndexError::Filter("row id past the end"));
                    }
                    for (a, b) in runs(ids) {
                        push_run(ids[a] as usize, ids[b - 1] as usize + 1, &mut top);
                    }
                }
                RowFilter::Bitmap(bits) => {
                    for i in 0..rows.min(bits.len() * 64) {
                        if bits[i / 64] >> (i % 64) & 1 == 1 {
                            top.push(i as u32, scorer.score_one(i));
                        }
                    }
                }
            }
            return Ok(top
                .into_sorted()
                .into_iter()
                .map(|(score, row)| Hit { row, score })
                .collect());
        }
        let kern = self.kernel(dict);
        match *filter {
            RowFilter::All => scan(&kern, 0, rows, &mut top),
            RowFilter::Sorted(ids) => {
                if ids.windows(2).any(|w| w[0] >= w[1]) {
                    return Err(IndexError::Filter("row ids not strictly ascending"));
                }
                if ids.last().is_some_and(|&r| r as usize >= rows) {
                    return Err(IndexError::Filter("row id past the end"));
                }
                for &r in ids {
                    top.push(r, kern.score_one(r as usize));
                }
            }
            RowFilter::Bitmap(bits) => {
                for (b, &word) in bits.iter().enumerate() {
                    let base = b * 64;
                    if word == 0 || base >= rows {
                        continue;
                    }
                    if word == u64::MAX && base + 64 <= rows {
                        scan(&kern, base, base + 64, &mut top);
                        continue;
                    }
                    let mut m = word;
                    while m != 0 {
                        let i = base + m.trailing_zeros() as usize;
                        m &= m - 1;
                        if i < rows {
                            top.push(i as u32, kern.score_one(i));
                        }
                    }
                }
            }
        }
        Ok(top
            .into_sorted()
            .into_iter()
            .map(|(score, row)| Hit { row, score })
            .collect())
    }

    /// Score of one row with the same f32 arithmetic as the scan.
    pub fn score_row(&self, dict: &Dictionary, row: usize) -> Result<f32, IndexError> {
        self.check(dict)?;
        if row >= dict.rows() {
            return Err(IndexError::Filter("row id past the end"));
        }
        if self.classes.is_empty() {
            return Ok(0.0);
        }
        let kern = self.kernel(dict);
        Ok(match self.specific_kernels(dict)? {
            Some(sk) => specific_score(&kern, &sk, row),
            None => kern.score_one(row),
        })
    }

    /// Scores of the listed rows, in list order (the same f32 arithmetic as the
    /// scan and [`Weight::score_row`]): a ranking that reads a few rows of a
    /// large dictionary (labelled motions among a million candidates) scores
    /// only those.
    pub fn score_rows(&self, dict: &Dictionary, rows: &[u32]) -> Result<Vec<f32>, IndexError> {
        let scorer = self.scorer(dict)?;
        if rows.iter().any(|&r| r as usize >= dict.rows()) {
            return Err(IndexError::Filter("row id past the end"));
        }
        let mut out = vec![0.0f32; rows.len()];
        // Runs of consecutive rows (candidates are indexed take by take) are
        // scored a block at a time.
        for (a, b) in runs(rows) {
            scorer.score_into(rows[a] as usize, &mut out[a..b]);
        }
        Ok(out)
    }

    /// This query bound to `dict`: scores any row, or a block of rows, with the
    /// scan's f32 arithmetic (checked once here, not per call).
    pub fn scorer<'a>(&self, dict: &'a Dictionary) -> Result<RowScorer<'a>, IndexError> {
        self.check(dict)?;
        if self.classes.is_empty() {
            return Ok(RowScorer {
                kern: None,
                specific: None,
                rows: dict.rows(),
                columns: Vec::new(),
                mode: self.cohort_mode,
            });
        }
        Ok(RowScorer {
            kern: Some(self.kernel(dict)),
            specific: self.specific_kernels(dict)?,
            rows: dict.rows(),
            columns: self.kernel_order().iter().map(|c| c.column).collect(),
            mode: self.cohort_mode,
        })
    }

    /// Per-class weights, similarities and normalised values of one row, in f64.
    pub fn explain(&self, dict: &Dictionary, row: usize) -> Result<Explanation, IndexError> {
        self.check(dict)?;
        if row >= dict.rows() {
            return Err(IndexError::Filter("row id past the end"));
        }
        let zt = self.options.zt_norm;
        let zs: Vec<f64> = self
            .classes
            .iter()
            .map(|c| znorm(dict.column(c.column)[row], c.z_mean, c.z_std))
            .collect();
        let tnorm = if zt {
            if self.cohort_n == 0 {
                Some((0.0, 1.0))
            } else {
                let s = dict.stats(self.cohort_mode);
                let own: Vec<f64> = self
                    .classes
                    .iter()
                    .zip(&zs)
                    .filter(|(c, _)| c.in_cohort)
                    .map(|(_, &z)| z)
                    .collect();
                Some(tnorm_excluding(self.cohort_n, s.mean[row], s.m2[row], &own))
            }
        } else {
            None
        };
        let mut parts = Vec::new();
        let mut total = 0.0;
        for (c, &z) in self.classes.iter().zip(&zs) {
            let s = dict.column(c.column)[row] as f64;
            let value = match tnorm {
                Some((m, sd)) => (z - m) / sd,
                None => s,
            };
            total += c.weight as f64 * value;
            parts.push(ExplainPart {
                key: c.key.clone(),
                weight: c.weight as f64,
                similarity: s,
                z: zt.then_some(z),
                value,
            });
        }
        let mut score = if parts.is_empty() {
            0.0
        } else {
            total / parts.len() as f64
        };
        // The sub-query penalty of the scan, in its f32 arithmetic.
        if let Some(sk) = self.specific_kernels(dict)? {
            let kern = self.kernel(dict);
            score += (specific_score(&kern, &sk, row) - kern.score_one(row)) as f64;
        }
        Ok(Explanation {
            row: row as u32,
            score,
            parts,
            tnorm,
        })
    }
}

/// Parse, search and report in one call.
pub fn search(
    model: &Model,
    dict: &Dictionary,
    text: &str,
    options: &QueryOptions,
    k: usize,
    filter: &RowFilter<'_>,
) -> Result<SearchResult, IndexError> {
    let w = Weight::new(model, text, options);
    let hits = w.search(dict, k, filter)?;
    Ok(SearchResult {
        hits,
        unknown_words: w.unknown_words,
        unknown_classes: w.unknown_classes,
    })
}

/// The runs of consecutive row numbers in `rows`, as index ranges `a..b` of
/// `rows` (`rows[a..b]` is `rows[a], rows[a] + 1, ..`).
fn runs(rows: &[u32]) -> impl Iterator<Item = (usize, usize)> + '_ {
    let mut a = 0;
    std::iter::from_fn(move || {
        if a >= rows.len() {
            return None;
        }
        let mut b = a + 1;
        while b < rows.len() && rows[b] == rows[b - 1].wrapping_add(1) {
            b += 1;
        }
        let run = (a, b);
        a = b;
        Some(run)
    })
}

/// Name queries' kernels with their weighted-mean scale.
type NameKernels<'a> = Vec<(ColumnScan<'a>, f32)>;

/// A row's score with the sub-query penalty ([`super::sub_query`]).
fn specific_score(base: &ColumnScan<'_>, sk: &(NameKernels<'_>, NameKernels<'_>), i: usize) -> f32 {
    let best = |ks: &[(ColumnScan<'_>, f32)]| {
        ks.iter()
            .map(|(k, scale)| k.score_one(i) * scale)
            .fold(f32::NEG_INFINITY, f32::max)
    };
    let gap = best(&sk.1) - best(&sk.0);
    base.score_one(i) - SPECIFIC_WEIGHT * gap.max(0.0)
}

/// A [`Weight`] bound to one dictionary ([`Weight::scorer`]): the score of any
/// row, alone or a block at a time, bit-identical to [`Weight::search`]'s.
#[derive(Debug, Clone)]
pub struct RowScorer<'a> {
    /// `None`: no known class, every row scores 0.
    kern: Option<ColumnScan<'a>>,
    /// Sub-query ranking's name kernels.
    specific: Option<(NameKernels<'a>, NameKernels<'a>)>,
    rows: usize,
    /// The dictionary column of each of the column scan's columns, in its order.
    columns: Vec<usize>,
    /// The class mode whose T-norm statistics the scan reads.
    mode: ClassMode,
}

impl RowScorer<'_> {
    /// Rows of the dictionary.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The score of row `i` (`i < rows()`; a row past the end panics).
    #[inline]
    pub fn score_one(&self, i: usize) -> f32 {
        match (&self.kern, &self.specific) {
            (None, _) => 0.0,
            (Some(k), None) => k.score_one(i),
            (Some(k), Some(sk)) => specific_score(k, sk, i),
        }
    }

    /// The column scan that scores every row, when no sub-query ranking applies
    /// and the query knows a class (the fused candidates' pass reads it directly).
    pub fn column_scan(&self) -> Option<&ColumnScan<'_>> {
        match (&self.kern, &self.specific) {
            (Some(k), None) => Some(k),
            _ => None,
        }
    }

    /// The dictionary column of each of [`RowScorer::column_scan`]'s columns, in
    /// the scan's order.
    pub fn scan_columns(&self) -> &[usize] {
        &self.columns
    }

    /// The class mode of the scan's T-norm statistics.
    pub fn cohort_mode(&self) -> ClassMode {
        self.mode
    }

    /// The scores of rows `from..from + out.len()` into `out` (a row past the
    /// end panics); whole vector chunks where no sub-query ranking applies.
    pub fn score_into(&self, from: usize, out: &mut [f32]) {
        assert!(from + out.len() <= self.rows, "rows past the end");
        match (&self.kern, &self.specific) {
            (None, _) => out.fill(0.0),
            (Some(k), None) => crate::linalg::simd::score_into(k, from, out),
            (Some(k), Some(sk)) => specific_block(k, sk, from, out),
        }
    }
}

/// Rows per block of the sub-query ranking's scans.
const SPECIFIC_BLOCK: usize = 2048;

/// [`specific_score`] of rows `from..from + out.len()`, each name kernel
/// scanned a block at a time: the same operations in the same order per row
/// (the best name by `f32::max` over the list in order), so the same bits.
fn specific_block(
    base: &ColumnScan<'_>,
    sk: &(NameKernels<'_>, NameKernels<'_>),
    from: usize,
    out: &mut [f32],
) {
    let len = out.len();
    let mut tmp = vec![0.0f32; len.min(SPECIFIC_BLOCK)];
    let mut own = vec![0.0f32; len.min(SPECIFIC_BLOCK)];
    let mut rival = vec![0.0f32; len.min(SPECIFIC_BLOCK)];
    for (c, chunk) in out.chunks_mut(SPECIFIC_BLOCK).enumerate() {
        let s = from + c * SPECIFIC_BLOCK;
        let n = chunk.len();
        crate::linalg::simd::score_into(base, s, chunk);
        for (ks, best) in [(&sk.0, &mut own), (&sk.1, &mut rival)] {
            let best = &mut best[..n];
            best.fill(f32::NEG_INFINITY);
            for (k, scale) in ks {
                let t = &mut tmp[..n];
                crate::linalg::simd::score_into(k, s, t);
                for (b, &x) in best.iter_mut().zip(t.iter()) {
                    *b = b.max(x * scale);
                }
            }
        }
        for ((o, &r), &w) in chunk.iter_mut().zip(&rival[..n]).zip(&own[..n]) {
            let gap = r - w;
            *o -= SPECIFIC_WEIGHT * gap.max(0.0);
        }
    }
}
