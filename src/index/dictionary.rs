//! The identification dictionary (paper eq 10): one row per registered motion, one column
//! per class, `S_ij = S_j(x_i) = sum_k (x_i^T u_jk)^2` (eq 9).
//!
//! Rows are computed in blocks as one f32 matrix product `X (rows x dim) * U (dim x sum d)`
//! (faer), then squared and summed per class. The result is stored column-major (one
//! contiguous `Vec<f32>` per class) because a query reads only its own few columns.
//! With unit-length scaling each row is divided by `|x|^2` after the product, which is the
//! same as normalising x first.

use super::model::Model;
use super::tile_route::TileRoute;
use super::{IndexError, check_shape};
use crate::linalg::simd::norm2_f64;
use crate::linalg::{TileScratch, amx, tile_gemm};
use crate::words::ClassMode;
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::new());
}

/// Rows per block of the product; the projection scratch is `BLOCK x total_d` f32.
pub const BLOCK: usize = 512;

/// Per-row statistics of the Z-normed similarities over one mode's T-norm cohort
/// (classes with >= `min_tnorm_count` training motions). A query removes its own classes
/// from these exactly (see [`super::znorm::tnorm_excluding`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RowStats {
    /// Number of cohort classes.
    pub cohort: usize,
    /// Mean of the row's Z-values over the cohort.
    pub mean: Vec<f32>,
    /// Sum of squared deviations from that mean (M2), so variance = m2 / cohort.
    pub m2: Vec<f32>,
}

/// Which matrix product computes dictionary rows. Both give the same similarities
/// within about 2^-14 of a row's largest one (`tests/dictionary_routes.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RowProduct {
    /// The AMX tile product where [`amx::available`] (the CPU and OS allow it and
    /// it is not turned off), else f32.
    #[default]
    Auto,
    /// faer's f32 product.
    F32,
    /// The AMX bf16x3 tile product (`linalg::tile_gemm`); an error
    /// ([`IndexError::Unavailable`]) where the CPU or OS lacks AMX.
    Amx,
}

/// Caller-owned scratch for [`similarities_into`], reused across calls in a hot loop.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    proj: Vec<f32>,
    y: Vec<f32>,
    inv_norm2: Vec<f32>,
    /// Kernel-mapped rows and the map's scratch (`Config::kernel`).
    phi: Vec<f32>,
    kernel: crate::subspace::KernelScratch,
    tiles: TileScratch,
    product: RowProduct,
}

impl Scratch {
    /// Empty scratch; it grows on first use. Rows take [`RowProduct::Auto`].
    pub fn new() -> Self {
        Self::default()
    }

    /// Empty scratch whose rows take `product` (tests compare routes in one process).
    pub fn on(product: RowProduct) -> Self {
        Self {
            product,
            ..Self::default()
        }
    }
}

/// Low-level hot-loop call: similarities of the `n = features.len() / dim` rows of
/// `features` (row-major) to every class, written column-major into `out`
/// (class j, row i at `out[j * stride + i]`; `stride >= n`). Single-threaded, so callers
/// can parallelise over blocks; keep `n` around a few hundred rows for cache reuse.
pub fn similarities_into(
    model: &Model,
    features: &[f32],
    out: &mut [f32],
    stride: usize,
    scratch: &mut Scratch,
) -> Result<(), IndexError> {
    check_shape(features, model.input_dim)?;
    similarities_block(model, features, out, stride, scratch)
}

/// [`similarities_into`] for rows of the right shape: checks finiteness (the error
/// names the row within `features`) and computes with the scratch's [`RowProduct`].
fn similarities_block(
    model: &Model,
    features: &[f32],
    out: &mut [f32],
    stride: usize,
    scratch: &mut Scratch,
) -> Result<(), IndexError> {
    let n = features.len() / model.input_dim;
    let cols = model.classes.len();
    if stride < n || out.len() < cols.saturating_sub(1) * stride + n {
        return Err(IndexError::Config("output buffer too small"));
    }
    if let Some(map) = &model.kernel {
        // Rows enter the bases' space through the kernel map, which names a
        // non-finite input row.
        let mut phi = std::mem::take(&mut scratch.phi);
        phi.resize(n * map.r, 0.0);
        let r = match map.map_into_with(features, &mut phi, &mut scratch.kernel) {
            Err(crate::subspace::SubspaceError::NonFinite { row }) => {
                Err(IndexError::NonFinite { row })
            }
            Err(e) => Err(e.into()),
            Ok(()) => space_similarities(model, &phi, out, stride, scratch),
        };
        scratch.phi = phi;
        return r;
    }
    space_similarities(model, features, out, stride, scratch)
}

