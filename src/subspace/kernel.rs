//! RBF-kernel CLAFIC through an explicit Nystrom feature map.
//!
//! Kernel CLAFIC (method.md 12, "V + RBF kernel") replaces each class's subspace of
//! the feature space by the principal subspace of its members in the RBF kernel's
//! feature space: `S_j(x) = |A_j^T k_j(x)|^2`, with `k_j(x)` the kernel values of x
//! against the class's members and `A_j` the kernel matrix's leading eigenvectors over
//! `sqrt(lambda)`. Scoring that directly costs a kernel evaluation against every
//! member of every class per row.
//!
//! Instead every row is mapped once to `phi(x) = W^T k_L(x)`, the kernel values
//! against m landmark rows L times `W = A Lambda^{-1/2}` of the landmarks' own kernel
//! matrix `K_LL = A Lambda A^T`. Then `phi(x)^T phi(y) = k_L(x)^T K_LL^+ k_L(y)`, the
//! kernel projected onto the landmarks' span; with every training row a landmark this
//! is exact for the training rows, every class's kernel principal subspace lies in the
//! span, and linear CLAFIC on `phi` (raw scaling) gives exactly the kernel CLAFIC
//! scores. With more training rows than [`RbfParams::max_landmarks`], an even spread
//! of exactly that many stands for the rest (the Nystrom approximation).
//!
//! Rows are scaled to unit length first (configuration V's scaling), so
//! `|x - l|^2 = 2 - 2 x.l` and `k(x, x) = 1`: every mapped row has length at most 1.
//! The width `gamma = gscale / median |x_a - x_b|^2` over training pairs makes the
//! kernel free of the features' units.

use super::errors::SubspaceError;
use crate::linalg::exp::exp_in_place;
use crate::linalg::simd::norm2_f64;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par, Side};
use serde::{Deserialize, Serialize};

/// Unchecked parameters of the RBF map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RbfParams {
    /// Kernel width as a multiple of `1 / median squared distance` (dimensionless).
    pub gscale: f64,
    /// Most landmark rows (an even spread of the training rows beyond that).
    pub max_landmarks: usize,
    /// Landmark kernel eigenvalues below `rel_floor * lambda_max` are dropped (their
    /// directions are rounding, and W divides by `sqrt(lambda)`).
    pub rel_floor: f64,
}

impl Default for RbfParams {
    /// numpy's "V + RBF kernel": gscale 1; eigenvalues below 1e-6 of the largest
    /// dropped. At most 256 landmarks: a cost guard, chosen by cost (every row costs
    /// `2 m dim` multiply-adds for its kernel values plus `m r` for W, and the model's
    /// space has up to m dimensions, so training and indexing grow with m). The cost
    /// targets are a dictionary within 2x linear CLAFIC's and training within 10 s
    /// for 10^4 labelled motions; at that size (synth 33 x 60, one run each)
    /// 1,024 landmarks took 42.4 s to train and segmented 5.6x slower than linear
    /// CLAFIC, 256 took 8.9 s and 1.96x. Public folds of more than 256 training rows
    /// (up to about 300) use 256 of them: the rule of docs/evaluation.md gives 0.8583
    /// with 256 landmarks against 0.8606 with 1,024.
    fn default() -> Self {
        RbfParams {
            gscale: 1.0,
            max_landmarks: 256,
            rel_floor: 1e-6,
        }
    }
}

impl RbfParams {
    /// Validates the parameters.
    pub fn check(&self) -> Result<(), SubspaceError> {
        if !(self.gscale.is_finite() && self.gscale > 0.0) {
            return Err(SubspaceError::InvalidKernel(
                "gscale must be finite and > 0",
            ));
        }
        if self.max_landmarks < 2 {
            return Err(SubspaceError::InvalidKernel("max_landmarks must be >= 2"));
        }
        if !(self.rel_floor > 0.0 && self.rel_floor < 1.0) {
            return Err(SubspaceError::InvalidKernel("rel_floor must be in (0, 1)"));
        }
        Ok(())
    }

