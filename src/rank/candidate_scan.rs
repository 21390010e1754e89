//! The candidates' ranking in one pass over their rows.
//!
//! Why: at a million candidates, scoring each fused part into a vector of every
//! row, gathering the other parts' rows, taking each row's logarithm, adding,
//! standardising and selecting took about 70 ms, of which the column scan was
//! 7 %. Here a block of rows is scored by every fused part into small buffers,
//! fused and offered to a bounded heap, and its scores are added to the
//! source's moments, so memory traffic is the columns read once and nothing
//! allocated grows with the number of rows.
//!
//! A block whose rows are consecutive in every part (stored candidates' blocks
//! are) goes through `linalg::simd::fused_block`, which does all of that in
//! registers a few rows at a time; any other block through the buffers. The
//! chunks of the parallel pass share the best k-th kept score ([`SharedBound`]),
//! so a chunk turns away rows another chunk has already beaten k times.
//!
//! The arithmetic per row is the one `linalg::simd::fuse_block` defines (parts
//! summed in listed order from 0, then the duration prior subtracted), so the
//! scores are those of scoring every row into vectors first.

use super::block_skip::{
    PassPlan, Piece, RUN, SAMPLE_ROWS, SEED_MAX_K, first_sample_group, in_sample, plan_block,
    split_at_sample,
};
use super::ranker::{ordered_score, rank_key};
use super::rows::{RowIndex, RowInfo};
use crate::index::block_bounds::{BOUND_ROWS, ScanBound};
use crate::index::duration::{DurationPrior, ln_seconds};
use crate::index::query::{Hit, RowScorer};
use crate::linalg::simd::{
    BlockPart, BlockSink, FusedBlock, PenaltyPrior, fuse_block, fused_block, max_ordered, moments8,
};
use rayon::prelude::*;
use std::ops::Range;
use std::sync::atomic::{AtomicU32, Ordering};

/// Rows per block: one buffer of this many f32 per fused part stays in cache.
pub(super) const BLOCK: usize = 2048;

/// Rows screened together by [`Top::offer_block`] once its heap is full.
const SCREEN: usize = 32;

/// Row numbers per chunk of the parallel pass (fixed, so results do not
/// depend on the threads).
const CHUNK: usize = 1 << 16;

/// Independent f64 accumulators of [`Moments`]: row `r` adds to lane `r % LANES`.
const LANES: usize = 8;

/// One part's share of a candidate's score.
#[derive(Debug, Clone)]
pub(super) struct FusedPart<'a> {
    /// Its weight in the sum.
    pub weight: f32,
    /// The part's query bound to its dictionary.
    pub scorer: RowScorer<'a>,
    /// This part's row of each ranked row (`u32::MAX`: not indexed there, the
    /// part adds 0); `None`: the ranked rows themselves.
    pub map: Option<&'a [u32]>,
    /// `ranker::consecutive_runs` of `map`, when known.
    pub runs: Option<&'a [u32]>,
    /// Upper bounds of the part's score per block of its dictionary's rows.
    pub bound: Option<ScanBound<'a>>,
}

/// How candidates are scored: the fused parts (or the first part alone) minus
/// the duration prior.
#[derive(Debug, Clone)]
pub(super) struct CandidateScorer<'a> {
    /// Parts, the primary first.
    pub parts: Vec<FusedPart<'a>>,
    /// `false`: the first part's score alone (no sum, no prior).
    pub fused: bool,
    /// `(strength, prior)`: the score loses `strength x penalty`.
    pub prior: Option<(f32, DurationPrior)>,
    /// The ranked rows (durations, when `ln_seconds` is not given).
    pub rows: &'a [RowInfo],
    /// Each row's [`ln_seconds`], precomputed.
    pub ln_seconds: Option<&'a [f32]>,
    /// The rows' precomputed index (their takes as runs), when there is one.
    pub index: Option<&'a RowIndex>,
}

/// Sum and sum of squares of scores in f64, in [`LANES`] accumulators by row
/// number, each adding its rows in ascending order and combined in lane
/// order: the same rows give the same moments however they are split into
/// ranges and blocks.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Moments {
    sum: [f64; LANES],
    sq: [f64; LANES],
    n: usize,
}

impl Moments {
    /// Adds the scores of rows `first..first + scores.len()`.
    #[inline]
    pub(super) fn add(&mut self, first: usize, scores: &[f32]) {
        moments8(first, scores, &mut self.sum, &mut self.sq);
        self.n += scores.len();
    }

    /// Scores `block` in one fused pass, adding its scores and offering its rows
    /// to `top` (the same as scoring it into a buffer, [`Moments::add`] and
    /// [`Top::offer_block`]).
    fn add_fused(&mut self, block: &FusedBlock<'_, '_, '_>, top: &mut Top) {
        fused_block(block, &mut self.sum, &mut self.sq, top);
        self.n += block.len;
    }

