//! The identification dictionary and word queries (paper sections 3.5 and 4.1).
//!
//! Pipeline: [`Model::train`] (classes, CLAFIC bases, P(w), Z-norm statistics) ->
//! [`Dictionary::compute`] (eq 10: one row of similarities per registered motion) ->
//! [`Weight::new`] (a parsed word query) -> [`Weight::search`] (eq 11, exact top-k).
//!
//! ```
//! use buyofu::index::{Config, Model, Dictionary, Weight, QueryOptions, RowFilter};
//! let dim = 3;
//! let names = ["wave right hand", "wave left hand", "sit chair"];
//! let x = [1.0f32, 0.1, 0.0, 0.9, 0.0, 0.1, 0.0, 0.0, 1.0];
//! let model = Model::train(&Config::default_v(), &names, &x, dim).unwrap();
//! let dict = Dictionary::compute(&model, &x, dim).unwrap();
//! let q = Weight::new(&model, "sit chair", &QueryOptions::from_config(model.config()).zt_norm(false));
//! let hits = q.search(&dict, 2, &RowFilter::All).unwrap();
//! assert_eq!(hits[0].row, 2);
//! ```

pub mod baseline;
pub mod block_bounds;
pub mod candidate_rows;
pub mod dictionary;
pub mod duration;
pub mod like;
pub mod like_rank;
pub mod model;
pub mod query;
pub mod refine;
pub mod stored;
pub mod sub_query;
mod tile_route;
pub mod topk;
pub mod znorm;

pub use baseline::{Baseline, BaselineParams, VarThreshold};
pub use block_bounds::{BOUND_ROWS, BlockBounds, ScanBound};
pub use candidate_rows::{
    CandidatePlan, CandidateScratch, Route, TakeTables, candidate_columns, candidate_rows,
};
pub use dictionary::{Dictionary, RowProduct, RowStats, Scratch};
pub use duration::DurationPrior;
pub use model::{ClassInfo, Config, Model, Weighting};
pub use query::{ExplainPart, Explanation, Hit, QueryOptions, RowFilter, SearchResult, Weight};
pub use topk::TopK;

use crate::linalg::simd::any_non_finite;
use crate::subspace::SubspaceError;
use thiserror::Error;

/// Errors of training, indexing, (de)serialising and querying.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum IndexError {
    /// Subspace training failed.
    #[error(transparent)]
    Subspace(#[from] SubspaceError),
    /// Names and feature rows do not match in number.
    #[error("{names} names but {rows} feature rows")]
    NameCount {
        /// Number of names.
        names: usize,
        /// Number of rows.
        rows: usize,
    },
    /// No training motion, or no class could be formed.
    #[error("no training data: {0}")]
    Empty(&'static str),
    /// The feature dimension differs from the model's.
    #[error("feature dimension {got} differs from the model's {expected}")]
    Dimension {
        /// Model dimension.
        expected: usize,
        /// Given dimension.
        got: usize,
    },
    /// The flat feature slice is not a whole number of rows.
    #[error("feature slice of length {len} is not a multiple of dim {dim}")]
    Ragged {
        /// Slice length.
        len: usize,
        /// Row length.
        dim: usize,
    },
    /// A feature value is NaN or infinite.
    #[error("feature row {row} holds a non-finite value")]
    NonFinite {
        /// Offending row.
        row: usize,
    },
    /// The dictionary does not belong to this model (column count differs).
    #[error("dictionary has {got} columns, model has {expected} classes")]
    Columns {
        /// Model classes.
        expected: usize,
        /// Dictionary columns.
        got: usize,
    },
    /// A query by example's DTW costs do not match its refined rows.
    #[error("{got} DTW costs for {rows} refined rows")]
    Costs {
        /// Costs given.
        got: usize,
        /// Rows refined.
        rows: usize,
    },
    /// A row filter refers to rows past the end, or is not sorted.
    #[error("invalid row filter: {0}")]
    Filter(&'static str),
    /// Model bytes are malformed.
    #[error("corrupt model bytes: {0}")]
    Corrupt(String),
    /// A stored dictionary blob is missing or malformed.
    #[error("stored dictionary blob {0}")]
    Stored(String),
    /// A configuration value is out of range.
    #[error("invalid configuration: {0}")]
    Config(&'static str),
    /// Too many rows or classes for the u32 row ids / offsets used.
    #[error("too large: {0}")]
    TooLarge(&'static str),
    /// A route was asked for that this CPU or OS cannot run.
    #[error("not available on this machine: {0}")]
    Unavailable(&'static str),
}

/// Check a flat feature slice against `dim`; returns the number of rows.
pub(crate) fn check_rows(features: &[f32], dim: usize) -> Result<usize, IndexError> {
    check_shape(features, dim)?;
    // A branch-free max over the exponent bits vectorises (`linalg::simd`); the
    // early-exit `all(is_finite)` did not and cost a third of the dictionary's time.
    if any_non_finite(features) {
        let row = features
            .chunks_exact(dim)
            .position(any_non_finite)
            .unwrap_or(0);
        return Err(IndexError::NonFinite { row });
    }
    Ok(features.len() / dim)
}

/// The shape half of [`check_rows`]: `dim >= 1` and whole rows.
pub(crate) fn check_shape(features: &[f32], dim: usize) -> Result<usize, IndexError> {
    if dim == 0 {
        return Err(IndexError::Config("feature dimension must be >= 1"));
    }
    if !features.len().is_multiple_of(dim) {
        return Err(IndexError::Ragged {
            len: features.len(),
            dim,
        });
    }
    Ok(features.len() / dim)
}
