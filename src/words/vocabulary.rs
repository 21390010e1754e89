//! Vocabulary learned from training names, used to cut separator-free (Japanese) names
//! and to fold inflections: words sharing an English stem (`hand`, `hands`) are one
//! word, spelled as its most frequent form in the training names.

use super::stem::stem;
use super::tokenize::{normalise, raw_pieces};
use std::collections::{BTreeMap, HashMap, HashSet};

/// Known words with their counts in the training names.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Vocabulary {
    counts: BTreeMap<String, u32>,
    set: HashSet<String>,
    max_chars: usize,
    /// Stem -> the known word spelling it (the most frequent when several do).
    stems: HashMap<String, String>,
}

impl Vocabulary {
    /// An empty vocabulary.
    pub fn new() -> Self {
        Self::default()
    }

    /// Learn from training names: every separated piece (lower-case) becomes a word; then
    /// a non-ASCII word that is fully covered by other known words (e.g. `椅子座る` when
    /// `椅子` and `座る` are known) is dropped, so that longest match splits it.
    pub fn learn<'a>(names: impl IntoIterator<Item = &'a str>) -> Self {
        let mut v = Self::new();
        for name in names {
            for (p, _) in raw_pieces(name) {
                v.insert_count(&normalise(&p), 1);
            }
        }
        let compounds: Vec<String> = v
            .counts
            .keys()
            .filter(|w| !w.is_ascii() && w.chars().count() > 1 && v.is_compound(w))
            .cloned()
            .collect();
        for w in compounds {
            v.counts.remove(&w);
            v.set.remove(&w);
        }
        // Fold words sharing a stem into their most frequent spelling (ties: the
        // shorter, then the first alphabetically).
        let mut groups: BTreeMap<String, Vec<(String, u32)>> = BTreeMap::new();
        for (w, &c) in &v.counts {
            groups.entry(stem(w)).or_default().push((w.clone(), c));
        }
        for (_, mut g) in groups {
            if g.len() < 2 {
                continue;
            }
            g.sort_by(|a, b| {
                b.1.cmp(&a.1)
                    .then(a.0.len().cmp(&b.0.len()))
                    .then(a.0.cmp(&b.0))
            });
            let total: u32 = g.iter().map(|x| x.1).sum();
            for (w, _) in &g[1..] {
                v.counts.remove(w);
                v.set.remove(w);
            }
            v.counts.insert(g[0].0.clone(), total);
        }
        v.max_chars = v.set.iter().map(|w| w.chars().count()).max().unwrap_or(0);
        v.rebuild_stems();
        v
    }

    fn rebuild_stems(&mut self) {
        let mut best: HashMap<String, (String, u32)> = HashMap::new();
        for (w, &c) in &self.counts {
            let e = best.entry(stem(w)).or_insert_with(|| (w.clone(), c));
            if c > e.1 {
                *e = (w.clone(), c);
            }
        }
        self.stems = best.into_iter().map(|(s, (w, _))| (s, w)).collect();
    }

    /// The known word `w` (lower-case) stands for: itself when known, else the known
    /// word with the same stem (`kicks` -> `kick`), else none.
    pub fn canonical(&self, w: &str) -> Option<&str> {
        if let Some(k) = self.set.get(w) {
            return Some(k.as_str());
        }
        self.stems.get(&stem(w)).map(|s| s.as_str())
    }

    fn insert_count(&mut self, w: &str, c: u32) {
        if w.is_empty() {
            return;
        }
        *self.counts.entry(w.to_string()).or_insert(0) += c;
        if self.set.insert(w.to_string()) {
            self.max_chars = self.max_chars.max(w.chars().count());
        }
    }

    /// Add a word (e.g. from a user dictionary) with count 0 if new.
    pub fn insert(&mut self, w: &str) {
        let w = w.to_lowercase();
        self.insert_count(&w, 0);
        self.stems.entry(stem(&w)).or_insert(w);
    }

    /// Is `w` (lower-case) known?
    pub fn contains(&self, w: &str) -> bool {
        self.set.contains(w)
    }

    /// Number of words.
    pub fn len(&self) -> usize {
        self.counts.len()
    }

    /// Letters of the longest word.
    pub fn max_chars(&self) -> usize {
        self.max_chars
    }

    /// No word known.
    pub fn is_empty(&self) -> bool {
        self.counts.is_empty()
    }

    /// Words and counts, sorted.
    pub fn iter(&self) -> impl Iterator<Item = (&str, u32)> {
        self.counts.iter().map(|(w, &c)| (w.as_str(), c))
    }

    /// Rebuild from (word, count) pairs (deserialisation).
    pub fn from_counts(items: impl IntoIterator<Item = (String, u32)>) -> Self {
        let mut v = Self::new();
        for (w, c) in items {
            v.insert_count(&w, c);
        }
        v.rebuild_stems();
        v
    }

    /// Greedy longest-match cover; `exclude` is skipped as a match. Returns the pieces and
    /// whether every piece is a known word.
    fn cover(&self, s: &str, exclude: Option<&str>) -> (Vec<String>, bool) {
        let chars: Vec<(usize, char)> = s.char_indices().collect();
        let n = chars.len();
        let byte = |i: usize| if i < n { chars[i].0 } else { s.len() };
        let mut out = Vec::new();
        let mut unknown_start: Option<usize> = None;
        let mut all_known = true;
        let mut i = 0;
        while i < n {
            let mut hit = None;
            let longest = self.max_chars.min(n - i);
            for len in (1..=longest).rev() {
                let cand = &s[byte(i)..byte(i + len)];
                if Some(cand) != exclude && self.set.contains(cand) {
                    hit = Some(len);
                    break;
                }
            }
            match hit {
                Some(len) => {
                    if let Some(u) = unknown_start.take() {
                        out.push(s[byte(u)..byte(i)].to_string());
                    }
                    out.push(s[byte(i)..byte(i + len)].to_string());
                    i += len;
                }
                None => {
                    all_known = false;
                    unknown_start.get_or_insert(i);
                    i += 1;
                }
            }
        }
        if let Some(u) = unknown_start {
            out.push(s[byte(u)..].to_string());
        }
        (out, all_known)
    }

    fn is_compound(&self, w: &str) -> bool {
        let (pieces, known) = self.cover(w, Some(w));
        known && pieces.len() > 1
    }

    /// Cut a separator-free run by greedy longest match; characters matching no word are
    /// kept together as one unknown word.
    pub fn segment(&self, s: &str) -> Vec<String> {
        self.cover(s, None).0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::words::tokenize::tokenize_with;

    #[test]
    fn learns_and_splits_japanese() {
        let v = Vocabulary::learn(["椅子 座る", "立つ", "椅子座る", "立つ→歩く"]);
        assert!(v.contains("椅子") && v.contains("座る") && !v.contains("椅子座る"));
        let w: Vec<String> = tokenize_with("立つ→椅子座る", Some(&v))
            .into_iter()
            .map(|w| w.text)
            .collect();
        assert_eq!(w, ["立つ", "椅子", "座る"]);
        assert_eq!(v.segment("未知椅子"), ["未知", "椅子"]);
    }

    #[test]
    fn inflections_fold_into_the_most_frequent_spelling() {
        let v = Vocabulary::learn(["raise left hand", "raise right hand", "raise both hands"]);
        assert!(v.contains("hand") && !v.contains("hands"));
        assert_eq!(v.iter().find(|w| w.0 == "hand").map(|w| w.1), Some(3));
        assert_eq!(v.canonical("hands"), Some("hand"));
        assert_eq!(v.canonical("raised"), Some("raise"));
        assert_eq!(v.canonical("kick"), None);
        let back = Vocabulary::from_counts(v.iter().map(|(w, c)| (w.to_string(), c)));
        assert_eq!(back.canonical("raising"), Some("raise"));
    }
}
