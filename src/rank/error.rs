//! Errors of the ranking path.

use crate::index::IndexError;

/// Why a ranking could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RankError {
    /// A ranking parameter is out of range.
    #[error("ranking parameter `{name}`: {expected}")]
    Param {
        /// The parameter (a field of [`super::RankParams`]).
        name: &'static str,
        /// What it must be.
        expected: String,
    },
    /// Scoring a dictionary failed.
    #[error(transparent)]
    Index(#[from] IndexError),
    /// The inputs do not fit together (a row map of the wrong length, ...).
    #[error("ranking input: {0}")]
    Input(&'static str),
}
