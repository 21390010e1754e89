//! CLAFIC in the training set's own leading subspace (the "factor space").
//!
//! The exact routes of [`super::gram`] solve one eigenproblem of size
//! `min(n_j, dim)` per class: with thousands of labelled motions nearly every class
//! costs a full `dim x dim` (1755 x 1755 whole-body) decomposition, and training grew
//! far faster than the data. Every class's autocorrelation `R_j` is built from rows of
//! the same training matrix X, so one decomposition of X's autocorrelation gives an
//! orthonormal basis B (dim x r, descending energy) that holds nearly all of every
//! row; then each class needs only its rows' coordinates `z = B^T x` and an `r x r`
//! (or `n_j x n_j`) eigenproblem, with r a few hundred.
//!
//! What is lost is measured, not assumed: a class's exact energy `tr R_j = mean |x|^2`
//! comes from the rows themselves, the energy its coordinates keep from the small
//! problem, and their difference is the class's *residual*. d_j is chosen against the
//! exact energy (so a(d) is never overstated), and a class whose residual exceeds
//! [`FactorSpace::max_residual`] of its energy is solved on the exact route instead.
//! The measured comparison with the exact routes is in docs/performance.md ("Scale").

use super::clafic::{Subspace, check_features, gather};
use super::errors::SubspaceError;
use super::gram::{Route, fit_rows};
use super::params::{ClaficValidParams, Scaling};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par, Side};
use rayon::prelude::*;

/// How the shared basis is truncated and when a class leaves it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FactorSpace {
    /// The shared basis keeps the leading directions until the training rows' energy
    /// left out is at most this share of the total (dimensionless).
    pub global_residual: f64,
    /// A class whose rows keep less than `1 - max_residual` of their energy in the
    /// shared basis is solved exactly (dimensionless share of `tr R_j`).
    pub max_residual: f64,
    /// Below this many training rows the exact routes are cheap: fit exactly.
    pub min_rows: usize,
}

impl Default for FactorSpace {
    /// Measured on the synthetic 10,000-motion library (docs/performance.md, "Scale"): leaving out
    /// 1e-3 of the rows' energy keeps 243 of 1755 whole-body directions (1e-4 keeps
    /// 580 and costs 3x the time); no class of 512 or more rows then exceeds 5e-3.
    fn default() -> Self {
        FactorSpace {
            global_residual: 1e-3,
            max_residual: 5e-3,
            min_rows: 512,
        }
    }
}

/// An orthonormal basis of the training rows' leading subspace.
#[derive(Debug, Clone, PartialEq)]
pub struct SharedBasis {
    /// Feature dimension.
    pub dim: usize,
    /// Number of directions kept.
    pub r: usize,
    /// `dim x r`, column-major, in descending eigenvalue order of `X^T X`.
    pub basis: Vec<f32>,
    /// Eigenvalues of `X^T X / n` for the kept directions, descending (energy units
    /// of the scaled rows).
    pub eigenvalues: Vec<f64>,
    /// Share of the rows' energy outside the kept directions.
    pub residual: f64,
}

/// Output of [`ClaficValidParams::fit_shared`].
#[derive(Debug, Clone)]
pub struct SharedFit {
    /// One subspace per class.
    pub subspaces: Vec<Subspace>,
    /// The shared basis used (`None` when every class was fitted exactly).
    pub shared: Option<SharedBasis>,
    /// Classes fitted on the exact routes (few rows, or too much residual).
    pub exact_classes: Vec<usize>,
}

/// Every row of `features`, scaled, as f32 row-major `rows x dim`, with each scaled
/// row's energy `|x|^2` in f64 (1 or 0 with unit-length scaling).
pub(crate) fn scaled_rows(features: &[f32], dim: usize, scaling: Scaling) -> (Vec<f32>, Vec<f64>) {
    let mut x = Vec::with_capacity(features.len());
    let mut energy = Vec::with_capacity(features.len() / dim.max(1));
    for row in features.chunks_exact(dim) {
        let n2: f64 = row.iter().map(|&a| a as f64 * a as f64).sum();
        let s = match scaling {
            Scaling::Raw => 1.0,
            Scaling::UnitLength => {
                if n2 > 0.0 {
                    1.0 / n2.sqrt()
                } else {
                    0.0
                }
            }
        };
        x.extend(row.iter().map(|&a| (a as f64 * s) as f32));
        energy.push(n2 * s * s);
    }
    (x, energy)
}

