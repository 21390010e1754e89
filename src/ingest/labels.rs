//! The labels file: `take<TAB>start_frame<TAB>end_frame<TAB>part<TAB>name`.
//!
//! `take` is the file path as given or its stem; frames are 0-based and the end is
//! inclusive; `part` is a body part name (`whole`, `right-arm`, ...); `name` is the
//! basic motion's name, e.g. `hikite -> seiken chudan tsuki`. Empty lines, lines
//! starting with `#` and a header line whose first field is `take` are skipped.

use crate::features::Part;
use std::collections::BTreeMap;
use std::path::Path;

/// One labelled segment.
#[derive(Debug, Clone, PartialEq)]
pub struct Label {
    /// First frame, 0-based.
    pub start_frame: usize,
    /// Last frame, inclusive.
    pub end_frame: usize,
    /// The part the name is about.
    pub part: Part,
    /// The name.
    pub name: String,
    /// Line in the labels file (1-based), for error messages.
    pub line: usize,
}

/// Labels by take key (path or stem), in file order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Labels {
    /// The labels file, for error messages.
    pub file: String,
    /// Segments per take key.
    pub by_take: BTreeMap<String, Vec<Label>>,
}

/// A malformed labels line.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("{file}:{line}: {message}")]
pub struct LabelsError {
    /// The file.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// What was expected.
    pub message: String,
}

impl Labels {
    /// Parses labels text.
    pub fn parse(text: &str, file: &str) -> Result<Labels, LabelsError> {
        let mut by_take: BTreeMap<String, Vec<Label>> = BTreeMap::new();
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            let l = raw.trim_end_matches('\r');
            if l.trim().is_empty() || l.starts_with('#') {
                continue;
            }
            let err = |message: String| LabelsError {
                file: file.to_string(),
                line,
                message,
            };
            let cols: Vec<&str> = l.split('\t').collect();
            if cols[0] == "take" {
                continue;
            }
            if cols.len() != 5 {
                return Err(err(format!(
                    "expected 5 tab-separated columns (take, start_frame, end_frame, part, name), found {}",
                    cols.len()
                )));
            }
            let num = |s: &str, what: &str| {
                s.trim().parse::<usize>().map_err(|_| {
                    err(format!(
                        "{what}: expected a frame number (0-based integer), found `{s}`"
                    ))
                })
            };
            let start_frame = num(cols[1], "start_frame")?;
            let end_frame = num(cols[2], "end_frame")?;
            if end_frame < start_frame {
                return Err(err(format!(
                    "end_frame {end_frame} is before start_frame {start_frame}"
                )));
            }
            let part = cols[3].trim().parse::<Part>().map_err(err)?;
            let name = cols[4].trim();
            if name.is_empty() {
                return Err(err(
                    "expected a motion name in column 5, found nothing".into()
                ));
            }
            by_take
                .entry(cols[0].trim().to_string())
                .or_default()
                .push(Label {
                    start_frame,
                    end_frame,
                    part,
                    name: name.to_string(),
                    line,
                });
        }
        Ok(Labels {
            file: file.to_string(),
            by_take,
        })
    }

    /// Reads a labels file.
    pub fn read(path: &Path) -> Result<Labels, LabelsError> {
        let file = path.display().to_string();
        let text = super::side_file::read_side_bytes(path).map_err(|e| LabelsError {
            file: file.clone(),
            line: 0,
            message: format!("cannot read: {e}"),
        })?;
        let text = String::from_utf8_lossy(&text);
        Labels::parse(&text, &file)
    }

    /// The labels of a take, looked up by its path as given, then by its stem.
    pub fn for_take(&self, path: &str, stem: &str) -> Option<&[Label]> {
        self.by_take
            .get(path)
            .or_else(|| self.by_take.get(stem))
            .map(|v| v.as_slice())
    }

    /// Adds another file's labels.
    pub fn merge(&mut self, other: Labels) {
        for (k, v) in other.by_take {
            self.by_take.entry(k).or_default().extend(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_reports_line() {
        let t = "# comment\ntake\tstart_frame\tend_frame\tpart\tname\na\t0\t10\twhole\thikite -> chudan tsuki\r\n";
        let l = Labels::parse(t, "l.tsv").unwrap();
        assert_eq!(l.for_take("x/a.bvh", "a").unwrap()[0].end_frame, 10);
        let e = Labels::parse("a\t5\t2\twhole\tx\n", "l.tsv").unwrap_err();
        assert_eq!(e.line, 1);
        let e = Labels::parse("\na\t1\tx\twhole\tn\n", "l.tsv")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("l.tsv:2:") && e.contains("end_frame"), "{e}");
        let e = Labels::parse("a\t1\t2\tarm\tn\n", "l.tsv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown part"), "{e}");
    }
}
