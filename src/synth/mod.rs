//! (placeholder until synth lands)
#![allow(missing_docs)]
#[derive(Default)]
pub struct SynthParams { pub seed: u64, pub performers: usize, pub takes_per_performer: usize }
pub struct SynthSet { pub takes: Vec<()> }
pub fn generate(_: &SynthParams) -> SynthSet { SynthSet { takes: vec![] } }
pub fn write_set(_: &SynthSet, _: &std::path::Path) -> std::io::Result<()> { Ok(()) }
