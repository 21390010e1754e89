//! Names from file names (`import --names-from-files PATTERN`): many archives
//! encode the motion in the file name (`dataset-2_run_normal_003.bvh`), so a
//! pattern over the file stem names each take's whole-take motion.
//!
//! Syntax: literal text and `{field}` placeholders, matched against the whole
//! file stem (the name without folder and extension). `{_}` matches and
//! discards; any other `{word}` (letters, digits, `-`) is kept. The name is
//! the kept fields in pattern order, joined by single spaces:
//! `{_}_{content}_{style}_{_}` names `dataset-2_run_normal_003` `run normal`.
//! Each field matches one or more characters; two fields need literal text
//! between them; `{` and `}` are only for fields.

/// One piece of a pattern.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Piece {
    /// Text that must be there as it is.
    Literal(String),
    /// A field: kept (`true`) or discarded (`{_}`).
    Field(bool),
}

/// A parsed `--names-from-files` pattern.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NamePattern {
    text: String,
    pieces: Vec<Piece>,
}

impl NamePattern {
    /// Parses a pattern; the error says what is wrong with it.
    pub fn parse(text: &str) -> Result<NamePattern, String> {
        let mut pieces = Vec::new();
        let mut lit = String::new();
        let mut chars = text.chars();
        while let Some(c) = chars.next() {
            match c {
                '{' => {
                    let mut field = String::new();
                    let mut closed = false;
                    for c in chars.by_ref() {
                        if c == '}' {
                            closed = true;
                            break;
                        }
                        field.push(c);
                    }
                    if !closed {
                        return Err(format!("`{text}`: a `{{` without its `}}`"));
                    }
                    if field.is_empty()
                        || !field
                            .chars()
                            .all(|c| c.is_alphanumeric() || c == '-' || c == '_')
                    {
                        return Err(format!(
                            "`{text}`: a field is `{{word}}` (letters, digits, `-`) or `{{_}}`, found `{{{field}`"
                        ));
                    }
                    if !lit.is_empty() {
                        pieces.push(Piece::Literal(std::mem::take(&mut lit)));
                    } else if matches!(pieces.last(), Some(Piece::Field(_))) {
                        return Err(format!(
                            "`{text}`: two fields need text between them (where would one end?)"
                        ));
                    }
                    pieces.push(Piece::Field(field != "_"));
                }
                '}' => return Err(format!("`{text}`: a `}}` without its `{{`")),
                c => lit.push(c),
            }
        }
        if !lit.is_empty() {
            pieces.push(Piece::Literal(lit));
        }
        if !pieces.contains(&Piece::Field(true)) {
            return Err(format!(
                "`{text}`: no field to name the motion with (add one such as `{{content}}`)"
            ));
        }
        Ok(NamePattern {
            text: text.to_string(),
            pieces,
        })
    }

    /// The pattern as given.
    pub fn as_str(&self) -> &str {
        &self.text
    }

    /// The name `stem` gives, or `None` when it does not match.
    pub fn name_of(&self, stem: &str) -> Option<String> {
        let mut kept = Vec::new();
        if matches(&self.pieces, stem, &mut kept) {
            Some(kept.join(" "))
        } else {
            None
        }
    }
}

/// Whether `pieces` match all of `s`, pushing the kept fields (the first
/// match, each field as short as the rest allows).
fn matches<'a>(pieces: &[Piece], s: &'a str, kept: &mut Vec<&'a str>) -> bool {
    match pieces.split_first() {
        None => s.is_empty(),
        Some((Piece::Literal(l), rest)) => s
            .strip_prefix(l.as_str())
            .is_some_and(|r| matches(rest, r, kept)),
        Some((Piece::Field(_), _)) if s.is_empty() => false,
        Some((Piece::Field(keep), rest)) => {
            for (i, _) in s.char_indices().skip(1).chain([(s.len(), ' ')]) {
                let n = kept.len();
                if *keep {
                    kept.push(&s[..i]);
                }
                if matches(rest, &s[i..], kept) {
                    return true;
                }
                kept.truncate(n);
            }
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bandai_names_and_bad_patterns() {
        let p = NamePattern::parse("{_}_{content}_{style}_{_}").unwrap();
        assert_eq!(
            p.name_of("dataset-2_raise-up-both-hands_elderly_006")
                .as_deref(),
            Some("raise-up-both-hands elderly")
        );
        assert_eq!(
            p.name_of("dataset-2_run_normal_003").as_deref(),
            Some("run normal")
        );
        assert_eq!(p.name_of("run_normal"), None);
        assert_eq!(p.name_of("a_b_c_"), None, "a field is never empty");
        let q = NamePattern::parse("take-{motion}").unwrap();
        assert_eq!(q.name_of("take-kick").as_deref(), Some("kick"));
        assert_eq!(q.name_of("takes-kick"), None);
        for bad in ["{a}{b}", "{}", "{a", "x}", "{_}_{_}", "plain", "{a b}"] {
            assert!(NamePattern::parse(bad).is_err(), "{bad}");
        }
    }
}
