//! The library API over a store: train, search, register and segment without the CLI.
//!
//! `train` learns every part's model from the labelled basic motions and
//! indexes every registered motion; `register` adds dictionary rows for motions
//! added later (imports, segmentation); `search` answers a word query with hits
//! that say where they are and why they matched; `segment` finds candidate
//! basic motions in long takes; `export` writes a motion as a BVH clip.

pub mod export;
pub mod register;
pub mod search;
pub mod segment;
pub mod train;

pub use search::{SearchHit, SearchMethod, SearchOptions, SearchOutput, motion_label, search};
pub use segment::{SegmentOptions, SegmentSummary, segment, segment_with_progress};
pub use train::{TrainOptions, TrainSummary, train, train_with_progress};

use crate::index::IndexError;
use crate::store::StoreError;

/// Errors of the engine.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EngineError {
    /// The store failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// Training or scoring failed.
    #[error(transparent)]
    Index(#[from] IndexError),
    /// Nothing to train on.
    #[error(
        "no labelled basic motions to train on{0}; import takes with names (a --dataset or --labels) first"
    )]
    NoTraining(String),
    /// No model for the part.
    #[error("no trained model for part `{0}`; run `buyofu train` first")]
    NoModel(String),
    /// A parameter is out of range.
    #[error("{0}")]
    Params(String),
    /// A file could not be read or written.
    #[error("{file}: {message}")]
    File {
        /// The file.
        file: String,
        /// What went wrong.
        message: String,
    },
}
