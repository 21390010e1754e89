//! Query by example: how alike two motions are, from their dictionary rows or
//! their feature vectors, and a compact table that ranks 10^6 rows in one pass.
//!
//! Two views of a motion, both fixed-length:
//! - its **profile**: the dictionary row (eq 10, one similarity per class) Z-normed
//!   per class with the model's training statistics, then centred and scaled to
//!   unit length over the classes of the model's mode (the T-norm cohort). The dot
//!   product of two profiles is the Pearson correlation of their Z-normed rows,
//!   i.e. the cosine of their ZT-normed rows (T-norm over the same classes).
//! - its **shape**: the feature vector (configuration V), each value standardised
//!   with the searched rows' mean and standard deviation ([`FeatureScale`]: the
//!   vector mixes metres, m/s and rotation-matrix entries), then scaled to unit
//!   length. The dot product is `1 - d^2 / 2` for the Euclidean distance `d` of
//!   the unit vectors, so ranking by it is ranking by distance.
//!
//! [`Combined`](LikeMethod::Combined) adds the two scores after standardising
//! each over the searched rows (mean 0, sd 1 per query), with equal weights fixed
//! before any measurement.
//!
//! [`CompactTable`] keeps per row a centred low-rank projection (principal axes
//! fitted on at most [`PCA_SAMPLE`] rows) of both views, `RANK` values each, so a
//! query is one dot product of `2 * RANK` values per row; the per-query
//! standardisation of the combination folds into the query vector through the
//! table's stored covariance.

use super::IndexError;
use super::dictionary::Dictionary;
use super::model::Model;
use super::query::{Hit, RowFilter};
use super::topk::TopK;
use super::znorm::znorm;
use crate::features::Part;
use crate::features::part::NormMode;
use crate::subspace::{ClaficParams, DimRule, Scaling};

/// Values per view in a [`CompactTable`] row (fixed before measuring quality).
pub const RANK: usize = 16;

/// Largest number of rows the principal axes are fitted on (evenly strided).
pub const PCA_SAMPLE: usize = 2048;

/// The shipped `search --like` similarity: the outcome of the rule fixed before
/// measuring (the compact method with the highest mean AP over the three
/// query-by-example protocols of `eval`; docs/query-by-example.md).
pub const DEFAULT_METHOD: LikeMethod = LikeMethod::Profile;

/// How two motions are compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LikeMethod {
    /// Correlation of the Z-normed dictionary rows (profiles).
    Profile,
    /// Distance between unit-length feature vectors.
    Features,
    /// Standardised profile score plus standardised feature score.
    Combined,
}

impl LikeMethod {
    /// The JSON / report name.
    pub fn name(self) -> &'static str {
        match self {
            LikeMethod::Profile => "profile",
            LikeMethod::Features => "features",
            LikeMethod::Combined => "combined",
        }
    }
}

/// The classes a profile runs over: the T-norm cohort of the model's mode, or
/// every class of that mode when the cohort is empty (a tiny training set), or
/// every class.
pub fn profile_classes(model: &Model) -> Vec<usize> {
    let mode = model.config().mode;
    let cohort: Vec<usize> = model.cohort(mode).iter().map(|&j| j as usize).collect();
    if !cohort.is_empty() {
        return cohort;
    }
    let of_mode: Vec<usize> = (0..model.classes().len())
        .filter(|&j| model.classes()[j].key.mode() == mode)
        .collect();
    if of_mode.is_empty() {
        (0..model.classes().len()).collect()
    } else {
        of_mode
    }
}

/// The profile of one row: `sim(j)` is the row's similarity to class j.
pub fn profile_of(model: &Model, classes: &[usize], sim: impl Fn(usize) -> f32) -> Vec<f32> {
    let c = model.classes();
    let z: Vec<f64> = classes
        .iter()
        .map(|&j| znorm(sim(j), c[j].z_mean, c[j].z_std))
        .collect();
    centred_unit(&z)
}

fn centred_unit(z: &[f64]) -> Vec<f32> {
    let n = z.len().max(1) as f64;
    let mean = z.iter().sum::<f64>() / n;
    let norm = z.iter().map(|v| (v - mean).powi(2)).sum::<f64>().sqrt();
    let s = if norm > 1e-12 && norm.is_finite() {
        1.0 / norm
    } else {
        0.0
    };
    z.iter().map(|v| ((v - mean) * s) as f32).collect()
}

