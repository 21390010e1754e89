//! Hyper-parameters of CLAFIC, checked before fitting (linfa style).

use super::errors::SubspaceError;
use serde::{Deserialize, Serialize};

/// How the subspace size d_j is chosen from the cumulative contribution
/// `a(m) = sum_{k<=m} lambda_k / sum_k lambda_k` (paper eq 8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DimRule {
    /// The paper's literal rule: the largest d with `a(d) <= kappa`, at least 1.
    /// On raw features this usually gives d = 1 (method.md section 11).
    LargestBelow,
    /// The smallest d with `a(d) >= kappa`: keeps at least a `kappa` share of the energy.
    SmallestAbove,
}

/// How each feature vector is scaled before it enters the autocorrelation
/// and before it is scored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Scaling {
    /// Use x as it is (the paper). Scores then grow with |x|^2.
    Raw,
    /// Divide x by its Euclidean length (classic CLAFIC); scores lie in [0, 1].
    /// A zero vector stays zero (it has no direction and scores 0 everywhere).
    UnitLength,
}

/// Unchecked CLAFIC hyper-parameters. Call [`ClaficParams::check`] (or `fit`, which checks).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ClaficParams {
    /// Share of the energy (eigenvalue sum) that decides d_j, in (0, 1].
    pub kappa: f64,
    /// Which side of kappa d_j is taken on.
    pub rule: DimRule,
    /// Scaling of x.
    pub scaling: Scaling,
    /// Optional cap on d_j (memory / speed guard); `None` = no cap.
    pub max_dim: Option<usize>,
    /// Eigenvalues below `rel_floor * lambda_max` are treated as zero (numerical rank);
    /// they never enter a basis, because the Gram route divides by sqrt(lambda).
    pub rel_floor: f64,
}

impl Default for ClaficParams {
    /// The default configuration "V": unit-length x, smallest d with a(d) >= 0.95.
    fn default() -> Self {
        Self {
            kappa: 0.95,
            rule: DimRule::SmallestAbove,
            scaling: Scaling::UnitLength,
            max_dim: None,
            rel_floor: 1e-9,
        }
    }
}

impl ClaficParams {
    /// Same as `Default`.
    pub fn new() -> Self {
        Self::default()
    }
    /// The paper's literal setting: raw x, largest d with a(d) <= 0.9.
    pub fn paper() -> Self {
        Self {
            kappa: 0.9,
            rule: DimRule::LargestBelow,
            scaling: Scaling::Raw,
            ..Self::default()
        }
    }
    /// Set kappa.
    pub fn kappa(mut self, kappa: f64) -> Self {
        self.kappa = kappa;
        self
    }
    /// Set the d rule.
    pub fn rule(mut self, rule: DimRule) -> Self {
        self.rule = rule;
        self
    }
    /// Set the scaling of x.
    pub fn scaling(mut self, scaling: Scaling) -> Self {
        self.scaling = scaling;
        self
    }
    /// Cap d_j.
    pub fn max_dim(mut self, max_dim: Option<usize>) -> Self {
        self.max_dim = max_dim;
        self
    }
    /// Set the relative eigenvalue floor.
    pub fn rel_floor(mut self, rel_floor: f64) -> Self {
        self.rel_floor = rel_floor;
        self
    }
    /// Validate the parameters.
    pub fn check(&self) -> Result<ClaficValidParams, SubspaceError> {
        if !(self.kappa > 0.0 && self.kappa <= 1.0) {
            return Err(SubspaceError::InvalidKappa(self.kappa));
        }
        if !(self.rel_floor >= 0.0 && self.rel_floor < 1.0) {
            return Err(SubspaceError::InvalidFloor(self.rel_floor));
        }
        if self.max_dim == Some(0) {
            return Err(SubspaceError::InvalidMaxDim);
        }
        Ok(ClaficValidParams(*self))
    }
}

/// Parameters that passed [`ClaficParams::check`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClaficValidParams(pub(crate) ClaficParams);

impl ClaficValidParams {
    /// The checked parameters.
    pub fn params(&self) -> &ClaficParams {
        &self.0
    }

    /// Choose d from eigenvalues sorted in descending order (already floored to >= 0).
    /// Returns at least 1 when any eigenvalue is positive, never more than the
    /// number of positive eigenvalues or `max_dim`.
    pub fn choose_dim(&self, eig_desc: &[f64]) -> usize {
        let rank = eig_desc.iter().take_while(|&&l| l > 0.0).count();
        self.choose_dim_of(eig_desc, eig_desc[..rank].iter().sum())
    }

    /// [`ClaficValidParams::choose_dim`] against a given total energy `total`
    /// (`tr R`), which may exceed the sum of the eigenvalues listed: the leading
    /// eigenvalues of a problem solved in a subspace (see [`super::factor_space`]).
    /// With only some of the energy listed, `SmallestAbove` may find no d reaching
    /// kappa and then keeps every listed direction.
    pub fn choose_dim_of(&self, eig_desc: &[f64], total: f64) -> usize {
        let p = &self.0;
        let rank = eig_desc.iter().take_while(|&&l| l > 0.0).count();
        if rank == 0 || total.is_nan() || total <= 0.0 {
            return 0;
        }
        // Tolerance so that a(d) == kappa up to rounding counts as equal.
        let tol = 1e-12;
        let mut cum = 0.0;
        let d = match p.rule {
            DimRule::LargestBelow => {
                let mut best = 1;
                for (i, &l) in eig_desc[..rank].iter().enumerate() {
                    cum += l;
                    if cum / total <= p.kappa + tol {
                        best = i + 1;
                    } else {
                        break;
                    }
                }
                best
            }
            DimRule::SmallestAbove => {
                let mut d = rank;
                for (i, &l) in eig_desc[..rank].iter().enumerate() {
                    cum += l;
                    if cum / total >= p.kappa - tol {
                        d = i + 1;
                        break;
                    }
                }
                d
            }
        };
        let d = d.clamp(1, rank);
        match p.max_dim {
            Some(m) => d.min(m),
            None => d,
        }
    }
}
