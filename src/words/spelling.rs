//! Typo suggestions: the vocabulary words that an unknown word is plausibly a
//! mistyping of, by optimal-string-alignment distance (`strsim`), so a swapped
//! pair of letters (`wlak` -> `walk`) costs 1 like one wrong letter.
//!
//! # When is a word plausibly a typo of a vocabulary word?
//!
//! Most misspellings are one slip: one letter wrong, missing, added, or two
//! neighbours swapped (Damerau 1964 found over 80% of errors so); two slips
//! become likely only in longer words. And the first letter is seldom the wrong
//! one (under a tenth of misspellings in Pollock & Zamora's 1984 data, as
//! surveyed by Kukich 1992).
//! Against that, a short word lies within two edits of a large share of all
//! short words, real ones included: `jump` is two edits from `up`, `walk` from
//! `jack`, `down` from `bow`, and none of them is a typo. So a vocabulary word
//! `c` is a candidate for a typed word `w` of `n` letters only when all hold:
//!
//! - the distance is at most [`auto_limit`]`(w)`: 1 for 3-6 letters, 2 for seven
//!   or more, and words of one or two letters are never taken for typos (nearly
//!   every short word is one edit from them); the lengths then differ by at most
//!   that much, so `jump` (4) is never offered `up` (2);
//! - `w` and `c` start with the same letter, or their first two letters are
//!   swapped (`awlk` -> `walk`): `cup` is not a typo of `up`, `wall` may be one
//!   of `walk`;
//! - `w` is not itself a known English word: words of the built-in motion
//!   synonyms ([`super::related`], by stem) are real words of other meanings
//!   (`wade` is not a misspelt `wave`); they get words of the same meaning
//!   instead. English words outside that list cannot be told from typos here.
//!
//! A candidate is suggested; the closest one is applied when no vocabulary word
//! (of any first letter) is as close ([`correction`]), otherwise the query says
//! "did you mean ...?".
//!
//! Measured on the Bandai-Namco vocabulary (42 words of three letters or more):
//! of the 63,563 words of a US English word list (Debian's wamerican) that are not
//! in it, a looser rule (distance 2 for 3-6 letters, 3 for longer) corrects
//! 339 and suggests for 3,511; this one corrects 158 and suggests for 12 (321 and
//! 13 without the first-letter rule). Of its 12,083 single-edit non-word typos,
//! the looser rule corrects 12,034 and this one 10,102: 10,021 of the 10,058
//! that keep the first letter, and of the 2,025 that change it only swaps of the
//! first two letters, the price of the first-letter rule (real typists change
//! the first letter far less often than a uniform edit does).

use super::related::is_listed;
use super::vocabulary::Vocabulary;

/// The largest distance at which a vocabulary word counts as a typo of `word`:
/// 1 for words of three to six letters, 2 for seven or more; words shorter than
/// three letters are never corrected nor suggested (too many words lie within
/// one edit of them).
pub fn auto_limit(word: &str) -> usize {
    match word.chars().count() {
        0..=2 => 0,
        3..=6 => 1,
        _ => 2,
    }
}

/// `a` and `b` start with the same letter, or with the same two letters swapped.
fn same_start(a: &[u8], b: &[u8]) -> bool {
    match (a, b) {
        ([x, ..], [y, ..]) if x == y => true,
        ([x0, x1, ..], [y0, y1, ..]) => x0 == y1 && x1 == y0,
        _ => false,
    }
}

/// Is `candidate` (a vocabulary word) at distance `d` plausibly what `word` was a
/// typo of? The distance and first-letter rules of the module notes; the known
/// English word rule is applied by [`suggestions`].
pub fn is_plausible_typo(word: &str, candidate: &str, d: usize) -> bool {
    d > 0 && d <= auto_limit(word) && same_start(word.as_bytes(), candidate.as_bytes())
}

/// Vocabulary words within [`auto_limit`] of `word`, whatever their first letter,
/// closest first (ties by higher count, then alphabetically): (word, distance,
/// plausible typo target). Empty for a word that is never a typo.
fn within_reach(word: &str, vocab: &Vocabulary) -> Vec<(String, usize, bool)> {
    let limit = auto_limit(word);
    // A word longer than every vocabulary word by more than the limit is no
    // typo of any (and its distances would cost length x vocabulary steps).
    if !word.is_ascii() || limit == 0 || word.len() > vocab.max_chars() + limit || is_listed(word) {
        return Vec::new();
    }
    let mut out: Vec<(String, usize, u32, bool)> = vocab
        .iter()
        .filter(|(w, _)| w.is_ascii() && !w.bytes().all(|b| b.is_ascii_digit()))
        .filter_map(|(w, c)| {
            let d = strsim::osa_distance(word, w);
            (d > 0 && d <= limit).then(|| (w.to_string(), d, c, is_plausible_typo(word, w, d)))
        })
        .collect();
    out.sort_by(|a, b| a.1.cmp(&b.1).then(b.2.cmp(&a.2)).then(a.0.cmp(&b.0)));
    out.into_iter().map(|(w, d, _, p)| (w, d, p)).collect()
}