/// [`similarities_block`] for rows already in the bases' space (`model.dim` wide).
pub(crate) fn space_similarities(
    model: &Model,
    features: &[f32],
    out: &mut [f32],
    stride: usize,
    scratch: &mut Scratch,
) -> Result<(), IndexError> {
    let n = features.len() / model.dim;
    let route = match scratch.product {
        RowProduct::Auto if amx::available() => model.tiles.get(model),
        RowProduct::Auto | RowProduct::F32 => None,
        RowProduct::Amx => Some(
            model
                .tiles
                .get(model)
                .ok_or(IndexError::Unavailable("the AMX tile product"))?,
        ),
    };
    if n == 0 {
        return Ok(());
    }
    if let Some(route) = route {
        return tile_similarities(model, route, features, n, out, stride, scratch);
    }
    row_scales(model, features, scratch)?;
    similarities_scaled(model, features, out, stride, scratch)
}

/// Fills `scratch.inv_norm2` (1 / |x|^2 for unit-length scaling, else 1) and checks
/// that every value is finite in the same pass: in f64 a sum of squared finite f32
/// values cannot overflow, so the sum is finite exactly when the row is. (A separate
/// finiteness pass cost a tenth of the dictionary's time, reading the rows once more.)
fn row_scales(model: &Model, features: &[f32], scratch: &mut Scratch) -> Result<(), IndexError> {
    let dim = model.dim;
    let n = features.len() / dim;
    scratch.inv_norm2.resize(n, 1.0);
    let unit = model.space_unit();
    for (row, (r, s)) in features
        .chunks_exact(dim)
        .zip(scratch.inv_norm2.iter_mut())
        .enumerate()
    {
        *s = row_scale(unit, norm2_f64(r), row)?;
    }
    Ok(())
}

/// The scale of one row from its sum of squares `n2`; an error when `n2` is not
/// finite (then some value of the row is not).
fn row_scale(unit: bool, n2: f64, row: usize) -> Result<f32, IndexError> {
    if !n2.is_finite() {
        return Err(IndexError::NonFinite { row });
    }
    Ok(match (unit, n2 > 0.0) {
        (false, _) => 1.0,
        (true, true) => (1.0 / n2) as f32,
        (true, false) => 0.0,
    })
}

/// The f32 route, after [`similarities_block`] checked the buffer and [`row_scales`]
/// filled the scratch for these rows.
fn similarities_scaled(
    model: &Model,
    features: &[f32],
    out: &mut [f32],
    stride: usize,
    scratch: &mut Scratch,
) -> Result<(), IndexError> {
    let dim = model.dim;
    let n = features.len() / dim;
    let td = model.total_d;
    scratch.proj.resize(n * td, 0.0);
    let x = MatRef::from_row_major_slice(features, n, dim);
    match &model.factored {
        None => {
            let u = MatRef::from_column_major_slice(&model.basis, dim, td);
            let p = MatMut::from_column_major_slice_mut(&mut scratch.proj, n, td);
            matmul(p, Accum::Replace, x, u, 1.0f32, Par::Seq);
        }
        Some(f) => {
            // (x^T B) C: two smaller products (see `model::Factored`).
            scratch.y.resize(n * f.r, 0.0);
            let b = MatRef::from_column_major_slice(&f.b, dim, f.r);
            let y = MatMut::from_column_major_slice_mut(&mut scratch.y, n, f.r);
            matmul(y, Accum::Replace, x, b, 1.0f32, Par::Seq);
            let y = MatRef::from_column_major_slice(&scratch.y, n, f.r);
            let c = MatRef::from_column_major_slice(&f.c, f.r, td);
            let p = MatMut::from_column_major_slice_mut(&mut scratch.proj, n, td);
            matmul(p, Accum::Replace, y, c, 1.0f32, Par::Seq);
        }
    }
    class_energies(model, &scratch.proj, n, &scratch.inv_norm2, out, stride);
    Ok(())
}

