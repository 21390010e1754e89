//! Upper bounds of a word query's ZT-normed score over blocks of
//! [`BOUND_ROWS`] dictionary rows, so a top-k pass can turn a whole block
//! away without reading its columns (the block-max idea of search engines'
//! posting lists, for the T-norm of method.md section 12).
//!
//! Why: at a million candidates the fused pass is bound by its arithmetic (a
//! square root and a division per row and part), and for a typical query fewer
//! than 4 % of the 256-row blocks hold a row that reaches the final k-th score.
//!
//! The bound. Write a row's cohort mean `m`, its population deviation
//! `sigma = sqrt(m2 / n)` and each column's standardised value
//! `e_j = (z_j - m) / sigma` (`z_j = s_j alpha_j + beta_j`, the query kernel's
//! Z-norm). With the query's own cohort columns `Q` (`q` of them, `np = n - q`)
//! removed from the cohort, the T-normed score of `linalg::simd::ColumnScan` is
//! exactly
//!
//! ```text
//! t = inv_nw * (sum_j w_j e_j + (W / np) sum_Q e_j)
//!           / sqrt((n - sum_Q e_j^2 - (sum_Q e_j)^2 / np) / np)
//! ```
//!
//! (`W = sum_j w_j`; `sigma` cancels; the standard-deviation floor only makes
//! the denominator larger). The numerator is linear in the `e_j` and the
//! denominator's argument falls as they grow, so each block keeps, per column,
//! the largest and smallest `e_j` of its rows, and a query bounds the numerator
//! from above and the denominator from below with them. Every bound carries a
//! margin for the f32 arithmetic of the exact score: relative 1e-4, plus a term
//! proportional to the magnitudes that cancel in it (a block whose rows make
//! those too large, or whose denominator could come near 0, is not bounded).
//!
//! A bound describes the dictionary it was built from: [`BlockBounds::scan_bound`]
//! checks that the scan reads the very columns and statistics (by address) and
//! the same Z-norm constants (by bits), and gives no bound otherwise.

use super::dictionary::Dictionary;
use super::model::Model;
use super::query::RowScorer;
use crate::words::ClassMode;
use rayon::prelude::*;

/// Dictionary rows per block (block `b` holds rows `b * BOUND_ROWS ..`).
pub const BOUND_ROWS: usize = 64;

/// Blocks bounded per call of the vectorised loop.
const STEP: usize = 64;

/// The denominator's argument below which a block is not bounded: the exact
/// score's f32 variance could then be far from the real one.
const MIN_DEN2: f64 = 1e-2;

/// Per-block extremes of every column of one dictionary, for each class mode
/// with T-norm statistics.
#[derive(Debug, Clone, Default)]
pub struct BlockBounds {
    rows: usize,
    modes: [Option<ModeBounds>; 3],
}

/// One class mode's extremes.
#[derive(Debug, Clone)]
struct ModeBounds {
    /// Cohort size.
    n: usize,
    /// Address of the statistics' means the extremes were built from.
    mean_addr: usize,
    /// Per block, the largest `|m| / sigma` of its rows (`inf`: not bounded).
    ratio: Vec<f32>,
    /// Per dictionary column.
    cols: Vec<ColumnBounds>,
}

/// One column's extremes of `e_j` per block.
#[derive(Debug, Clone)]
struct ColumnBounds {
    /// Address of the column's values.
    addr: usize,
    /// The Z-norm constants, as the query kernel computes them.
    alpha: f32,
    beta: f32,
    max: Vec<f32>,
    min: Vec<f32>,
    /// Per block, `H` with `1e-4 + w H` bounding a query of this column alone
    /// (in the cohort, weight `w > 0`): [`single_column`].
    single: Vec<f32>,
}

/// `H` of one block for a query of one cohort column alone (`np = n - 1`,
/// `inv_nw = 1`, `W = w`): the value at the block's largest `e` of
/// `t / w = (1 + 1/np) e / den(e)` (t rises with e), with the margin of
/// [`ScanBound::upper`] divided by `w` (`ub = 1e-4 + w H`), rounded up.
fn single_column(hi: f32, lo: f32, ratio: f32, n: f64) -> f32 {
    let np = n - 1.0;
    let (h, l) = (hi as f64, lo as f64);
    let den2 = (n - h * h - h * h / np) / np;
    let big = h.abs().max(l.abs());
    if den2.is_nan() || den2 < MIN_DEN2 || !big.is_finite() || !ratio.is_finite() {
        return f32::INFINITY;
    }
    let den = den2.sqrt();
    let g = if h > 0.0 {
        (1.0 + 1.0 / np) * h / den
    } else {
        0.0
    };
    let cancel = 2.0 * (big + ratio as f64 + 1.0) / den;
    let v = g * (1.0 + 1e-4) + 1e-5 * cancel;
    (v as f32).next_up()
}

