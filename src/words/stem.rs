//! English stemming (Snowball, via `rust-stemmers`), so `kicks`, `kicking` and
//! `kick` are one word in training names and queries alike.
//!
//! Only ASCII letters are stemmed: digits (`1`, `2`) and separator-free
//! non-ASCII runs (Japanese) are returned unchanged, since the English stemmer
//! would only damage them.

use rust_stemmers::{Algorithm, Stemmer};
use std::sync::OnceLock;

fn stemmer() -> &'static Stemmer {
    static S: OnceLock<Stemmer> = OnceLock::new();
    S.get_or_init(|| Stemmer::create(Algorithm::English))
}

/// The Snowball English stem of a lower-case word; other words unchanged.
pub fn stem(word: &str) -> String {
    if word.is_empty() || !word.bytes().all(|b| b.is_ascii_lowercase()) {
        return word.to_string();
    }
    stemmer().stem(word).into_owned()
}

#[cfg(test)]
mod tests {
    use super::stem;

    #[test]
    fn inflections_share_a_stem() {
        for (a, b) in [
            ("kicks", "kick"),
            ("walking", "walk"),
            ("runs", "run"),
            ("running", "run"),
            ("waving", "wave"),
            ("raised", "raise"),
            ("hands", "hand"),
            ("jumping", "jump"),
            ("jacks", "jack"),
        ] {
            assert_eq!(stem(a), stem(b), "{a} vs {b}");
        }
        assert_ne!(stem("walk"), stem("wave"));
        assert_eq!(stem("12"), "12");
        assert_eq!(stem("座る"), "座る");
        assert_eq!(stem(""), "");
    }
}