/// Vocabulary words that `word` is plausibly a typo of (module notes), closest
/// first (ties by higher count, then alphabetically), at most `max`, with
/// distances. None for a word of the built-in synonym list (a real word).
pub fn suggestions(word: &str, vocab: &Vocabulary, max: usize) -> Vec<(String, usize)> {
    within_reach(word, vocab)
        .into_iter()
        .filter(|c| c.2)
        .take(max)
        .map(|(w, d, _)| (w, d))
        .collect()
}

/// The correction to apply: the closest vocabulary word, when it is a plausible
/// typo target and no other vocabulary word is as close. Words failing only the
/// first-letter rule still count as equally close here, so they make a word
/// ambiguous (`kack` is as near `back` as `kick`: suggested, not corrected).
pub fn correction(word: &str, vocab: &Vocabulary) -> Option<String> {
    let near = within_reach(word, vocab);
    match near.as_slice() {
        [(w, _, true)] => Some(w.clone()),
        [(w, d, true), (_, d2, _), ..] if d2 > d => Some(w.clone()),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn swapped_letters_are_corrected_ambiguity_is_not() {
        let v = Vocabulary::learn(["walk", "wave", "run", "raise hand"]);
        assert_eq!(correction("wlak", &v).as_deref(), Some("walk"));
        assert_eq!(correction("rasie", &v).as_deref(), Some("raise"));
        // `wale` is one edit from both walk and wave: suggested, not applied.
        assert_eq!(correction("wale", &v), None);
        let s: Vec<String> = suggestions("wale", &v, 3)
            .into_iter()
            .map(|s| s.0)
            .collect();
        assert!(s.contains(&"walk".to_string()) && s.contains(&"wave".to_string()));
        assert_eq!(correction("xq", &v), None);
        assert!(suggestions("zzzzzz", &v, 3).is_empty());
    }

    fn words(s: Vec<(String, usize)>) -> Vec<String> {
        s.into_iter().map(|s| s.0).collect()
    }

    #[test]
    fn distance_must_be_small_for_the_length() {
        let v = Vocabulary::learn(["up", "bow", "walk", "jack", "run", "hop", "stretching"]);
        // Two edits in four letters is not a typo (jump/up, down/bow, walk/jack).
        assert!(suggestions("jump", &v, 3).is_empty());
        assert!(suggestions("down", &v, 3).is_empty());
        let v2 = Vocabulary::learn(["jack", "jump"]);
        assert!(suggestions("walk", &v2, 3).is_empty());
        // One or two letters: never.
        assert!(suggestions("hp", &v, 3).is_empty() && suggestions("u", &v, 3).is_empty());
        // Seven letters or more: two edits are a typo.
        assert_eq!(correction("strechng", &v).as_deref(), Some("stretching"));
        assert_eq!(correction("strecthing", &v).as_deref(), Some("stretching"));
        assert!(suggestions("strchng", &v, 3).is_empty(), "three edits");
    }

    #[test]
    fn first_letter_must_match_or_be_swapped() {
        let v = Vocabulary::learn(["up", "walk", "run"]);
        assert!(suggestions("cup", &v, 3).is_empty());
        assert_eq!(correction("upp", &v).as_deref(), Some("up"));
        assert_eq!(correction("awlk", &v).as_deref(), Some("walk"));
        assert!(suggestions("talk", &v, 3).is_empty());
        // A word as close but of another first letter still makes it ambiguous.
        let v = Vocabulary::learn(["back", "kick"]);
        assert_eq!(correction("kack", &v), None);
        assert_eq!(words(suggestions("kack", &v, 3)), ["kick"]);
        assert!(is_plausible_typo("wlak", "walk", 1));
        assert!(!is_plausible_typo("jump", "up", 2));
        assert!(!is_plausible_typo("walk", "walk", 0));
    }

    #[test]
    fn listed_english_words_are_not_typos() {
        // `wade` (walk.v.01) and `hop` are words of the built-in list.
        let v = Vocabulary::learn(["wave", "hip"]);
        assert!(words(suggestions("wade", &v, 3)).is_empty());
        assert_eq!(correction("hop", &v), None);
        assert_eq!(correction("wavr", &v).as_deref(), Some("wave"));
    }
}