/// The leading eigen-directions of `X^T X` of the scaled rows `x` (row-major
/// `n x dim`, f32), truncated to keep all but `residual_share` of the energy (0 keeps
/// every direction above `rel_floor` of the largest). Fewer rows than dimensions go
/// through the `n x n` Gram matrix in f64; otherwise `X^T X` (`dim x dim`) is formed
/// and decomposed in f32: the basis only has to hold the rows, and how well it does
/// is measured afterwards per class in f64 (the class residual).
pub fn shared_basis(
    x: &[f32],
    n: usize,
    dim: usize,
    residual_share: f64,
    rel_floor: f64,
) -> Result<SharedBasis, SubspaceError> {
    if n == 0 || dim == 0 {
        return Err(SubspaceError::ZeroEnergy(0));
    }
    if n < dim {
        let x64: Vec<f64> = x.iter().map(|&v| v as f64).collect();
        let xm = MatRef::from_row_major_slice(&x64, n, dim);
        let xt = MatRef::from_column_major_slice(&x64, dim, n);
        let mut g = Mat::<f64>::zeros(n, n);
        matmul(&mut g, Accum::Replace, xm, xt, 1.0, Par::rayon(0));
        let evd = g
            .self_adjoint_eigen(Side::Lower)
            .map_err(|_| SubspaceError::Eigen(0))?;
        let s: Vec<f64> = (0..n).map(|i| evd.S().column_vector()[i]).collect();
        let (keep, residual) = truncate(&s, residual_share, rel_floor)?;
        let r = keep.len();
        // u_k = X^T v_k / sqrt(mu_k), renormalised.
        let mut vs = Mat::<f64>::zeros(n, r);
        for (k, &i) in keep.iter().enumerate() {
            let sc = 1.0 / s[i].sqrt();
            for a in 0..n {
                vs[(a, k)] = evd.U()[(a, i)] * sc;
            }
        }
        let mut b = Mat::<f64>::zeros(dim, r);
        matmul(&mut b, Accum::Replace, xt, vs.as_ref(), 1.0, Par::rayon(0));
        let mut basis = vec![0.0f32; dim * r];
        for k in 0..r {
            let nrm = (0..dim).map(|i| b[(i, k)] * b[(i, k)]).sum::<f64>().sqrt();
            let sc = if nrm > 0.0 { 1.0 / nrm } else { 0.0 };
            for i in 0..dim {
                basis[k * dim + i] = (b[(i, k)] * sc) as f32;
            }
        }
        let inv_n = 1.0 / n as f64;
        return Ok(SharedBasis {
            dim,
            r,
            basis,
            eigenvalues: keep.iter().map(|&i| s[i] * inv_n).collect(),
            residual,
        });
    }
    let xm = MatRef::from_row_major_slice(x, n, dim);
    let xt = MatRef::from_column_major_slice(x, dim, n);
    let mut g = Mat::<f32>::zeros(dim, dim);
    matmul(&mut g, Accum::Replace, xt, xm, 1.0f32, Par::rayon(0));
    let evd = g
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| SubspaceError::Eigen(0))?;
    let s: Vec<f64> = (0..dim)
        .map(|i| evd.S().column_vector()[i] as f64)
        .collect();
    let (keep, residual) = truncate(&s, residual_share, rel_floor)?;
    let r = keep.len();
    let mut basis = vec![0.0f32; dim * r];
    for (k, &i) in keep.iter().enumerate() {
        for a in 0..dim {
            basis[k * dim + a] = evd.U()[(a, i)];
        }
    }
    let inv_n = 1.0 / n as f64;
    Ok(SharedBasis {
        dim,
        r,
        basis,
        eigenvalues: keep.iter().map(|&i| s[i] * inv_n).collect(),
        residual,
    })
}

/// Indices (descending eigenvalue) of the eigenvalues `s` (ascending, as faer returns
/// them) to keep, and the share of the energy left out.
fn truncate(
    s: &[f64],
    residual_share: f64,
    rel_floor: f64,
) -> Result<(Vec<usize>, f64), SubspaceError> {
    let m = s.len();
    let total: f64 = s.iter().map(|v| v.max(0.0)).sum();
    let top = s.last().copied().unwrap_or(0.0);
    if !(top.is_finite() && top > 0.0 && total > 0.0) {
        return Err(SubspaceError::ZeroEnergy(0));
    }
    let mut keep = Vec::new();
    let mut kept = 0.0;
    for i in (0..m).rev() {
        if s[i] <= rel_floor * top || s[i] <= 0.0 {
            break;
        }
        if residual_share > 0.0 && kept >= (1.0 - residual_share) * total {
            break;
        }
        kept += s[i];
        keep.push(i);
    }
    Ok((keep, ((total - kept) / total).max(0.0)))
}

/// Coordinates `Z = X B` (row-major `n x r`, f32) of the scaled rows in `basis`
/// (`dim x r`, column-major).
pub(crate) fn coordinates(x: &[f32], n: usize, dim: usize, basis: &[f32]) -> Vec<f32> {
    let r = basis.len() / dim.max(1);
    let xm = MatRef::from_row_major_slice(x, n, dim);
    let b = MatRef::from_column_major_slice(basis, dim, r);
    // Z^T (r x n) column-major is Z row-major.
    let mut z = vec![0.0f32; n * r];
    matmul(
        faer::MatMut::from_column_major_slice_mut(&mut z, r, n),
        Accum::Replace,
        b.transpose(),
        xm.transpose(),
        1.0f32,
        Par::rayon(0),
    );
    z
}