/// Each class's energy from a column-major projection `proj` (`n` rows, column `k`
/// at `proj[k * n..]`): class j, row i at `out[j * stride + i]` is the sum of the
/// squares of its columns, times `scale[i]`.
#[inline]
pub(crate) fn class_energies(
    model: &Model,
    proj: &[f32],
    n: usize,
    scale: &[f32],
    out: &mut [f32],
    stride: usize,
) {
    for (j, c) in model.classes.iter().enumerate() {
        let o = &mut out[j * stride..j * stride + n];
        o.fill(0.0);
        let a = c.offset as usize;
        for k in a..a + c.d as usize {
            let pc = &proj[k * n..(k + 1) * n];
            for (oi, &v) in o.iter_mut().zip(pc) {
                *oi += v * v;
            }
        }
        for (oi, &s) in o.iter_mut().zip(scale) {
            *oi *= s;
        }
    }
}

/// The AMX route of [`similarities_block`]: the product lands row-major (`n x total_d`
/// padded), so each row's classes are contiguous runs to square and sum.
fn tile_similarities(
    model: &Model,
    route: &TileRoute,
    features: &[f32],
    n: usize,
    out: &mut [f32],
    stride: usize,
    scratch: &mut Scratch,
) -> Result<(), IndexError> {
    let dim = model.dim;
    let unit = model.space_unit();
    // Row norms come from the packing pass of the first product (one read of the rows).
    let scales = |scratch: &mut Scratch| -> Result<(), IndexError> {
        scratch.inv_norm2.resize(n, 1.0);
        for (row, (s, &n2)) in scratch
            .inv_norm2
            .iter_mut()
            .zip(scratch.tiles.row_sumsq())
            .enumerate()
        {
            *s = row_scale(unit, n2, row)?;
        }
        Ok(())
    };
    let ldc = match route {
        TileRoute::Direct(u) => {
            tile_gemm(features, n, dim, u, &mut scratch.proj, &mut scratch.tiles);
            scales(scratch)?;
            u.out_stride()
        }
        TileRoute::Factored { b, c } => {
            tile_gemm(features, n, dim, b, &mut scratch.y, &mut scratch.tiles);
            scales(scratch)?;
            tile_gemm(
                &scratch.y,
                n,
                b.out_stride(),
                c,
                &mut scratch.proj,
                &mut scratch.tiles,
            );
            c.out_stride()
        }
    };
    for i in 0..n {
        let row = &scratch.proj[i * ldc..i * ldc + model.total_d];
        let s = scratch.inv_norm2[i];
        for (j, c) in model.classes.iter().enumerate() {
            let a = c.offset as usize;
            let e: f32 = row[a..a + c.d as usize].iter().map(|v| v * v).sum();
            out[j * stride + i] = e * s;
        }
    }
    Ok(())
}

/// Similarity dictionary: `rows x classes`, column-major, plus per-row T-norm statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct Dictionary {
    pub(crate) rows: usize,
    pub(crate) columns: Vec<Vec<f32>>,
    /// Indexed by `ClassMode::code()`.
    pub(crate) stats: [RowStats; 3],
    pub(crate) with_stats: bool,
}

struct BlockOut {
    n: usize,
    sims: Vec<f32>,
    stats: [(Vec<f32>, Vec<f32>); 3],
}

fn block_stats(model: &Model, sims: &[f32], n: usize, stride: usize) -> [(Vec<f32>, Vec<f32>); 3] {
    let mut out: [(Vec<f32>, Vec<f32>); 3] = Default::default();
    for (code, slot) in out.iter_mut().enumerate() {
        let cohort = &model.cohorts[code];
        if cohort.is_empty() {
            continue;
        }
        let mut sum = vec![0f64; n];
        for &j in cohort {
            let c = &model.classes[j as usize];
            let (mu, inv) = (c.z_mean as f64, 1.0 / c.z_std as f64);
            let col = &sims[j as usize * stride..j as usize * stride + n];
            for (s, &v) in sum.iter_mut().zip(col) {
                *s += (v as f64 - mu) * inv;
            }
        }
        let k = cohort.len() as f64;
        let mean: Vec<f64> = sum.iter().map(|s| s / k).collect();
        let mut m2 = vec![0f64; n];
        for &j in cohort {
            let c = &model.classes[j as usize];
            let (mu, inv) = (c.z_mean as f64, 1.0 / c.z_std as f64);
            let col = &sims[j as usize * stride..j as usize * stride + n];
            for ((m, &v), &me) in m2.iter_mut().zip(col).zip(&mean) {
                let d = (v as f64 - mu) * inv - me;
                *m += d * d;
            }
        }
        *slot = (
            mean.iter().map(|&v| v as f32).collect(),
            m2.iter().map(|&v| v as f32).collect(),
        );
    }
    out
}

