//! Dictionary rows of segmentation candidates from per-frame projections.
//!
//! A take yields thousands of candidates (every boundary pair, method.md section 8),
//! and their resampled feature vectors overlap heavily: they all interpolate the same
//! frames. The feature is linear in the frame data, so instead of cutting every vector
//! and multiplying it by the stacked basis U (dim x sum d), we project every *frame* once
//! per sample position and let each candidate interpolate projections:
//!
//! `x^T W = sum_k (1 - a_k) P_k[f0_k] + a_k P_k[f1_k]`, `P_k[f] = F[f]^T W_k`,
//!
//! where `W_k` are the rows of W that belong to sample k. For first-frame blocks
//! (legs) the start frame's yaw mixes x and z components linearly, so three variants
//! are kept per frame (fixed channels, the cos part and the sin part of the x/z pairs,
//! see [`crate::features::frames_linear`]) and the constant shift `-R w` is added
//! through the column sums `Gx`, `Gz` of W's position rows. `|x|^2` (unit-length
//! scaling) comes from per-frame norms and next-frame dot products.
//!
//! W is either U itself (*direct*: a candidate costs `~2 n sum d` multiply-adds) or the
//! model's factor B (*factored*, `U = B C`: `~2 n r` plus one batched `r x sum d` GEMM
//! per candidate). [`Route::Auto`] picks the cheaper by a flop estimate.
//!
//! Output layout: column-major like the dictionary, class j and candidate i at
//! `out[j * candidates.len() + i]`. Results equal [`super::dictionary::similarities_into`]
//! on [`PartFrames::vector_into`] vectors up to f32 rounding (the tests allow 5e-5 of the row's
//! largest similarity; about 2e-6 is typical).

use super::IndexError;
use super::model::Model;
use crate::features::PartFrames;
use crate::features::frames_linear::{LinearFrames, LinearLayout};
use crate::segment::Candidate;
use crate::subspace::Scaling;
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

/// Candidates per work unit: the factored route multiplies this many projections by C
/// at once, and the parallel wrapper hands out chunks of this size.
pub const CHUNK: usize = 256;

/// Frames per parallel unit of the per-frame projection.
const FRAME_CHUNK: usize = 128;

/// Which projection W the per-frame tables use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Route {
    /// The cheaper of the two by a flop estimate.
    #[default]
    Auto,
    /// W = U: interpolate projections onto every basis vector.
    Direct,
    /// W = B (the model's factor, `U = B C`), then one GEMM by C per chunk. Falls back to
    /// direct when the model has no factor.
    Factored,
}

/// Everything that depends on the model and the part's layout, not on the take:
/// built once and shared by every take (and thread).
#[derive(Debug, Clone)]
pub struct CandidatePlan {
    layout: LinearLayout,
    n: usize,
    /// Width of one projection (sum d, or the factor rank r).
    m: usize,
    factored: bool,
    /// Variants per frame and sample: 1, or 3 with turned first-frame blocks.
    variants: usize,
    /// `fixed.len() x n m`, row-major: fixed channel -> (sample, column).
    wa: Vec<f32>,
    /// `2 pairs x 2 n m`, row-major: pair channels -> (cos | sin part, sample, column).
    wq: Vec<f32>,
    /// Sum over samples and first-frame blocks of W's position-x and position-z rows.
    gx: Vec<f32>,
    gz: Vec<f32>,
    unit: bool,
    dim: usize,
}

