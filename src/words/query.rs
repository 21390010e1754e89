//! What a user typed -> the words of the training names, and what was changed.
//!
//! In order: split and lower-case like names; user synonyms (longest phrase first);
//! two adjacent words whose concatenation is a known word are joined (`bye bye` ->
//! `byebye`); inflections become the known word of their stem (`kicks` -> `kick`);
//! an unknown word that is two known words run together is split (`jumpingjack`);
//! an unknown word of the built-in motion synonyms ([`super::related`]) is a real
//! word, not a typo: it stays unknown and is offered the known words closest in
//! meaning (`jump` -> related `hop`); any other unknown word with one clearly
//! closest plausible typo target is corrected (`wlak` -> `walk`), others get
//! suggestions ([`super::spelling`] says when a word is plausibly a typo). Every
//! change is reported, so a search never silently answers a different question.

use super::related::{is_listed, related_words};
use super::spelling::{correction, suggestions};
use super::synonyms::Synonyms;
use super::tokenize::{ArrowSide, Word, normalise, raw_pieces};
use super::vocabulary::Vocabulary;
use std::collections::BTreeMap;

/// Why a query word was changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Reason {
    /// A user synonym.
    Synonym,
    /// An inflection of a known word (same English stem).
    Inflection,
    /// Two words joined into one known word.
    Joined,
    /// One word split into known words.
    Split,
    /// A typo with one clearly closest known word.
    Typo,
}

/// One change made to the query.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Correction {
    /// What was typed (words joined by spaces).
    pub from: String,
    /// What was used instead.
    pub to: String,
    /// Why.
    pub reason: Reason,
}

/// A normalised query.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ParsedQuery {
    /// The words used, in query order.
    pub words: Vec<Word>,
    /// What was changed.
    pub corrections: Vec<Correction>,
    /// Unknown word -> known words it is plausibly a typo of (closest first), when
    /// no single one was clearly meant. Typos only: a real word (one of the
    /// built-in motion synonyms) never gets suggestions, it gets [`Self::related`].
    pub suggestions: BTreeMap<String, Vec<String>>,
    /// Unknown word -> known words of the same meaning by the built-in motion
    /// synonyms (WordNet 3.0 groups), best first, at most
    /// [`super::related::MAX_RELATED`] (order: [`super::Groups::related`]). Only
    /// offered: the word is not replaced, so it still matches no motion. A word
    /// that the user's synonyms file has a key for is replaced before this, so it
    /// never appears here (a user entry overrides the built-in list). Empty lists
    /// are not stored.
    pub related: BTreeMap<String, Vec<String>>,
}

/// Normalises `text` against a training vocabulary and user synonyms.
pub fn parse_query(text: &str, vocab: &Vocabulary, synonyms: &Synonyms) -> ParsedQuery {
    let mut out = ParsedQuery::default();
    // Pieces, lower-cased; separator-free non-ASCII runs cut by longest match.
    let mut pieces: Vec<(String, ArrowSide)> = Vec::new();
    for (p, side) in raw_pieces(text) {
        if p.is_ascii() {
            pieces.push((normalise(&p), side));
        } else {
            for w in vocab.segment(&p.to_lowercase()) {
                pieces.push((w, side));
            }
        }
    }
    // Synonyms, longest key first at each position.
    if !synonyms.is_empty() {
        let words: Vec<String> = pieces.iter().map(|p| p.0.clone()).collect();
        let mut next = Vec::new();
        let mut i = 0;
        while i < pieces.len() {
            match synonyms.match_at(&words[i..]) {
                Some((n, value)) => {
                    out.corrections.push(Correction {
                        from: words[i..i + n].join(" "),
                        to: value.join(" "),
                        reason: Reason::Synonym,
                    });
                    for v in value {
                        next.push((v.clone(), pieces[i].1));
                    }
                    i += n;
                }
                None => {
                    next.push(pieces[i].clone());
                    i += 1;
                }
            }
        }
        pieces = next;
    }
    let mut i = 0;
    while i < pieces.len() {
        let (w, side) = (&pieces[i].0, pieces[i].1);
        let mut push = |text: &str| {
            out.words.push(Word {
                text: text.to_string(),
                side,
            })
        };
        if let Some((nw, _)) = pieces.get(i + 1).filter(|n| n.1 == side && w.is_ascii())
            && let Some(k) = vocab.canonical(&format!("{w}{nw}"))
        {
            out.corrections.push(Correction {
                from: format!("{w} {nw}"),
                to: k.to_string(),
                reason: Reason::Joined,
            });
            push(k);
            i += 2;
            continue;
        }
        i += 1;
        if let Some(k) = vocab.canonical(w) {
            if k != w {
                out.corrections.push(Correction {
                    from: w.clone(),
                    to: k.to_string(),
                    reason: Reason::Inflection,
                });
            }
            push(k);
            continue;
        }
        if !w.is_ascii() || w.bytes().all(|b| b.is_ascii_digit()) {
            push(w);
            continue;
        }
        if let Some((a, b)) = split_known(w, vocab) {
            out.corrections.push(Correction {
                from: w.clone(),
                to: format!("{a} {b}"),
                reason: Reason::Split,
            });
            push(&a);
            push(&b);
            continue;
        }
        if is_listed(w) {
            let r = related_words(w, vocab);
            if !r.is_empty() {
                out.related.insert(w.clone(), r);
            }
            push(w);
            continue;
        }
        if let Some(k) = correction(w, vocab) {
            out.corrections.push(Correction {
                from: w.clone(),
                to: k.clone(),
                reason: Reason::Typo,
            });
            push(&k);
            continue;
        }
        let s: Vec<String> = suggestions(w, vocab, 3).into_iter().map(|s| s.0).collect();
        if !s.is_empty() {
            out.suggestions.insert(w.clone(), s);
        }
        push(w);
    }
    out
}

