//! Ranking parameters, checked before use (the `ClaficParams` pattern).

use super::error::RankError;
use super::fusion::Fusion;
use crate::index::baseline::BaselineParams;
use crate::index::model::Weighting;
use crate::index::query::QueryOptions;
use crate::words::ClassMode;

/// The ranking algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// CLAFIC word-pair subspaces (eq 11).
    Clafic,
    /// The authors' earlier method (mean and variance per word, section 9).
    Baseline,
}

/// Query options that override the model's own configuration, applied
/// together when a query is parsed; each `None` keeps the model's
/// (configuration V: pairs, -log P weighting, ZT-norm on).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct QueryOverrides {
    /// Classes: words, pairs or direction-aware pairs.
    pub mode: Option<ClassMode>,
    /// -log P weighting.
    pub weighting: Option<Weighting>,
    /// ZT-norm.
    pub zt_norm: Option<bool>,
}

impl QueryOverrides {
    /// The model's query options with these overrides.
    pub fn apply(&self, mut qo: QueryOptions) -> QueryOptions {
        if let Some(m) = self.mode {
            qo = qo.mode(m);
        }
        if let Some(w) = self.weighting {
            qo = qo.weighting(w);
        }
        if let Some(z) = self.zt_norm {
            qo = qo.zt_norm(z);
        }
        qo
    }
}

/// Unchecked ranking parameters; every default is the shipped, measured one.
/// Call [`RankParams::check`] before ranking.
#[derive(Debug, Clone, PartialEq)]
pub struct RankParams {
    /// Method (default CLAFIC).
    pub method: Method,
    /// Overrides of the model's query options (default none).
    pub query: QueryOverrides,
    /// How automatic candidates are scored (default [`Fusion::default`]: whole
    /// weighted 1, legs 0.5, duration prior 0.4). It applies when the primary part is the
    /// fusion's first part (a listed part that is not indexed drops out);
    /// otherwise candidates are scored by the primary part alone, without the prior.
    pub fusion: Fusion,
    /// Sub-query ranking for labelled motions (default on; candidates never use it).
    pub rivals: bool,
    /// Temporal suppression of automatic candidates: drop a candidate whose eq 15
    /// agreement with a better candidate of the same take exceeds this (default
    /// 0.5; `None` off). Labelled motions are never suppressed.
    pub suppress: Option<f64>,
    /// Baseline variance threshold (default p50).
    pub baseline: BaselineParams,
}

/// Checked [`RankParams`].
#[derive(Debug, Clone, PartialEq)]
pub struct ValidRankParams(RankParams);

impl std::ops::Deref for ValidRankParams {
    type Target = RankParams;
    fn deref(&self) -> &RankParams {
        &self.0
    }
}

impl Default for RankParams {
    /// The shipped ranking, as measured (docs/evaluation.md).
    fn default() -> Self {
        RankParams {
            method: Method::Clafic,
            query: QueryOverrides::default(),
            fusion: Fusion::default(),
            rivals: true,
            suppress: Some(0.5),
            baseline: BaselineParams::default(),
        }
    }
}

impl RankParams {
    /// Checks every field.
    pub fn check(self) -> Result<ValidRankParams, RankError> {
        let bad = |name, expected: &str| {
            Err(RankError::Param {
                name,
                expected: expected.to_string(),
            })
        };
        if let Some(t) = self.suppress
            && !(0.0..=1.0).contains(&t)
        {
            return bad("suppress", "an agreement in [0, 1]");
        }
        let f = &self.fusion;
        if f.weights.is_empty() {
            return bad("fusion", "at least one part");
        }
        if f.weights.iter().any(|w| !w.1.is_finite()) {
            return bad("fusion", "finite weights");
        }
        if !(f.duration_prior.is_finite() && f.duration_prior >= 0.0) {
            return bad("fusion.duration_prior", "a finite number >= 0");
        }
        let mut parts = f.parts();
        parts.sort();
        if parts.windows(2).any(|w| w[0] == w[1]) {
            return bad("fusion", "each part listed once");
        }
        Ok(ValidRankParams(self))
    }

    /// [`check`](Self::check) by reference.
    pub fn checked(&self) -> Result<ValidRankParams, RankError> {
        self.clone().check()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::Part;

    #[test]
    fn defaults_pass_and_bad_values_are_named() {
        assert!(RankParams::default().check().is_ok());
        let e = RankParams {
            suppress: Some(1.5),
            ..Default::default()
        }
        .check()
        .unwrap_err();
        assert!(e.to_string().contains("suppress"), "{e}");
        let twice = RankParams {
            fusion: Fusion {
                weights: vec![(Part::Whole, 1.0), (Part::Whole, 1.0)],
                duration_prior: 0.0,
            },
            ..Default::default()
        };
        assert!(twice.check().is_err());
        let neg = RankParams {
            fusion: Fusion {
                duration_prior: -1.0,
                ..Fusion::default()
            },
            ..Default::default()
        };
        assert!(neg.check().is_err());
    }
}