    /// [`Moments::add_fused`] of `block`'s rows except its pieces (`pieces`:
    /// [`plan_block`] of this block) whose bound cannot enter `top`: those are
    /// rejected with their bound. `sampled`: only the sample pieces add to the
    /// moments, and they are never skipped. Returns the rows scored.
    fn add_fused_skipping<'p, 's, 'a>(
        &mut self,
        block: &FusedBlock<'p, 's, 'a>,
        pieces: &[Piece],
        sampled: bool,
        apart: bool,
        sub_parts: &mut Vec<BlockPart<'s, 'a>>,
        top: &mut Top,
    ) -> usize {
        let mut unsampled = Moments::default();
        let mut scored = 0;
        // The rows scored next (all sample pieces or none, when `sampled`).
        let mut run = 0..0;
        let mut run_sample = true;
        let mut flush = |run: &mut Range<usize>, sample: bool, top: &mut Top| {
            if run.start < run.end {
                let m = if sample || !sampled {
                    &mut *self
                } else {
                    &mut unsampled
                };
                m.add_fused(&block.rows(run.start, run.end, sub_parts), top);
                scored += run.end - run.start;
            }
            *run = run.end..run.end;
        };
        for piece in pieces {
            let a = piece.start as usize - block.first;
            let b = piece.end as usize - block.first;
            if piece.sample && apart {
                // Scored and offered by the sample's own pass.
                flush(&mut run, run_sample, top);
                run = b..b;
                continue;
            }
            let keep = piece.sample && sampled;
            if !keep && top.floor().is_some_and(|f| ordered_score(piece.ub) < f) {
                // Below the suppression floor: not needed, and not a rejection.
                flush(&mut run, run_sample, top);
                top.prune(ordered_score(piece.ub));
                run = b..b;
                continue;
            }
            if !keep
                && top
                    .bound()
                    .is_some_and(|bound| ordered_score(piece.ub) <= bound)
            {
                flush(&mut run, run_sample, top);
                top.reject(ordered_score(piece.ub));
                run = b..b;
                continue;
            }
            if run.start < run.end && (keep != run_sample || (run.end - run.start) >= RUN) {
                flush(&mut run, run_sample, top);
            }
            if run.start >= run.end {
                run = a..a;
                run_sample = keep;
            }
            run.end = b;
        }
        flush(&mut run, run_sample, top);
        scored
    }

    /// [`Moments::add`] of the rows among `first..first + scores.len()` in
    /// the sample of `stride` ([`super::block_skip::moment_stride`]).
    fn add_sample(&mut self, first: usize, scores: &[f32], stride: usize) {
        let mut a = 0;
        while a < scores.len() {
            let r = first + a;
            let b = ((r / SAMPLE_ROWS + 1) * SAMPLE_ROWS - first).min(scores.len());
            if in_sample(r, stride) {
                self.add(r, &scores[a..b]);
            }
            a = b;
        }
    }

    /// Adds `other`'s lanes to these (chunks combined in row order).
    fn merge(&mut self, other: &Moments) {
        for l in 0..LANES {
            self.sum[l] += other.sum[l];
            self.sq[l] += other.sq[l];
        }
        self.n += other.n;
    }

    /// Scores added.
    pub(super) fn count(&self) -> usize {
        self.n
    }

    /// Mean and population standard deviation (at least 1e-6), as the
    /// per-source standardisation uses them.
    pub(super) fn mean_sd(&self) -> (f64, f64) {
        let sum: f64 = self.sum.iter().sum();
        let sq: f64 = self.sq.iter().sum();
        let n = self.n.max(1) as f64;
        let mean = sum / n;
        let sd = (sq / n - mean * mean).max(0.0).sqrt().max(1e-6);
        (mean, sd)
    }
}

/// What one pass found.
#[derive(Debug, Clone)]
pub(super) struct Pass {
    /// The best rows by score, at most the number asked for, in rank order.
    pub top: Vec<Hit>,
    /// The best score of the rows not in `top`, or an upper bound of it when
    /// blocks were skipped (`None`: every row is there).
    pub best_rejected: Option<f32>,
    /// Moments of the scores of the rows in the pass's moments sample (every
    /// scored row when no sample was asked for).
    pub moments: Moments,
    /// Rows scored (the others' blocks were turned away by their bounds).
    pub scored: usize,
    /// With a suppression floor ([`Diverse`]): an upper bound of the scores of
    /// the rows left out below it (`None`: none was). Those rows are not in
    /// `top` and not counted in `best_rejected`.
    pub pruned: Option<f32>,
}

/// What a ranking that suppresses near-copies needs of the pass: its first
/// `n` survivors ([`crate::segment::suppress_overlaps`] keeps a candidate
/// unless a better one of the same take overlaps it).
///
/// Why a floor: the best candidate of a take always survives, so once `n`
/// different takes each have a row scoring at least `f`, the `n`-th survivor
/// scores at least `f` too, and a row below `f` can neither be among the
/// first `n` nor suppress one of them (only better rows suppress). Blocks
/// whose bound is below the floor are left out. The floor is the `n`-th best
/// of the takes' best scores seen so far, shared by the pass's chunks; the
/// caller keeps the survivors only when the last ranks strictly above
/// [`Pass::pruned`] (the standardisation could tie them), asks for more rows
/// when a full list lies wholly above it, and else passes again without a
/// floor. Without it the pass had to find the `20 x top` best rows that
/// suppression looks through.
#[derive(Debug, Clone, Copy)]
pub(super) struct Diverse<'s> {
    /// Survivors the caller keeps.
    pub n: usize,
    /// The floor as an [`ordered_score`] (0: none yet).
    pub floor: &'s AtomicU32,
}

/// Why a pass could not score a row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct BadMap;

