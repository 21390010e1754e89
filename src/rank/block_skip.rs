//! How the candidates' pass may leave rows unscored: its pieces (blocks of
//! [`BOUND_ROWS`] ranked rows) with an upper bound of their scores, and which
//! of them form the sample the per-source moments are taken from.
//!
//! Why a sample: the per-source standardisation needs the mean and standard
//! deviation of every candidate's score, which meant scoring every row even
//! when the block bounds show that almost none can reach the top. Above
//! `2 x` [`MOMENT_SAMPLE`] candidates the moments are those of a fixed
//! systematic sample of at least [`MOMENT_SAMPLE`] rows: every
//! [`moment_stride`]-th group of [`SAMPLE_ROWS`] ranked rows. It does not
//! depend on the threads or the bounds, and every row outside it may be
//! skipped. A piece that holds a sampled group is split there; when blocks
//! may be skipped the sample's groups are scored by a pass of their own
//! (`CandidateScorer::sample_pass`) and the rest of the piece skipped when its
//! bound allows, else the group is scored in its place.
//!
//! Why these sizes: neighbouring candidates (cuts of one take) score alike,
//! so a sample is worth about as many rows as it has groups, not rows. At
//! 10^6 candidates the first sample, 1,040 groups of 64 rows (65,536 rows),
//! moved the top hit's standardised score by 0.038 on average (at most
//! 0.110) against every row's moments, over 49 queries. 1,024 groups of 16
//! rows (16,384 rows) keep the groups and so about the error (0.039, at most
//! 0.143) with a quarter of the rows; 256 blocks of 64 rows, the same rows in
//! a quarter of the groups, moved it by up to 0.236. At 10^6 the first
//! sample had been about 45 % of the rows a query scored. See docs/performance.md
//! (Serve, Hot query).

use super::candidate_scan::BLOCK;
use crate::index::block_bounds::{BOUND_ROWS, ScanBound};
use crate::linalg::simd::BlockPart;

/// Rows a skipping pass scores in one call of the fused kernel at most, so
/// its bound is checked again that often (and the kernel's set-up amortised).
pub(super) const RUN: usize = 512;

/// Largest k for which a skipping pass seeds its bound (the seed scores about
/// `2k` rows per chunk).
pub(super) const SEED_MAX_K: usize = 4096;

/// Rows the moments' sample holds at least (when the candidates number
/// `2 x` this or more; below, every row is in it).
pub const MOMENT_SAMPLE: usize = 1 << 14;

/// Ranked rows in one group of the moments' sample (a divisor of
/// [`BOUND_ROWS`], and a multiple of the fused kernel's 16-row step).
pub const SAMPLE_ROWS: usize = 16;

const _: () = assert!(BOUND_ROWS.is_multiple_of(SAMPLE_ROWS));

/// The sample of `n` candidates: every `stride`-th group of [`SAMPLE_ROWS`]
/// ranked rows (1: every row).
pub fn moment_stride(n: usize) -> usize {
    (n / MOMENT_SAMPLE).max(1)
}

/// Whether ranked row `row` is in the sample of `stride`.
#[inline]
pub fn in_sample(row: usize, stride: usize) -> bool {
    stride <= 1 || (row / SAMPLE_ROWS).is_multiple_of(stride)
}

/// What a pass may skip and which rows its moments take.
#[derive(Debug, Clone, Copy)]
pub(super) struct PassPlan<'b, 'a> {
    /// Each read part's block bounds (`None`: nothing is skipped).
    pub bounds: Option<&'b [&'b ScanBound<'a>]>,
    /// The moments' sample ([`moment_stride`]); 0: no moment is needed.
    pub stride: usize,
    /// The sample's rows are scored (and offered to the top) by a pass of
    /// their own, in row order and from memory they alone occupy: this pass
    /// leaves them out and takes no moments.
    pub sample_apart: bool,
}

/// Ranked rows `start..end` (within one [`BOUND_ROWS`]-aligned block of ranked
/// rows and one block of the pass) and an upper bound of their scores.
#[derive(Debug, Clone, Copy)]
pub(super) struct Piece {
    pub start: u32,
    pub end: u32,
    /// `inf` when there are no bounds.
    pub ub: f32,
    /// In the moments' sample.
    pub sample: bool,
}

