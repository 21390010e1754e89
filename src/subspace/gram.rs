//! The two eigen routes of CLAFIC.
//!
//! The autocorrelation `R = (1/n) X^T X` (dim x dim) has rank <= n. When n < dim the
//! same non-zero spectrum comes from the n x n Gram matrix `G = X X^T`: if
//! `G v = mu v`, then `u = X^T v / sqrt(mu)` is a unit eigenvector of R with eigenvalue
//! `mu / n`. That costs O(n^2 dim + n^3) instead of O(dim^2 n + dim^3).
//! All arithmetic here is f64; bases are rounded to f32 only when stored.

use super::errors::SubspaceError;
use super::params::ClaficValidParams;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par, Side};

/// Which eigenproblem to solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Route {
    /// Gram when n < dim, direct otherwise.
    Auto,
    /// n x n Gram matrix.
    Gram,
    /// dim x dim autocorrelation.
    Direct,
}

/// Output of one eigen route: basis (dim x d, column-major, f64) and the positive
/// eigenvalues of R in descending order.
pub(crate) struct RawBasis {
    pub basis: Vec<f64>,
    pub eigenvalues: Vec<f64>,
}

/// Eigenvalues (ascending, as faer returns them) and eigenvectors of a symmetric matrix,
/// returned in descending order with the relative floor applied.
fn eigen_desc(
    a: MatRef<'_, f64>,
    floor: f64,
    class: usize,
) -> Result<(Vec<f64>, Mat<f64>), SubspaceError> {
    let evd = a
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| SubspaceError::Eigen(class))?;
    let s = evd.S().column_vector();
    let n = s.nrows();
    let u = evd.U();
    let lmax = if n > 0 { s[n - 1].max(0.0) } else { 0.0 };
    if !lmax.is_finite() {
        return Err(SubspaceError::Eigen(class));
    }
    let cut = lmax * floor;
    let mut vals = Vec::with_capacity(n);
    for i in (0..n).rev() {
        let l = s[i];
        if l > cut && l > 0.0 {
            vals.push(l);
        } else {
            break;
        }
    }
    let r = vals.len();
    let mut vecs = Mat::<f64>::zeros(u.nrows(), r);
    for (k, i) in (n - r..n).rev().enumerate() {
        for row in 0..u.nrows() {
            vecs[(row, k)] = u[(row, i)];
        }
    }
    Ok((vals, vecs))
}

/// Fit one class from its scaled samples `x` (row-major n x dim, f64), choosing d
/// against the energy `total` when given (the class's exact
/// `tr R` when `x` holds only its coordinates in a subspace) instead of the sum of
/// the eigenvalues found.
pub(crate) fn fit_rows(
    params: &ClaficValidParams,
    x: &[f64],
    n: usize,
    dim: usize,
    route: Route,
    class: usize,
    total: Option<f64>,
) -> Result<RawBasis, SubspaceError> {
    let choose = |eig: &[f64]| match total {
        Some(t) => params.choose_dim_of(eig, t),
        None => params.choose_dim(eig),
    };
    if n == 0 {
        return Err(SubspaceError::EmptyClass(class));
    }
    let use_gram = match route {
        Route::Auto => n < dim,
        Route::Gram => true,
        Route::Direct => false,
    };
    let floor = params.params().rel_floor;
    // X as n x dim (row-major) and X^T as dim x n (the same memory read column-major).
    let xm = MatRef::from_row_major_slice(x, n, dim);
    let xt = MatRef::from_column_major_slice(x, dim, n);
    let inv_n = 1.0 / n as f64;
    if use_gram {
        let mut g = Mat::<f64>::zeros(n, n);
        matmul(&mut g, Accum::Replace, xm, xt, 1.0, Par::Seq);
        let (mu, v) = eigen_desc(g.as_ref(), floor, class)?;
        if mu.is_empty() {
            return Err(SubspaceError::ZeroEnergy(class));
        }
        let eig_r: Vec<f64> = mu.iter().map(|m| m * inv_n).collect();
        let d = choose(&eig_r);
        let mut vs = Mat::<f64>::zeros(n, d);
        for k in 0..d {
            let s = 1.0 / mu[k].sqrt();
            for i in 0..n {
                vs[(i, k)] = v[(i, k)] * s;
            }
        }
        let mut u = Mat::<f64>::zeros(dim, d);
        matmul(&mut u, Accum::Replace, xt, vs.as_ref(), 1.0, Par::Seq);
        let mut basis = Vec::with_capacity(dim * d);
        for k in 0..d {
            // Renormalise: rounding in small eigenvalues would otherwise leak into |u|.
            let col: Vec<f64> = (0..dim).map(|i| u[(i, k)]).collect();
            let nrm = col.iter().map(|a| a * a).sum::<f64>().sqrt();
            let s = if nrm > 0.0 { 1.0 / nrm } else { 0.0 };
            basis.extend(col.iter().map(|a| a * s));
        }
        Ok(RawBasis {
            basis,
            eigenvalues: eig_r,
        })
    } else {
        let mut r = Mat::<f64>::zeros(dim, dim);
        matmul(&mut r, Accum::Replace, xt, xm, inv_n, Par::Seq);
        let (lam, u) = eigen_desc(r.as_ref(), floor, class)?;
        if lam.is_empty() {
            return Err(SubspaceError::ZeroEnergy(class));
        }
        let d = choose(&lam);
        let mut basis = Vec::with_capacity(dim * d);
        for k in 0..d {
            basis.extend((0..dim).map(|i| u[(i, k)]));
        }
        Ok(RawBasis {
            basis,
            eigenvalues: lam,
        })
    }
}
