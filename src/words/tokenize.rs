//! Splitting a motion name into words.
//!
//! A basic-motion name reads `start posture -> end posture` (paper section 3.4). Words are
//! separated by anything that is not a letter or digit (spaces, `-`, `_`, `・`, ...), by
//! camelCase humps (`kickLFront` -> kick, L, Front; `HTTPServer` -> HTTP, Server) and by
//! letter/digit boundaries. Single-letter `L`/`R` become `left`/`right`; everything is
//! lower-cased. Runs of non-ASCII letters with no separator (Japanese) are cut by longest
//! match against a [`Vocabulary`] learned from training names.

use super::vocabulary::Vocabulary;
use serde::{Deserialize, Serialize};

/// Which side of the arrow a word sits on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum ArrowSide {
    /// Before `->`: the start posture.
    Start,
    /// After `->`: the end posture.
    End,
    /// The name has no arrow.
    Both,
}

impl ArrowSide {
    /// Stable byte code (serialisation).
    pub fn code(self) -> u8 {
        match self {
            ArrowSide::Start => 0,
            ArrowSide::End => 1,
            ArrowSide::Both => 2,
        }
    }
    /// Inverse of [`ArrowSide::code`].
    pub fn from_code(c: u8) -> Option<ArrowSide> {
        match c {
            0 => Some(ArrowSide::Start),
            1 => Some(ArrowSide::End),
            2 => Some(ArrowSide::Both),
            _ => None,
        }
    }
}

/// One word of a name, lower-case, with its side.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Word {
    /// Lower-case text.
    pub text: String,
    /// Start / End side of the arrow, or Both.
    pub side: ArrowSide,
}

/// Split at the first arrow (`->` or `→`); further arrows count as the end side.
fn split_sides(name: &str) -> Vec<(&str, ArrowSide)> {
    let mut cut = None;
    for (i, c) in name.char_indices() {
        if c == '→' {
            cut = Some((i, i + c.len_utf8()));
            break;
        }
        if c == '-' && name[i + 1..].starts_with('>') {
            cut = Some((i, i + 2));
            break;
        }
    }
    match cut {
        None => vec![(name, ArrowSide::Both)],
        Some((a, b)) => vec![(&name[..a], ArrowSide::Start), (&name[b..], ArrowSide::End)],
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Class {
    Lower,
    Upper,
    Digit,
    Other,
}

fn class_of(c: char) -> Class {
    if c.is_numeric() {
        Class::Digit
    } else if c.is_uppercase() {
        Class::Upper
    } else if c.is_lowercase() {
        Class::Lower
    } else {
        Class::Other
    }
}

/// Split one separator-free chunk at camelCase humps and digit boundaries.
fn split_camel(chunk: &str) -> Vec<&str> {
    let chars: Vec<(usize, char)> = chunk.char_indices().collect();
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..chars.len() {
        let (pos, c) = chars[i];
        let prev = class_of(chars[i - 1].1);
        let cur = class_of(c);
        let next = chars.get(i + 1).map(|&(_, c)| class_of(c));
        let digit_edge = (prev == Class::Digit) != (cur == Class::Digit);
        let hump = prev == Class::Lower && cur == Class::Upper;
        let acronym_end = prev == Class::Upper && cur == Class::Upper && next == Some(Class::Lower);
        if digit_edge || hump || acronym_end {
            out.push(&chunk[start..pos]);
            start = pos;
        }
    }
    if start < chunk.len() {
        out.push(&chunk[start..]);
    }
    out
}

/// Lower-case a piece; single-letter `L`/`R` become `left`/`right`.
pub(crate) fn normalise(piece: &str) -> String {
    match piece {
        "L" | "l" => "left".to_string(),
        "R" | "r" => "right".to_string(),
        _ => piece.to_lowercase(),
    }
}

/// Split a name into pieces (before vocabulary segmentation and lower-casing).
pub(crate) fn raw_pieces(name: &str) -> Vec<(String, ArrowSide)> {
    let mut out = Vec::new();
    for (part, side) in split_sides(name) {
        for chunk in part.split(|c: char| !c.is_alphanumeric()) {
            if chunk.is_empty() {
                continue;
            }
            for piece in split_camel(chunk) {
                out.push((piece.to_string(), side));
            }
        }
    }
    out
}

/// Split a name into words without a vocabulary (Japanese runs stay whole).
pub fn tokenize(name: &str) -> Vec<Word> {
    tokenize_with(name, None)
}

/// Split a name into words; with a `vocab`, runs of non-ASCII letters are cut by
/// longest match against it and inflected words become the known word of their stem.
pub fn tokenize_with(name: &str, vocab: Option<&Vocabulary>) -> Vec<Word> {
    let mut out = Vec::new();
    for (piece, side) in raw_pieces(name) {
        match vocab {
            Some(v) if !piece.is_ascii() => {
                for w in v.segment(&piece.to_lowercase()) {
                    out.push(Word { text: w, side });
                }
            }
            Some(v) => {
                let w = normalise(&piece);
                let text = v.canonical(&w).map(str::to_string).unwrap_or(w);
                out.push(Word { text, side });
            }
            None => out.push(Word {
                text: normalise(&piece),
                side,
            }),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texts(name: &str) -> Vec<String> {
        tokenize(name).into_iter().map(|w| w.text).collect()
    }

    #[test]
    fn camel_digits_and_sides() {
        assert_eq!(
            texts("kickLFront1Reps"),
            ["kick", "left", "front", "1", "reps"]
        );
        assert_eq!(texts("HTTPServer_x-y"), ["http", "server", "x", "y"]);
        let w = tokenize("attention -> chair sit");
        assert_eq!(w.len(), 3);
        assert_eq!(w[0].side, ArrowSide::Start);
        assert_eq!(
            w[2],
            Word {
                text: "sit".into(),
                side: ArrowSide::End
            }
        );
        let w = tokenize("立つ→椅子 座る");
        assert_eq!(w[0].side, ArrowSide::Start);
        assert_eq!(w[2].text, "座る");
        assert!(
            tokenize("walk R")
                .iter()
                .any(|w| w.text == "right" && w.side == ArrowSide::Both)
        );
        assert!(tokenize("").is_empty());
        assert!(tokenize("-> ->").is_empty());
        assert_eq!(texts("a->b->c"), ["a", "b", "c"]);
    }
}