impl<'a> CandidateScorer<'a> {
    /// Scores every row of `ranges` (ascending, disjoint, within the rows) and
    /// keeps the `k` best. Errors when a part's row map points past its
    /// dictionary.
    ///
    /// The rows are cut into fixed chunks of [`CHUNK`] row numbers, scored in
    /// parallel, each with its own heap and moments, and merged in chunk
    /// order: the result does not depend on the number of threads.
    ///
    /// `moments`: `None` when no moment is needed; `Some(stride)`: the moments
    /// of the rows in every `stride`-th group of [`SAMPLE_ROWS`] ranked rows
    /// ([`super::block_skip::moment_stride`]; 1: every row). A block of
    /// [`BOUND_ROWS`] rows (or its part outside that sample) whose score bound (every read
    /// part's [`FusedPart::bound`]) cannot enter the top goes unscored. The top
    /// k are the same either way; the best rejected score is then an upper
    /// bound of the rest's (a skipped block counts with its bound).
    pub(super) fn pass(
        &self,
        ranges: &[Range<u32>],
        k: usize,
        moments: Option<usize>,
        survivors: Option<usize>,
    ) -> Result<Pass, BadMap> {
        let mut chunks: Vec<Vec<Range<u32>>> = Vec::new();
        let mut last_chunk = usize::MAX;
        for r in ranges {
            let mut a = r.start;
            while a < r.end {
                let c = a as usize / CHUNK;
                let b = (((c + 1) * CHUNK) as u64).min(r.end as u64) as u32;
                if c != last_chunk {
                    chunks.push(Vec::new());
                    last_chunk = c;
                }
                if let Some(list) = chunks.last_mut() {
                    list.push(a..b);
                }
                a = b;
            }
        }
        let shared = SharedBound::default();
        let floor = AtomicU32::new(0);
        let diverse = survivors.map(|n| Diverse { n, floor: &floor });
        // Every row's moments: no block may go unscored.
        let bounds = if moments == Some(1) {
            None
        } else {
            self.skip_bounds()
        };
        let stride = moments.unwrap_or(0);
        let plan = PassPlan {
            bounds: bounds.as_deref(),
            stride,
            // Blocks may be skipped, so the sample would be scattered calls
            // of SAMPLE_ROWS rows among skipped blocks: score it apart.
            sample_apart: bounds.is_some() && stride > 1,
        };
        let chunk_pass = || -> Vec<Result<(Top, Moments, usize), BadMap>> {
            if chunks.len() > 1 {
                chunks
                    .par_iter()
                    .map(|c| self.pass_chunk(c, k, &shared, diverse, &plan))
                    .collect()
            } else {
                chunks
                    .iter()
                    .map(|c| self.pass_chunk(c, k, &shared, diverse, &plan))
                    .collect()
            }
        };
        let (sample, parts) = if plan.sample_apart {
            let (sample, parts) =
                rayon::join(|| self.sample_pass(&chunks, k, stride, diverse), chunk_pass);
            (Some(sample?), parts)
        } else {
            (None, chunk_pass())
        };
        let mut moments = Moments::default();
        let mut tops = Vec::with_capacity(parts.len() + 1);
        let mut scored = 0;
        for p in parts {
            let (top, m, n) = p?;
            moments.merge(&m);
            scored += n;
            tops.push(top);
        }
        if let Some((top, m, n)) = sample {
            moments = m;
            scored += n;
            tops.push(top);
        }
        Ok(Top::merge(tops, k).finish(moments, scored))
    }

