//! The library API over a store: train, search, register and segment without the CLI.
//!
//! `train` learns every part's model from the labelled basic motions and
//! indexes every registered motion; `register` adds dictionary rows for motions
//! added later (imports, segmentation); `search` answers a word query with hits
//! that say where they are and why they matched; `segment` finds candidate
//! basic motions in long takes; `export` writes a motion as a BVH clip.

mod catalogue;
pub mod export;
pub mod frames;
pub mod labels;
pub mod like;
pub mod listing;
pub mod maintenance;
pub mod output;
pub mod reading;
pub mod register;
pub mod search;
pub mod searcher;
pub mod segment;
pub mod show;
pub mod suggest;
pub mod train;
pub mod vocabulary;

pub use like::{LikeExample, LikeUsed, search_like};
pub use search::{
    ExplainItem, SearchHit, SearchMethod, SearchOptions, SearchOutput, motion_label, search,
};
pub use searcher::Searcher;
pub use segment::{SegmentOptions, SegmentSummary, segment, segment_with_progress};
pub use train::{TrainOptions, TrainSummary, train, train_with_progress};

use crate::index::IndexError;
use crate::store::StoreError;

/// Fails with [`EngineError::UnknownCollection`] for the first name in `names`
/// that is no collection of `store` (a typo would otherwise filter everything out).
pub fn check_collections(store: &crate::store::Store, names: &[String]) -> Result<(), EngineError> {
    for n in names {
        if store.collection_id(n)?.is_none() {
            return Err(EngineError::UnknownCollection {
                name: n.clone(),
                known: store
                    .collections(None)?
                    .into_iter()
                    .map(|c| c.name)
                    .collect(),
            });
        }
    }
    Ok(())
}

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
    #[error("no labelled basic motions to train on{0}; import takes with names (labels) first")]
    NoTraining(String),
    /// No model for the part: nothing was trained yet (or not this part).
    #[error("no trained model for part `{0}`; train first")]
    NoModel(crate::features::Part),
    /// One stored motion's span does not fit its take's frames.
    #[error("motion {motion} (take {take}): {source}")]
    Motion {
        /// The motion id.
        motion: i64,
        /// Its take id.
        take: i64,
        /// The span and the frames there are.
        #[source]
        source: crate::features::FeatureError,
    },
    /// A collection named in a filter does not exist.
    #[error("no collection named `{name}`; the database has: {}", if known.is_empty() { "none (import takes first)".to_string() } else { known.join(", ") })]
    UnknownCollection {
        /// The name asked for.
        name: String,
        /// The collections there are.
        known: Vec<String>,
    },
    /// An option is out of range.
    #[error("option `{name}`: {expected}")]
    Param {
        /// The option (a field of the options struct).
        name: &'static str,
        /// What it must be.
        expected: String,
    },
    /// Ranking parameters are out of range.
    #[error(transparent)]
    Rank(#[from] crate::rank::RankError),
    /// Feature parameters are out of range.
    #[error(transparent)]
    Features(#[from] crate::features::FeatureParamsError),
    /// Segmentation parameters are out of range.
    #[error(transparent)]
    Segment(#[from] crate::segment::SegmentParamsError),
    /// Stored synonyms do not parse.
    #[error("stored synonyms: {0}")]
    Synonyms(#[from] crate::words::SynonymError),
    /// A motion file (a take's source, its skeleton, a clip) did not parse; the
    /// error names the file and the position.
    #[error(transparent)]
    Format(#[from] crate::formats::FormatError),
    /// A clip file could not be read as a take.
    #[error(transparent)]
    Import(#[from] Box<crate::ingest::IngestError>),
    /// A file could not be written.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// A span of a clip file does not fit its frames.
    #[error("{file}: {source}")]
    Span {
        /// The file.
        file: String,
        /// The span and the frames there are.
        #[source]
        source: crate::features::FeatureError,
    },
    /// A label's field is out of its limits (nothing was stored).
    #[error("label `{field}`: {message}")]
    Label {
        /// The field: `take`, `start_frame`, `end_frame`, `name` or `part`.
        field: &'static str,
        /// What it must be.
        message: String,
    },
    /// The write contradicts what is stored (a duplicate label, a candidate
    /// edited as a label); nothing was stored.
    #[error("{0}")]
    Conflict(String),
    /// A file is not what the command needs (no cause beyond this).
    #[error("{file}: {message}")]
    File {
        /// The file.
        file: String,
        /// What went wrong.
        message: String,
    },
}
