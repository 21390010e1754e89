//! The front door of the evaluation: one protocol on one data folder, every
//! method and part, one [`Report`]. The CLI's `eval` only parses flags into
//! [`EvalParams`] and prints the report.

use super::EvalError;
use super::methods::{self, MethodSpec};
use super::protocols::{self, Protocol};
use super::report::Report;
use super::run::{EvalParams, FeatureCache, run_clip_protocol};
use std::path::Path;

/// Which configurations an evaluation compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MethodSet {
    /// Baseline, the paper's method and the default (Table 7's short list).
    Main,
    /// Every ablation row of Tables 5 and 6, then the default.
    #[default]
    All,
    /// The default alone.
    Default,
}

impl MethodSet {
    /// The configurations.
    pub fn specs(self, params: &EvalParams) -> Vec<MethodSpec> {
        match self {
            MethodSet::Main => methods::main_methods(params.baseline),
            MethodSet::All => methods::all_methods(params.baseline),
            MethodSet::Default => vec![methods::default_method()],
        }
    }
}

/// Runs `protocol` over `data` (the dataset's folder or one holding it, like
/// `shared/data`). For [`Protocol::Synthetic`] without `data`, synthetic
/// performers are generated (seed `params.seed`) into a temporary folder.
pub fn run(
    protocol: Protocol,
    data: Option<&Path>,
    params: &EvalParams,
) -> Result<Report, EvalError> {
    let t0 = std::time::Instant::now();
    params.segment.check()?;
    let mut params = params.clone();
    if params.min_pair_count.is_none() {
        params.min_pair_count = Some(protocol.min_pair_count());
    }
    let synth_dir;
    let data: &Path = match data {
        Some(d) => d,
        None if protocol == Protocol::Synthetic => {
            synth_dir = std::env::temp_dir().join(format!(
                "buyofu-eval-synth-{}-{}",
                std::process::id(),
                params.seed
            ));
            let set = crate::synth::generate(&crate::synth::SynthParams {
                seed: params.seed,
                ..Default::default()
            });
            crate::synth::write_set(&set, &synth_dir).map_err(|source| EvalError::Synth {
                dir: synth_dir.clone(),
                source,
            })?;
            &synth_dir
        }
        None => {
            return Err(EvalError::Unsupported {
                protocol: protocol.name(),
                message: "this protocol needs a data folder",
            });
        }
    };
    let specs = params.methods.specs(&params);
    let report = if protocol == Protocol::Mixed {
        super::mixed::run(data, &params)?
    } else if protocol.is_candidates() {
        super::candidates::run(protocol, data, &specs, &params, params.seed)?
    } else {
        let set = protocols::load(protocol, data).map_err(|source| EvalError::Load {
            protocol: protocol.name(),
            source: Box::new(source),
        })?;
        let folds = protocols::folds(protocol, &set);
        let mut cache = FeatureCache::default();
        let mut results = Vec::new();
        for spec in &specs {
            for &part in &params.parts {
                results.push(run_clip_protocol(
                    protocol, &set, &folds, spec, part, &params, &mut cache,
                )?);
            }
        }
        Report {
            dataset: protocol.name().into(),
            folds: folds.len(),
            results,
            seconds: 0.0,
        }
    };
    Ok(Report {
        seconds: t0.elapsed().as_secs_f64(),
        ..report
    })
}
