//! Classes: single words, word pairs and direction-aware word pairs (paper section 3.4).
//!
//! Pairs disambiguate homographs: every 2-combination of a name's distinct words is a
//! class. Pairs are ordered lexicographically so `(chair, sit)` and `(sit, chair)` are one
//! class. A one-word name yields no pair, so single-word classes are always kept as well.

use super::tokenize::{ArrowSide, Word};
use serde::{Deserialize, Serialize};

/// A word with its side (used by direction-aware pairs).
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Term {
    /// Lower-case word.
    pub word: String,
    /// ArrowSide of the arrow.
    pub side: ArrowSide,
}

/// One class of the identification dictionary.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ClassKey {
    /// A single word.
    Word(String),
    /// An unordered pair of distinct words, stored with `.0 < .1`.
    Pair(String, String),
    /// A pair of (word, side) terms, stored with `.0 < .1`.
    DirectedPair(Term, Term),
}

/// Which kind of classes a query (or T-norm cohort) uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ClassMode {
    /// Single words (no pairs).
    Words,
    /// Word pairs (the paper).
    Pairs,
    /// Pairs keyed by (word, side).
    DirectedPairs,
}

impl ClassMode {
    /// Stable byte code (serialisation).
    pub fn code(self) -> u8 {
        match self {
            ClassMode::Words => 0,
            ClassMode::Pairs => 1,
            ClassMode::DirectedPairs => 2,
        }
    }
    /// Inverse of [`ClassMode::code`].
    pub fn from_code(c: u8) -> Option<Self> {
        match c {
            0 => Some(ClassMode::Words),
            1 => Some(ClassMode::Pairs),
            2 => Some(ClassMode::DirectedPairs),
            _ => None,
        }
    }
}

impl ClassKey {
    /// The mode this class belongs to.
    pub fn mode(&self) -> ClassMode {
        match self {
            ClassKey::Word(_) => ClassMode::Words,
            ClassKey::Pair(..) => ClassMode::Pairs,
            ClassKey::DirectedPair(..) => ClassMode::DirectedPairs,
        }
    }
}

impl std::fmt::Display for ClassKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let side = |s: ArrowSide| match s {
            ArrowSide::Start => "<",
            ArrowSide::End => ">",
            ArrowSide::Both => "",
        };
        match self {
            ClassKey::Word(w) => write!(f, "{w}"),
            ClassKey::Pair(a, b) => write!(f, "{a}+{b}"),
            ClassKey::DirectedPair(a, b) => {
                write!(f, "{}{}+{}{}", a.word, side(a.side), b.word, side(b.side))
            }
        }
    }
}

/// Distinct words of a name, sorted.
pub fn distinct_words(words: &[Word]) -> Vec<String> {
    let mut v: Vec<String> = words.iter().map(|w| w.text.clone()).collect();
    v.sort();
    v.dedup();
    v
}

/// Distinct (word, side) terms of a name, sorted.
pub fn distinct_terms(words: &[Word]) -> Vec<Term> {
    let mut v: Vec<Term> = words
        .iter()
        .map(|w| Term {
            word: w.text.clone(),
            side: w.side,
        })
        .collect();
    v.sort();
    v.dedup();
    v
}

/// All 2-combinations of the sorted distinct words.
pub fn word_pairs(distinct: &[String]) -> Vec<ClassKey> {
    let mut out = Vec::new();
    for i in 0..distinct.len() {
        for j in i + 1..distinct.len() {
            out.push(ClassKey::Pair(distinct[i].clone(), distinct[j].clone()));
        }
    }
    out
}

/// All 2-combinations of the sorted distinct terms.
pub fn term_pairs(distinct: &[Term]) -> Vec<ClassKey> {
    let mut out = Vec::new();
    for i in 0..distinct.len() {
        for j in i + 1..distinct.len() {
            out.push(ClassKey::DirectedPair(
                distinct[i].clone(),
                distinct[j].clone(),
            ));
        }
    }
    out
}

/// Classes of one name in `mode`, with no fallback (a one-word name gives no pair).
pub fn classes_of(words: &[Word], mode: ClassMode) -> Vec<ClassKey> {
    match mode {
        ClassMode::Words => distinct_words(words)
            .into_iter()
            .map(ClassKey::Word)
            .collect(),
        ClassMode::Pairs => word_pairs(&distinct_words(words)),
        ClassMode::DirectedPairs => term_pairs(&distinct_terms(words)),
    }
}

/// Classes of a query in `mode`: as [`classes_of`], but a query with a single distinct
/// word (or term) falls back to that word's single-word class.
pub fn query_classes(words: &[Word], mode: ClassMode) -> Vec<ClassKey> {
    let c = classes_of(words, mode);
    if c.is_empty() {
        distinct_words(words)
            .into_iter()
            .map(ClassKey::Word)
            .collect()
    } else {
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::words::tokenize;

    #[test]
    fn pairs_are_canonical() {
        let w = tokenize("sit chair -> sit");
        let p = classes_of(&w, ClassMode::Pairs);
        assert_eq!(p, vec![ClassKey::Pair("chair".into(), "sit".into())]);
        let d = classes_of(&w, ClassMode::DirectedPairs);
        assert_eq!(d.len(), 3);
        assert_eq!(
            query_classes(&tokenize("walk"), ClassMode::Pairs),
            vec![ClassKey::Word("walk".into())]
        );
        assert!(classes_of(&tokenize("walk"), ClassMode::Pairs).is_empty());
    }
}
