//! Evaluation harness: the paper's experiments (Tables 5, 6 and 7) on public data.
//!
//! `protocols` says which clips, folds, queries and relevance; `methods` which
//! configurations; `run` trains and ranks per fold; `candidates` runs the
//! automatic-segmentation protocols; `mixed` the three datasets in one library;
//! `metrics` scores rankings; `report` writes Markdown and JSON.

pub mod candidates;
pub mod clips;
pub mod evaluate;
pub mod like;
mod like_rows;
pub mod methods;
pub mod metrics;
pub mod mixed;
pub mod protocols;
pub mod report;
pub mod run;

pub use evaluate::{MethodSet, run};
pub use protocols::Protocol;

/// Why an evaluation failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// The protocol's data could not be loaded.
    #[error("loading the {protocol} data: {source}")]
    Load {
        /// The protocol.
        protocol: &'static str,
        /// Why.
        #[source]
        source: Box<crate::ingest::IngestError>,
    },
    /// Training or indexing a fold failed.
    #[error(transparent)]
    Index(#[from] crate::index::IndexError),
    /// Ranking failed (or its parameters are out of range).
    #[error(transparent)]
    Rank(#[from] crate::rank::RankError),
    /// Segmentation parameters are out of range.
    #[error(transparent)]
    Segment(#[from] crate::segment::SegmentParamsError),
    /// Synthetic data could not be written.
    #[error("writing synthetic data to {dir}: {source}")]
    Synth {
        /// The folder.
        dir: std::path::PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A protocol needs something the method does not have.
    #[error("{protocol}: {message}")]
    Unsupported {
        /// The protocol.
        protocol: &'static str,
        /// What.
        message: &'static str,
    },
}
pub use run::{EvalParams, ResultRow};