    /// The moments' sample of `chunks` (every `stride`-th group of
    /// [`SAMPLE_ROWS`] ranked rows, within the ranges), scored and offered to a
    /// top of its own: each chunk's moments from zero, merged in chunk order,
    /// with its rows in ascending order, as [`CandidateScorer::pass_chunk`]
    /// adds them when the sample is not apart (the same bits).
    ///
    /// Why apart: inside the pass, each sampled group split its piece in
    /// three (a division per group to find them, a quarter of the pass's own
    /// time in `perf`), and the sample's rows had to be scored there even in a
    /// piece the bounds would skip. Apart, the pieces are cut without a
    /// division, and the sample's top (every chunk's rows) gives the
    /// suppression floor ([`Diverse`]) its first takes before the pass starts.
    fn sample_pass<'s>(
        &'s self,
        chunks: &[Vec<Range<u32>>],
        k: usize,
        stride: usize,
        diverse: Option<Diverse<'s>>,
    ) -> Result<(Top<'s>, Moments, usize), BadMap> {
        let mut top = Top::diverse(k, diverse, self);
        let mut total = Moments::default();
        let mut scored = 0;
        let prior = self.penalty_prior();
        let mut parts = Vec::with_capacity(self.parts.len());
        let mut bufs = vec![vec![0.0f32; SAMPLE_ROWS]; self.parts.len()];
        let mut fused = [0.0f32; SAMPLE_ROWS];
        let mut ln_buf = Vec::new();
        for chunk in chunks {
            let mut m = Moments::default();
            for range in chunk {
                let (start, end) = (range.start as usize, range.end as usize);
                let mut g = first_sample_group(start, stride);
                loop {
                    let a = (g * SAMPLE_ROWS).max(start);
                    if a >= end {
                        break;
                    }
                    let b = ((g + 1) * SAMPLE_ROWS).min(end);
                    let len = b - a;
                    scored += len;
                    g += stride;
                    let ln = self.ln_of(a, b, &mut ln_buf);
                    if self.read_parts(a, len, &mut parts)? {
                        let block = FusedBlock {
                            parts: &parts,
                            fused: self.fused,
                            prior,
                            ln,
                            first: a,
                            len,
                        };
                        m.add_fused(&block, &mut top);
                        continue;
                    }
                    let out = &mut fused[..len];
                    self.score_buffered(a, &mut bufs, prior, ln, out)?;
                    m.add(a, out);
                    top.offer_block(a, out);
                }
            }
            total.merge(&m);
        }
        Ok((top, total, scored))
    }

    /// Each read part's block bounds, when every read part has them and their
    /// weighted sum bounds the score (weights and the prior's strength not
    /// negative: the prior only lowers a score).
    fn skip_bounds(&self) -> Option<Vec<&ScanBound<'a>>> {
        let parts = &self.parts[..self.n_read()];
        if self.fused
            && (parts.iter().any(|p| p.weight.is_nan() || p.weight < 0.0)
                || self.prior.is_some_and(|(s, _)| s.is_nan() || s < 0.0))
        {
            return None;
        }
        parts.iter().map(|p| p.bound.as_ref()).collect()
    }

    /// Parts whose scores a row reads: every fused part, else the first.
    fn n_read(&self) -> usize {
        if self.fused { self.parts.len() } else { 1 }
    }

    /// The read parts of ranked rows `s..s + len` into `out` when the rows are
    /// consecutive in every read part and each has a column scan (`false`: not).
    fn read_parts<'s>(
        &'s self,
        s: usize,
        len: usize,
        out: &mut Vec<BlockPart<'s, 's>>,
    ) -> Result<bool, BadMap> {
        out.clear();
        for part in &self.parts[..self.n_read()] {
            match (part.scorer.column_scan(), part.first_row(s, len)?) {
                (Some(scan), Some(first)) => out.push(BlockPart {
                    weight: part.weight,
                    scan,
                    first,
                }),
                _ => return Ok(false),
            }
        }
        Ok(true)
    }

    /// Each row's ln seconds of ranked rows `s..e` when the prior needs them.
    fn ln_of<'b>(&'b self, s: usize, e: usize, buf: &'b mut Vec<f32>) -> &'b [f32] {
        match (self.prior, self.ln_seconds) {
            (Some(_), Some(ln)) if self.fused => &ln[s..e],
            (Some(_), None) if self.fused => {
                buf.clear();
                buf.extend(self.rows[s..e].iter().map(|r| ln_seconds(r.seconds) as f32));
                buf
            }
            _ => &[],
        }
    }

    /// The pieces of every block of `ranges` that the fused kernel scores, in
    /// the pass's order.
    fn plan(&self, ranges: &[Range<u32>], pp: &PassPlan<'_, '_>) -> Result<Vec<Piece>, BadMap> {
        let mut plan = Vec::new();
        let mut parts = Vec::with_capacity(self.parts.len());
        let mut scratch = Vec::new();
        for range in ranges {
            let mut s = range.start as usize;
            let end = range.end as usize;
            while s < end {
                let e = (s + BLOCK).min(end);
                if self.read_parts(s, e - s, &mut parts)? {
                    plan_block(&parts, self.fused, s, e - s, pp, &mut scratch, &mut plan);
                }
                s = e;
            }
        }
        Ok(plan)
    }

    /// Scores the pieces of `plan` with the best bounds (enough rows for `k`)
    /// and raises `shared` to their k-th best score: those rows are scored
    /// again in order by their chunk, so any row below them is beaten k times.
    /// The rest of the pass then skips from its first block on.
    fn seed<'s>(
        &'s self,
        plan: &[Piece],
        k: usize,
        shared: &SharedBound,
        diverse: Option<Diverse<'s>>,
    ) -> Result<(), BadMap> {
        // A bound already shared (a chunk scored before this one) is the k-th
        // of every row scored so far, which a seed of this chunk's best
        // pieces seldom beats: with one thread every chunk after the first
        // had seeded for nothing.
        if k == 0 || k > SEED_MAX_K || plan.is_empty() || shared.is_set() {
            return Ok(());
        }
        let want = (2 * k).div_ceil(BOUND_ROWS).max(4).min(plan.len());
        let mut order: Vec<usize> = (0..plan.len()).collect();
        let by_bound = |a: &usize, b: &usize| plan[*b].ub.total_cmp(&plan[*a].ub);
        let chosen = match diverse {
            None => {
                order.select_nth_unstable_by(want - 1, by_bound);
                order.truncate(want);
                order
            }
            // The suppression floor needs `n` takes: the best piece of each of
            // the takes with the best bounds, twice as many as it needs.
            Some(d) => {
                let takes = want.max(2 * d.n);
                let pool = (4 * takes).min(plan.len());
                order.select_nth_unstable_by(pool - 1, by_bound);
                order.truncate(pool);
                order.sort_unstable_by(by_bound);
                let mut seen = std::collections::HashSet::new();
                order.retain(|&i| {
                    self.rows
                        .get(plan[i].start as usize)
                        .is_some_and(|r| seen.insert(r.take))
                });
                order.truncate(takes);
                order
            }
        };
        let mut top = Top::diverse(k, diverse, self);
        let (mut sum, mut sq) = ([0.0f64; LANES], [0.0f64; LANES]);
        let mut parts = Vec::with_capacity(self.parts.len());
        let mut ln_buf = Vec::new();
        let prior = self.penalty_prior();
        for &i in &chosen {
            let (s, e) = (plan[i].start as usize, plan[i].end as usize);
            if !self.read_parts(s, e - s, &mut parts)? {
                continue;
            }
            let block = FusedBlock {
                parts: &parts,
                fused: self.fused,
                prior,
                ln: self.ln_of(s, e, &mut ln_buf),
                first: s,
                len: e - s,
            };
            fused_block(&block, &mut sum, &mut sq, &mut top);
        }
        if let Some(o) = top.kth_ordered() {
            shared.0.fetch_max(o, Ordering::Relaxed);
        }
        Ok(())
    }

    /// The scores of ranked rows `s..s + out.len()` through a buffer per part
    /// (`bufs`, one per part, each at least that long), for rows that are not
    /// consecutive in every part: each part scored, then fused with the prior
    /// (the first part's alone when not `fused`).
    fn score_buffered(
        &self,
        s: usize,
        bufs: &mut [Vec<f32>],
        prior: Option<PenaltyPrior>,
        ln: &[f32],
        out: &mut [f32],
    ) -> Result<(), BadMap> {
        let len = out.len();
        for (part, buf) in self.parts.iter().zip(bufs.iter_mut()) {
            part.score_block(s, &mut buf[..len])?;
        }
        if self.fused {
            let weighted: Vec<(f32, &[f32])> = self
                .parts
                .iter()
                .zip(bufs.iter())
                .map(|(p, b)| (p.weight, &b[..len]))
                .collect();
            fuse_block(&weighted, prior, ln, out);
        } else {
            out.copy_from_slice(&bufs[0][..len]);
        }
        Ok(())
    }

    /// The duration prior as the kernels take it.
    fn penalty_prior(&self) -> Option<PenaltyPrior> {
        self.prior.map(|(strength, p)| PenaltyPrior {
            strength,
            mean: p.mean,
            sd: p.sd,
        })
    }

    /// One chunk's rows.
    fn pass_chunk<'s>(
        &'s self,
        ranges: &[Range<u32>],
        k: usize,
        shared: &'s SharedBound,
        diverse: Option<Diverse<'s>>,
        pp: &PassPlan<'_, '_>,
    ) -> Result<(Top<'s>, Moments, usize), BadMap> {
        // Pieces when a block may be skipped or only a sample adds to the moments.
        let plan = if pp.bounds.is_some() || pp.stride > 1 {
            Some(self.plan(ranges, pp)?)
        } else {
            None
        };
        if let (Some(plan), Some(_)) = (&plan, pp.bounds) {
            self.seed(plan, k, shared, diverse)?;
        }
        let mut scored = 0;
        let mut next_piece = 0;
        let mut bufs = vec![vec![0.0f32; BLOCK]; self.parts.len()];
        let mut fused = vec![0.0f32; BLOCK];
        let mut ln_buf = Vec::new();
        let mut block_parts: Vec<BlockPart<'_, '_>> = Vec::with_capacity(self.parts.len());
        let mut sub_parts: Vec<BlockPart<'_, '_>> = Vec::with_capacity(self.parts.len());
        let mut top = Top::diverse(k, diverse, self);
        top.shared = Some(shared);
        let mut moments = Moments::default();
        let prior = self.penalty_prior();
        for range in ranges {
            let mut s = range.start as usize;
            let end = range.end as usize;
            while s < end {
                let e = (s + BLOCK).min(end);
                let len = e - s;
                let ln = self.ln_of(s, e, &mut ln_buf);
                // The usual block: every part's rows consecutive and scored by one
                // column scan, so the fused kernel reads each column once.
                if self.read_parts(s, len, &mut block_parts)? {
                    let block = FusedBlock {
                        parts: &block_parts,
                        fused: self.fused,
                        prior,
                        ln,
                        first: s,
                        len,
                    };
                    match &plan {
                        Some(plan) => {
                            let n = plan[next_piece..]
                                .iter()
                                .take_while(|p| (p.start as usize) < e)
                                .count();
                            let pieces = &plan[next_piece..next_piece + n];
                            next_piece += n;
                            scored += moments.add_fused_skipping(
                                &block,
                                pieces,
                                pp.stride > 1,
                                pp.sample_apart,
                                &mut sub_parts,
                                &mut top,
                            );
                        }
                        None => {
                            moments.add_fused(&block, &mut top);
                            scored += len;
                        }
                    }
                    s = e;
                    continue;
                }
                let out = &mut fused[..len];
                self.score_buffered(s, &mut bufs, prior, ln, out)?;
                if pp.sample_apart {
                    // The sample's rows were offered by its own pass.
                    let mut next = first_sample_group(s, pp.stride);
                    split_at_sample(s, e, pp.stride, &mut next, |a, b, sample| {
                        if !sample {
                            top.offer_block(a, &out[a - s..b - s]);
                            scored += b - a;
                        }
                    });
                    s = e;
                    continue;
                }
                if pp.stride > 1 {
                    moments.add_sample(s, out, pp.stride);
                } else {
                    moments.add(s, out);
                }
                top.offer_block(s, out);
                scored += len;
                s = e;
            }
        }
        Ok((top, moments, scored))
    }
}