    /// Validates and fits the map on the training rows `features` (row-major, `dim`
    /// per row).
    pub fn fit(&self, features: &[f32], dim: usize) -> Result<RbfMap, SubspaceError> {
        self.check()?;
        if dim == 0 || !features.len().is_multiple_of(dim) {
            return Err(SubspaceError::DimensionMismatch {
                len: features.len(),
                dim,
            });
        }
        // A zero row has no direction (it scores 0 everywhere, as in linear CLAFIC
        // with unit-length scaling), so it is never a landmark.
        let directed: Vec<&[f32]> = features
            .chunks_exact(dim)
            .filter(|r| r.iter().any(|&v| v != 0.0))
            .collect();
        if directed.is_empty() {
            return Err(SubspaceError::InvalidKernel(
                "no training row has a direction (all are zero vectors)",
            ));
        }
        // Exactly min(n, max_landmarks) rows, evenly spread: row floor(i n / m).
        let n = directed.len();
        let want = n.min(self.max_landmarks);
        let mut landmarks: Vec<f32> = Vec::with_capacity(want * dim);
        for i in 0..want {
            push_unit(&mut landmarks, directed[i * n / want]);
        }
        let m = landmarks.len() / dim;
        // Gram of the unit landmarks in f64: the kernel matrix must be positive
        // semi-definite to the precision W is built with.
        let l64: Vec<f64> = landmarks.iter().map(|&v| v as f64).collect();
        let lm = MatRef::from_row_major_slice(&l64, m, dim);
        let lt = MatRef::from_column_major_slice(&l64, dim, m);
        let mut g = Mat::<f64>::zeros(m, m);
        matmul(&mut g, Accum::Replace, lm, lt, 1.0, Par::rayon(0));
        let mut d2: Vec<f64> = Vec::with_capacity(m * (m - 1) / 2);
        for a in 0..m {
            for b in 0..a {
                d2.push((g[(a, a)] + g[(b, b)] - 2.0 * g[(a, b)]).max(0.0));
            }
        }
        let gamma = self.gscale / kernel_scale(&mut d2);
        let k = Mat::<f64>::from_fn(m, m, |a, b| {
            (-gamma * (g[(a, a)] + g[(b, b)] - 2.0 * g[(a, b)]).max(0.0)).exp()
        });
        let evd = k
            .self_adjoint_eigen(Side::Lower)
            .map_err(|_| SubspaceError::Eigen(0))?;
        let s: Vec<f64> = (0..m).map(|i| evd.S().column_vector()[i]).collect();
        let top = s.iter().cloned().fold(0.0, f64::max);
        let keep: Vec<usize> = (0..m)
            .rev()
            .filter(|&i| s[i] > top * self.rel_floor)
            .collect();
        let r = keep.len();
        // W: m x r, column-major, column k = a_k / sqrt(lambda_k) (descending lambda).
        let mut w = vec![0.0f32; m * r];
        for (c, &i) in keep.iter().enumerate() {
            let sc = 1.0 / s[i].sqrt();
            for a in 0..m {
                w[c * m + a] = (evd.U()[(a, i)] * sc) as f32;
            }
        }
        Ok(RbfMap {
            dim,
            m,
            r,
            gamma,
            landmarks,
            w,
        })
    }
}

/// Smallest squared distance the width is relative to (unit rows, so distances lie in
/// [0, 4]). Rows are mapped in f32 as `2 - 2 x.l`, which carries about `5e-6` of
/// rounding at 1,755 dimensions; with the width relative to `1e-3` at least, that
/// rounding moves a kernel value's exponent by at most 0.5 %. (Real training sets have
/// medians near 0.7; near-duplicate rows had medians of 1e-12, and the rounding alone
/// then sent every kernel value to 0.)
const MIN_SCALE: f64 = 1e-3;

/// The squared distance the width is relative to: the median over the pairs `d2`;
/// when most pairs are duplicates (median 0) the median of the distinct ones; when
/// every row is the same direction, 1 (the kernel is then constant whatever the width).
/// Never below [`MIN_SCALE`].
fn kernel_scale(d2: &mut Vec<f64>) -> f64 {
    raw_scale(d2).max(MIN_SCALE)
}

fn raw_scale(d2: &mut Vec<f64>) -> f64 {
    let median = |v: &mut [f64]| -> f64 {
        if v.is_empty() {
            return 0.0;
        }
        let mid = v.len() / 2;
        *v.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1
    };
    let m = median(d2);
    if m.is_finite() && m > 0.0 {
        return m;
    }
    d2.retain(|&v| v > 0.0);
    let m = median(d2);
    if m.is_finite() && m > 0.0 { m } else { 1.0 }
}

fn push_unit(out: &mut Vec<f32>, row: &[f32]) {
    let n2: f64 = row.iter().map(|&a| a as f64 * a as f64).sum();
    let s = if n2 > 0.0 { 1.0 / n2.sqrt() } else { 0.0 };
    out.extend(row.iter().map(|&a| (a as f64 * s) as f32));
}

/// Caller-owned scratch of [`RbfMap::map_into_with`].
#[derive(Debug, Clone, Default)]
pub struct KernelScratch {
    k: Vec<f32>,
    inv: Vec<f32>,
}

/// A fitted Nystrom map `x -> W^T k_L(x / |x|)`.
#[derive(Debug, Clone, PartialEq)]
pub struct RbfMap {
    /// Input feature dimension.
    pub dim: usize,
    /// Landmark rows.
    pub m: usize,
    /// Output dimension (landmark kernel eigenvalues kept).
    pub r: usize,
    /// Kernel width, 1 / (squared unit-feature distance).
    pub gamma: f64,
    /// `m x dim`, row-major, unit length.
    pub landmarks: Vec<f32>,
    /// `m x r`, column-major.
    pub w: Vec<f32>,
}

