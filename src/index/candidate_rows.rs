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
use crate::features::Span as Candidate;
use crate::features::frames_linear::{LinearFrames, LinearLayout};
use crate::linalg::simd::accumulate;
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

/// Candidates per work unit: the factored route multiplies this many projections by C
/// at once, and the parallel wrapper hands out chunks of this size.
pub const CHUNK: usize = 256;

/// Frames per parallel unit of the per-frame projection.
const FRAME_CHUNK: usize = 256;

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
    /// `m` rounded up to whole 16-float vectors: the table's row width per variant (the
    /// extra columns of W are zero), so the interpolation needs no scalar tail.
    mp: usize,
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
        if frames.dim() != model.input_dim {
            return Err(IndexError::Dimension {
                expected: model.input_dim,
                got: frames.dim(),
            });
        }
        let layout = frames.linear_layout();
        let n = layout.points;
        let ch = layout.channels;
        let dim = model.input_dim;
        let td = model.total_d;
        let factored = match (route, &model.factored) {
            _ if model.kernel.is_some() => false,
            (Route::Direct, _) | (_, None) => false,
            (Route::Factored, Some(_)) => true,
            (Route::Auto, Some(f)) => {
                // Multiply-adds per candidate, assuming ~2.3 candidates per frame (synthetic
                // arm takes): the per-frame projection (dim m / 2.3), the interpolation
                // (~2 n V m, memory bound so counted twice) and, factored, r sum d.
                let v = if layout.turned { 3.0 } else { 1.0 };
                let cost =
                    |m: f64, extra: f64| dim as f64 * v * m / 2.3 + 4.0 * n as f64 * v * m + extra;
                cost(f.r as f64, f.r as f64 * td as f64) < cost(td as f64, 0.0)
            }
        };
        // With a factor the dictionary computes `x^T (B C)`, which may be a truncation of U
        // (`Config::factor_tol`); the direct route then uses `B C` too, so every route
        // gives the dictionary's rows.
        let owned: Vec<f32>;
        // With a kernel the linear stage is the landmarks' dot products: the landmarks,
        // row-major `m x dim`, are W column-major.
        let (m, w): (usize, &[f32]) = match (&model.kernel, &model.factored, factored) {
            (Some(k), _, _) => (k.m, &k.landmarks),
            (None, Some(f), true) => (f.r, &f.b),
            (None, Some(f), false) => {
                owned = f.product(dim, td);
                (td, &owned)
            }
            (None, None, _) => (td, &model.basis),
        };
        // W is dim x m column-major: entry (row, col) at w[col * dim + row].
        let row_of = |b: usize, k: usize, c: usize| (b * n + k) * ch + c;
        let mp = m.div_ceil(16) * 16;
        let nm = n * mp;
        let mut wa = vec![0.0f32; layout.fixed.len() * nm];
        for (r, &(b, c)) in layout.fixed.iter().enumerate() {
            for k in 0..n {
                let src = row_of(b, k, c);
                let dst = &mut wa[r * nm + k * mp..r * nm + k * mp + m];
                for (i, d) in dst.iter_mut().enumerate() {
                    *d = w[i * dim + src];
                }
            }
        }
        // Columns of wq: sample k, then cos part | sin part, then i.
        let mut wq = vec![0.0f32; 2 * layout.pairs.len() * 2 * nm];
        for (pi, &(b, p, q)) in layout.pairs.iter().enumerate() {
            let (rp, rq) = (2 * pi * 2 * nm, (2 * pi + 1) * 2 * nm);
            for k in 0..n {
                let (sp, sq) = (row_of(b, k, p), row_of(b, k, q));
                let (cc, sc) = (2 * k * mp, 2 * k * mp + mp);
                for i in 0..m {
                    let (ux, uz) = (w[i * dim + sp], w[i * dim + sq]);
                    // cos part: ux p + uz q; sin part: uz p - ux q.
                    wq[rp + cc + i] = ux;
                    wq[rq + cc + i] = uz;
                    wq[rp + sc + i] = uz;
                    wq[rq + sc + i] = -ux;
                }
            }
        }
        let mut gx = vec![0.0f32; mp];
        let mut gz = vec![0.0f32; mp];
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
            mp,
            factored,
            wa,
            wq,
            gx,
            gz,
            unit: model.kernel.is_some() || model.space_unit(),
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

    fn check_frames(&self, frames: &PartFrames) -> Result<(), IndexError> {
        if frames.dim() != self.dim || frames.linear_layout() != self.layout {
            return Err(IndexError::Config(
                "frames do not match the candidate plan's layout",
            ));
        }
        Ok(())
    }

    /// Per-take work shared by all of its candidates: sample weights of every candidate,
    /// and for each sample k the projections of exactly the frames some candidate reads at
    /// sample k (samples 0 and n-1 sit on boundaries, so their tables are small). Parallel
    /// over candidate chunks and (sample, frame chunk) GEMMs when `par`.
    pub fn prepare(
        &self,
        frames: &PartFrames,
        candidates: &[Candidate],
        par: bool,
        t: &mut TakeTables,
    ) -> Result<(), IndexError> {
        self.check_frames(frames)?;
        let nf = frames.n_frames();
        if candidates.iter().any(|c| c.start > c.end || c.end >= nf) {
            return Err(IndexError::Config("candidate outside the take"));
        }
        let n = self.n;
        let nc = candidates.len();
        t.lin = frames.linear_frames(&self.layout);
        t.n_frames = nf;
        t.starts.clear();
        t.starts.extend(candidates.iter().map(|c| c.start as u32));
        t.weights.resize(nc * n, (0, 0, 0.0));
        let fill = |(cs, ws): (&[Candidate], &mut [(u32, u32, f32)])| {
            let mut times = vec![0.0f64; n];
            let mut tmp = vec![(0usize, 0usize, 0.0f32); n];
            for (c, w) in cs.iter().zip(ws.chunks_exact_mut(n)) {
                frames.sample_weights(c.start, c.end, &mut times, &mut tmp);
                for (o, &(f0, f1, a)) in w.iter_mut().zip(&tmp) {
                    *o = (f0 as u32, if a == 0.0 { f0 as u32 } else { f1 as u32 }, a);
                }
            }
        };
        if par {
            candidates
                .par_chunks(CHUNK)
                .zip(t.weights.par_chunks_mut(CHUNK * n))
                .for_each(fill);
        } else {
            candidates
                .chunks(CHUNK)
                .zip(t.weights.chunks_mut(CHUNK * n))
                .for_each(fill);
        }
        // Which frames each sample reads, then compact slots in frame order.
        t.slot.clear();
        t.slot.resize(n * nf, u32::MAX);
        for w in t.weights.chunks_exact(n) {
            for (k, &(f0, f1, _)) in w.iter().enumerate() {
                t.slot[k * nf + f0 as usize] = 0;
                t.slot[k * nf + f1 as usize] = 0;
            }
        }
        let rs = self.variants * self.mp;
        t.rows.clear();
        t.base.clear();
        let mut total = 0usize;
        for k in 0..n {
            t.base.push(total * rs);
            for f in 0..nf {
                if t.slot[k * nf + f] == 0 {
                    t.slot[k * nf + f] = (t.rows.len() - total_rows_before(&t.base, rs)) as u32;
                    t.rows.push(f as u32);
                }
            }
            total = t.rows.len();
        }
        t.table.resize(total * rs, 0.0);
        // Units of work: (sample, first compact row, rows), each with its own table slice.
        let mut units: Vec<(usize, usize, &mut [f32])> = Vec::new();
        let mut rest: &mut [f32] = &mut t.table;
        for k in 0..n {
            let len = if k + 1 < n { t.base[k + 1] / rs } else { total } - t.base[k] / rs;
            let mut r0 = 0;
            while r0 < len {
                let r = FRAME_CHUNK.min(len - r0);
                let (head, tail) = std::mem::take(&mut rest).split_at_mut(r * rs);
                units.push((k, t.base[k] / rs + r0, head));
                rest = tail;
                r0 += r;
            }
        }
        let (ca, cq, m, nm) = (
            self.layout.fixed.len(),
            2 * self.layout.pairs.len(),
            self.mp,
            n * self.mp,
        );
        let wa = MatRef::from_row_major_slice(&self.wa, ca, nm);
        let wq = MatRef::from_row_major_slice(&self.wq, cq, 2 * nm);
        let (lin, rows) = (&t.lin, &t.rows);
        let job = |(k, r0, out): (usize, usize, &mut [f32])| {
            let nr = out.len() / rs;
            let frames_of = &rows[r0..r0 + nr];
            let mut ga = Vec::with_capacity(nr * ca);
            for &f in frames_of {
                ga.extend_from_slice(&lin.a[f as usize * ca..(f as usize + 1) * ca]);
            }
            let p = MatMut::from_row_major_slice_mut(out, nr, rs);
            let (pa, pq) = p.split_at_col_mut(m);
            let a = MatRef::from_row_major_slice(&ga, nr, ca);
            matmul(
                pa,
                Accum::Replace,
                a,
                wa.subcols(k * m, m),
                1.0f32,
                Par::Seq,
            );
            if cq > 0 {
                let mut gq = Vec::with_capacity(nr * cq);
                for &f in frames_of {
                    gq.extend_from_slice(&lin.q[f as usize * cq..(f as usize + 1) * cq]);
                }
                let q = MatRef::from_row_major_slice(&gq, nr, cq);
                matmul(
                    pq,
                    Accum::Replace,
                    q,
                    wq.subcols(2 * k * m, 2 * m),
                    1.0f32,
                    Par::Seq,
                );
            }
        };
        if par {
            units.into_par_iter().for_each(job);
        } else {
            units.into_iter().for_each(job);
        }
        Ok(())
    }

    /// Rows of candidates `range` of a prepared take, written column-major into `out`
    /// (class j, candidate `range.start + i` at `out[j * stride + i]`). Single-threaded.
    #[allow(clippy::too_many_arguments)]
    pub fn rows_from_tables(
        &self,
        model: &Model,
        frames: &PartFrames,
        t: &TakeTables,
        range: std::ops::Range<usize>,
        out: &mut [f32],
        stride: usize,
        scratch: &mut CandidateScratch,
    ) -> Result<(), IndexError> {
        let nc = range.len();
        let cols = model.classes.len();
        if stride < nc || out.len() < cols.saturating_sub(1) * stride + nc {
            return Err(IndexError::Config("output buffer too small"));
        }
        if range.end > t.starts.len() || t.n_frames != frames.n_frames() {
            return Err(IndexError::Config(
                "tables do not match the take or candidates",
            ));
        }
        for sub in range.clone().step_by(CHUNK) {
            let r = sub..range.end.min(sub + CHUNK);
            self.chunk(
                model,
                frames,
                t,
                r,
                &mut out[sub - range.start..],
                stride,
                scratch,
            )?;
        }
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn chunk(
        &self,
        model: &Model,
        frames: &PartFrames,
        t: &TakeTables,
        range: std::ops::Range<usize>,
        out: &mut [f32],
        stride: usize,
        s: &mut CandidateScratch,
    ) -> Result<(), IndexError> {
        let (n, m, mp, nc) = (self.n, self.m, self.mp, range.len());
        let rs = self.variants * mp;
        let nf = t.n_frames;
        let lin = &t.lin;
        s.y.resize(nc * mp, 0.0);
        s.inv.resize(nc, 1.0);
        let n_ff = self.layout.first_frame_blocks.len() as f64;
        for (ci, cand) in range.enumerate() {
            let weights = &t.weights[cand * n..(cand + 1) * n];
            s.list.clear();
            let ff = self
                .layout
                .turned
                .then(|| frames.first_frame(t.starts[cand] as usize, lin.origin));
            let mut n2 = 0.0f64;
            let mut sxz = [0.0f64; 2];
            for (k, &(f0, f1, a)) in weights.iter().enumerate() {
                let (f0, f1) = (f0 as usize, f1 as usize);
                let a64 = a as f64;
                let b64 = 1.0 - a64;
                if a == 0.0 {
                    n2 += lin.norm2[f0];
                } else {
                    n2 += b64 * b64 * lin.norm2[f0]
                        + 2.0 * a64 * b64 * lin.dot_next[f0]
                        + a64 * a64 * lin.norm2[f1];
                }
                for (f, wt, w64) in [(f0, 1.0 - a, b64), (f1, a, a64)] {
                    if wt == 0.0 {
                        continue;
                    }
                    let o = t.base[k] + t.slot[k * nf + f] as usize * rs;
                    s.list.push((wt, o));
                    if let Some(ft) = ff {
                        s.list.push((wt * ft.c as f32, o + mp));
                        s.list.push((wt * ft.s as f32, o + 2 * mp));
                        sxz[0] += w64 * lin.sum_xz[f][0];
                        sxz[1] += w64 * lin.sum_xz[f][1];
                    }
                }
            }
            let y = &mut s.y[ci * mp..(ci + 1) * mp];
            accumulate(&t.table, &s.list, y);
            if let Some(ft) = ff {
                let [wx, wz] = ft.w;
                // -R w projected: -(c wx - s wz) Gx - (s wx + c wz) Gz.
                let ax = -(ft.c * wx - ft.s * wz) as f32;
                let az = -(ft.s * wx + ft.c * wz) as f32;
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
        if let Some(map) = &model.kernel {
            // y = x.l per landmark; the map takes 1 / |x| where inv holds 1 / |x|^2
            // (0 for a zero or non-finite candidate: its mapped row is zero).
            s.k.resize(nc * m, 0.0);
            for ci in 0..nc {
                s.k[ci * m..(ci + 1) * m].copy_from_slice(&s.y[ci * mp..ci * mp + m]);
                s.inv[ci] = s.inv[ci].sqrt();
            }
            s.phi.resize(nc * map.r, 0.0);
            map.phi_from_dots(&mut s.k, &s.inv[..nc], &mut s.phi);
            return super::dictionary::space_similarities(model, &s.phi, out, stride, &mut s.dict);
        }
        if self.factored {
            let f = model
                .factored
                .as_ref()
                .expect("factored plan needs a factored model");
            let td = model.total_d;
            s.z.resize(nc * td, 0.0);
            let y = MatRef::from_row_major_slice_with_stride(&s.y[..nc * mp], nc, m, mp);
            let cm = MatRef::from_column_major_slice(&f.c, f.r, td);
            let z = MatMut::from_column_major_slice_mut(&mut s.z[..nc * td], nc, td);
            matmul(z, Accum::Replace, y, cm, 1.0f32, Par::Seq);
            super::dictionary::class_energies(model, &s.z[..nc * td], nc, &s.inv, out, stride);
        } else {
            for ci in 0..nc {
                let y = &s.y[ci * mp..(ci + 1) * mp];
                let inv = s.inv[ci];
                for (j, cl) in model.classes.iter().enumerate() {
                    let a = cl.offset as usize;
                    let seg = &y[a..a + cl.d as usize];
                    let sum: f32 = seg.iter().map(|v| v * v).sum();
                    out[j * stride + ci] = sum * inv;
                }
            }
        }
        Ok(())
    }
}

fn total_rows_before(base: &[usize], rs: usize) -> usize {
    base.last().map_or(0, |b| b / rs)
}

/// A prepared take: see [`CandidatePlan::prepare`]. Reusable across takes.
#[derive(Debug, Clone, Default)]
pub struct TakeTables {
    lin: LinearFrames,
    n_frames: usize,
    starts: Vec<u32>,
    /// Per candidate and sample: (f0, f1, a); `f1 == f0` when `a == 0`.
    weights: Vec<(u32, u32, f32)>,
    /// `slot[k * n_frames + f]`: row of frame f in sample k's table (u32::MAX: unused).
    slot: Vec<u32>,
    /// Frames of every sample's table rows, sample after sample.
    rows: Vec<u32>,
    /// Offset of sample k's table in `table`.
    base: Vec<usize>,
    /// Rows of `V m` floats: fixed part, cos part, sin part.
    table: Vec<f32>,
}

impl TakeTables {
    /// Empty tables.
    pub fn new() -> Self {
        Self::default()
    }
    /// Floats held by the projection tables (for reports).
    pub fn table_len(&self) -> usize {
        self.table.len()
    }
}

/// Caller-owned scratch for [`candidate_rows`] and [`CandidatePlan::rows_from_tables`].
#[derive(Debug, Clone, Default)]
pub struct CandidateScratch {
    tables: TakeTables,
    list: Vec<(f32, usize)>,
    y: Vec<f32>,
    z: Vec<f32>,
    inv: Vec<f32>,
    /// Kernel values and mapped rows (`Config::kernel`), and the scratch of the
    /// mapped rows' scoring.
    k: Vec<f32>,
    phi: Vec<f32>,
    dict: super::dictionary::Scratch,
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
/// call (for many takes build one plan and use [`plan_rows`], or call
/// [`candidate_columns`]).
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
    let nc = candidates.len();
    if out.len() != model.classes.len() * nc {
        return Err(IndexError::Config(
            "output buffer must be classes x candidates",
        ));
    }
    let mut t = std::mem::take(&mut scratch.tables);
    let r = plan
        .prepare(frames, candidates, false, &mut t)
        .and_then(|()| plan.rows_from_tables(model, frames, &t, 0..nc, out, nc, scratch));
    scratch.tables = t;
    r
}

/// The simple parallel call: rows of every take's candidates, concatenated in take order,
/// as dictionary columns (`columns[j][i]`, ready for [`super::Dictionary::from_columns`]).
/// Parallel over takes, sample tables and candidate chunks.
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
    let total: usize = takes.iter().map(|t| t.1.len()).sum();
    let mut columns: Vec<Vec<f32>> = (0..cols).map(|_| vec![0.0; total]).collect();
    // Column-major blocks per take, then one copy into the columns.
    let per_take: Vec<Result<Vec<f32>, IndexError>> = takes
        .par_iter()
        .map(|&(frames, cands)| {
            let mut t = TakeTables::new();
            plan.prepare(frames, cands, true, &mut t)?;
            let nc = cands.len();
            let mut buf = vec![0.0f32; cols * nc];
            let mut chunks: Vec<(usize, Vec<f32>)> = (0..nc)
                .step_by(CHUNK)
                .collect::<Vec<_>>()
                .into_par_iter()
                .map_init(CandidateScratch::new, |s, c0| {
                    let len = CHUNK.min(nc - c0);
                    let mut o = vec![0.0f32; cols * len];
                    plan.rows_from_tables(model, frames, &t, c0..c0 + len, &mut o, len, s)
                        .map(|()| (c0, o))
                })
                .collect::<Result<_, _>>()?;
            for (c0, o) in chunks.drain(..) {
                let len = o.len() / cols.max(1);
                for j in 0..cols {
                    buf[j * nc + c0..j * nc + c0 + len].copy_from_slice(&o[j * len..(j + 1) * len]);
                }
            }
            Ok(buf)
        })
        .collect();
    let mut at = 0;
    for (t, &(_, cands)) in per_take.into_iter().zip(takes) {
        let buf = t?;
        let nc = cands.len();
        for (j, c) in columns.iter_mut().enumerate() {
            c[at..at + nc].copy_from_slice(&buf[j * nc..(j + 1) * nc]);
        }
        at += nc;
    }
    Ok(columns)
}
