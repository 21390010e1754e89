//! Words of the same meaning: a built-in list of motion synonyms (groups selected
//! from WordNet 3.0 synsets, `motion_synonyms.txt`, compiled into the binary) that
//! answers "which vocabulary words are closest in meaning to this unknown word?".
//!
//! The related words are only **offered**, never substituted: an unknown word stays
//! unknown, so a search for it alone finds nothing and says so, listing the words
//! it could have meant ("no motion is named `jump`; closest in meaning: hop"). A
//! WordNet synset holds words of one sense, but a word typed alone has several
//! (`spring` the season, `lie` the untruth), and a group joins a motion with its
//! more specific kinds (`jog` is a kind of `run`, not the same motion), so
//! answering a different question silently would be wrong more often than the
//! one word it saves typing. Substitution is the collection owner's call: the
//! user's synonyms file ([`super::Synonyms`]) is applied first and replaces a word,
//! so it overrides this list for its keys and extends it with words of its own.
//!
//! The list's words are also known English words: a word in it is never taken for
//! a typo of another word ([`super::spelling`]).

use super::stem::stem;
use super::vocabulary::Vocabulary;
use std::collections::HashMap;
use std::sync::OnceLock;

/// The built-in list's text (WordNet 3.0 licence and attribution in its header).
pub const MOTION_SYNONYMS: &str = include_str!("motion_synonyms.txt");

/// The most related words offered for one unknown word.
pub const MAX_RELATED: usize = 5;

/// Why a synonym list was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GroupsError {
    /// A word that is not lower-case ASCII letters.
    #[error("line {line}: `{word}` is not a lower-case word (letters a-z only)")]
    BadWord {
        /// 1-based line number.
        line: usize,
        /// The word.
        word: String,
    },
    /// A line with fewer than two distinct words.
    #[error("line {line}: a group needs at least two different words")]
    TooSmall {
        /// 1-based line number.
        line: usize,
    },
    /// A word twice on one line.
    #[error("line {line}: `{word}` appears twice")]
    Repeated {
        /// 1-based line number.
        line: usize,
        /// The word.
        word: String,
    },
}

/// Groups of words of one meaning, each in its line order (the head word first).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Groups {
    groups: Vec<Vec<String>>,
    /// Stem of a member -> the groups holding it, in file order.
    by_stem: HashMap<String, Vec<usize>>,
}

impl Groups {
    /// Parses one group a line: words separated by white space, `#` to the end of
    /// a line is a comment, blank lines are skipped.
    pub fn parse(text: &str) -> Result<Groups, GroupsError> {
        let mut out = Groups::default();
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            let body = raw.split('#').next().unwrap_or("");
            let mut group: Vec<String> = Vec::new();
            for w in body.split_whitespace() {
                if !w.bytes().all(|b| b.is_ascii_lowercase()) {
                    return Err(GroupsError::BadWord {
                        line,
                        word: w.to_string(),
                    });
                }
                if group.iter().any(|g| g == w) {
                    return Err(GroupsError::Repeated {
                        line,
                        word: w.to_string(),
                    });
                }
                group.push(w.to_string());
            }
            match group.len() {
                0 => continue,
                1 => return Err(GroupsError::TooSmall { line }),
                _ => {}
            }
            let g = out.groups.len();
            for w in &group {
                let at = out.by_stem.entry(stem(w)).or_default();
                if at.last() != Some(&g) {
                    at.push(g);
                }
            }
            out.groups.push(group);
        }
        Ok(out)
    }

    /// The built-in list (`motion_synonyms.txt`), parsed once.
    pub fn builtin() -> &'static Groups {
        static G: OnceLock<Groups> = OnceLock::new();
        G.get_or_init(|| Groups::parse(MOTION_SYNONYMS).expect("motion_synonyms.txt parses"))
    }

    /// The groups, each in line order.
    pub fn groups(&self) -> &[Vec<String>] {
        &self.groups
    }

    /// Number of groups.
    pub fn len(&self) -> usize {
        self.groups.len()
    }

    /// No group.
    pub fn is_empty(&self) -> bool {
        self.groups.is_empty()
    }

    /// Is `word` (lower-case) in some group, by stem (`jumping` counts as `jump`)?
    pub fn contains(&self, word: &str) -> bool {
        self.by_stem.contains_key(&stem(word))
    }

    /// Vocabulary words sharing a group with `word` (matched by stem), best first,
    /// at most `max`.
    ///
    /// Order: the groups holding the word from the smallest to the largest (a
    /// smaller group is a narrower meaning: `crouch` is in {squat, crouch, ...}
    /// before {sit, perch, ..., squat, crouch, ...}), ties in file order; within a
    /// group, line order, which puts the synset's own words before its troponyms'
    /// (`jog` -> run, ..., dash). A member counts when the vocabulary knows it or a
    /// word of its stem ([`Vocabulary::canonical`]); each vocabulary word is listed
    /// once, and never the word itself.
    pub fn related(&self, word: &str, vocab: &Vocabulary, max: usize) -> Vec<String> {
        let key = stem(word);
        let Some(at) = self.by_stem.get(&key) else {
            return Vec::new();
        };
        let mut at = at.clone();
        at.sort_by_key(|&g| (self.groups[g].len(), g));
        let mut out: Vec<String> = Vec::new();
        for g in at {
            for m in &self.groups[g] {
                if out.len() >= max {
                    return out;
                }
                if m == word || stem(m) == key {
                    continue;
                }
                if let Some(k) = vocab.canonical(m)
                    && k != word
                    && !out.iter().any(|o| o == k)
                {
                    out.push(k.to_string());
                }
            }
        }
        out
    }
}

