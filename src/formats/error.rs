//! Errors of the file readers.
//!
//! Every variant names the file, and (where it applies) the 1-based line and
//! column of the offending token, what was expected and what was found. Columns
//! count bytes (a tab is one column).

use std::fmt;

/// Where in a file something was found: 1-based line and byte column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Pos {
    /// 1-based line number.
    pub line: usize,
    /// 1-based column (bytes).
    pub column: usize,
}

impl fmt::Display for Pos {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}, column {}", self.line, self.column)
    }
}

/// An error while reading a motion file.
#[non_exhaustive]
#[derive(thiserror::Error, Debug)]
pub enum FormatError {
    /// The file could not be read.
    #[error("{file}: cannot read file: {source}")]
    Io {
        /// The file.
        file: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A token did not match the grammar.
    #[error("{file}: {pos}: expected {expected}, found {found}")]
    Syntax {
        /// The file.
        file: String,
        /// Where.
        pos: Pos,
        /// What the grammar wanted there.
        expected: String,
        /// What the file had (quoted token, or "end of file" / "end of line").
        found: String,
    },
    /// A number was NaN or infinite.
    #[error("{file}: {pos}: expected a finite number, found {found}")]
    NonFinite {
        /// The file.
        file: String,
        /// Where.
        pos: Pos,
        /// The token.
        found: String,
    },
    /// A line held the wrong number of values.
    #[error("{file}: {pos}: expected {expected} values ({what}), found {found}")]
    ValueCount {
        /// The file.
        file: String,
        /// Where (start of the line or of the first surplus value).
        pos: Pos,
        /// What the values are for, e.g. "one BVH frame" or "bone `ltibia`".
        what: String,
        /// Expected count.
        expected: usize,
        /// Found count.
        found: usize,
    },
    /// The declared frame count differs from the frames present.
    #[error(
        "{file}: {pos}: expected {expected} frames (declared by `Frames:`), found {found}; the file is cut short (import with --lenient to use the {found} frames present)"
    )]
    FrameCount {
        /// The file.
        file: String,
        /// Where the frame count was declared.
        pos: Pos,
        /// Declared count.
        expected: usize,
        /// Frames present.
        found: usize,
    },
    /// A configured limit was exceeded (see [`super::Limits`]).
    #[error("{file}: {pos}: limit `{limit}` exceeded: expected at most {max}, found {found}")]
    Limit {
        /// The file.
        file: String,
        /// Where.
        pos: Pos,
        /// The name of the `Limits` field.
        limit: &'static str,
        /// The limit.
        max: u64,
        /// The claimed or present amount.
        found: u64,
    },
    /// The frames would need more memory than the input's budget (see
    /// [`super::Limits::memory_budget`]); refused before they are allocated.
    #[error(
        "{file}: {pos}: {what} would need {need_bytes} bytes of memory, over the budget of {budget_bytes} bytes for a {input_bytes}-byte input ({per_input_byte} x its bytes + {base_bytes}; limits `memory_per_input_byte`, `memory_base_bytes`)"
    )]
    Budget {
        /// The file.
        file: String,
        /// Where the claim or the frame that passes the budget is.
        pos: Pos,
        /// What the memory is for, e.g. "48000 frames of 4096 joints".
        what: String,
        /// Bytes the frames would need.
        need_bytes: u64,
        /// The budget, bytes.
        budget_bytes: u64,
        /// The input's size, bytes.
        input_bytes: u64,
        /// `Limits::memory_per_input_byte`.
        per_input_byte: u64,
        /// `Limits::memory_base_bytes`.
        base_bytes: u64,
    },
    /// A name was used that is not defined (unknown bone or joint).
    #[error("{file}: {pos}: expected {expected}, found unknown {kind} `{name}`")]
    Unknown {
        /// The file.
        file: String,
        /// Where.
        pos: Pos,
        /// "bone", "joint", "dof", ...
        kind: &'static str,
        /// The name as written.
        name: String,
        /// What would have been accepted.
        expected: String,
    },
    /// A name was defined twice.
    #[error("{file}: {pos}: expected a unique {kind} name, found duplicate `{name}`")]
    Duplicate {
        /// The file.
        file: String,
        /// Where the second definition is.
        pos: Pos,
        /// "joint", "bone", ...
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A value is well formed but not acceptable (e.g. zero frame time).
    #[error("{file}: {pos}: expected {expected}, found {found}")]
    Invalid {
        /// The file.
        file: String,
        /// Where.
        pos: Pos,
        /// What is acceptable.
        expected: String,
        /// What the file had.
        found: String,
    },
    /// Something required is missing from the whole file (no position applies
    /// beyond the end of the file, which `pos` gives).
    #[error("{file}: {pos}: expected {expected}, found none in the file")]
    Missing {
        /// The file.
        file: String,
        /// End of file (or end of the section that should have held it).
        pos: Pos,
        /// What is missing, e.g. "a `:bonedata` section".
        expected: String,
    },
}

impl FormatError {
    /// The file the error is about.
    pub fn file(&self) -> &str {
        self.location().0
    }

    /// Where in the file, when a position applies.
    pub fn pos(&self) -> Option<Pos> {
        self.location().1
    }

    /// The file and, but for I/O errors, the position.
    fn location(&self) -> (&str, Option<Pos>) {
        match self {
            FormatError::Io { file, .. } => (file, None),
            FormatError::Syntax { file, pos, .. }
            | FormatError::NonFinite { file, pos, .. }
            | FormatError::ValueCount { file, pos, .. }
            | FormatError::FrameCount { file, pos, .. }
            | FormatError::Limit { file, pos, .. }
            | FormatError::Budget { file, pos, .. }
            | FormatError::Unknown { file, pos, .. }
            | FormatError::Duplicate { file, pos, .. }
            | FormatError::Invalid { file, pos, .. }
            | FormatError::Missing { file, pos, .. } => (file, Some(*pos)),
        }
    }
}
