//! Typo suggestions: the vocabulary words closest to an unknown word by
//! optimal-string-alignment distance (`strsim`), so a swapped pair of letters
//! (`wlak` -> `walk`) costs 1 like one wrong letter.

use super::vocabulary::Vocabulary;

/// The largest distance at which a unique closest word is applied: 1, or 2 for
/// words of seven letters or more; words shorter than three letters are never
/// corrected (too many words lie within one edit of them).
pub fn auto_limit(word: &str) -> usize {
    match word.chars().count() {
        0..=2 => 0,
        3..=6 => 1,
        _ => 2,
    }
}

/// The largest distance at which a word is still suggested.
fn suggest_limit(word: &str) -> usize {
    auto_limit(word).max(1) + 1
}

/// Vocabulary words within the suggestion distance of `word`, closest first
/// (ties by higher count, then alphabetically), at most `max`, with distances.
pub fn suggestions(word: &str, vocab: &Vocabulary, max: usize) -> Vec<(String, usize)> {
    if !word.is_ascii() || word.is_empty() {
        return Vec::new();
    }
    let limit = suggest_limit(word);
    let mut out: Vec<(String, usize, u32)> = vocab
        .iter()
        .filter(|(w, _)| w.is_ascii() && !w.bytes().all(|b| b.is_ascii_digit()))
        .filter_map(|(w, c)| {
            let d = strsim::osa_distance(word, w);
            (d <= limit && d > 0).then(|| (w.to_string(), d, c))
        })
        .collect();
    out.sort_by(|a, b| a.1.cmp(&b.1).then(b.2.cmp(&a.2)).then(a.0.cmp(&b.0)));
    out.truncate(max);
    out.into_iter().map(|(w, d, _)| (w, d)).collect()
}

/// The correction to apply, if the closest word is unique and close enough.
pub fn correction(word: &str, vocab: &Vocabulary) -> Option<String> {
    let s = suggestions(word, vocab, 2);
    let limit = auto_limit(word);
    match s.as_slice() {
        [(w, d)] if *d <= limit => Some(w.clone()),
        [(w, d), (_, d2)] if *d <= limit && d2 > d => Some(w.clone()),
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
}
