//! The candidates protocols (Table 7): search automatic segmentation candidates.

use super::methods::MethodSpec;
use super::report::Report;
use super::run::EvalParams;
use super::protocols::Protocol;
use crate::ingest::IngestError;
use std::path::Path;

/// Runs a candidates protocol.
pub fn run(protocol: Protocol, _data: &Path, _specs: &[MethodSpec], _params: &EvalParams, _seed: u64) -> Result<Report, IngestError> {
    Err(IngestError::Adapter { file: protocol.name().into(), message: "candidates protocols are not built yet".into() })
}