impl FusedPart<'_> {
    /// This part's row of ranked row `first` when ranked rows `first..first + len`
    /// are consecutive rows of its dictionary (`None`: they are not).
    fn first_row(&self, first: usize, len: usize) -> Result<Option<usize>, BadMap> {
        let Some(map) = self.map else {
            return Ok(Some(first));
        };
        let m = map.get(first..first + len).ok_or(BadMap)?;
        let Some(&m0) = m.first() else {
            return Ok(None);
        };
        let consecutive = m0 != u32::MAX
            && m0 as usize + m.len() <= self.scorer.rows()
            && match self.runs.and_then(|r| r.get(first)) {
                Some(&run) => run as usize >= m.len(),
                None => m
                    .iter()
                    .enumerate()
                    .fold(true, |ok, (i, &x)| ok & (x == m0.wrapping_add(i as u32))),
            };
        Ok(consecutive.then_some(m0 as usize))
    }

    /// This part's scores of ranked rows `first..first + out.len()`.
    fn score_block(&self, first: usize, out: &mut [f32]) -> Result<(), BadMap> {
        let Some(map) = self.map else {
            self.scorer.score_into(first, out);
            return Ok(());
        };
        // The usual case: the block's rows are consecutive in this part too
        // (one read of the runs when they are known).
        if let Some(m0) = self.first_row(first, out.len())? {
            self.scorer.score_into(m0, out);
            return Ok(());
        }
        let m = map.get(first..first + out.len()).ok_or(BadMap)?;
        let rows = self.scorer.rows();
        for (o, &x) in out.iter_mut().zip(m) {
            *o = match x {
                u32::MAX => 0.0,
                x if (x as usize) < rows => self.scorer.score_one(x as usize),
                _ => return Err(BadMap),
            };
        }
        Ok(())
    }
}

