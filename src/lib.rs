//! buyofu: a motion-capture database searched with words.
//!
//! The modules read like the pipeline:
//! `formats` (parse files) -> `skeleton` (forward kinematics, body map) ->
//! `standardise` (swing rotations, standard body size, facing) -> `features`
//! (n-point resampled vectors per body part) -> `words` (names to word pairs) ->
//! `subspace` (CLAFIC per pair) -> `index` (identification dictionary, query, top-k)
//! -> `segment` (candidates in long takes) -> `rank` (the one ranking path) ->
//! `eval` (the paper's protocols) -> `store` (one SQLite file) -> `engine` (the
//! library API over a store). `synth` makes synthetic performers for tests and
//! the demo. docs/architecture.md says which module may use which.
//!
//! Method: Yukawa & Tamamoto, IPSJ Journal 2009.
//!
//! # Quick start
//!
//! Synthesise a few takes, import them, train, search, segment the long takes
//! and search their candidates:
//!
//! ```
//! use buyofu::{Dataset, ImportOptions, MotionSource, OpenMode, SearchOptions, Store};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let dir = tempfile::tempdir()?;
//! let takes = dir.path().join("takes");
//! let set = buyofu::synth::generate(&buyofu::synth::SynthParams::default());
//! buyofu::synth::write_set(&set, &takes)?;
//!
//! let mut store = Store::open_with(&dir.path().join("library.db"), OpenMode::Create)?;
//! let opts = ImportOptions { dataset: Some(Dataset::Synth), ..Default::default() };
//! buyofu::import(&mut store, &[takes], &opts)?;
//! buyofu::train(&mut store, &Default::default())?;
//!
//! let found = buyofu::search(&store, "jodan uke", &SearchOptions::default())?;
//! assert!(found.hits[0].name.as_deref().unwrap_or("").contains("jodan uke"));
//!
//! buyofu::segment(&mut store, &Default::default())?;
//! let auto = SearchOptions { source: Some(MotionSource::Auto), ..Default::default() };
//! let candidates = buyofu::search(&store, "mae geri", &auto)?;
//! assert!(!candidates.hits.is_empty());
//! # Ok(())
//! # }
//! ```

#![warn(missing_docs)]

pub mod engine;
pub mod eval;
pub mod features;
pub mod formats;
pub mod huge_pages;
pub mod index;
pub mod ingest;
pub mod linalg;
pub mod rank;
pub mod segment;
#[cfg(feature = "server")]
pub mod server;
pub mod skeleton;
pub mod standardise;
pub mod store;
pub mod subspace;
pub mod synth;
pub mod words;

pub use engine::search::search;
pub use engine::segment::segment;
pub use engine::train::train;
pub use engine::{
    EngineError, SearchHit, SearchOptions, SearchOutput, SegmentOptions, TrainOptions,
};
pub use features::Part;
pub use ingest::{ImportOptions, datasets::Dataset};
pub use rank::{MotionSource, RankParams};
pub use store::{OpenMode, Store};

/// Imports files or folders into `store` (BVH, ASF/AMC; see [`ImportOptions`]) and
/// indexes the new motions in every trained part, in one transaction: the
/// simple call of [`engine::register::import_and_index`].
pub fn import(
    store: &mut Store,
    paths: &[std::path::PathBuf],
    opts: &ImportOptions,
) -> Result<store::ImportSummary, ingest::IngestError> {
    engine::register::import_and_index(store, paths, opts, &|| {})
}