/// Profiles of every row of `dict` (row-major, `classes.len()` per row). The
/// dictionary must hold those columns.
pub fn profiles(
    model: &Model,
    dict: &Dictionary,
    classes: &[usize],
) -> Result<Vec<f32>, IndexError> {
    if !dict.has_columns(classes) {
        return Err(IndexError::Filter("profile columns not loaded"));
    }
    let mut out = Vec::with_capacity(dict.rows() * classes.len());
    for i in 0..dict.rows() {
        out.extend(profile_of(model, classes, |j| dict.column(j)[i]));
    }
    Ok(out)
}

/// Each row of a row-major matrix scaled to unit length (zero rows stay zero).
pub fn unit_rows(x: &[f32], dim: usize) -> Vec<f32> {
    let mut out = x.to_vec();
    if dim == 0 {
        return out;
    }
    for r in out.chunks_exact_mut(dim) {
        let n = r.iter().map(|&v| v as f64 * v as f64).sum::<f64>().sqrt();
        let s = if n > 0.0 && n.is_finite() {
            (1.0 / n) as f32
        } else {
            0.0
        };
        r.iter_mut().for_each(|v| *v *= s);
    }
    out
}

/// `a . b` in f32 with eight independent lanes (vectorises).
#[inline]
pub fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0f32; 8];
    let mut ca = a.chunks_exact(8);
    let mut cb = b.chunks_exact(8);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for l in 0..8 {
            acc[l] += x[l] * y[l];
        }
    }
    let tail: f32 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    acc.iter().sum::<f32>() + tail
}

/// Per-value standardisation of feature vectors: `(x - mean) / sd` with the
/// searched rows' statistics (sd floored at 1e-6 of the largest sd, so a
/// constant value contributes nothing instead of dividing by zero).
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureScale {
    mean: Vec<f32>,
    inv_sd: Vec<f32>,
}

impl FeatureScale {
    /// Values a row has.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Statistics of the rows of `x` (row-major, `dim` wide).
    pub fn fit(x: &[f32], dim: usize) -> FeatureScale {
        let n = x.len().checked_div(dim).unwrap_or(0).max(1) as f64;
        let mut m = vec![0f64; dim];
        let mut q = vec![0f64; dim];
        for r in x.chunks_exact(dim.max(1)) {
            for (k, &v) in r.iter().enumerate() {
                m[k] += v as f64;
                q[k] += v as f64 * v as f64;
            }
        }
        let sd: Vec<f64> = (0..dim)
            .map(|k| (q[k] / n - (m[k] / n).powi(2)).max(0.0).sqrt())
            .collect();
        let floor = sd.iter().cloned().fold(0.0, f64::max) * 1e-6;
        FeatureScale {
            mean: m.iter().map(|v| (v / n) as f32).collect(),
            inv_sd: sd
                .iter()
                .map(|&s| {
                    if s > floor && s > 0.0 {
                        (1.0 / s) as f32
                    } else {
                        0.0
                    }
                })
                .collect(),
        }
    }

    /// Standardised unit-length shapes of the rows of `x`.
    pub fn shapes(&self, x: &[f32]) -> Vec<f32> {
        let dim = self.mean.len();
        let mut out = x.to_vec();
        for r in out.chunks_exact_mut(dim.max(1)) {
            for (k, v) in r.iter_mut().enumerate() {
                *v = (*v - self.mean[k]) * self.inv_sd[k];
            }
        }
        unit_rows(&out, dim)
    }
}

/// A gallery in both views: `n` rows of profiles (`c` wide) and unit-length
/// feature vectors (`dim` wide).
#[derive(Debug, Clone, Default)]
pub struct Views {
    /// Rows.
    pub n: usize,
    /// Profiles, row-major.
    pub profiles: Vec<f32>,
    /// Profile width (classes).
    pub c: usize,
    /// Unit-length feature vectors, row-major.
    pub shapes: Vec<f32>,
    /// Feature dimension.
    pub dim: usize,
}

impl Views {
    /// Both views of the rows of `dict` with raw `features` (row-major, `dim`
    /// wide), the shapes standardised by `scale` (the gallery's).
    pub fn new(
        model: &Model,
        dict: &Dictionary,
        features: &[f32],
        dim: usize,
        scale: &FeatureScale,
    ) -> Result<Views, IndexError> {
        let classes = profile_classes(model);
        let n = dict.rows();
        if dim == 0 || features.len() != n * dim {
            return Err(IndexError::NameCount {
                names: n,
                rows: features.len().checked_div(dim).unwrap_or(0),
            });
        }
        Ok(Views {
            n,
            profiles: profiles(model, dict, &classes)?,
            c: classes.len(),
            shapes: scale.shapes(features),
            dim,
        })
    }