impl CandidatePlan {
    /// Plan for `model` and the layout of `frames` (any take of the same part and
    /// feature parameters).
    pub fn new(model: &Model, frames: &PartFrames, route: Route) -> Result<Self, IndexError> {
        if frames.dim() != model.dim {
            return Err(IndexError::Dimension { expected: model.dim, got: frames.dim() });
        }
        let layout = frames.linear_layout();
        let n = layout.points;
        let ch = layout.channels;
        let dim = model.dim;
        let td = model.total_d;
        let factored = match (route, &model.factored) {
            (Route::Direct, _) | (_, None) => false,
            (Route::Factored, Some(_)) => true,
            (Route::Auto, Some(f)) => {
                // Per frame: one GEMM row; per candidate: the interpolation (memory bound,
                // counted 4x) plus, factored, the r x sum d product. Assumes ~2 candidates
                // per frame (a typical arm take).
                let v = if layout.turned { 3.0 } else { 1.0 };
                let cost = |m: f64, extra: f64| 0.5 * 2.0 * dim as f64 * v * m + 4.0 * 4.0 * n as f64 * v * m + extra;
                cost(f.r as f64, 2.0 * f.r as f64 * td as f64) < cost(td as f64, 0.0)
            }
        };
        let (m, w): (usize, &[f32]) = match (&model.factored, factored) {
            (Some(f), true) => (f.r, &f.b),
            _ => (td, &model.basis),
        };
        // W is dim x m column-major: entry (row, col) at w[col * dim + row].
        let row_of = |b: usize, k: usize, c: usize| (b * n + k) * ch + c;
        let nm = n * m;
        let mut wa = vec![0.0f32; layout.fixed.len() * nm];
        for (r, &(b, c)) in layout.fixed.iter().enumerate() {
            for k in 0..n {
                let src = row_of(b, k, c);
                let dst = &mut wa[r * nm + k * m..r * nm + (k + 1) * m];
                for (i, d) in dst.iter_mut().enumerate() {
                    *d = w[i * dim + src];
                }
            }
        }
        let mut wq = vec![0.0f32; 2 * layout.pairs.len() * 2 * nm];
        for (pi, &(b, p, q)) in layout.pairs.iter().enumerate() {
            let (rp, rq) = (2 * pi * 2 * nm, (2 * pi + 1) * 2 * nm);
            for k in 0..n {
                let (sp, sq) = (row_of(b, k, p), row_of(b, k, q));
                for i in 0..m {
                    let (ux, uz) = (w[i * dim + sp], w[i * dim + sq]);
                    // cos part: ux p + uz q; sin part: uz p - ux q.
                    wq[rp + k * m + i] = ux;
                    wq[rq + k * m + i] = uz;
                    wq[rp + nm + k * m + i] = uz;
                    wq[rq + nm + k * m + i] = -ux;
                }
            }
        }
        let mut gx = vec![0.0f32; m];
        let mut gz = vec![0.0f32; m];
        for &b in &layout.first_frame_blocks {
            for k in 0..n {
                let (sx, sz) = (row_of(b, k, 0), row_of(b, k, 2));
                for i in 0..m {
                    gx[i] += w[i * dim + sx];
                    gz[i] += w[i * dim + sz];
                }
            }
        }
        Ok(CandidatePlan {
            variants: if layout.turned { 3 } else { 1 },
            layout,
            n,
            m,
            factored,
            wa,
            wq,
            gx,
            gz,
            unit: model.config.clafic.scaling == Scaling::UnitLength,
            dim,
        })
    }

    /// True when the plan uses the model's factor B (then C follows per chunk).
    pub fn is_factored(&self) -> bool {
        self.factored
    }

    /// Width of the per-frame projection (sum d or the factor rank).
    pub fn width(&self) -> usize {
        self.m
    }

    /// Floats in the per-frame table of a take of `n_frames` frames.
    pub fn table_len(&self, n_frames: usize) -> usize {
        n_frames * self.variants * self.n * self.m
    }

    fn check_frames(&self, frames: &PartFrames) -> Result<(), IndexError> {
        if frames.dim() != self.dim || frames.linear_layout() != self.layout {
            return Err(IndexError::Config("frames do not match the candidate plan's layout"));
        }
        Ok(())
    }