/// `w` as two known words (each at least two letters), the longest first part winning.
fn split_known(w: &str, vocab: &Vocabulary) -> Option<(String, String)> {
    let n = w.len();
    // Two known words are at most twice the longest one (each cut hashes
    // both halves: a 100,000-letter word would cost 10^10 steps).
    if n > 2 * vocab.max_chars() {
        return None;
    }
    (2..n.saturating_sub(1)).rev().find_map(|cut| {
        let a = vocab.canonical(&w[..cut])?;
        let b = vocab.canonical(&w[cut..])?;
        Some((a.to_string(), b.to_string()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texts(q: &ParsedQuery) -> Vec<&str> {
        q.words.iter().map(|w| w.text.as_str()).collect()
    }

    fn vocab() -> Vocabulary {
        Vocabulary::learn([
            "walk normal",
            "walk-turn-left active",
            "kick right",
            "bye",
            "byebye",
            "jump jack",
            "raise-up-both-hands",
            "raise-up-left-hand",
            "raise-up-right-hand",
        ])
    }

    #[test]
    fn inflections_compounds_typos() {
        let v = vocab();
        let none = Synonyms::default();
        let q = parse_query("Kicks", &v, &none);
        assert_eq!(texts(&q), ["kick"]);
        assert_eq!(q.corrections[0].reason, Reason::Inflection);
        assert_eq!(
            texts(&parse_query("raised hands", &v, &none)),
            ["raise", "hand"]
        );
        assert_eq!(texts(&parse_query("walking", &v, &none)), ["walk"]);
        assert_eq!(
            texts(&parse_query("jumping jacks", &v, &none)),
            ["jump", "jack"]
        );
        let q = parse_query("bye bye", &v, &none);
        assert_eq!(texts(&q), ["byebye"]);
        assert_eq!(q.corrections[0].reason, Reason::Joined);
        assert_eq!(texts(&parse_query("bye", &v, &none)), ["bye"]);
        let q = parse_query("wlak", &v, &none);
        assert_eq!(texts(&q), ["walk"]);
        assert_eq!(q.corrections[0].reason, Reason::Typo);
        let q = parse_query("jumpjack", &v, &none);
        assert_eq!(texts(&q), ["jump", "jack"]);
        let q = parse_query("qqqq", &v, &none);
        assert_eq!(texts(&q), ["qqqq"]);
        assert!(q.corrections.is_empty() && q.suggestions.is_empty());
        assert!(parse_query("", &v, &none).words.is_empty());
    }

    #[test]
    fn synonyms_apply_first() {
        let v = vocab();
        let s = Synonyms::from_toml("stroll = \"walk\"").unwrap();
        let q = parse_query("strolling left", &v, &s);
        assert_eq!(texts(&q), ["walk", "left"]);
        assert_eq!(q.corrections[0].reason, Reason::Synonym);
    }
}