    /// Profile of row i.
    pub fn profile(&self, i: usize) -> &[f32] {
        &self.profiles[i * self.c..(i + 1) * self.c]
    }

    /// Unit feature vector of row i.
    pub fn shape(&self, i: usize) -> &[f32] {
        &self.shapes[i * self.dim..(i + 1) * self.dim]
    }

    /// Exact scores of every row against row `q` of `query` (higher is more alike).
    pub fn scores(&self, query: &Views, q: usize, method: LikeMethod) -> Vec<f32> {
        let a = || {
            (0..self.n)
                .map(|i| dot(query.profile(q), self.profile(i)))
                .collect::<Vec<f32>>()
        };
        let b = || {
            (0..self.n)
                .map(|i| dot(query.shape(q), self.shape(i)))
                .collect::<Vec<f32>>()
        };
        match method {
            LikeMethod::Profile => a(),
            LikeMethod::Features => b(),
            LikeMethod::Combined => {
                let (za, zb) = (standardised(&a()), standardised(&b()));
                za.iter().zip(&zb).map(|(x, y)| x + y).collect()
            }
        }
    }
}

/// Scores standardised to mean 0 and sd 1 (sd floored at 1e-9).
pub fn standardised(s: &[f32]) -> Vec<f32> {
    let n = s.len().max(1) as f64;
    let m = s.iter().map(|&v| v as f64).sum::<f64>() / n;
    let v = s.iter().map(|&x| (x as f64 - m).powi(2)).sum::<f64>() / n;
    let sd = v.sqrt().max(1e-9);
    s.iter().map(|&x| ((x as f64 - m) / sd) as f32).collect()
}

/// Principal axes of rows (row-major, `dim` wide): the mean and up to `rank`
/// orthonormal axes (`dim` values each), fitted on at most [`PCA_SAMPLE`] rows.
fn principal_axes(x: &[f32], dim: usize, rank: usize) -> Result<(Vec<f32>, Vec<f32>), IndexError> {
    let n = x.len() / dim.max(1);
    let mut mean = vec![0f64; dim];
    for r in x.chunks_exact(dim) {
        for (m, &v) in mean.iter_mut().zip(r) {
            *m += v as f64;
        }
    }
    mean.iter_mut().for_each(|m| *m /= n.max(1) as f64);
    let mean: Vec<f32> = mean.iter().map(|&m| m as f32).collect();
    let step = n.div_ceil(PCA_SAMPLE).max(1);
    let mut centred = Vec::new();
    for r in x.chunks_exact(dim).step_by(step) {
        centred.extend(r.iter().zip(&mean).map(|(v, m)| v - m));
    }
    let rows = centred.len() / dim;
    let rank = rank.min(rows).min(dim);
    if rank == 0 {
        return Ok((mean, Vec::new()));
    }
    let params = ClaficParams {
        kappa: 1.0,
        rule: DimRule::SmallestAbove,
        scaling: Scaling::Raw,
        max_dim: Some(rank),
        ..ClaficParams::default()
    };
    let members: Vec<usize> = (0..rows).collect();
    let axes = match params.fit(&centred, dim, &[members]) {
        Ok(mut s) => s.pop().map(|s| s.basis).unwrap_or_default(),
        // All rows alike (no energy): nothing to project on.
        Err(crate::subspace::SubspaceError::ZeroEnergy(_)) => Vec::new(),
        Err(e) => return Err(e.into()),
    };
    Ok((mean, axes))
}

fn project(x: &[f32], mean: &[f32], axes: &[f32], rank: usize, out: &mut [f32]) {
    let dim = mean.len();
    let centred: Vec<f32> = x.iter().zip(mean).map(|(v, m)| v - m).collect();
    for k in 0..rank {
        out[k] = if (k + 1) * dim <= axes.len() {
            dot(&centred, &axes[k * dim..(k + 1) * dim])
        } else {
            0.0
        };
    }
}