impl RbfMap {
    /// Maps the rows of `features` (row-major, `dim` per row) into `out` (row-major,
    /// `r` per row). A zero row has no direction and maps to zero (it scores 0
    /// everywhere, as with linear unit-length CLAFIC); a non-finite value is an error
    /// naming its row.
    pub fn map_into(&self, features: &[f32], out: &mut [f32]) -> Result<(), SubspaceError> {
        self.map_into_with(features, out, &mut KernelScratch::default())
    }

    /// [`RbfMap::map_into`] with caller-owned scratch (reused across calls in a hot
    /// loop: the kernel values of a block are `512 m` floats).
    pub fn map_into_with(
        &self,
        features: &[f32],
        out: &mut [f32],
        scratch: &mut KernelScratch,
    ) -> Result<(), SubspaceError> {
        let dim = self.dim;
        if !features.len().is_multiple_of(dim) {
            return Err(SubspaceError::DimensionMismatch {
                len: features.len(),
                dim,
            });
        }
        let n = features.len() / dim;
        if out.len() != n * self.r {
            return Err(SubspaceError::DimensionMismatch {
                len: out.len(),
                dim: self.r,
            });
        }
        const BLOCK: usize = 512;
        scratch.k.resize(BLOCK.min(n) * self.m, 0.0);
        for (bi, (blk, o)) in features
            .chunks(BLOCK * dim)
            .zip(out.chunks_mut(BLOCK * self.r))
            .enumerate()
        {
            let b = blk.len() / dim;
            // 1 / |x| per row, which also finds non-finite rows: a sum of squared
            // finite f32 values is finite in f64. (A NaN would otherwise vanish in the
            // clamp below and score as a row on a landmark.)
            scratch.inv.clear();
            for (i, row) in blk.chunks_exact(dim).enumerate() {
                let n2 = norm2_f64(row);
                if !n2.is_finite() {
                    return Err(SubspaceError::NonFinite {
                        row: bi * BLOCK + i,
                    });
                }
                scratch.inv.push(if n2 > 0.0 {
                    (1.0 / n2.sqrt()) as f32
                } else {
                    0.0
                });
            }
            let kb = &mut scratch.k[..b * self.m];
            // x.l for every landmark (m x b, column-major), on the unscaled rows.
            matmul(
                MatMut::from_column_major_slice_mut(kb, self.m, b),
                Accum::Replace,
                MatRef::from_row_major_slice(&self.landmarks, self.m, dim),
                MatRef::from_column_major_slice(blk, dim, b),
                1.0f32,
                Par::Seq,
            );
            self.phi_from_dots(kb, &scratch.inv, o);
        }
        Ok(())
    }

    /// The mapped rows of b rows from their landmark dot products: `dots` holds
    /// `x.l` (m x b, column-major, on the unscaled rows) and is overwritten by the
    /// kernel values; `inv_norm` is `1 / |x|` per row (0: no direction, the mapped
    /// row is zero); `out` receives `phi` (b x r, row-major). Shared by
    /// [`RbfMap::map_into_with`] and the candidates' per-frame route, which gets
    /// its dot products from its own tables.
    pub(crate) fn phi_from_dots(&self, dots: &mut [f32], inv_norm: &[f32], out: &mut [f32]) {
        let b = inv_norm.len();
        let gamma = self.gamma as f32;
        for (col, &inv) in dots.chunks_exact_mut(self.m).zip(inv_norm) {
            if inv.is_nan() || inv <= 0.0 {
                // No direction: no kernel value, so the mapped row is zero.
                col.fill(0.0);
                continue;
            }
            for v in col.iter_mut() {
                // |x/|x| - l|^2 = 2 - 2 x.l / |x| for a unit landmark; rounding
                // below zero is clamped.
                *v = -gamma * (2.0 - 2.0 * *v * inv).max(0.0);
            }
            exp_in_place(col);
        }
        // phi = W^T k: (r x b) column-major = row-major b x r.
        matmul(
            MatMut::from_column_major_slice_mut(&mut out[..b * self.r], self.r, b),
            Accum::Replace,
            MatRef::from_column_major_slice(&self.w, self.m, self.r).transpose(),
            MatRef::from_column_major_slice(&dots[..b * self.m], self.m, b),
            1.0f32,
            Par::Seq,
        );
    }

    /// [`RbfMap::map_into`] into a new vector.
    pub fn map(&self, features: &[f32]) -> Result<Vec<f32>, SubspaceError> {
        let mut out = vec![0.0f32; features.len() / self.dim.max(1) * self.r];
        self.map_into(features, &mut out)?;
        Ok(out)
    }
}
