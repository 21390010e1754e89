//! Evaluation harness: the paper's experiments (Tables 5, 6 and 7) on public data.
//!
//! `protocols` says which clips, folds, queries and relevance; `methods` which
//! configurations; `run` trains and ranks per fold; `candidates` runs the
//! automatic-segmentation protocols; `metrics` scores rankings; `report`
//! writes Markdown and JSON.

pub mod candidates;
pub mod clips;
pub mod dtw;
pub mod methods;
pub mod metrics;
pub mod protocols;
pub mod qbe;
pub mod report;
pub mod run;

pub use protocols::Protocol;
pub use run::{EvalParams, ResultRow};
