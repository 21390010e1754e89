//! The configurations an evaluation compares, laid out like the paper's Tables 5
//! and 6, plus buyofu's default.

use crate::features::FeatureParams;
use crate::index::baseline::BaselineParams;
use crate::index::model::{Config, Weighting};
use crate::words::ClassMode;
use serde_json::json;

/// The ranking algorithm of a configuration.
#[derive(Debug, Clone)]
pub enum Algo {
    /// CLAFIC word(-pair) subspaces.
    Clafic(Config),
    /// The authors' MVA 2005 method (section 9).
    Baseline(BaselineParams),
}

/// One configuration: a row label, the JSON `method` and `options`, features and algorithm.
#[derive(Debug, Clone)]
pub struct MethodSpec {
    /// `default`, `paper`, `baseline` or `ablation`.
    pub method: String,
    /// Row label in the Markdown table.
    pub label: String,
    /// What the configuration changes, for the JSON.
    pub options: serde_json::Value,
    /// Feature parameters.
    pub features: FeatureParams,
    /// Algorithm.
    pub algo: Algo,
}

fn no_norm(p: FeatureParams) -> FeatureParams {
    FeatureParams {
        normalise: false,
        ..p
    }
}

/// buyofu's shipped default ("V" of method.md section 12).
pub fn default_method() -> MethodSpec {
    MethodSpec {
        method: "default".into(),
        label: "default (V)".into(),
        options: json!({"features": "v", "scaling": "unit", "rule": "smallest-above 0.95", "pairs": true, "weighting": true, "zt_norm": true, "normalisation": true, "kernel": "rbf"}),
        features: FeatureParams::default(),
        algo: Algo::Clafic(Config::default_v()),
    }
}

/// The paper's method with all its techniques.
pub fn paper_method() -> MethodSpec {
    MethodSpec {
        method: "paper".into(),
        label: "proposed, all (paper)".into(),
        options: json!({"features": "paper", "scaling": "raw", "rule": "largest-below 0.9", "pairs": true, "weighting": true, "normalisation": true}),
        features: FeatureParams::paper(),
        algo: Algo::Clafic(Config::paper()),
    }
}

/// The baseline with a variance threshold.
pub fn baseline_method(params: BaselineParams) -> MethodSpec {
    MethodSpec {
        method: "baseline".into(),
        label: "baseline".into(),
        options: json!({"pairs": false, "normalisation": false, "threshold": format!("{:?}", params.threshold)}),
        features: no_norm(FeatureParams::paper()),
        algo: Algo::Baseline(BaselineParams {
            pairs: false,
            ..params
        }),
    }
}

/// Every row of the ablation tables, then the default.
pub fn all_methods(baseline: BaselineParams) -> Vec<MethodSpec> {
    let mut out = vec![baseline_method(baseline)];
    for (label, pairs, norm) in [
        ("baseline + pairs", true, false),
        ("baseline + normalisation", false, true),
        ("baseline + both", true, true),
    ] {
        out.push(MethodSpec {
            method: "ablation".into(),
            label: label.into(),
            options: json!({"base": "baseline", "pairs": pairs, "normalisation": norm}),
            features: if norm {
                FeatureParams::paper()
            } else {
                no_norm(FeatureParams::paper())
            },
            algo: Algo::Baseline(BaselineParams { pairs, ..baseline }),
        });
    }
    let paper = Config::paper();
    let proposed = |mode, weighting, norm: bool, label: &str, opts: serde_json::Value| MethodSpec {
        method: "ablation".into(),
        label: label.into(),
        options: opts,
        features: if norm {
            FeatureParams::paper()
        } else {
            no_norm(FeatureParams::paper())
        },
        algo: Algo::Clafic(Config {
            mode,
            weighting,
            ..paper
        }),
    };
    out.push(proposed(
        ClassMode::Words,
        Weighting::None,
        false,
        "proposed (words)",
        json!({"base": "paper", "pairs": false, "weighting": false, "normalisation": false}),
    ));
    out.push(proposed(
        ClassMode::Words,
        Weighting::NegLogP,
        false,
        "proposed + weighting",
        json!({"base": "paper", "pairs": false, "weighting": true, "normalisation": false}),
    ));
    out.push(proposed(
        ClassMode::Pairs,
        Weighting::None,
        false,
        "proposed + pairs",
        json!({"base": "paper", "pairs": true, "weighting": false, "normalisation": false}),
    ));
    out.push(proposed(
        ClassMode::Words,
        Weighting::None,
        true,
        "proposed + normalisation",
        json!({"base": "paper", "pairs": false, "weighting": false, "normalisation": true}),
    ));
    out.push(paper_method());
    let d = default_method();
    let ablation =
        |label: &str, options: serde_json::Value, features: &FeatureParams, algo| MethodSpec {
            method: "ablation".into(),
            label: label.into(),
            options,
            features: features.clone(),
            algo,
        };
    if let Algo::Clafic(cfg) = &d.algo {
        out.push(ablation(
            "default without ZT-norm",
            json!({"base": "default", "zt_norm": false}),
            &d.features,
            Algo::Clafic(Config {
                zt_norm: false,
                ..*cfg
            }),
        ));
        out.push(ablation(
            "default with linear CLAFIC",
            json!({"base": "default", "kernel": "linear"}),
            &d.features,
            Algo::Clafic(Config {
                kernel: None,
                ..*cfg
            }),
        ));
        out.push(ablation(
            "default with Z-norm only",
            json!({"base": "default", "t_norm": false}),
            &d.features,
            Algo::Clafic(Config {
                min_tnorm_count: usize::MAX,
                ..*cfg
            }),
        ));
    }
    out.push(ablation(
        "default without velocity",
        json!({"base": "default", "velocity": false}),
        &FeatureParams {
            velocity: false,
            ..d.features.clone()
        },
        d.algo.clone(),
    ));
    out.push(ablation(
        "default with time resampling",
        json!({"base": "default", "arc_length_mix": 0.0}),
        &FeatureParams {
            arc_length_mix: 0.0,
            ..d.features.clone()
        },
        d.algo.clone(),
    ));
    out.push(d);
    out
}

/// The short list: baseline, paper, default.
pub fn main_methods(baseline: BaselineParams) -> Vec<MethodSpec> {
    vec![baseline_method(baseline), paper_method(), default_method()]
}
