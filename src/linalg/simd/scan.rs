//! The data of the fused column scan (word queries, paper eq 11): a weighted sum of a
//! few dictionary columns per row, optionally Z-normed and T-normed against per-row
//! cohort statistics. [`ColumnScan::score_one`] defines the score; every instruction
//! set's scan reproduces its operations in the same order (plain f32, no fused
//! multiply-add), so all of them give identical scores.

/// Rows per chunk of the scan.
pub const LANES: usize = 32;

/// Where a scan offers its rows: a top-k collector that may say "scores at or below
/// this cannot enter" once it is full.
pub trait TopSink {
    /// Scores at or below this are dropped once [`TopSink::is_full`].
    fn threshold(&self) -> f32;
    /// Whether the threshold is in force.
    fn is_full(&self) -> bool;
    /// Offer row `row` with `score` (rows arrive in ascending order).
    fn push(&mut self, row: u32, score: f32);
    /// Offer rows `first..first + scores.len()` (in ascending order, after
    /// every row offered before); the same as pushing each.
    #[inline(always)]
    fn push_run(&mut self, first: u32, scores: &[f32]) {
        for (l, &s) in scores.iter().enumerate() {
            self.push(first + l as u32, s);
        }
    }
}

/// Constants of the fused scan over `cols`.
///
/// Without T-norm: `score = (sum_j lw_j s_j) * inv_nw + loff`. With T-norm
/// ([`TNorm`]): `z_j = s_j alpha_j + beta_j`, and the score is the weighted sum of
/// `z_j` minus the row's cohort mean (with the query's own cohort columns `0..n_cohort`
/// removed from it), over the cohort's standard deviation, times `inv_nw`.
#[derive(Debug, Clone)]
pub struct ColumnScan<'a> {
    /// The columns read, cohort members first; each at least as long as the rows scanned.
    pub cols: Vec<&'a [f32]>,
    /// Weight of each column in the T-normed sum.
    pub w: Vec<f32>,
    /// Z-norm scale: `z = s * alpha + beta`.
    pub alpha: Vec<f32>,
    /// Z-norm offset.
    pub beta: Vec<f32>,
    /// Columns `0..n_cohort` are in the T-norm cohort.
    pub n_cohort: usize,
    /// 1 / number of query classes.
    pub inv_nw: f32,
    /// Weights of the linear path (no T-norm).
    pub lw: Vec<f32>,
    /// Offset of the linear path.
    pub loff: f32,
    /// T-norm statistics; `None` for the linear path.
    pub zt: Option<TNorm<'a>>,
}

/// Per-row T-norm statistics and the constants that remove the query's own cohort
/// columns from them.
#[derive(Debug, Clone)]
pub struct TNorm<'a> {
    /// Mean of each row's Z-values over the cohort.
    pub mean: &'a [f32],
    /// Sum of squared deviations from that mean.
    pub m2: &'a [f32],
    /// Cohort size.
    pub n: f32,
    /// Cohort size without the query's own cohort columns.
    pub np: f32,
    /// `1 / np`.
    pub inv_np: f32,
    /// Sum of the weights `w`.
    pub sum_w: f32,
    /// Smallest standard deviation divided by (f64, as `index::znorm` states it).
    pub std_floor: f64,
}

