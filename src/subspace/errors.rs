//! Errors of subspace training.

use thiserror::Error;

/// Why a CLAFIC fit (or its parameter check) failed.
///
/// Every fault on user input is reported here; the training code never panics.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SubspaceError {
    /// kappa must lie in (0, 1].
    #[error("kappa must be in (0, 1], got {0}")]
    InvalidKappa(f64),
    /// The relative eigenvalue floor must be finite and in [0, 1).
    #[error("relative eigenvalue floor must be in [0, 1), got {0}")]
    InvalidFloor(f64),
    /// `max_dim` of zero would make every class empty.
    #[error("max_dim must be at least 1")]
    InvalidMaxDim,
    /// The feature dimension is zero.
    #[error("feature dimension must be at least 1")]
    ZeroDimension,
    /// The flat feature slice is not a whole number of rows of `dim` values.
    #[error("feature slice of length {len} is not a multiple of dim {dim}")]
    DimensionMismatch {
        /// Length of the slice given.
        len: usize,
        /// Expected row length.
        dim: usize,
    },
    /// A class lists a row index past the end of the feature matrix.
    #[error("class {class} refers to row {row}, but there are only {rows} rows")]
    RowOutOfRange {
        /// Class index.
        class: usize,
        /// Offending row.
        row: usize,
        /// Number of rows available.
        rows: usize,
    },
    /// A class has no training sample.
    #[error("class {0} has no training sample")]
    EmptyClass(usize),
    /// A feature value is NaN or infinite.
    #[error("feature row {row} holds a non-finite value")]
    NonFinite {
        /// Offending row.
        row: usize,
    },
    /// Every sample of the class is the zero vector, so there is no direction to learn.
    #[error("class {0} has zero energy (all samples are zero vectors)")]
    ZeroEnergy(usize),
    /// The eigen solver did not converge.
    #[error("eigendecomposition failed for class {0}")]
    Eigen(usize),
    /// An RBF-kernel parameter or training set the map cannot be fitted with.
    #[error("RBF kernel map: {0}")]
    InvalidKernel(&'static str),
}