/// The hot query-by-example table: per row `2 * RANK` values (the centred
/// projections of its profile, then of its unit feature vector).
///
/// Stored as two halves (profile values, then feature values), each in blocks
/// of [`BLOCK_ROWS`] rows, value-major inside a block (see [`value_at`]; the
/// last block padded with zeros): a scan multiplies one value of 16 rows at
/// once, with no sum across a vector, and a query that weights only one half
/// reads only that half's memory (the default method reads 64 of the 128
/// bytes of a row).
#[derive(Debug, Clone)]
pub struct CompactTable {
    rows: usize,
    data: Vec<f32>,
    p_mean: Vec<f32>,
    p_axes: Vec<f32>,
    s_mean: Vec<f32>,
    s_axes: Vec<f32>,
    /// Covariance of the stored projections, `WIDTH x WIDTH`, f64.
    cov: Vec<f64>,
}

/// Values per [`CompactTable`] row.
pub const WIDTH: usize = 2 * RANK;

impl CompactTable {
    /// Fits the axes on `views` and projects every row.
    pub fn build(views: &Views) -> Result<CompactTable, IndexError> {
        let (p_mean, p_axes) = principal_axes(&views.profiles, views.c.max(1), RANK)?;
        let (s_mean, s_axes) = principal_axes(&views.shapes, views.dim.max(1), RANK)?;
        let mut rows = vec![0f32; views.n * WIDTH];
        for (i, row) in rows.chunks_exact_mut(WIDTH).enumerate() {
            let (a, b) = row.split_at_mut(RANK);
            project(views.profile(i), &p_mean, &p_axes, RANK, a);
            project(views.shape(i), &s_mean, &s_axes, RANK, b);
        }
        let mut t = CompactTable {
            rows: views.n,
            data: to_blocks(&rows),
            p_mean,
            p_axes,
            s_mean,
            s_axes,
            cov: Vec::new(),
        };
        t.cov = t.covariance();
        Ok(t)
    }

    /// A table from precomputed rows (`WIDTH` values each) and axes, e.g. for a
    /// benchmark; the covariance is computed here.
    pub fn from_rows(
        data: Vec<f32>,
        views_like: &CompactTable,
    ) -> Result<CompactTable, IndexError> {
        if !data.len().is_multiple_of(WIDTH) {
            return Err(IndexError::Ragged {
                len: data.len(),
                dim: WIDTH,
            });
        }
        let mut t = CompactTable {
            rows: data.len() / WIDTH,
            data: to_blocks(&data),
            cov: Vec::new(),
            ..views_like.clone()
        };
        t.cov = t.covariance();
        Ok(t)
    }

    fn covariance(&self) -> Vec<f64> {
        let mut mean = [0f64; WIDTH];
        let mut cov = vec![0f64; WIDTH * WIDTH];
        for i in 0..self.rows {
            let r = self.row(i);
            for a in 0..WIDTH {
                mean[a] += r[a] as f64;
                for b in a..WIDTH {
                    cov[a * WIDTH + b] += r[a] as f64 * r[b] as f64;
                }
            }
        }
        let n = self.rows.max(1) as f64;
        for a in 0..WIDTH {
            for b in a..WIDTH {
                let v = cov[a * WIDTH + b] / n - mean[a] / n * mean[b] / n;
                cov[a * WIDTH + b] = v;
                cov[b * WIDTH + a] = v;
            }
        }
        cov
    }

    /// Rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Row i's stored values (`i < rows()`).
    pub fn row(&self, i: usize) -> [f32; WIDTH] {
        let blocks = self.rows.div_ceil(BLOCK_ROWS);
        let (b, l) = (i / BLOCK_ROWS, i % BLOCK_ROWS);
        std::array::from_fn(|v| self.data[value_at(blocks, b, v) + l])
    }

    /// The scores of the 16 rows of block `b` for `w` over values `lo..hi`.
    #[inline(always)]
    fn block_scores(&self, b: usize, w: &[f32; WIDTH], lo: usize, hi: usize) -> [f32; BLOCK_ROWS] {
        block_scores(&self.data, self.rows.div_ceil(BLOCK_ROWS), b, w, lo, hi)
    }

    /// The query vector of an example (its profile and unit feature vector) for
    /// `method`: a row's score is its dot product with the stored row. For the
    /// combination each half is divided by the standard deviation of its score
    /// over the table's rows, so both count alike.
    pub fn query(&self, profile: &[f32], shape: &[f32], method: LikeMethod) -> Vec<f32> {
        let mut w = vec![0f32; WIDTH];
        {
            let (a, b) = w.split_at_mut(RANK);
            if profile.len() == self.p_mean.len() {
                project(profile, &vec![0.0; profile.len()], &self.p_axes, RANK, a);
            }
            if shape.len() == self.s_mean.len() {
                project(shape, &vec![0.0; shape.len()], &self.s_axes, RANK, b);
            }
        }
        match method {
            LikeMethod::Profile => w[RANK..].fill(0.0),
            LikeMethod::Features => w[..RANK].fill(0.0),
            LikeMethod::Combined => {
                for half in [0..RANK, RANK..WIDTH] {
                    let mut var = 0.0f64;
                    for a in half.clone() {
                        for b in half.clone() {
                            var += w[a] as f64 * w[b] as f64 * self.cov[a * WIDTH + b];
                        }
                    }
                    let s = 1.0 / var.sqrt().max(1e-9);
                    w[half].iter_mut().for_each(|v| *v = (*v as f64 * s) as f32);
                }
            }
        }
        w
    }

