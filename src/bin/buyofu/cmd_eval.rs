//! `eval`: the paper's protocols on a data folder (flags in, report out).

use crate::UsageError;
use crate::args::EvalArgs;
use buyofu::eval::{EvalParams, MethodSet, Protocol};
use buyofu::features::Part;
use buyofu::index::baseline::{BaselineParams, VarThreshold};
use std::path::Path;

pub fn run(db: &Path, a: EvalArgs) -> anyhow::Result<()> {
    if let Some(f) = &a.json {
        // The output is checked before the evaluation runs.
        buyofu::engine::output::check_output(f, a.force, &crate::cmd_sensors::protected(db))?;
    }
    let threshold: VarThreshold = a
        .threshold
        .parse()
        .map_err(|e| UsageError(format!("--threshold: {e}")))?;
    let mut rank = buyofu::rank::RankParams {
        rivals: !a.no_rivals,
        ..Default::default()
    };
    let fused = match a.fusion.as_str() {
        "off" | "none" => false,
        s => {
            rank.fusion = s
                .parse()
                .map_err(|e| UsageError(format!("--fusion: {e}")))?;
            true
        }
    };
    let params = EvalParams {
        methods: if a.quick {
            MethodSet::Main
        } else {
            MethodSet::All
        },
        baseline: BaselineParams {
            threshold,
            ..Default::default()
        },
        parts: crate::args::parts_or(&a.part, &Part::ALL),
        min_pair_count: a.min_pair_count,
        segment: buyofu::segment::SegmentParams {
            sigma: a.sigma,
            t_min: a.t_min,
            multi_focus: !a.single_focus,
            ..Default::default()
        },
        inside_min_frac: a.inside_min_frac,
        fused,
        rank,
        seed: a.seed,
        ..Default::default()
    };
    let protocol: Protocol = a.dataset.into();
    if a.data.is_none() && protocol != Protocol::Synthetic {
        return Err(UsageError("--data DIR is required for this dataset".into()).into());
    }
    let report = if protocol.is_qbe() {
        let data = a.data.as_deref().unwrap_or(std::path::Path::new("."));
        let p = buyofu::eval::like::LikeParams {
            segment: params.segment.clone(),
            dtw_queries: a.dtw_queries,
            ..Default::default()
        };
        buyofu::eval::like::run(protocol, data, &p)?
    } else {
        buyofu::eval::run(protocol, a.data.as_deref(), &params)?
    };
    let md = if protocol.is_qbe() {
        buyofu::eval::like::markdown(&report)
    } else {
        report.markdown()
    };
    crate::outln!("{}", md.trim_end());
    if let Some(f) = &a.json {
        let text = serde_json::to_string_pretty(&report)?;
        buyofu::engine::output::write_output(
            f,
            a.force,
            &crate::cmd_sensors::protected(db),
            |w| w.write_all(text.as_bytes()),
        )?;
    }
    Ok(())
}