impl BlockBounds {
    /// The extremes of `dict`, whose classes and Z-norm statistics are `model`'s.
    /// Costs one pass over every column (a few tens of ms at 10^6 rows), so it
    /// is for an index kept loaded, not for a one-query process.
    pub fn build(model: &Model, dict: &Dictionary) -> BlockBounds {
        let rows = dict.rows();
        let blocks = rows.div_ceil(BOUND_ROWS);
        let mut out = BlockBounds {
            rows,
            modes: Default::default(),
        };
        if !dict.with_stats || dict.cols() != model.classes().len() {
            return out;
        }
        for mode in [ClassMode::Words, ClassMode::Pairs, ClassMode::DirectedPairs] {
            let s = dict.stats(mode);
            if s.cohort == 0 || s.mean.len() != rows || s.m2.len() != rows {
                continue;
            }
            let n = s.cohort as f32;
            // Per row: 1 / sigma and m / sigma (0 and inf where sigma is 0 or
            // not finite, which leaves the block unbounded).
            let inv: Vec<(f32, f32)> = s
                .mean
                .iter()
                .zip(&s.m2)
                .map(|(&m, &m2)| {
                    let sigma = (m2 as f64 / n as f64).sqrt();
                    if sigma > 0.0 && sigma.is_finite() && m.is_finite() {
                        ((1.0 / sigma) as f32, (m as f64 / sigma) as f32)
                    } else {
                        (f32::NAN, f32::NAN)
                    }
                })
                .collect();
            let ratio: Vec<f32> = inv
                .chunks(BOUND_ROWS)
                .map(|c| {
                    c.iter().fold(0.0f32, |r, &(i, mi)| {
                        if i.is_nan() {
                            f32::INFINITY
                        } else {
                            r.max(mi.abs())
                        }
                    })
                })
                .collect();
            let cols: Vec<ColumnBounds> = model
                .classes()
                .par_iter()
                .enumerate()
                .map(|(j, c)| {
                    let col = dict.column(j);
                    let alpha = 1.0 / c.z_std;
                    let beta = -c.z_mean / c.z_std;
                    let mut max = Vec::with_capacity(blocks);
                    let mut min = Vec::with_capacity(blocks);
                    let mut single = Vec::with_capacity(blocks);
                    for (sb, ib) in col.chunks(BOUND_ROWS).zip(inv.chunks(BOUND_ROWS)) {
                        let (mut hi, mut lo) = (f32::NEG_INFINITY, f32::INFINITY);
                        for (&v, &(i, mi)) in sb.iter().zip(ib) {
                            let e = (v * alpha + beta) * i - mi;
                            if e.is_nan() {
                                hi = f32::INFINITY;
                                lo = f32::NEG_INFINITY;
                            } else {
                                hi = hi.max(e);
                                lo = lo.min(e);
                            }
                        }
                        single.push(single_column(hi, lo, ratio[max.len()], n as f64));
                        max.push(hi);
                        min.push(lo);
                    }
                    ColumnBounds {
                        addr: col.as_ptr() as usize,
                        alpha,
                        beta,
                        max,
                        min,
                        single,
                    }
                })
                .collect();
            out.modes[mode.code() as usize] = Some(ModeBounds {
                n: s.cohort,
                mean_addr: s.mean.as_ptr() as usize,
                ratio,
                cols,
            });
        }
        out
    }