/// The `k` best hits by [`rank_key`], remembering the best score it turned
/// away: entrants go to a buffer, and when it holds `2k` the `k` best are
/// selected and the rest dropped (linear time overall, where a binary heap
/// paid a pop and a push for each of many early entrants).
struct Top<'s> {
    k: usize,
    /// `(key, score bits)`; once `k` are kept, only better than `worst` enter.
    buf: Vec<(u64, u32)>,
    /// Key of the worst kept hit after the last selection (`u64::MAX`: none yet).
    worst: u64,
    /// [`ordered_score`] of the best score turned away (`None`: none).
    rejected: Option<u32>,
    /// The pass's bound shared by its chunks (the fused blocks read and raise it).
    shared: Option<&'s SharedBound>,
    /// Each take's best entrant, for the suppression floor.
    takes: Option<TakeBests<'s>>,
    /// Entries of `buf` already noted in `takes`.
    noted: usize,
    /// [`ordered_score`] of the best bound of a block left out below the floor.
    pruned: Option<u32>,
}

/// The best score of each take among a top's entrants, raising the
/// suppression floor ([`Diverse`]) to the `n`-th best of them.
struct TakeBests<'s> {
    diverse: Diverse<'s>,
    rows: &'s [RowInfo],
    index: Option<&'s RowIndex>,
    best: std::collections::HashMap<i64, u32, TakeHash>,
    /// The run of rows the last entrant lay in and its take, so that
    /// entrants of one take, which arrive together, look it up once.
    run: (Range<u32>, i64),
    scratch: Vec<u32>,
}

/// A multiplicative hash of a take number (the default SipHash costs about a
/// tenth of a query's time).
#[derive(Debug, Clone, Copy, Default)]
struct TakeHash;

impl std::hash::BuildHasher for TakeHash {
    type Hasher = TakeHasher;
    fn build_hasher(&self) -> TakeHasher {
        TakeHasher(0)
    }
}

/// The hasher of [`TakeHash`].
struct TakeHasher(u64);