impl Dictionary {
    /// An empty dictionary for `model` (append rows with [`Dictionary::append`]).
    pub fn empty(model: &Model) -> Self {
        let mut stats: [RowStats; 3] = Default::default();
        for (code, s) in stats.iter_mut().enumerate() {
            s.cohort = model.cohorts[code].len();
        }
        Dictionary {
            rows: 0,
            columns: vec![Vec::new(); model.classes.len()],
            stats,
            with_stats: true,
        }
    }

    /// Rows of every motion in `features` (row-major, `dim` per row), in parallel.
    pub fn compute(model: &Model, features: &[f32], dim: usize) -> Result<Self, IndexError> {
        Self::compute_on(RowProduct::Auto, model, features, dim)
    }

    /// [`Dictionary::compute`] with the given product (tests compare both in one process).
    pub fn compute_on(
        product: RowProduct,
        model: &Model,
        features: &[f32],
        dim: usize,
    ) -> Result<Self, IndexError> {
        let mut d = Self::empty(model);
        d.append_on(product, model, features, dim)?;
        Ok(d)
    }

    /// Without T-norm statistics (used in training before Z-norm stats exist).
    pub(crate) fn compute_raw(
        model: &Model,
        features: &[f32],
        dim: usize,
    ) -> Result<Self, IndexError> {
        let mut d = Self::empty(model);
        d.with_stats = false;
        d.append(model, features, dim)?;
        Ok(d)
    }

    /// Register more motions: compute and append their rows (automatic indexing).
    pub fn append(
        &mut self,
        model: &Model,
        features: &[f32],
        dim: usize,
    ) -> Result<(), IndexError> {
        self.append_on(RowProduct::Auto, model, features, dim)
    }

    /// [`Dictionary::append`] with the given product.
    pub fn append_on(
        &mut self,
        product: RowProduct,
        model: &Model,
        features: &[f32],
        dim: usize,
    ) -> Result<(), IndexError> {
        if dim != model.input_dim {
            return Err(IndexError::Dimension {
                expected: model.input_dim,
                got: dim,
            });
        }
        if self.columns.len() != model.classes.len() {
            return Err(IndexError::Columns {
                expected: model.classes.len(),
                got: self.columns.len(),
            });
        }
        let n = check_shape(features, dim)?;
        if self.rows + n > u32::MAX as usize {
            return Err(IndexError::TooLarge("dictionary rows (u32 row ids)"));
        }
        let cols = model.classes.len();
        for c in &mut self.columns {
            c.reserve(n);
        }
        for s in &mut self.stats {
            if s.cohort > 0 && self.with_stats {
                s.mean.reserve(n);
                s.m2.reserve(n);
            }
        }
        let with_stats = self.with_stats;
        // Groups of blocks bound the temporary memory to GROUP * BLOCK rows.
        const GROUP: usize = 64;
        // Each block is checked for non-finite values by the norm pass of its own
        // product; on an error everything appended so far is rolled back.
        let before = self.rows;
        for (gi, group) in features.chunks(GROUP * BLOCK * dim).enumerate() {
            let outs: Vec<Result<BlockOut, IndexError>> = group
                .par_chunks(BLOCK * dim)
                .enumerate()
                .map(|(bi, blk)| {
                    let n = blk.len() / dim;
                    let mut sims = vec![0f32; n * cols];
                    // One scratch per worker thread for the whole run: `map_init`
                    // made a new one per rayon split, re-faulting megabytes of pages.
                    SCRATCH.with_borrow_mut(|scratch| {
                        scratch.product = product;
                        similarities_block(model, blk, &mut sims, n, scratch).map_err(|e| match e {
                            IndexError::NonFinite { row } => IndexError::NonFinite {
                                row: (gi * GROUP + bi) * BLOCK + row,
                            },
                            e => e,
                        })
                    })?;
                    let stats = if with_stats {
                        block_stats(model, &sims, n, n)
                    } else {
                        Default::default()
                    };
                    Ok(BlockOut { n, sims, stats })
                })
                .collect();
            if let Some(e) = outs.iter().find_map(|o| o.as_ref().err()) {
                let e = e.clone();
                self.truncate(before);
                return Err(e);
            }
            for o in outs {
                let o = o?;
                for (j, col) in self.columns.iter_mut().enumerate() {
                    col.extend_from_slice(&o.sims[j * o.n..(j + 1) * o.n]);
                }
                for (s, (m, q)) in self.stats.iter_mut().zip(o.stats) {
                    s.mean.extend(m);
                    s.m2.extend(q);
                }
                self.rows += o.n;
            }
        }
        Ok(())
    }