/// The pieces of ranked rows `s..s + len`, whose rows are consecutive in every
/// read part (`parts`, with the plan's bounds in the same order): each part's
/// bound of the dictionary blocks a piece's rows fall in, weighted and summed
/// (the first part's alone when not `fused`), rounded up.
pub(super) fn plan_block(
    parts: &[BlockPart<'_, '_>],
    fused: bool,
    s: usize,
    len: usize,
    pp: &PassPlan<'_, '_>,
    scratch: &mut Vec<f32>,
    out: &mut Vec<Piece>,
) {
    let width = BLOCK / BOUND_ROWS + 2;
    scratch.clear();
    scratch.resize(width * parts.len(), f32::INFINITY);
    if let Some(bounds) = pp.bounds {
        for (i, (p, b)) in parts.iter().zip(bounds).enumerate() {
            let lo = p.first / BOUND_ROWS;
            let hi = (p.first + len - 1) / BOUND_ROWS;
            b.upper_range(lo, &mut scratch[i * width..i * width + hi - lo + 1]);
        }
    }
    // The first sampled group at or after the block's first row: one division
    // a block, then a step of `stride` groups (a sampled group is never next
    // to another when `stride > 1`, so each is a piece of its own).
    let stride = pp.stride;
    let mut next_sample = if stride > 1 {
        first_sample_group(s, stride)
    } else {
        0
    };
    let mut a = 0;
    while a < len {
        let b = (((s + a) / BOUND_ROWS + 1) * BOUND_ROWS - s).min(len);
        let mut sum = 0.0f64;
        for (i, p) in parts.iter().enumerate() {
            let lo = p.first / BOUND_ROWS;
            let x = (p.first + a) / BOUND_ROWS - lo;
            let y = (p.first + b - 1) / BOUND_ROWS - lo;
            // A piece of at most BOUND_ROWS rows meets one or two of the part's blocks.
            let mut m = f32::NEG_INFINITY;
            for &v in &scratch[i * width + x..=i * width + y] {
                m = m.max(v);
            }
            let m = m as f64;
            sum += if fused { p.weight as f64 * m } else { m };
        }
        let ub = sum + 1e-6 * sum.abs();
        let ub = if ub.is_nan() {
            f32::INFINITY
        } else {
            (ub as f32).next_up()
        };
        // Split where the sample starts or ends (with no sample, every row
        // is in it: one piece).
        if stride <= 1 {
            out.push(Piece {
                start: (s + a) as u32,
                end: (s + b) as u32,
                ub,
                sample: true,
            });
            a = b;
            continue;
        }
        split_at_sample(s + a, s + b, stride, &mut next_sample, |c, d, sample| {
            out.push(Piece {
                start: c as u32,
                end: d as u32,
                ub,
                sample,
            })
        });
        a = b;
    }
}

/// The first group of the sample of `stride` (> 1) at or after the group of
/// ranked row `row` (a group index: rows `g * SAMPLE_ROWS ..`).
#[inline]
pub(super) fn first_sample_group(row: usize, stride: usize) -> usize {
    (row / SAMPLE_ROWS).div_ceil(stride) * stride
}

/// Cuts ranked rows `start..end` where the sample of `stride` (> 1) starts or
/// ends, calling `piece(a, b, sampled)` for each part in order. `next` is the
/// first sampled group at or after some earlier row of the same ascending
/// walk (it only moves forward, so a block needs one division, not one a
/// group): each sampled group is a piece of its own, since two never touch.
#[inline]
pub(super) fn split_at_sample(
    start: usize,
    end: usize,
    stride: usize,
    next: &mut usize,
    mut piece: impl FnMut(usize, usize, bool),
) {
    let mut c = start;
    while c < end {
        let g = c / SAMPLE_ROWS;
        while *next < g {
            *next += stride;
        }
        let (d, sample) = if *next == g {
            (((g + 1) * SAMPLE_ROWS).min(end), true)
        } else {
            ((*next * SAMPLE_ROWS).min(end), false)
        };
        piece(c, d, sample);
        c = d;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A group-by-group walk with [`in_sample`], the reference [`split_at_sample`] must equal.
    fn reference(start: usize, end: usize, stride: usize) -> Vec<(usize, usize, bool)> {
        let mut out = Vec::new();
        let mut c = start;
        while c < end {
            let sample = in_sample(c, stride);
            let mut d = c;
            while d < end && in_sample(d, stride) == sample {
                d = ((d / SAMPLE_ROWS + 1) * SAMPLE_ROWS).min(end);
            }
            out.push((c, d, sample));
            c = d;
        }
        out
    }

    proptest! {
        /// Regression test for the per-group division of the pass's plan
        /// (`split_at_sample_equals_the_group_walk`): the same pieces, for
        /// walks of several consecutive ranges as a block's pieces make them.
        #[test]
        fn split_at_sample_equals_the_group_walk(
            first in 0usize..200_000,
            lens in proptest::collection::vec(0usize..300, 1..12),
            stride in 2usize..80,
        ) {
            let mut next = first_sample_group(first, stride);
            let mut s = first;
            for len in lens {
                let mut got = Vec::new();
                split_at_sample(s, s + len, stride, &mut next, |a, b, x| got.push((a, b, x)));
                prop_assert_eq!(got, reference(s, s + len, stride));
                s += len;
            }
        }
    }
}
