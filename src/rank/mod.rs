//! The one ranking path: what `eval` measures is what `search` ships.
//!
//! A word query becomes one ordered list of rows here, whoever asks: the
//! engine (`buyofu search`, later the server) over rows loaded from a store, and
//! every `eval` protocol over rows built in memory. This module owns every
//! choice between the dictionary and that list:
//! - the method ([`Method`]: CLAFIC eq 11 or the authors' earlier baseline);
//! - query options over the model's defaults (classes, weighting, ZT-norm);
//! - how labelled motions are scored (the primary part, with sub-query ranking)
//!   and how automatic candidates are scored (the parts of [`Fusion`] without
//!   sub-query ranking, minus the [`DurationPrior`](crate::index::duration::DurationPrior));
//! - the per-source standardisation when both kinds are searched together
//!   (candidates' moments from a fixed sample from 32,768 of them, [`block_skip`]);
//! - temporal suppression of near-copy candidates.
//!
//! Layering: below `eval`, `store` and `engine`; above `index` and `segment`.

pub mod block_skip;
mod candidate_scan;
pub mod error;
pub mod fusion;
pub mod names;
pub mod params;
pub mod ranker;
pub mod rows;
pub mod training;

pub use error::RankError;
pub use fusion::Fusion;
pub use names::{RowNames, Tier};
pub use params::{Method, QueryOverrides, RankParams, ValidRankParams};
pub use ranker::{PartIndex, RankInput, Ranking, Scorer, consecutive_runs, parse_query, rank};
pub use rows::{MotionSource, RowIndex, RowInfo, RowSet};
pub use training::TrainingSet;