    /// Every row's score for query vector `w` (see [`CompactTable::query`]):
    /// `sum w_v x_v` over the values from the first to the last nonzero weight,
    /// in order, in f32 (the scan's arithmetic).
    pub fn score_all(&self, w: &[f32]) -> Result<Vec<f32>, IndexError> {
        let w = as_query(w)?;
        let (lo, hi) = active(w);
        let mut out = Vec::with_capacity(self.rows);
        for b in 0..self.rows.div_ceil(BLOCK_ROWS) {
            let s = self.block_scores(b, w, lo, hi);
            let n = (self.rows - b * BLOCK_ROWS).min(BLOCK_ROWS);
            out.extend_from_slice(&s[..n]);
        }
        Ok(out)
    }

    /// The best `k` allowed rows for query vector `w`, best first (ties by row).
    pub fn search(&self, w: &[f32], k: usize, filter: &RowFilter) -> Result<Vec<Hit>, IndexError> {
        let w = as_query(w)?;
        let (lo, hi) = active(w);
        let mut top = TopK::new(k);
        match filter {
            RowFilter::All => scan(self, w, lo, hi, &mut top),
            RowFilter::Sorted(rows) => {
                if rows.windows(2).any(|p| p[0] >= p[1]) {
                    return Err(IndexError::Filter("rows not strictly ascending"));
                }
                if rows.last().is_some_and(|&r| r as usize >= self.rows) {
                    return Err(IndexError::Filter("row past the end"));
                }
                // Each block holding an allowed row is scored once, whole.
                let mut i = 0;
                while i < rows.len() {
                    let b = rows[i] as usize / BLOCK_ROWS;
                    let s = self.block_scores(b, w, lo, hi);
                    while i < rows.len() && rows[i] as usize / BLOCK_ROWS == b {
                        top.push(rows[i], s[rows[i] as usize % BLOCK_ROWS]);
                        i += 1;
                    }
                }
            }
            RowFilter::Bitmap(bits) => {
                for b in 0..self.rows.div_ceil(BLOCK_ROWS) {
                    let s = self.block_scores(b, w, lo, hi);
                    for (l, &x) in s.iter().enumerate() {
                        let i = b * BLOCK_ROWS + l;
                        if i < self.rows && bits.get(i / 64).is_some_and(|m| m >> (i % 64) & 1 == 1)
                        {
                            top.push(i as u32, x);
                        }
                    }
                }
            }
        }
        Ok(top
            .into_sorted()
            .into_iter()
            .map(|(score, row)| Hit { row, score })
            .collect())
    }
}

/// Rows per block of a [`CompactTable`].
pub const BLOCK_ROWS: usize = 16;

/// Where value `v` of block `b`'s 16 rows starts in a table of `blocks`
/// blocks: half `v / RANK`, then the block, then the value within the half.
#[inline(always)]
fn value_at(blocks: usize, b: usize, v: usize) -> usize {
    (((v / RANK) * blocks + b) * RANK + v % RANK) * BLOCK_ROWS
}

/// Row-major rows (`WIDTH` values each) into blocks (see [`CompactTable`]).
fn to_blocks(rows: &[f32]) -> Vec<f32> {
    let n = rows.len() / WIDTH;
    let blocks = n.div_ceil(BLOCK_ROWS);
    let mut data = vec![0f32; blocks * WIDTH * BLOCK_ROWS];
    for (i, r) in rows.chunks_exact(WIDTH).enumerate() {
        let (b, l) = (i / BLOCK_ROWS, i % BLOCK_ROWS);
        for (v, &x) in r.iter().enumerate() {
            data[value_at(blocks, b, v) + l] = x;
        }
    }
    data
}