impl ClaficValidParams {
    /// Fit every class, the large ones in the shared basis of all the training rows
    /// (see the module documentation); `classes[j]` lists class j's rows. Equal to
    /// [`ClaficValidParams::fit`] when every class is small or poorly represented.
    pub fn fit_shared(
        &self,
        features: &[f32],
        dim: usize,
        classes: &[Vec<usize>],
        space: &FactorSpace,
    ) -> Result<SharedFit, SubspaceError> {
        let rows = check_features(features, dim)?;
        for (class, m) in classes.iter().enumerate() {
            if m.is_empty() {
                return Err(SubspaceError::EmptyClass(class));
            }
            if let Some(&row) = m.iter().find(|&&r| r >= rows) {
                return Err(SubspaceError::RowOutOfRange { class, row, rows });
            }
        }
        let large = classes.iter().any(|m| m.len() >= space.min_rows);
        if !large || rows == 0 {
            return Ok(SharedFit {
                subspaces: self.fit(features, dim, classes)?,
                shared: None,
                exact_classes: (0..classes.len()).collect(),
            });
        }
        let scaling = self.params().scaling;
        let (x, energy) = scaled_rows(features, dim, scaling);
        let shared = shared_basis(
            &x,
            rows,
            dim,
            space.global_residual,
            self.params().rel_floor,
        )?;
        let z = coordinates(&x, rows, dim, &shared.basis);
        let fits: Vec<Result<(Subspace, bool), SubspaceError>> = classes
            .par_iter()
            .enumerate()
            .map(|(j, m)| {
                if m.len() >= space.min_rows
                    && let Some(s) = self.fit_in_basis(&energy, &z, &shared, m, space, j)?
                {
                    return Ok((s, false));
                }
                let xj = gather(features, dim, m, scaling);
                let raw = fit_rows(self, &xj, m.len(), dim, Route::Auto, j, None)?;
                let trace = raw.eigenvalues.iter().sum();
                Ok((
                    Subspace {
                        dim,
                        basis: raw.basis.iter().map(|&v| v as f32).collect(),
                        eigenvalues: raw.eigenvalues,
                        trace,
                        n_samples: m.len(),
                    },
                    true,
                ))
            })
            .collect();
        let mut subspaces = Vec::with_capacity(classes.len());
        let mut exact_classes = Vec::new();
        for (j, f) in fits.into_iter().enumerate() {
            let (s, exact) = f?;
            if exact {
                exact_classes.push(j);
            }
            subspaces.push(s);
        }
        Ok(SharedFit {
            subspaces,
            shared: Some(shared),
            exact_classes,
        })
    }

    /// One class in the shared basis, or `None` when its residual is too large.
    fn fit_in_basis(
        &self,
        energy: &[f64],
        z: &[f32],
        shared: &SharedBasis,
        members: &[usize],
        space: &FactorSpace,
        class: usize,
    ) -> Result<Option<Subspace>, SubspaceError> {
        let (dim, r) = (shared.dim, shared.r);
        let n = members.len();
        let inv_n = 1.0 / n as f64;
        let trace: f64 = members.iter().map(|&i| energy[i]).sum::<f64>() * inv_n;
        if trace.is_nan() || trace <= 0.0 {
            return Err(SubspaceError::ZeroEnergy(class));
        }
        let zj: Vec<f64> = members
            .iter()
            .flat_map(|&i| z[i * r..(i + 1) * r].iter().map(|&v| v as f64))
            .collect();
        // The class's problem in coordinates: exact route on z (r columns).
        let raw = fit_rows(self, &zj, n, r, Route::Auto, class, Some(trace))?;
        let kept: f64 = raw.eigenvalues.iter().sum();
        if trace - kept > space.max_residual * trace {
            return Ok(None);
        }
        let d = raw.basis.len() / r;
        // Back to feature space: u = B w, renormalised (B is orthonormal, so only
        // rounding moves |u| from 1).
        let b64: Vec<f64> = shared.basis.iter().map(|&v| v as f64).collect();
        let b = MatRef::from_column_major_slice(&b64, dim, r);
        let w = MatRef::from_column_major_slice(&raw.basis, r, d);
        let mut u = Mat::<f64>::zeros(dim, d);
        matmul(&mut u, Accum::Replace, b, w, 1.0, Par::Seq);
        let mut basis = Vec::with_capacity(dim * d);
        for k in 0..d {
            let nrm = (0..dim).map(|i| u[(i, k)] * u[(i, k)]).sum::<f64>().sqrt();
            let sc = if nrm > 0.0 { 1.0 / nrm } else { 0.0 };
            basis.extend((0..dim).map(|i| (u[(i, k)] * sc) as f32));
        }
        Ok(Some(Subspace {
            dim,
            basis,
            eigenvalues: raw.eigenvalues,
            trace,
            n_samples: n,
        }))
    }
}