    /// Per-frame projections of one take: `table[f * V n m + v n m + k m + i]`, with
    /// `v` = fixed part, cos part, sin part. Parallel over frame chunks when `par`.
    pub fn project_frames(&self, lin: &LinearFrames, table: &mut Vec<f32>, par: bool) {
        let nf = lin.n_frames;
        let nm = self.n * self.m;
        let rs = self.variants * nm;
        table.resize(nf * rs, 0.0);
        let (ca, cq) = (self.layout.fixed.len(), 2 * self.layout.pairs.len());
        let wa = MatRef::from_row_major_slice(&self.wa, ca, nm);
        let wq = MatRef::from_row_major_slice(&self.wq, cq, 2 * nm);
        let job = |(ci, t): (usize, &mut [f32])| {
            let f0 = ci * FRAME_CHUNK;
            let rows = t.len() / rs;
            let p = MatMut::from_row_major_slice_mut(t, rows, rs);
            let (pa, pq) = p.split_at_col_mut(nm);
            let a = MatRef::from_row_major_slice(&lin.a[f0 * ca..(f0 + rows) * ca], rows, ca);
            matmul(pa, Accum::Replace, a, wa, 1.0f32, Par::Seq);
            if cq > 0 {
                let q = MatRef::from_row_major_slice(&lin.q[f0 * cq..(f0 + rows) * cq], rows, cq);
                matmul(pq, Accum::Replace, q, wq, 1.0f32, Par::Seq);
            }
        };
        if par {
            table[..nf * rs].par_chunks_mut(FRAME_CHUNK * rs).enumerate().for_each(job);
        } else {
            table[..nf * rs].chunks_mut(FRAME_CHUNK * rs).enumerate().for_each(job);
        }
    }