/// A query vector of the table's width.
fn as_query(w: &[f32]) -> Result<&[f32; WIDTH], IndexError> {
    w.try_into().map_err(|_| IndexError::Dimension {
        expected: WIDTH,
        got: w.len(),
    })
}

/// The values a query reads: from its first to its last nonzero weight (the
/// profile method reads only the profile half).
fn active(w: &[f32; WIDTH]) -> (usize, usize) {
    let lo = w.iter().position(|&x| x != 0.0).unwrap_or(0);
    let hi = w.iter().rposition(|&x| x != 0.0).map_or(0, |i| i + 1);
    (lo, hi.max(lo))
}

/// The scores of block `b`'s rows: per row `sum_{v in lo..hi} w_v x_v` in
/// order, f32 multiply then add (no fused multiply-add, so every compile of it
/// gives the same bits).
#[inline(always)]
fn block_scores(
    data: &[f32],
    blocks: usize,
    b: usize,
    w: &[f32; WIDTH],
    lo: usize,
    hi: usize,
) -> [f32; BLOCK_ROWS] {
    let mut acc = [0f32; BLOCK_ROWS];
    for (v, &wv) in w.iter().enumerate().take(hi).skip(lo) {
        let at = value_at(blocks, b, v);
        let x: &[f32; BLOCK_ROWS] = data[at..at + BLOCK_ROWS].try_into().expect("a block value");
        for l in 0..BLOCK_ROWS {
            acc[l] += wv * x[l];
        }
    }
    acc
}