    /// Drop rows from `rows` on (rollback of a failed append).
    fn truncate(&mut self, rows: usize) {
        for c in &mut self.columns {
            c.truncate(rows);
        }
        for s in &mut self.stats {
            s.mean.truncate(rows);
            s.m2.truncate(rows);
        }
        self.rows = rows;
    }

    /// Build from precomputed similarity columns (e.g. synthetic benchmarks, or rows
    /// computed elsewhere with [`similarities_into`]); computes the T-norm statistics.
    pub fn from_columns(model: &Model, columns: Vec<Vec<f32>>) -> Result<Self, IndexError> {
        if columns.len() != model.classes.len() {
            return Err(IndexError::Columns {
                expected: model.classes.len(),
                got: columns.len(),
            });
        }
        let rows = columns.first().map_or(0, |c| c.len());
        if columns.iter().any(|c| c.len() != rows) {
            return Err(IndexError::Config("columns differ in length"));
        }
        if columns.iter().flatten().any(|v| !v.is_finite()) {
            return Err(IndexError::NonFinite { row: 0 });
        }
        let mut d = Self::empty(model);
        // Statistics block by block through a temporary column-major buffer.
        let mut buf = Vec::new();
        for start in (0..rows).step_by(BLOCK) {
            let n = BLOCK.min(rows - start);
            buf.clear();
            for c in &columns {
                buf.extend_from_slice(&c[start..start + n]);
            }
            let st = block_stats(model, &buf, n, n);
            for (s, (m, q)) in d.stats.iter_mut().zip(st) {
                s.mean.extend(m);
                s.m2.extend(q);
            }
        }
        d.columns = columns;
        d.rows = rows;
        Ok(d)
    }

    /// Number of rows (registered motions).
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// Number of columns (classes).
    pub fn cols(&self) -> usize {
        self.columns.len()
    }
    /// Column j: similarity of every row to class j.
    pub fn column(&self, j: usize) -> &[f32] {
        &self.columns[j]
    }
    /// Row i as a vector (a copy; rows are not contiguous).
    pub fn row(&self, i: usize) -> Option<Vec<f32>> {
        (i < self.rows).then(|| self.columns.iter().map(|c| c[i]).collect())
    }
    /// T-norm statistics of `mode`'s cohort (empty vectors when the cohort is empty or
    /// the dictionary was built without statistics).
    pub fn stats(&self, mode: ClassMode) -> &RowStats {
        &self.stats[mode.code() as usize]
    }
    /// Bytes held by the similarity cells and the row statistics.
    pub fn memory_bytes(&self) -> usize {
        self.rows * self.columns.len() * 4
            + self
                .stats
                .iter()
                .map(|s| (s.mean.len() + s.m2.len()) * 4)
                .sum::<usize>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::index::Config;

    #[test]
    fn a_non_finite_row_far_in_appends_nothing_and_names_the_row() {
        let dim = 4;
        let names = ["a b", "b c", "c a"];
        let x = [
            1.0f32, 0.0, 0.2, 0.1, 0.0, 1.0, 0.1, 0.3, 0.2, 0.1, 1.0, 0.0,
        ];
        let model = Model::train(&Config::default_v(), &names, &x, dim).unwrap();
        let mut d = Dictionary::compute(&model, &x, dim).unwrap();
        let before = d.clone();
        // Past the first group of blocks, so earlier groups were already appended.
        let rows = 64 * BLOCK + 10;
        let mut more: Vec<f32> = x.iter().cycle().take(rows * dim).copied().collect();
        more[(64 * BLOCK + 3) * dim + 2] = f32::NAN;
        let e = d.append(&model, &more, dim).unwrap_err();
        assert_eq!(
            e,
            IndexError::NonFinite {
                row: 64 * BLOCK + 3
            }
        );
        assert_eq!(d, before);
    }
}