impl ColumnScan<'_> {
    /// The score of row `i`, scalar; the same operation order as one lane of every
    /// instruction set's scan.
    #[inline(always)]
    pub fn score_one(&self, i: usize) -> f32 {
        match &self.zt {
            None => {
                let mut acc = 0.0f32;
                for (col, &w) in self.cols.iter().zip(&self.lw) {
                    acc += w * col[i];
                }
                acc * self.inv_nw + self.loff
            }
            Some(zt) => {
                let m = zt.mean.get(i).copied().unwrap_or(0.0);
                let m2 = zt.m2.get(i).copied().unwrap_or(0.0);
                let (mut wz, mut sz, mut sq) = (0.0f32, 0.0f32, 0.0f32);
                let nc = self.n_cohort;
                for j in 0..nc {
                    let z = self.cols[j][i] * self.alpha[j] + self.beta[j];
                    wz += self.w[j] * z;
                    sz += z;
                    let d = z - m;
                    sq += d * d;
                }
                for j in nc..self.cols.len() {
                    let z = self.cols[j][i] * self.alpha[j] + self.beta[j];
                    wz += self.w[j] * z;
                }
                finish_zt(zt, wz, sz, sq, m, m2, self.inv_nw)
            }
        }
    }

    /// `LANES` rows starting at `start` (all in range), with fixed-size arrays so the
    /// loops vectorise for whichever instruction set the caller is compiled for.
    #[inline(always)]
    pub(super) fn chunk(&self, start: usize, out: &mut [f32; LANES]) {
        match &self.zt {
            None => {
                let mut acc = [0.0f32; LANES];
                for (col, &w) in self.cols.iter().zip(&self.lw) {
                    let s: &[f32; LANES] = col[start..start + LANES].try_into().unwrap();
                    for l in 0..LANES {
                        acc[l] += w * s[l];
                    }
                }
                for l in 0..LANES {
                    out[l] = acc[l] * self.inv_nw + self.loff;
                }
            }
            Some(zt) => {
                let m: &[f32; LANES] = zt.mean[start..start + LANES].try_into().unwrap();
                let m2: &[f32; LANES] = zt.m2[start..start + LANES].try_into().unwrap();
                let mut wz = [0.0f32; LANES];
                let mut sz = [0.0f32; LANES];
                let mut sq = [0.0f32; LANES];
                let nc = self.n_cohort;
                for j in 0..nc {
                    let s: &[f32; LANES] = self.cols[j][start..start + LANES].try_into().unwrap();
                    let (a, b, w) = (self.alpha[j], self.beta[j], self.w[j]);
                    for l in 0..LANES {
                        let z = s[l] * a + b;
                        wz[l] += w * z;
                        sz[l] += z;
                        let d = z - m[l];
                        sq[l] += d * d;
                    }
                }
                for j in nc..self.cols.len() {
                    let s: &[f32; LANES] = self.cols[j][start..start + LANES].try_into().unwrap();
                    let (a, b, w) = (self.alpha[j], self.beta[j], self.w[j]);
                    for l in 0..LANES {
                        let z = s[l] * a + b;
                        wz[l] += w * z;
                    }
                }
                for l in 0..LANES {
                    out[l] = finish_zt(zt, wz[l], sz[l], sq[l], m[l], m2[l], self.inv_nw);
                }
            }
        }
    }
}

/// The T-norm of one row from its accumulated sums.
#[inline(always)]
fn finish_zt(zt: &TNorm<'_>, wz: f32, sz: f32, sq: f32, m: f32, m2: f32, inv_nw: f32) -> f32 {
    let mp = (zt.n * m - sz) * zt.inv_np;
    let dm = mp - m;
    let m2p = m2 - sq - zt.np * (dm * dm);
    let var = (m2p * zt.inv_np).max(0.0);
    let sd = var.sqrt().max(zt.std_floor as f32);
    (wz - mp * zt.sum_w) * inv_nw / sd
}

/// A sink that keeps every score: row `r` goes to `out[r - base]` (never full, so
/// a scan offers it every row of its range; see [`super::score_into`]).
pub(super) struct SliceSink<'s> {
    pub(super) out: &'s mut [f32],
    pub(super) base: usize,
}

impl TopSink for SliceSink<'_> {
    fn threshold(&self) -> f32 {
        f32::NEG_INFINITY
    }
    fn is_full(&self) -> bool {
        false
    }
    #[inline(always)]
    fn push(&mut self, row: u32, score: f32) {
        self.out[row as usize - self.base] = score;
    }
    #[inline(always)]
    fn push_run(&mut self, first: u32, scores: &[f32]) {
        let a = first as usize - self.base;
        self.out[a..a + scores.len()].copy_from_slice(scores);
    }
}