/// Scores every row into `top`, on the best instruction set the CPU has.
fn scan(t: &CompactTable, w: &[f32; WIDTH], lo: usize, hi: usize, top: &mut TopK) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the feature was just detected.
            return unsafe { scan_avx512(t, w, lo, hi, top) };
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the features were just detected.
            return unsafe { scan_avx2(t, w, lo, hi, top) };
        }
    }
    scan_impl(t, w, lo, hi, top)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn scan_avx512(t: &CompactTable, w: &[f32; WIDTH], lo: usize, hi: usize, top: &mut TopK) {
    scan_impl(t, w, lo, hi, top)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn scan_avx2(t: &CompactTable, w: &[f32; WIDTH], lo: usize, hi: usize, top: &mut TopK) {
    scan_impl(t, w, lo, hi, top)
}

#[inline(always)]
fn scan_impl(t: &CompactTable, w: &[f32; WIDTH], lo: usize, hi: usize, top: &mut TopK) {
    let blocks = t.rows.div_ceil(BLOCK_ROWS);
    for b in 0..blocks {
        let s = block_scores(&t.data, blocks, b, w, lo, hi);
        let first = b * BLOCK_ROWS;
        let n = (t.rows - first).min(BLOCK_ROWS);
        // The rare pushes after a branch-free screen.
        let thr = top.threshold();
        let any = s[..n].iter().fold(false, |a, &x| a | (x > thr));
        if any || !top.is_full() {
            for (l, &x) in s[..n].iter().enumerate() {
                top.push((first + l) as u32, x);
            }
        }
    }
}

/// The name of block `b` of `part` for explanations: the joint, with `_path`
/// for the whole body's second waist block (first-frame normalised: travel and
/// turning).
pub fn block_name(part: Part, b: usize) -> String {
    let blocks = part.blocks();
    let Some(block) = blocks.get(b) else {
        return format!("block {b}");
    };
    let repeated = blocks.iter().filter(|x| x.point == block.point).count() > 1;
    if repeated && block.norm == NormMode::FirstFrame {
        format!("{}_path", block.point.name())
    } else {
        block.point.name().to_string()
    }
}

/// Which joints two unit feature vectors of `part` differ in most: per block,
/// (block, share of the squared distance, cosine of the two blocks), largest
/// share first. The vector holds the part's blocks one after the other.
pub fn joint_differences(part: Part, a: &[f32], b: &[f32]) -> Vec<(usize, f64, f64)> {
    let nb = part.blocks().len();
    if nb == 0 || a.len() != b.len() || !a.len().is_multiple_of(nb) {
        return Vec::new();
    }
    let len = a.len() / nb;
    let mut out: Vec<(usize, f64, f64)> = (0..nb)
        .map(|k| {
            let (x, y) = (&a[k * len..(k + 1) * len], &b[k * len..(k + 1) * len]);
            let d2: f64 = x.iter().zip(y).map(|(p, q)| ((p - q) as f64).powi(2)).sum();
            let nx = x.iter().map(|v| (*v as f64).powi(2)).sum::<f64>().sqrt();
            let ny = y.iter().map(|v| (*v as f64).powi(2)).sum::<f64>().sqrt();
            let cos = if nx > 0.0 && ny > 0.0 {
                dot(x, y) as f64 / (nx * ny)
            } else {
                0.0
            };
            (k, d2, cos)
        })
        .collect();
    let total: f64 = out.iter().map(|o| o.1).sum();
    for o in &mut out {
        o.1 = if total > 0.0 { o.1 / total } else { 0.0 };
    }
    out.sort_by(|x, y| y.1.total_cmp(&x.1).then(x.0.cmp(&y.0)));
    out
}

/// Which classes two profiles share most: (position in the profile's classes,
/// product of the two profile values), largest product first; the products sum
/// to the profiles' correlation.
pub fn shared_classes(a: &[f32], b: &[f32]) -> Vec<(usize, f64)> {
    let mut out: Vec<(usize, f64)> = a
        .iter()
        .zip(b)
        .enumerate()
        .map(|(i, (x, y))| (i, *x as f64 * *y as f64))
        .collect();
    out.sort_by(|x, y| y.1.total_cmp(&x.1).then(x.0.cmp(&y.0)));
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A seeded stream of values in [-0.5, 0.5) (a linear congruential generator).
    fn uniform(seed: u64) -> impl FnMut() -> f32 {
        let mut st = seed;
        move || {
            st = st
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((st >> 33) as f64 / (1u64 << 31) as f64) as f32 - 0.5
        }
    }

    #[test]
    fn profiles_correlate_and_shapes_rank_by_distance() {
        let z = centred_unit(&[1.0, 2.0, 3.0]);
        assert!((dot(&z, &z) - 1.0).abs() < 1e-6);
        assert!(z[0] < 0.0 && z[2] > 0.0 && z[1].abs() < 1e-6);
        // A constant row has no profile.
        assert!(centred_unit(&[2.0, 2.0]).iter().all(|v| *v == 0.0));
        let u = unit_rows(&[3.0, 4.0, 0.0, 0.0], 2);
        assert_eq!(u, vec![0.6, 0.8, 0.0, 0.0]);
        let s = standardised(&[1.0, 2.0, 3.0]);
        assert!((s.iter().sum::<f32>()).abs() < 1e-6 && s[2] > 1.2);
    }

    /// `n` random rows of 6 profile classes and 12 feature values, unit length.
    pub(crate) fn random_views(seed: u64, n: usize) -> Views {
        let mut r = uniform(seed);
        let p: Vec<f32> = (0..n * 6).map(|_| r()).collect();
        let f: Vec<f32> = (0..n * 12).map(|_| r()).collect();
        Views {
            n,
            profiles: unit_rows(&p, 6),
            c: 6,
            shapes: unit_rows(&f, 12),
            dim: 12,
        }
    }

    #[test]
    fn compact_table_ranks_like_the_exact_scores_when_rank_suffices() {
        // 300 rows in 6 profile classes and 12 feature values: the projections
        // keep everything, so compact and exact orders agree.
        let n = 300;
        let views = random_views(7, n);
        let t = CompactTable::build(&views).unwrap();
        for method in [
            LikeMethod::Profile,
            LikeMethod::Features,
            LikeMethod::Combined,
        ] {
            let exact = views.scores(&views, 5, method);
            let w = t.query(views.profile(5), views.shape(5), method);
            let hits = t.search(&w, 10, &RowFilter::All).unwrap();
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|&a, &b| exact[b].total_cmp(&exact[a]).then(a.cmp(&b)));
            let got: Vec<usize> = hits.iter().map(|h| h.row as usize).collect();
            assert_eq!(got, order[..10].to_vec(), "{method:?}");
            assert_eq!(got[0], 5);
        }
        // The bitmap and sorted filters give the same rows.
        let rows: Vec<u32> = (0..n as u32).filter(|r| r % 3 == 0).collect();
        let mut bits = vec![0u64; n.div_ceil(64)];
        for &r in &rows {
            bits[r as usize / 64] |= 1 << (r % 64);
        }
        let w = t.query(views.profile(9), views.shape(9), LikeMethod::Combined);
        let a = t.search(&w, 7, &RowFilter::Sorted(&rows)).unwrap();
        let b = t.search(&w, 7, &RowFilter::Bitmap(&bits)).unwrap();
        assert_eq!(a, b);
        assert!(a.iter().all(|h| h.row % 3 == 0));
    }

    /// Regression (computing every motion's feature vector for a profile
    /// ranking that never reads them makes `search --like` at 10^6 motions take
    /// 74 s and 21 GB): a gallery whose shapes are one zero value a row gives the
    /// profile method the same hits, bit for bit, as one with real shapes.
    #[test]
    fn like_profile_ranking_needs_no_feature_vectors() {
        let n = 700;
        let full = random_views(5, n);
        let bare = Views {
            shapes: vec![0.0; n],
            dim: 1,
            ..full.clone()
        };
        let (a, b) = (
            CompactTable::build(&full).unwrap(),
            CompactTable::build(&bare).unwrap(),
        );
        for q in [0, 17, 699] {
            let wa = a.query(full.profile(q), full.shape(q), LikeMethod::Profile);
            let wb = b.query(bare.profile(q), bare.shape(q), LikeMethod::Profile);
            let ha = a.search(&wa, 25, &RowFilter::All).unwrap();
            let hb = b.search(&wb, 25, &RowFilter::All).unwrap();
            let bits = |h: &[Hit]| {
                h.iter()
                    .map(|x| (x.row, x.score.to_bits()))
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&ha), bits(&hb), "query {q}");
        }
    }

    /// The blocked table scores every row as the per-row formula does (values
    /// from the first to the last nonzero weight, in order), for all rows, a
    /// sorted list and a bitmap, with a last block that is not full.
    #[test]
    fn blocked_scores_equal_the_row_formula() {
        let mut r = uniform(11);
        let n = 16 * 7 + 5;
        let rows: Vec<f32> = (0..n * WIDTH).map(|_| r()).collect();
        let fit = CompactTable {
            rows: 0,
            data: Vec::new(),
            p_mean: Vec::new(),
            p_axes: Vec::new(),
            s_mean: Vec::new(),
            s_axes: Vec::new(),
            cov: Vec::new(),
        };
        let t = CompactTable::from_rows(rows.clone(), &fit).unwrap();
        assert_eq!(t.rows(), n);
        for half in [0..RANK, RANK..WIDTH, 0..WIDTH, 3..9] {
            let mut w = [0f32; WIDTH];
            for v in half.clone() {
                w[v] = r();
            }
            let want: Vec<f32> = rows
                .chunks_exact(WIDTH)
                .map(|x| {
                    let mut acc = 0f32;
                    for v in half.clone() {
                        acc += w[v] * x[v];
                    }
                    acc
                })
                .collect();
            let got = t.score_all(&w).unwrap();
            assert_eq!(
                got.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                want.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                "{half:?}"
            );
            assert_eq!(t.row(n - 1).to_vec(), rows[(n - 1) * WIDTH..].to_vec());
            let mut order: Vec<u32> = (0..n as u32).collect();
            order.sort_by(|&a, &b| {
                want[b as usize]
                    .total_cmp(&want[a as usize])
                    .then(a.cmp(&b))
            });
            let all: Vec<u32> = t
                .search(&w, 9, &RowFilter::All)
                .unwrap()
                .iter()
                .map(|h| h.row)
                .collect();
            assert_eq!(all, order[..9].to_vec());
            let some: Vec<u32> = (0..n as u32).filter(|r| r % 5 != 2).collect();
            let mut bits = vec![0u64; n.div_ceil(64)];
            for &x in &some {
                bits[x as usize / 64] |= 1 << (x % 64);
            }
            let a = t.search(&w, 9, &RowFilter::Sorted(&some)).unwrap();
            let b = t.search(&w, 9, &RowFilter::Bitmap(&bits)).unwrap();
            let want_some: Vec<u32> = order
                .iter()
                .copied()
                .filter(|r| r % 5 != 2)
                .take(9)
                .collect();
            assert_eq!(a, b);
            assert_eq!(a.iter().map(|h| h.row).collect::<Vec<_>>(), want_some);
        }
        assert!(t.score_all(&[0.0; 3]).is_err());
    }

    #[test]
    fn joints_that_differ_are_named() {
        let part = Part::RightArm;
        let a = vec![1.0f32; 6];
        let mut b = a.clone();
        b[0] = -1.0; // the first block (r_wrist) differs
        let d = joint_differences(part, &a, &b);
        assert_eq!(d[0].0, 0);
        assert!((d[0].1 - 1.0).abs() < 1e-9);
        assert_eq!(block_name(part, 0), "r_wrist");
        assert_eq!(block_name(Part::Whole, 12), "waist_path");
        assert_eq!(block_name(Part::Whole, 7), "waist");
    }
}
