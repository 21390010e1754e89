//! CLAFIC: one subspace per class from the autocorrelation of its samples (paper eqs 7-9).

use super::errors::SubspaceError;
use super::gram::{Route, fit_rows};
use super::params::{ClaficParams, ClaficValidParams, Scaling};
use rayon::prelude::*;

/// The subspace of one class.
#[derive(Debug, Clone, PartialEq)]
pub struct Subspace {
    /// Feature dimension.
    pub dim: usize,
    /// Orthonormal basis, `dim x d` column-major: basis vector k is
    /// `basis[k*dim .. (k+1)*dim]`, in descending eigenvalue order.
    pub basis: Vec<f32>,
    /// All positive eigenvalues of R = (1/n) sum x x^T (above the floor), descending.
    /// Units: squared feature units (dimensionless with unit-length x).
    pub eigenvalues: Vec<f64>,
    /// The class's energy `tr R` (squared feature units): the sum of `eigenvalues`
    /// when the class was solved exactly, more when it was solved in a shared basis
    /// that lists only the leading ones ([`super::factor_space`]).
    pub trace: f64,
    /// Number of training samples n_j.
    pub n_samples: usize,
}

impl Subspace {
    /// Subspace size d_j.
    pub fn d(&self) -> usize {
        self.basis.len().checked_div(self.dim).unwrap_or(0)
    }

    /// Cumulative contribution a(d_j) actually kept (eq 8).
    pub fn contribution(&self) -> f64 {
        let total = self.trace;
        if total <= 0.0 {
            return 0.0;
        }
        self.eigenvalues.iter().take(self.d()).sum::<f64>() / total
    }

    /// Similarity `S(x) = sum_k (x^T u_k)^2` (eq 9), with x scaled as given.
    /// Returns `None` when `x.len() != dim`.
    pub fn similarity(&self, x: &[f32], scaling: Scaling) -> Option<f64> {
        if x.len() != self.dim {
            return None;
        }
        let scale = match scaling {
            Scaling::Raw => 1.0,
            Scaling::UnitLength => {
                let n2: f64 = x.iter().map(|&a| (a as f64) * (a as f64)).sum();
                if n2 > 0.0 { 1.0 / n2 } else { 0.0 }
            }
        };
        let mut s = 0.0;
        for u in self.basis.chunks_exact(self.dim) {
            let p: f64 = u.iter().zip(x).map(|(&a, &b)| a as f64 * b as f64).sum();
            s += p * p;
        }
        Some(s * scale)
    }

    /// The projector `U U^T` (dim x dim, row-major, f64); for tests and diagnostics.
    pub fn projector(&self) -> Vec<f64> {
        let dim = self.dim;
        let mut p = vec![0.0; dim * dim];
        for u in self.basis.chunks_exact(dim) {
            for i in 0..dim {
                for j in 0..dim {
                    p[i * dim + j] += u[i] as f64 * u[j] as f64;
                }
            }
        }
        p
    }
}

/// Check that `features` is a finite `rows x dim` matrix; returns rows.
pub fn check_features(features: &[f32], dim: usize) -> Result<usize, SubspaceError> {
    if dim == 0 {
        return Err(SubspaceError::ZeroDimension);
    }
    if !features.len().is_multiple_of(dim) {
        return Err(SubspaceError::DimensionMismatch {
            len: features.len(),
            dim,
        });
    }
    for (row, r) in features.chunks_exact(dim).enumerate() {
        if !r.iter().all(|v| v.is_finite()) {
            return Err(SubspaceError::NonFinite { row });
        }
    }
    Ok(features.len() / dim)
}

/// Gather rows `idx` of `features`, scaled, as f64 row-major.
pub(crate) fn gather(features: &[f32], dim: usize, idx: &[usize], scaling: Scaling) -> Vec<f64> {
    let mut x = Vec::with_capacity(idx.len() * dim);
    for &r in idx {
        let row = &features[r * dim..(r + 1) * dim];
        let s = match scaling {
            Scaling::Raw => 1.0,
            Scaling::UnitLength => {
                let n2: f64 = row.iter().map(|&a| (a as f64) * (a as f64)).sum();
                if n2 > 0.0 { 1.0 / n2.sqrt() } else { 0.0 }
            }
        };
        x.extend(row.iter().map(|&a| a as f64 * s));
    }
    x
}

impl ClaficValidParams {
    /// Fit one class from its member rows, choosing the eigen route explicitly.
    /// `class` only labels errors.
    pub fn fit_class_route(
        &self,
        features: &[f32],
        dim: usize,
        members: &[usize],
        route: Route,
        class: usize,
    ) -> Result<Subspace, SubspaceError> {
        let rows = check_features(features, dim)?;
        self.fit_unchecked(features, dim, rows, members, route, class)
    }

    fn fit_unchecked(
        &self,
        features: &[f32],
        dim: usize,
        rows: usize,
        members: &[usize],
        route: Route,
        class: usize,
    ) -> Result<Subspace, SubspaceError> {
        if members.is_empty() {
            return Err(SubspaceError::EmptyClass(class));
        }
        if let Some(&row) = members.iter().find(|&&r| r >= rows) {
            return Err(SubspaceError::RowOutOfRange { class, row, rows });
        }
        let x = gather(features, dim, members, self.params().scaling);
        let raw = fit_rows(self, &x, members.len(), dim, route, class, None)?;
        Ok(Subspace {
            dim,
            basis: raw.basis.iter().map(|&v| v as f32).collect(),
            trace: raw.eigenvalues.iter().sum(),
            eigenvalues: raw.eigenvalues,
            n_samples: members.len(),
        })
    }

    /// Fit every class in parallel (rayon). `features` is row-major `rows x dim`;
    /// `classes[j]` lists the training rows whose name contains class j.
    pub fn fit(
        &self,
        features: &[f32],
        dim: usize,
        classes: &[Vec<usize>],
    ) -> Result<Vec<Subspace>, SubspaceError> {
        let rows = check_features(features, dim)?;
        classes
            .par_iter()
            .enumerate()
            .map(|(j, m)| self.fit_unchecked(features, dim, rows, m, Route::Auto, j))
            .collect()
    }
}

impl ClaficParams {
    /// Check the parameters, then fit every class (see [`ClaficValidParams::fit`]).
    pub fn fit(
        &self,
        features: &[f32],
        dim: usize,
        classes: &[Vec<usize>],
    ) -> Result<Vec<Subspace>, SubspaceError> {
        self.check()?.fit(features, dim, classes)
    }
}