    /// Rows of `candidates` (at most [`CHUNK`] recommended) from a take's tables, written
    /// column-major into `out` (class j, candidate i at `out[j * stride + i]`).
    /// Single-threaded.
    #[allow(clippy::too_many_arguments)]
    pub fn rows_from_table(
        &self,
        model: &Model,
        frames: &PartFrames,
        lin: &LinearFrames,
        table: &[f32],
        candidates: &[Candidate],
        out: &mut [f32],
        stride: usize,
        scratch: &mut CandidateScratch,
    ) -> Result<(), IndexError> {
        let nc = candidates.len();
        let cols = model.classes.len();
        if stride < nc || out.len() < cols.saturating_sub(1) * stride + nc {
            return Err(IndexError::Config("output buffer too small"));
        }
        if table.len() < self.table_len(lin.n_frames) || lin.n_frames != frames.n_frames() {
            return Err(IndexError::Config("frame table does not match the take"));
        }
        if let Some(c) = candidates.iter().find(|c| c.start > c.end || c.end >= frames.n_frames()) {
            let _ = c;
            return Err(IndexError::Config("candidate outside the take"));
        }
        for sub in (0..nc).step_by(CHUNK) {
            let part = &candidates[sub..nc.min(sub + CHUNK)];
            self.chunk(model, frames, lin, table, part, &mut out[sub..], stride, scratch);
        }
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn chunk(
        &self,
        model: &Model,
        frames: &PartFrames,
        lin: &LinearFrames,
        table: &[f32],
        candidates: &[Candidate],
        out: &mut [f32],
        stride: usize,
        s: &mut CandidateScratch,
    ) {
        let (n, m, nc) = (self.n, self.m, candidates.len());
        let nm = n * m;
        let rs = self.variants * nm;
        s.times.resize(n, 0.0);
        s.weights.resize(n, (0, 0, 0.0));
        s.y.resize(nc * m, 0.0);
        s.inv.resize(nc, 1.0);
        let n_ff = self.layout.first_frame_blocks.len() as f64;
        for (ci, c) in candidates.iter().enumerate() {
            frames.sample_weights(c.start, c.end, &mut s.times, &mut s.weights);
            s.list.clear();
            let ff = self.layout.turned.then(|| frames.first_frame(c.start, lin.origin));
            let mut n2 = 0.0f64;
            let mut sxz = [0.0f64; 2];
            for (k, &(f0, f1, a)) in s.weights.iter().enumerate() {
                let a64 = a as f64;
                let b64 = 1.0 - a64;
                if f1 == f0 || a == 0.0 {
                    n2 += lin.norm2[f0];
                } else {
                    n2 += b64 * b64 * lin.norm2[f0] + 2.0 * a64 * b64 * lin.dot_next[f0] + a64 * a64 * lin.norm2[f1];
                }
                for (f, wt) in [(f0, 1.0 - a), (f1, a)] {
                    if wt == 0.0 {
                        continue;
                    }
                    let o = f * rs + k * m;
                    s.list.push((wt, o));
                    if let Some(t) = ff {
                        s.list.push((wt * t.c as f32, o + nm));
                        s.list.push((wt * t.s as f32, o + 2 * nm));
                        let w = if f == f0 { b64 } else { a64 };
                        sxz[0] += w * lin.sum_xz[f][0];
                        sxz[1] += w * lin.sum_xz[f][1];
                    }
                }
            }
            let y = &mut s.y[ci * m..(ci + 1) * m];
            accumulate(table, &s.list, y);
            if let Some(t) = ff {
                let [wx, wz] = t.w;
                // -R w projected: -(c wx - s wz) Gx - (s wx + c wz) Gz.
                let ax = -(t.c * wx - t.s * wz) as f32;
                let az = -(t.s * wx + t.c * wz) as f32;
                for ((yi, &gx), &gz) in y.iter_mut().zip(&self.gx).zip(&self.gz) {
                    *yi += ax * gx + az * gz;
                }
                n2 += -2.0 * (wx * sxz[0] + wz * sxz[1]) + n as f64 * n_ff * (wx * wx + wz * wz);
            }
            s.inv[ci] = if self.unit {
                if n2 > 0.0 { (1.0 / n2) as f32 } else { 0.0 }
            } else {
                1.0
            };
        }
        if self.factored {
            let f = model.factored.as_ref().expect("factored plan needs a factored model");
            let td = model.total_d;
            s.z.resize(nc * td, 0.0);
            let y = MatRef::from_row_major_slice(&s.y[..nc * m], nc, m);
            let cm = MatRef::from_column_major_slice(&f.c, f.r, td);
            let z = MatMut::from_column_major_slice_mut(&mut s.z[..nc * td], nc, td);
            matmul(z, Accum::Replace, y, cm, 1.0f32, Par::Seq);
            for (j, cl) in model.classes.iter().enumerate() {
                let o = &mut out[j * stride..j * stride + nc];
                o.fill(0.0);
                let a = cl.offset as usize;
                for k in a..a + cl.d as usize {
                    for (oi, &v) in o.iter_mut().zip(&s.z[k * nc..(k + 1) * nc]) {
                        *oi += v * v;
                    }
                }
                for (oi, &iv) in o.iter_mut().zip(&s.inv) {
                    *oi *= iv;
                }
            }
        } else {
            for ci in 0..nc {
                let y = &s.y[ci * m..(ci + 1) * m];
                let inv = s.inv[ci];
                for (j, cl) in model.classes.iter().enumerate() {
                    let a = cl.offset as usize;
                    let seg = &y[a..a + cl.d as usize];
                    let sum: f32 = seg.iter().map(|v| v * v).sum();
                    out[j * stride + ci] = sum * inv;
                }
            }
        }
    }
}

/// `y = sum (w * table[o..o + y.len()])` over `list`, 16 lanes at a time so the
/// accumulators stay in registers while all rows stream past.
#[inline(always)]
fn accumulate_generic(table: &[f32], list: &[(f32, usize)], y: &mut [f32]) {
    const L: usize = 16;
    let m = y.len();
    let mut i = 0;
    while i + 2 * L <= m {
        let mut acc0 = [0.0f32; L];
        let mut acc1 = [0.0f32; L];
        for &(w, o) in list {
            let r: &[f32; 2 * L] = table[o + i..o + i + 2 * L].try_into().unwrap();
            for l in 0..L {
                acc0[l] += w * r[l];
                acc1[l] += w * r[L + l];
            }
        }
        y[i..i + L].copy_from_slice(&acc0);
        y[i + L..i + 2 * L].copy_from_slice(&acc1);
        i += 2 * L;
    }
    while i < m {
        let mut acc = 0.0f32;
        for &(w, o) in list {
            acc += w * table[o + i];
        }
        y[i] = acc;
        i += 1;
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn accumulate_avx512(table: &[f32], list: &[(f32, usize)], y: &mut [f32]) {
    accumulate_generic(table, list, y)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn accumulate_avx2(table: &[f32], list: &[(f32, usize)], y: &mut [f32]) {
    accumulate_generic(table, list, y)
}

fn accumulate(table: &[f32], list: &[(f32, usize)], y: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F (checked just above).
            return unsafe { accumulate_avx512(table, list, y) };
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU supports AVX2 and FMA (checked just above).
            return unsafe { accumulate_avx2(table, list, y) };
        }
    }
    accumulate_generic(table, list, y)
}

/// Caller-owned scratch for [`candidate_rows`] and [`CandidatePlan::rows_from_table`].
#[derive(Debug, Clone, Default)]
pub struct CandidateScratch {
    lin: LinearFrames,
    table: Vec<f32>,
    times: Vec<f64>,
    weights: Vec<(usize, usize, f32)>,
    list: Vec<(f32, usize)>,
    y: Vec<f32>,
    z: Vec<f32>,
    inv: Vec<f32>,
}

impl CandidateScratch {
    /// Empty scratch; it grows on first use.
    pub fn new() -> Self {
        Self::default()
    }
}

/// Low-level call: dictionary rows of `candidates` of one take, column-major into
/// `out` (`out.len() == classes * candidates.len()`, class j and candidate i at
/// `out[j * candidates.len() + i]`). Single-threaded; builds a [`CandidatePlan`] each
/// call (for many takes build one plan and use [`CandidatePlan::rows_from_table`], or
/// call [`candidate_columns`]).
pub fn candidate_rows(
    model: &Model,
    frames: &PartFrames,
    candidates: &[Candidate],
    out: &mut [f32],
    scratch: &mut CandidateScratch,
) -> Result<(), IndexError> {
    let plan = CandidatePlan::new(model, frames, Route::Auto)?;
    plan_rows(&plan, model, frames, candidates, out, scratch)
}

/// [`candidate_rows`] with a given plan.
pub fn plan_rows(
    plan: &CandidatePlan,
    model: &Model,
    frames: &PartFrames,
    candidates: &[Candidate],
    out: &mut [f32],
    scratch: &mut CandidateScratch,
) -> Result<(), IndexError> {
    plan.check_frames(frames)?;
    let nc = candidates.len();
    if out.len() != model.classes.len() * nc {
        return Err(IndexError::Config("output buffer must be classes x candidates"));
    }
    if nc == 0 {
        return Ok(());
    }
    scratch.lin = frames.linear_frames(&plan.layout);
    let mut table = std::mem::take(&mut scratch.table);
    plan.project_frames(&scratch.lin, &mut table, false);
    let lin = std::mem::take(&mut scratch.lin);
    let r = plan.rows_from_table(model, frames, &lin, &table, candidates, out, nc, scratch);
    scratch.table = table;
    scratch.lin = lin;
    r
}

/// The simple parallel call: rows of every take's candidates, concatenated in take order,
/// as dictionary columns (`columns[j][i]`, ready for [`super::Dictionary::from_columns`]).
/// Parallel over takes, frame chunks and candidate chunks.
pub fn candidate_columns(
    model: &Model,
    takes: &[(&PartFrames, &[Candidate])],
    route: Route,
) -> Result<Vec<Vec<f32>>, IndexError> {
    let cols = model.classes.len();
    let Some(&(first, _)) = takes.first() else {
        return Ok(vec![Vec::new(); cols]);
    };
    let plan = CandidatePlan::new(model, first, route)?;
    let per_take: Vec<Result<Vec<(usize, Vec<f32>)>, IndexError>> = takes
        .par_iter()
        .map(|&(frames, cands)| {
            plan.check_frames(frames)?;
            let lin = frames.linear_frames(&plan.layout);
            let mut table = Vec::new();
            plan.project_frames(&lin, &mut table, true);
            cands
                .par_chunks(CHUNK)
                .map_init(CandidateScratch::new, |s, ch| {
                    let mut buf = vec![0.0f32; cols * ch.len()];
                    plan.rows_from_table(model, frames, &lin, &table, ch, &mut buf, ch.len(), s)?;
                    Ok((ch.len(), buf))
                })
                .collect()
        })
        .collect();
    let total: usize = takes.iter().map(|t| t.1.len()).sum();
    let mut columns: Vec<Vec<f32>> = (0..cols).map(|_| Vec::with_capacity(total)).collect();
    for t in per_take {
        for (len, buf) in t? {
            for (j, c) in columns.iter_mut().enumerate() {
                c.extend_from_slice(&buf[j * len..(j + 1) * len]);
            }
        }
    }
    Ok(columns)
}
