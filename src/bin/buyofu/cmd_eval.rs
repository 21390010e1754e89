//! `eval`: the paper's protocols on a data folder.

use crate::args::EvalArgs;
use anyhow::Context;
use buyofu::eval::report::Report;
use buyofu::eval::{EvalParams, Protocol, methods, protocols, run};
use buyofu::features::Part;
use buyofu::index::baseline::{BaselineParams, VarThreshold};

pub fn run(a: EvalArgs) -> anyhow::Result<()> {
    let t0 = std::time::Instant::now();
    let threshold: VarThreshold = a
        .threshold
        .parse()
        .map_err(|e| anyhow::anyhow!("--threshold: {e}"))?;
    let baseline = BaselineParams {
        threshold,
        ..Default::default()
    };
    let specs = if a.quick {
        methods::main_methods(baseline)
    } else {
        methods::all_methods(baseline)
    };
    let parts: Vec<Part> = if a.part.is_empty() {
        Part::ALL.to_vec()
    } else {
        a.part.clone()
    };
    let min_pair_count = a
        .min_pair_count
        .unwrap_or(if a.dataset == Protocol::Mocap6 { 1 } else { 5 });
    let segment = buyofu::segment::SegmentParams {
        sigma: a.sigma,
        t_min: a.t_min,
        multi_focus: !a.single_focus,
        ..Default::default()
    };
    segment.check()?;
    let fusion = match a.fusion.as_str() {
        "off" | "none" => None,
        s => Some(
            s.parse::<buyofu::eval::candidates::Fusion>()
                .map_err(|e| anyhow::anyhow!("--fusion: {e}"))?,
        ),
    };
    let params = EvalParams {
        fusion,
        min_pair_count,
        parts: parts.clone(),
        segment,
        inside_min_frac: a.inside_min_frac,
        ..Default::default()
    };
    let data = if a.dataset == Protocol::Synthetic && a.data.is_none() {
        let dir = std::env::temp_dir().join(format!("buyofu-eval-synth-{}", std::process::id()));
        let set = buyofu::synth::generate(&buyofu::synth::SynthParams {
            seed: a.seed,
            ..Default::default()
        });
        buyofu::synth::write_set(&set, &dir)?;
        dir
    } else {
        a.data
            .clone()
            .context("--data DIR is required for this dataset")?
    };
    let report = if a.dataset.is_qbe() {
        let p = buyofu::eval::qbe::QbeParams {
            segment: params.segment.clone(),
            dtw_queries: a.dtw_queries,
            ..Default::default()
        };
        buyofu::eval::qbe::run(a.dataset, &data, &p)?
    } else if a.dataset.is_candidates() {
        buyofu::eval::candidates::run(a.dataset, &data, &specs, &params, a.seed)?
    } else {
        let set = protocols::load(a.dataset, &data)?;
        let folds = protocols::folds(a.dataset, &set);
        let mut cache = run::FeatureCache::default();
        let mut results = Vec::new();
        for spec in &specs {
            for &part in &parts {
                results.push(run::run_clip_protocol(
                    a.dataset, &set, &folds, spec, part, &params, &mut cache,
                )?);
            }
        }
        Report {
            dataset: a.dataset.name().into(),
            folds: folds.len(),
            results,
            seconds: 0.0,
        }
    };
    let report = Report {
        seconds: t0.elapsed().as_secs_f64(),
        ..report
    };
    {
        use std::io::Write as _;
        let md = if a.dataset.is_qbe() {
            buyofu::eval::qbe::markdown(&report)
        } else {
            report.markdown()
        };
        write!(std::io::stdout().lock(), "{md}")?;
    }
    if let Some(f) = &a.json {
        std::fs::write(f, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("writing {}", f.display()))?;
    }
    Ok(())
}
