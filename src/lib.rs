//! buyofu: a motion-capture database searched with words.
//!
//! The modules read like the pipeline:
//! `formats` (parse files) -> `skeleton` (forward kinematics, body map) ->
//! `standardise` (swing rotations, standard body size, facing) -> `features`
//! (n-point resampled vectors per body part) -> `words` (names to word pairs) ->
//! `subspace` (CLAFIC per pair) -> `index` (identification dictionary, query, top-k)
//! -> `segment` (candidates in long takes) -> `eval` (the paper's protocols) ->
//! `store` (one SQLite file). `synth` makes synthetic performers for tests and the demo.
//!
//! Method: Yukawa & Tamamoto, IPSJ Journal 2009; see `docs` in the README.

pub mod engine;
pub mod eval;
pub mod features;
pub mod formats;
pub mod index;
pub mod ingest;
pub mod linalg;
pub mod segment;
pub mod server;
pub mod skeleton;
pub mod standardise;
pub mod store;
pub mod subspace;
pub mod synth;
pub mod words;