    /// Rows of the dictionary the bounds describe.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The bounds of `scorer`'s T-normed column scan, when it reads this
    /// dictionary's columns and statistics with the kernel's Z-norm constants
    /// (`None` otherwise: no T-norm, a sub-query ranking, another dictionary).
    pub fn scan_bound(&self, scorer: &RowScorer<'_>) -> Option<ScanBound<'_>> {
        let scan = scorer.column_scan()?;
        let zt = scan.zt.as_ref()?;
        let mb = self.modes[scorer.cohort_mode().code() as usize].as_ref()?;
        let ids = scorer.scan_columns();
        if scorer.rows() != self.rows
            || zt.mean.as_ptr() as usize != mb.mean_addr
            || zt.n != mb.n as f32
            || ids.len() != scan.cols.len()
            || scan.n_cohort > ids.len()
        {
            return None;
        }
        let mut cols = Vec::with_capacity(ids.len());
        for (j, &c) in ids.iter().enumerate() {
            let cb = mb.cols.get(c)?;
            if cb.addr != scan.cols[j].as_ptr() as usize
                || cb.alpha.to_bits() != scan.alpha[j].to_bits()
                || cb.beta.to_bits() != scan.beta[j].to_bits()
            {
                return None;
            }
            cols.push(cb);
        }
        let n = mb.n as f64;
        let np = zt.np as f64;
        let big_w = zt.sum_w as f64;
        if np.is_nan() || np < 1.0 || !big_w.is_finite() {
            return None;
        }
        let coef: Vec<f64> = (0..cols.len())
            .map(|j| scan.w[j] as f64 + if j < scan.n_cohort { big_w / np } else { 0.0 })
            .collect();
        let w_abs = scan.w.iter().map(|w| w.abs() as f64).sum::<f64>() + big_w.abs();
        Some(ScanBound {
            cols,
            coef,
            w_abs,
            nc: scan.n_cohort,
            n,
            np,
            inv_nw: scan.inv_nw as f64,
            ratio: &mb.ratio,
            w0: scan.w.first().map_or(0.0, |&w| w as f64),
        })
    }
}

/// One query's bounds over one dictionary ([`BlockBounds::scan_bound`]).
#[derive(Debug, Clone)]
pub struct ScanBound<'b> {
    cols: Vec<&'b ColumnBounds>,
    /// Coefficient of each column's `e_j` in the numerator.
    coef: Vec<f64>,
    /// `sum_j |w_j| + |W|`: the scale of what cancels in the exact score.
    w_abs: f64,
    nc: usize,
    n: f64,
    np: f64,
    inv_nw: f64,
    ratio: &'b [f32],
    /// The first column's weight `w_0`.
    w0: f64,
}

impl ScanBound<'_> {
    /// Blocks of the dictionary.
    pub fn blocks(&self) -> usize {
        self.ratio.len()
    }

    /// An upper bound of the exact score (`ColumnScan::score_one`) of every row of
    /// block `b`, margin included (`inf`: none).
    pub fn upper(&self, b: usize) -> f32 {
        let mut out = [0.0f32];
        self.upper_into(b, &mut out);
        out[0]
    }

    /// [`ScanBound::upper`] of every block.
    pub fn upper_all(&self) -> Vec<f32> {
        let mut out = vec![0.0f32; self.blocks()];
        self.upper_range(0, &mut out);
        out
    }

    /// [`ScanBound::upper`] of blocks `first..first + out.len()`.
    pub fn upper_range(&self, first: usize, out: &mut [f32]) {
        for (c, o) in out.chunks_mut(STEP).enumerate() {
            self.upper_into(first + c * STEP, o);
        }
    }

    /// [`ScanBound::upper`] of blocks `first..first + out.len()` (at most
    /// [`STEP`]), a column at a time so the loops vectorise.
    fn upper_into(&self, first: usize, out: &mut [f32]) {
        let n = out.len().min(STEP);
        if self.nc == 1 && self.cols.len() == 1 && self.w0 > 0.0 && self.inv_nw == 1.0 {
            let h = &self.cols[0].single[first..first + n];
            for (o, &h) in out[..n].iter_mut().zip(h) {
                *o = ((1e-4 + self.w0 * h as f64) as f32).next_up();
            }
            return;
        }
        let mut num = [0.0f64; STEP];
        let mut big = [0.0f64; STEP];
        let mut e2 = [0.0f64; STEP];
        let mut smax = [0.0f64; STEP];
        let mut smin = [0.0f64; STEP];
        for (j, (c, &k)) in self.cols.iter().zip(&self.coef).enumerate() {
            let hi = &c.max[first..first + n];
            let lo = &c.min[first..first + n];
            let src = if k >= 0.0 { hi } else { lo };
            for i in 0..n {
                num[i] += k * src[i] as f64;
                big[i] = big[i].max((hi[i] as f64).abs()).max((lo[i] as f64).abs());
            }
            if j < self.nc {
                for i in 0..n {
                    let (h, l) = (hi[i] as f64, lo[i] as f64);
                    e2[i] += (h * h).max(l * l);
                    smax[i] += h;
                    smin[i] += l;
                }
            }
        }
        let ratio = &self.ratio[first..first + n];
        for i in 0..n {
            let s2 = (smax[i] * smax[i]).max(smin[i] * smin[i]);
            let den2 = (self.n - e2[i] - s2 / self.np) / self.np;
            out[i] = if num[i].is_finite() && den2 >= MIN_DEN2 && big[i].is_finite() {
                let den = den2.sqrt();
                let t = if num[i] > 0.0 {
                    self.inv_nw * num[i] / den
                } else {
                    0.0
                };
                let cancel = self.inv_nw * self.w_abs * (big[i] + ratio[i] as f64 + 1.0) / den;
                let ub = t + 1e-4 * (1.0 + t.abs()) + 1e-5 * cancel;
                if ub.is_finite() {
                    (ub as f32).next_up()
                } else {
                    f32::INFINITY
                }
            } else {
                f32::INFINITY
            };
        }
    }
}
