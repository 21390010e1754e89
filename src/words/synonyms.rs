//! User synonyms: `stroll = "walk"` maps a word (or phrase) a user types to words of
//! the training names. Only these substitute: what counts as the same motion is the
//! collection owner's call, so the file is theirs (`buyofu synonyms set FILE`). The
//! built-in motion synonyms ([`super::related`]) only offer words of the same
//! meaning for an unknown word; a user entry is applied first, so it overrides the
//! built-in list for its key and extends it with words the list lacks.
//!
//! Keys and values are split and lower-cased like names; a key matches a query word
//! by its stem, so `stroll` also covers `strolling`.

use super::stem::stem;
use super::tokenize::{normalise, raw_pieces};
use std::collections::BTreeMap;

/// Why a synonyms file was refused.
#[derive(Debug, thiserror::Error)]
pub enum SynonymError {
    /// Not TOML.
    #[error("synonyms file is not valid TOML: {0}")]
    Toml(#[from] toml::de::Error),
    /// A value that is not a string (or a table of strings, `[synonyms]`).
    #[error("synonym `{key}`: expected a string of words, like stroll = \"walk\"")]
    NotString {
        /// The key.
        key: String,
    },
    /// A key or value with no word in it.
    #[error("synonym `{key}`: the key and the value must each hold at least one word")]
    Empty {
        /// The key.
        key: String,
    },
}

/// A synonym table: phrase -> replacement words.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Synonyms {
    /// (key words, value words), keys sorted; each key's words are lower-case.
    entries: Vec<(Vec<String>, Vec<String>)>,
}

fn words_of(s: &str) -> Vec<String> {
    raw_pieces(s)
        .into_iter()
        .map(|(p, _)| normalise(&p))
        .collect()
}

impl Synonyms {
    /// Builds the table from (key, value) texts.
    pub fn from_pairs<'a>(
        pairs: impl IntoIterator<Item = (&'a str, &'a str)>,
    ) -> Result<Synonyms, SynonymError> {
        let mut map: BTreeMap<Vec<String>, Vec<String>> = BTreeMap::new();
        for (k, v) in pairs {
            let (kw, vw) = (words_of(k), words_of(v));
            if kw.is_empty() || vw.is_empty() {
                return Err(SynonymError::Empty { key: k.to_string() });
            }
            map.insert(kw, vw);
        }
        Ok(Synonyms {
            entries: map.into_iter().collect(),
        })
    }

    /// Parses a TOML file of `key = "words"` lines (optionally under `[synonyms]`).
    pub fn from_toml(text: &str) -> Result<Synonyms, SynonymError> {
        let table: toml::Table = text.parse()?;
        let table = match table.get("synonyms") {
            Some(toml::Value::Table(t)) if table.len() == 1 => t.clone(),
            _ => table,
        };
        let mut pairs = Vec::new();
        for (k, v) in &table {
            match v {
                toml::Value::String(s) => pairs.push((k.clone(), s.clone())),
                _ => return Err(SynonymError::NotString { key: k.clone() }),
            }
        }
        Self::from_pairs(pairs.iter().map(|(k, v)| (k.as_str(), v.as_str())))
    }

    /// The entries as (key, value) texts, words joined by spaces.
    pub fn pairs(&self) -> Vec<(String, String)> {
        self.entries
            .iter()
            .map(|(k, v)| (k.join(" "), v.join(" ")))
            .collect()
    }

    /// No entry.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The longest key matching `words` at its start (by stem): its length and value.
    pub fn match_at(&self, words: &[String]) -> Option<(usize, &[String])> {
        let mut best: Option<(usize, &[String])> = None;
        for (k, v) in &self.entries {
            let fits = k.len() <= words.len()
                && k.iter()
                    .zip(words)
                    .all(|(a, b)| a == b || stem(a) == stem(b));
            if fits && best.is_none_or(|(n, _)| k.len() > n) {
                best = Some((k.len(), v.as_slice()));
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_matches_by_stem() {
        let s = Synonyms::from_toml("stroll = \"walk\"\n\"star jump\" = \"jump jack\"\n").unwrap();
        assert_eq!(s.pairs().len(), 2);
        let q: Vec<String> = ["strolling", "fast"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(s.match_at(&q), Some((1, &["walk".to_string()][..])));
        let q: Vec<String> = ["star", "jumps"].iter().map(|s| s.to_string()).collect();
        assert_eq!(s.match_at(&q).map(|m| m.0), Some(2));
        assert!(s.match_at(&q[1..]).is_none());
        let t = Synonyms::from_toml("[synonyms]\nstroll = \"walk\"").unwrap();
        assert_eq!(t.pairs(), vec![("stroll".into(), "walk".into())]);
        assert!(matches!(
            Synonyms::from_toml("a = 1"),
            Err(SynonymError::NotString { .. })
        ));
        assert!(matches!(
            Synonyms::from_toml("a = \"--\""),
            Err(SynonymError::Empty { .. })
        ));
        assert!(Synonyms::from_toml("a = ").is_err());
    }
}
