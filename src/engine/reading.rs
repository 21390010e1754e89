//! What a person reads beside a word query's hits: a match strength that means
//! the same from one query to the next, and which stored names the query's
//! words matched.
//!
//! Eq 11 scores are comparable within one query only: their scale depends on
//! the query's classes, weights and normalisation (`kick` 272.96 next to
//! `jump jack` 4.1e6). A score is read here against the query's own labelled
//! motions instead: the *strength* of a row is
//! `100 × (s − s_other) / (s_named − s_other)`, clamped to 0..=100, where `s`
//! is the row's eq 11 score on the primary part (no rival penalty, no fusion,
//! no standardisation: the same quantity for labelled motions and candidates),
//! `s_named` the median of that score over the labelled motions named with
//! every query word, and `s_other` its median over the labelled motions that
//! are not. 100 reads "as much like the query as a typical motion named with
//! its words", 0 "no more than a typical motion named otherwise".

use crate::index::dictionary::Dictionary;
use crate::index::query::Weight;
use crate::rank::RowNames;
use crate::rank::names::holds_all;
use std::ops::Range;

/// The two reference scores of a query's strength.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrengthScale {
    /// Median score of the labelled motions named with every query word.
    pub named: f64,
    /// Median score of the other labelled motions.
    pub other: f64,
}

impl StrengthScale {
    /// The scale of `weight` (without rival names) over the labelled rows
    /// `manual` of `dict`; `None` when either group is empty or the medians do
    /// not separate (then no strength is shown).
    pub fn of(
        weight: &Weight,
        dict: &Dictionary,
        names: &RowNames,
        manual: &[Range<u32>],
        known: &[String],
    ) -> Option<StrengthScale> {
        if known.is_empty() || weight.classes.is_empty() {
            return None;
        }
        let (mut named, mut other) = (Vec::new(), Vec::new());
        for r in manual.iter().cloned().flatten() {
            match names.words(r) {
                Some(w) if holds_all(w, known) => named.push(r),
                Some(_) => other.push(r),
                None => {}
            }
        }
        if named.is_empty() || other.is_empty() {
            return None;
        }
        let median = |rows: &[u32]| -> Option<f64> {
            let mut s: Vec<f32> = weight.score_rows(dict, rows).ok()?;
            s.retain(|x| x.is_finite());
            if s.is_empty() {
                return None;
            }
            s.sort_by(f32::total_cmp);
            let m = s.len() / 2;
            Some(if s.len() % 2 == 1 {
                s[m] as f64
            } else {
                (s[m - 1] as f64 + s[m] as f64) / 2.0
            })
        };
        let scale = StrengthScale {
            named: median(&named)?,
            other: median(&other)?,
        };
        (scale.named > scale.other).then_some(scale)
    }

    /// The strength of a row whose score is `score`, 0 to 100.
    pub fn strength(&self, score: f64) -> f64 {
        if !score.is_finite() {
            return 0.0;
        }
        (100.0 * (score - self.other) / (self.named - self.other)).clamp(0.0, 100.0)
    }
}

/// One stored name a query's words matched.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MatchedName {
    /// The name as stored.
    pub name: String,
    /// Labelled motions with it.
    pub count: usize,
    /// The collections they are in.
    pub collections: Vec<String>,
}

/// At most `max` names (most motions first, then alphabetically) among
/// (name, collection) of the labelled motions whose normalised name holds
/// every word of `known`, and how many distinct names matched in all.
pub fn matched_names<'a>(
    named: impl IntoIterator<Item = (&'a str, &'a [String], &'a str)>,
    known: &[String],
    max: usize,
) -> (Vec<MatchedName>, usize) {
    let mut by: std::collections::BTreeMap<&str, (usize, Vec<String>)> = Default::default();
    if known.is_empty() {
        return (Vec::new(), 0);
    }
    for (name, words, collection) in named {
        if holds_all(words, known) {
            let e = by.entry(name).or_default();
            e.0 += 1;
            if !e.1.iter().any(|c| c == collection) {
                e.1.push(collection.to_string());
            }
        }
    }
    let total = by.len();
    let mut v: Vec<MatchedName> = by
        .into_iter()
        .map(|(name, (count, mut collections))| {
            collections.sort();
            MatchedName {
                name: name.to_string(),
                count,
                collections,
            }
        })
        .collect();
    v.sort_by(|a, b| b.count.cmp(&a.count).then(a.name.cmp(&b.name)));
    v.truncate(max);
    (v, total)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strength_reads_against_the_querys_own_motions() {
        let s = StrengthScale {
            named: 10.0,
            other: 2.0,
        };
        assert_eq!(s.strength(10.0), 100.0);
        assert_eq!(s.strength(2.0), 0.0);
        assert_eq!(s.strength(6.0), 50.0);
        assert_eq!(s.strength(99.0), 100.0);
        assert_eq!(s.strength(-5.0), 0.0);
        assert_eq!(s.strength(f64::NAN), 0.0);
    }

    #[test]
    fn matched_names_count_motions_per_stored_name() {
        let w = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let kick = w(&["kick", "normal"]);
        let front = w(&["front", "kick", "left", "reps"]);
        let walk = w(&["walk"]);
        let rows = vec![
            ("kick normal", &kick[..], "bandai"),
            ("kickLFront1Reps", &front[..], "hdm05"),
            ("kickLFront1Reps", &front[..], "hdm05"),
            ("walk", &walk[..], "bandai"),
        ];
        let (m, total) = matched_names(rows.clone(), &w(&["kick"]), 10);
        assert_eq!(total, 2);
        assert_eq!(m[0].name, "kickLFront1Reps");
        assert_eq!(
            (m[0].count, &m[0].collections[..]),
            (2, &["hdm05".to_string()][..])
        );
        assert_eq!(m[1].name, "kick normal");
        let (m, total) = matched_names(rows, &w(&["kick"]), 1);
        assert_eq!((m.len(), total), (1, 2));
    }
}