/// Is `word` (lower-case) a word of the built-in list, i.e. a known English word?
pub fn is_listed(word: &str) -> bool {
    Groups::builtin().contains(word)
}

/// The vocabulary words closest in meaning to `word` by the built-in list, best
/// first, at most [`MAX_RELATED`] ([`Groups::related`]).
pub fn related_words(word: &str, vocab: &Vocabulary) -> Vec<String> {
    Groups::builtin().related(word, vocab, MAX_RELATED)
}

/// The terminal phrase for an unknown query word: that no motion is named with it,
/// then the words closest in meaning, then typo suggestions, e.g. "no motion is
/// named `jump`; closest in meaning: hop, leap" or "no motion is named `wale`; did
/// you mean walk, wave?".
pub fn describe_unknown(word: &str, related: &[String], suggestions: &[String]) -> String {
    let mut s = format!("no motion is named `{word}`");
    if !related.is_empty() {
        s.push_str("; closest in meaning: ");
        s.push_str(&related.join(", "));
    }
    if !suggestions.is_empty() {
        s.push_str("; did you mean ");
        s.push_str(&suggestions.join(", "));
        s.push('?');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn parser_reads_groups_and_refuses_bad_lines() {
        let g = Groups::parse("# head\n\njump leap hop  # jump.v.01\nrun jog\n").unwrap();
        assert_eq!(g.len(), 2);
        assert_eq!(g.groups()[0], strings(&["jump", "leap", "hop"]));
        assert!(g.contains("jumping") && g.contains("jog") && !g.contains("walk"));
        assert_eq!(
            Groups::parse("a b\nJump leap"),
            Err(GroupsError::BadWord {
                line: 2,
                word: "Jump".into()
            })
        );
        assert_eq!(
            Groups::parse("sit_down sit"),
            Err(GroupsError::BadWord {
                line: 1,
                word: "sit_down".into()
            })
        );
        assert_eq!(
            Groups::parse("x y\n\nlonely # one word"),
            Err(GroupsError::TooSmall { line: 3 })
        );
        assert_eq!(
            Groups::parse("hop hop"),
            Err(GroupsError::Repeated {
                line: 1,
                word: "hop".into()
            })
        );
        assert!(Groups::parse("").unwrap().is_empty());
    }

    #[test]
    fn builtin_list_is_wordnet_motion_groups_with_licence() {
        let g = Groups::builtin();
        assert!((40..=80).contains(&g.len()), "{} groups", g.len());
        assert!(MOTION_SYNONYMS.contains("WordNet 3.0 Copyright 2006 by Princeton University"));
        assert!(MOTION_SYNONYMS.contains("Permission to use, copy, modify and distribute"));
        assert!(MOTION_SYNONYMS.contains("PROVIDED \"AS IS\""));
        // Every group line names the synsets it was taken from.
        for line in MOTION_SYNONYMS.lines().filter(|l| !l.starts_with('#')) {
            if !line.trim().is_empty() {
                assert!(line.contains("# ") && line.contains('.'), "{line}");
            }
        }
        for w in [
            "jump", "hop", "leap", "run", "jog", "sprint", "dash", "walk", "stroll", "crouch",
            "squat", "hit", "strike", "punch", "kick", "wave", "bow", "raise", "lift", "turn",
            "rotate", "spin", "sit", "stand", "throw", "toss", "catch", "clap", "sneak",
        ] {
            assert!(g.contains(w), "{w}");
        }
        // Left out by the sense-frequency rule or by hand.
        for w in ["shoot", "set", "motion", "qqqq"] {
            assert!(!g.contains(w), "{w}");
        }
    }

    #[test]
    fn related_words_are_vocabulary_words_best_first() {
        let g = Groups::parse(
            "sit seat perch squat crouch\nsquat crouch hunker\nrun trot jog sprint dash\n",
        )
        .unwrap();
        let v = Vocabulary::learn(["run fast", "dash", "sit", "hunker down", "squat"]);
        assert_eq!(g.related("jog", &v, 5), strings(&["run", "dash"]));
        assert_eq!(g.related("jogging", &v, 5), strings(&["run", "dash"]));
        assert_eq!(g.related("jog", &v, 1), strings(&["run"]));
        // The smaller group first: squat, hunker before sit.
        assert_eq!(
            g.related("crouch", &v, 5),
            strings(&["squat", "hunker", "sit"])
        );
        assert!(g.related("walk", &v, 5).is_empty());
        // Members are matched to the vocabulary by stem (`sprints` -> sprint).
        let v = Vocabulary::learn(["sprints", "jogs"]);
        assert_eq!(g.related("run", &v, 5), strings(&["jogs", "sprints"]));
    }

    #[test]
    fn describe_unknown_phrases() {
        assert_eq!(
            describe_unknown("jump", &strings(&["hop", "leap"]), &[]),
            "no motion is named `jump`; closest in meaning: hop, leap"
        );
        assert_eq!(
            describe_unknown("wale", &[], &strings(&["walk", "wave"])),
            "no motion is named `wale`; did you mean walk, wave?"
        );
        assert_eq!(
            describe_unknown("qqqq", &[], &[]),
            "no motion is named `qqqq`"
        );
    }
}