impl std::hash::Hasher for TakeHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(5) ^ b as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }
    fn write_i64(&mut self, x: i64) {
        self.0 = (self.0 ^ x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

impl<'s> TakeBests<'s> {
    fn new(diverse: Diverse<'s>, rows: &'s [RowInfo], index: Option<&'s RowIndex>) -> Self {
        TakeBests {
            diverse,
            rows,
            index,
            best: std::collections::HashMap::with_hasher(TakeHash),
            run: (0..0, 0),
            scratch: Vec::new(),
        }
    }

    /// The take of ranked row `row`.
    fn take(&mut self, row: u32) -> Option<i64> {
        if self.run.0.contains(&row) {
            return Some(self.run.1);
        }
        match self.index.filter(|ix| ix.len() == self.rows.len()) {
            Some(ix) => {
                self.run = ix.take_run(row)?;
                Some(self.run.1)
            }
            None => self.rows.get(row as usize).map(|r| r.take),
        }
    }

    /// Ranked row `row` scored `ordered` (an [`ordered_score`]).
    fn note(&mut self, row: u32, ordered: u32) {
        // A score under the floor cannot raise it.
        if ordered < self.diverse.floor.load(Ordering::Relaxed) {
            return;
        }
        let Some(take) = self.take(row) else {
            return;
        };
        let e = self.best.entry(take).or_insert(0);
        *e = (*e).max(ordered);
    }

    /// Raises the floor to the `n`-th best take's best, once `n` takes are seen.
    fn publish(&mut self) {
        let n = self.diverse.n;
        if n == 0 || self.best.len() < n {
            return;
        }
        self.scratch.clear();
        self.scratch.extend(self.best.values().copied());
        let (_, nth, _) = self.scratch.select_nth_unstable_by(n - 1, |a, b| b.cmp(a));
        self.diverse.floor.fetch_max(*nth, Ordering::Relaxed);
    }
}

/// The best k-th kept score any chunk of a pass has reached, as an
/// [`ordered_score`] (0: none yet). A row scoring strictly below it is beaten by
/// that chunk's k kept rows, so no chunk needs to keep it; a tie may still belong
/// (rows of an earlier chunk win ties), so ties are offered. Which rows were kept
/// along the way depends on the threads' timing, the pass's result does not: its
/// top k are the exact k best and its best rejected score the best of the rest.
#[derive(Debug, Default)]
struct SharedBound(AtomicU32);

impl SharedBound {
    /// Whether a chunk has shared a bound yet (0: none, every row enters).
    fn is_set(&self) -> bool {
        self.0.load(Ordering::Relaxed) != 0
    }
}

impl<'s> Top<'s> {
    fn new(k: usize) -> Self {
        Top {
            k,
            buf: Vec::with_capacity((2 * k).min(1 << 20) + 1),
            worst: u64::MAX,
            rejected: None,
            shared: None,
            takes: None,
            noted: 0,
            pruned: None,
        }
    }

    /// A top that notes its entrants' takes for the suppression floor.
    fn diverse(k: usize, diverse: Option<Diverse<'s>>, cs: &'s CandidateScorer<'_>) -> Self {
        let mut t = Top::new(k);
        t.takes = diverse.map(|d| TakeBests::new(d, cs.rows, cs.index));
        t
    }

    /// The suppression floor as an [`ordered_score`], once there is one.
    fn floor(&self) -> Option<u32> {
        let f = self.takes.as_ref()?.diverse.floor.load(Ordering::Relaxed);
        (f != 0).then_some(f)
    }

    /// A block whose bound has [`ordered_score`] `ordered` was left out below the floor.
    fn prune(&mut self, ordered: u32) {
        self.pruned = Some(self.pruned.map_or(ordered, |r| r.max(ordered)));
    }

    /// Notes the entrants since the last call in `takes` and raises the floor.
    fn note_entrants(&mut self) {
        let Some(t) = self.takes.as_mut() else {
            return;
        };
        if self.noted >= self.buf.len() {
            return;
        }
        for &(key, _) in &self.buf[self.noted..] {
            t.note(key as u32, !((key >> 32) as u32));
        }
        self.noted = self.buf.len();
        t.publish();
    }

    fn reject(&mut self, ordered: u32) {
        self.rejected = Some(self.rejected.map_or(ordered, |r| r.max(ordered)));
    }

    /// The [`ordered_score`] of the k-th best row offered, once `k` (> 0) were.
    fn kth_ordered(&mut self) -> Option<u32> {
        self.compact();
        if self.k == 0 || self.buf.len() < self.k {
            return None;
        }
        let worst = self.buf.iter().map(|e| e.0).max()?;
        Some(!((worst >> 32) as u32))
    }

    /// Keeps the `k` best of the buffer.
    fn compact(&mut self) {
        self.note_entrants();
        if self.buf.len() <= self.k {
            return;
        }
        if self.k == 0 {
            let best = self.buf.iter().map(|e| e.0).min();
            self.buf.clear();
            self.noted = 0;
            if let Some(b) = best {
                self.reject(!((b >> 32) as u32));
            }
            return;
        }
        self.buf.select_nth_unstable(self.k - 1);
        let best_out = self.buf[self.k..].iter().map(|e| e.0).min();
        self.buf.truncate(self.k);
        self.noted = self.buf.len();
        if let Some(b) = best_out {
            self.reject(!((b >> 32) as u32));
        }
        self.worst = self.buf.iter().map(|e| e.0).max().unwrap_or(u64::MAX);
        if let (Some(shared), true) = (self.shared, self.worst != u64::MAX) {
            shared
                .0
                .fetch_max(!((self.worst >> 32) as u32), Ordering::Relaxed);
        }
    }

    /// Offers rows `first..first + scores.len()` (after every row offered
    /// before). Once `k` are kept, a row can enter only with a better score
    /// than the worst kept one (a tie loses: its row is higher), so a block is
    /// screened in one vectorised pass and only its entrants are buffered.
    fn offer_block(&mut self, first: usize, scores: &[f32]) {
        let mut i = 0;
        while i < scores.len() && self.worst == u64::MAX {
            let h = Hit {
                row: (first + i) as u32,
                score: scores[i],
            };
            self.buf.push((rank_key(&h), h.score.to_bits()));
            i += 1;
            if self.buf.len() >= self.k.max(1) * 2 {
                self.compact();
                if self.k == 0 {
                    self.worst = 0;
                }
            }
        }
        if i == scores.len() {
            return;
        }
        if self.k == 0 {
            if let Some(b) = scores[i..].iter().map(|&x| ordered_score(x)).max() {
                self.reject(b);
            }
            return;
        }
        let mut thr = !((self.worst >> 32) as u32);
        let rest = &scores[i..];
        // The block's best score (a max over unsigned lanes).
        let best = max_ordered(rest);
        if best <= thr {
            self.reject(best);
            return;
        }
        // Groups of SCREEN rows: one whose best cannot enter is turned away
        // whole (the best rejected score is a max, so one value stands for it).
        for (g, group) in rest.chunks(SCREEN).enumerate() {
            let best = max_ordered(group);
            if best <= thr {
                self.reject(best);
                continue;
            }
            for (j, &x) in group.iter().enumerate() {
                let o = ordered_score(x);
                if o <= thr {
                    self.reject(o);
                    continue;
                }
                let h = Hit {
                    row: (first + i + g * SCREEN + j) as u32,
                    score: x,
                };
                self.buf.push((rank_key(&h), x.to_bits()));
                if self.buf.len() >= 2 * self.k {
                    self.compact();
                    thr = !((self.worst >> 32) as u32);
                }
            }
        }
    }

    /// The `k` best of several chunks' buffers, with the best score any of
    /// them (or this merge) turned away.
    fn merge(tops: Vec<Top<'s>>, k: usize) -> Top<'s> {
        let mut out = Top::new(k);
        for mut t in tops {
            t.note_entrants();
            if let Some(r) = t.rejected {
                out.reject(r);
            }
            if let Some(p) = t.pruned {
                out.prune(p);
            }
            out.buf.extend(t.buf);
        }
        out.compact();
        out
    }

    fn finish(mut self, moments: Moments, scored: usize) -> Pass {
        self.compact();
        self.buf.sort_unstable();
        let hit = |&(key, bits): &(u64, u32)| Hit {
            row: key as u32,
            score: f32::from_bits(bits),
        };
        Pass {
            top: self.buf.iter().map(hit).collect(),
            best_rejected: self.rejected.map(score_of_ordered),
            pruned: self.pruned.map(score_of_ordered),
            scored,
            moments,
        }
    }
}

impl BlockSink for Top<'_> {
    fn bound(&self) -> Option<u32> {
        let own = (self.worst != u64::MAX).then_some(!((self.worst >> 32) as u32));
        // Strictly below the shared bound: at or below one less.
        let shared = self
            .shared
            .map_or(0, |s| s.0.load(Ordering::Relaxed))
            .checked_sub(1);
        match (own, shared) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        }
    }

    fn enter(&mut self, row: u32, score: f32) {
        let h = Hit { row, score };
        self.buf.push((rank_key(&h), score.to_bits()));
        if self.buf.len() >= self.k.max(1) * 2 {
            self.compact();
            if self.k == 0 {
                self.worst = 0;
            }
        }
    }

    fn reject(&mut self, ordered: u32) {
        Top::reject(self, ordered)
    }
}

/// The score whose [`ordered_score`] is `o`.
fn score_of_ordered(o: u32) -> f32 {
    let b = o ^ 0x8000_0000;
    // Inverse of the sign-magnitude flip of `ordered_score`.
    let bits = if b & 0x8000_0000 != 0 {
        b ^ 0x7FFF_FFFF
    } else {
        b
    };
    f32::from_bits(bits)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The block screen keeps exactly the k best of a brute-force sort, and
    /// reports the best score left out, with ties, zeros of both signs,
    /// infinities and NaN among the scores.
    #[test]
    fn block_top_equals_a_sort() {
        let scores = super::super::ranker::awkward_scores(3000, 0x2545_F491_4F6C_DD1D);
        for k in [0usize, 1, 7, 100, 2999, 3000, 5000] {
            let mut top = Top::new(k);
            for (c, block) in scores.chunks(97).enumerate() {
                top.offer_block(c * 97, block);
            }
            let pass = top.finish(Moments::default(), 0);
            let mut all: Vec<Hit> = scores
                .iter()
                .enumerate()
                .map(|(r, &score)| Hit {
                    row: r as u32,
                    score,
                })
                .collect();
            all.sort_by(|a, b| b.score.total_cmp(&a.score).then(a.row.cmp(&b.row)));
            let bits = |v: &[Hit]| {
                v.iter()
                    .map(|h| (h.row, h.score.to_bits()))
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&pass.top), bits(&all[..k.min(all.len())]), "k {k}");
            let want = all.get(k).map(|h| h.score.to_bits());
            assert_eq!(pass.best_rejected.map(f32::to_bits), want, "k {k}");
        }
    }

    /// The suppression floor is the `n`-th best of the takes' best entrants:
    /// rows of 6 takes (runs of the row index, one take twice) enter a top,
    /// and the floor is the 3rd best take's best, looked up by runs and by
    /// rows alike; below 3 takes there is none, and a later worse row does
    /// not lower it.
    #[test]
    fn the_suppression_floor_is_the_nth_best_takes_best() {
        let takes = [10i64, 10, 11, 11, 11, 12, 13, 13, 14, 10, 15];
        let scores = [0.5f32, 2.0, 1.0, 3.0, -1.0, 0.25, 1.5, 1.75, -2.0, 0.0, 2.5];
        let rows: Vec<RowInfo> = takes
            .iter()
            .map(|&take| RowInfo {
                source: crate::store::MotionSource::Auto,
                take,
                start: 0,
                end: 1,
                seconds: 1.0,
            })
            .collect();
        let index = RowIndex::new(&rows);
        for with_index in [false, true] {
            let cs = CandidateScorer {
                parts: Vec::new(),
                fused: false,
                prior: None,
                rows: &rows,
                ln_seconds: None,
                index: with_index.then_some(&index),
            };
            let floor = AtomicU32::new(0);
            let d = Diverse {
                n: 3,
                floor: &floor,
            };
            let mut top = Top::diverse(100, Some(d), &cs);
            top.offer_block(0, &scores[..3]);
            top.compact();
            // Takes 10 and 11 only.
            assert_eq!(top.floor(), None);
            top.offer_block(3, &scores[3..]);
            top.compact();
            // Bests: 10 -> 2.0, 11 -> 3.0, 12 -> 0.25, 13 -> 1.75, 14 -> -2.0, 15 -> 2.5.
            assert_eq!(top.floor(), Some(ordered_score(2.0)), "index {with_index}");
            let mut worse = Top::diverse(100, Some(d), &cs);
            worse.offer_block(5, &[-5.0, -5.0, -5.0, -5.0]);
            worse.compact();
            assert_eq!(floor.load(Ordering::Relaxed), ordered_score(2.0));
        }
    }

    /// However the same rows are split, the moments are the same bits, and
    /// they are the sum and sum of squares.
    #[test]
    fn moments_do_not_depend_on_the_split() {
        let scores: Vec<f32> = (0..1000)
            .map(|i| ((i * 37 % 101) as f32).sin() * 3.0)
            .collect();
        let mut a = Moments::default();
        a.add(5, &scores);
        let mut b = Moments::default();
        for (c, part) in scores.chunks(13).enumerate() {
            b.add(5 + c * 13, part);
        }
        let mut c = Moments::default();
        for (i, &x) in scores.iter().enumerate() {
            c.add(5 + i, &[x]);
        }
        assert_eq!(a.mean_sd(), b.mean_sd());
        assert_eq!(a.mean_sd(), c.mean_sd());
        let n = scores.len() as f64;
        let mean = scores.iter().map(|&x| x as f64).sum::<f64>() / n;
        let var = scores.iter().map(|&x| (x as f64).powi(2)).sum::<f64>() / n - mean * mean;
        let (m, sd) = a.mean_sd();
        assert!((m - mean).abs() < 1e-12 && (sd - var.sqrt()).abs() < 1e-12);
    }
}
