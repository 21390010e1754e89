//! The portable version of every kernel. These bodies are `#[inline(always)]`, so
//! `avx2.rs` and `avx512.rs` recompile the same loops for wider vectors where no
//! explicit intrinsics are needed: per-lane operations are the same, and so are the
//! results.

use super::TileRows;
use super::fused::{BlockSink, FusedBlock, offer};
use super::scan::{ColumnScan, LANES, TopSink};
use crate::linalg::bf16::{KG, MT, split};

/// A score as an unsigned number in `f32::total_cmp` order (bigger is better).
#[inline(always)]
pub fn ordered_f32(x: f32) -> u32 {
    let b = x.to_bits() as i32;
    (b ^ ((((b >> 31) as u32) >> 1) as i32)) as u32 ^ 0x8000_0000
}

/// The largest [`ordered_f32`] of `v` (0 for an empty slice), in 16 lanes.
#[inline(always)]
pub(super) fn max_ordered(v: &[f32]) -> u32 {
    let mut acc = [0u32; 16];
    let mut chunks = v.chunks_exact(16);
    for c in &mut chunks {
        let c: &[f32; 16] = c.try_into().expect("chunk of 16");
        for l in 0..16 {
            acc[l] = acc[l].max(ordered_f32(c[l]));
        }
    }
    let tail = chunks
        .remainder()
        .iter()
        .fold(0u32, |m, &x| m.max(ordered_f32(x)));
    acc.iter().fold(tail, |m, &x| m.max(x))
}

/// True when some value is NaN or infinite: the largest `|bits|` reaches the all-ones
/// exponent. A branch-free unsigned max over 16 lanes vectorises; the early-exit
/// `all(is_finite)` did not and cost a third of the dictionary's time.
#[inline(always)]
pub(super) fn any_non_finite(v: &[f32]) -> bool {
    const EXP: u32 = 0x7f80_0000;
    let mut acc = [0u32; 16];
    let mut chunks = v.chunks_exact(16);
    for c in &mut chunks {
        let c: &[f32; 16] = c.try_into().expect("chunk of 16");
        for l in 0..16 {
            acc[l] = acc[l].max(c[l].to_bits() & 0x7fff_ffff);
        }
    }
    let tail = chunks.remainder().iter().any(|x| !x.is_finite());
    tail || acc.iter().any(|&a| a >= EXP)
}

/// `sum v^2` in f64 with eight independent lanes (vectorises; a single running sum is
/// latency-bound at one add per 4 cycles). No fused multiply-add, so every compile of
/// it gives the same sum.
#[inline(always)]
pub(super) fn norm2_f64(v: &[f32]) -> f64 {
    let mut acc = [0f64; 8];
    let mut chunks = v.chunks_exact(8);
    for c in &mut chunks {
        for (a, &x) in acc.iter_mut().zip(c) {
            *a += x as f64 * x as f64;
        }
    }
    let tail: f64 = chunks
        .remainder()
        .iter()
        .map(|&x| x as f64 * x as f64)
        .sum();
    acc.iter().sum::<f64>() + tail
}

/// `y = sum (w * table[o..o + y.len()])` over `list`, separate multiply and add.
pub(super) fn accumulate(table: &[f32], list: &[(f32, usize)], y: &mut [f32]) {
    let m = y.len();
    y.fill(0.0);
    for &(w, o) in list {
        for (yi, &r) in y.iter_mut().zip(&table[o..o + m]) {
            *yi += w * r;
        }
    }
}

/// Rows ahead that packing prefetches: the rows come from memory once, and the
/// split loop otherwise waits on their loads.
const PREFETCH_ROWS: usize = 2;

/// Prefetches `a[at..at + k]` (if in bounds) into L1, one cache line at a time.
#[inline(always)]
fn prefetch_row(a: &[f32], at: usize, k: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let end = (at + k).min(a.len());
        let mut p = at;
        while p < end {
            // SAFETY: prefetching never faults; `p` is in bounds of `a`.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(a.as_ptr().add(p) as *const i8) };
            p += 16;
        }
    }
}

#[inline(always)]
fn split_chunk(src: &[f32; KG], hi: &mut [u16; KG], lo: &mut [u16; KG], acc: &mut [f64; KG]) {
    for e in 0..KG {
        acc[e] += src[e] as f64 * src[e] as f64;
        (hi[e], lo[e]) = split(src[e]);
    }
}

/// See [`super::pack_lhs_tiles`].
#[inline(always)]
pub(super) fn pack_lhs_tiles(rows: &TileRows<'_>, dst: &mut [u16], sumsq: &mut [f64]) {
    let &TileRows { a, n, lda, k, kp } = rows;
    let c1 = kp / KG;
    let np = dst.len() / (2 * kp);
    for i in 0..np {
        let (rt, r) = (i / MT, i % MT);
        let mut acc = [0f64; KG];
        prefetch_row(a, (i + PREFETCH_ROWS) * lda, k);
        for q in 0..c1 {
            let at_hi = ((rt * 2 * c1 + q) * MT + r) * KG;
            let at_lo = ((rt * 2 * c1 + c1 + q) * MT + r) * KG;
            // hi chunks precede lo chunks within a row tile, so one split gives both.
            let (left, right) = dst.split_at_mut(at_lo);
            let h: &mut [u16; KG] = (&mut left[at_hi..at_hi + KG]).try_into().expect("32");
            let l: &mut [u16; KG] = (&mut right[..KG]).try_into().expect("32");
            let lo_k = q * KG;
            if i < n && lo_k + KG <= k {
                // Fixed-size chunks keep the copies inline (a variable-length copy
                // became a memmove call per 32 values: an eighth of the time).
                let src: &[f32; KG] = a[i * lda + lo_k..i * lda + lo_k + KG]
                    .try_into()
                    .expect("32");
                split_chunk(src, h, l, &mut acc);
            } else {
                let mut src = [0f32; KG];
                if i < n && lo_k < k {
                    src[..k - lo_k].copy_from_slice(&a[i * lda + lo_k..i * lda + k]);
                }
                split_chunk(&src, h, l, &mut acc);
            }
        }
        if i < n {
            sumsq[i] = acc.iter().sum();
        }
    }
}

/// The chunked scan: [`LANES`] rows at a time through fixed-size arrays, a whole chunk
/// skipped when no lane beats a full collector's threshold.
#[inline(always)]
pub(super) fn scan<S: TopSink>(k: &ColumnScan<'_>, from: usize, to: usize, top: &mut S) {
    let mut i = from;
    let mut buf = [0.0f32; LANES];
    while i + LANES <= to {
        k.chunk(i, &mut buf);
        // Branch-free "any lane beats the threshold" (vectorises, unlike a NaN-aware max).
        let thr = top.threshold();
        let mut any = false;
        for &s in &buf {
            any |= s > thr;
        }
        if any || !top.is_full() {
            for (l, &s) in buf.iter().enumerate() {
                top.push((i + l) as u32, s);
            }
        }
        i += LANES;
    }
    while i < to {
        top.push(i as u32, k.score_one(i));
        i += 1;
    }
}

/// `out = sum_p w_p b_p` (parts in order, from 0), then minus `strength x z^2 / 2`
/// per row ([`super::PenaltyPrior::penalty`]): the fused candidates' score of a
/// block.
#[inline(always)]
pub(super) fn fuse_block(
    parts: &[(f32, &[f32])],
    prior: Option<super::PenaltyPrior>,
    ln: &[f32],
    out: &mut [f32],
) {
    out.fill(0.0);
    for &(w, b) in parts {
        for (t, &x) in out.iter_mut().zip(b) {
            *t += w * x;
        }
    }
    if let Some(p) = prior {
        for (t, &l) in out.iter_mut().zip(ln) {
            *t -= p.strength * p.penalty(l);
        }
    }
}

/// Adds scores of rows `first..first + scores.len()` to eight f64 lanes of sums
/// and sums of squares, row `r` to lane `r % 8`, each lane in row order.
#[inline(always)]
pub(super) fn moments8(first: usize, scores: &[f32], sum: &mut [f64; 8], sq: &mut [f64; 8]) {
    let mut i = 0;
    while i < scores.len() && !(first + i).is_multiple_of(8) {
        let x = scores[i] as f64;
        sum[(first + i) % 8] += x;
        sq[(first + i) % 8] += x * x;
        i += 1;
    }
    let mut groups = scores[i..].chunks_exact(8);
    for g in &mut groups {
        let g: &[f32; 8] = g.try_into().expect("group of 8");
        for l in 0..8 {
            let x = g[l] as f64;
            sum[l] += x;
            sq[l] += x * x;
        }
    }
    for (l, &x) in groups.remainder().iter().enumerate() {
        let x = x as f64;
        sum[l] += x;
        sq[l] += x * x;
    }
}

/// One fused block row by row ([`FusedBlock::score_one`]), each score added to
/// lane `row % 8` of the moments and offered to `sink`.
#[inline(always)]
pub(super) fn fused_block<S: BlockSink>(
    b: &FusedBlock<'_, '_, '_>,
    sum: &mut [f64; 8],
    sq: &mut [f64; 8],
    sink: &mut S,
) {
    fused_rows(b, 0..b.len, sum, sq, sink)
}

/// Block rows `range` of [`fused_block`].
#[inline(always)]
pub(super) fn fused_rows<S: BlockSink>(
    b: &FusedBlock<'_, '_, '_>,
    range: std::ops::Range<usize>,
    sum: &mut [f64; 8],
    sq: &mut [f64; 8],
    sink: &mut S,
) {
    for i in range {
        let x = b.score_one(i);
        let r = b.first + i;
        let xd = x as f64;
        sum[r % 8] += xd;
        sq[r % 8] += xd * xd;
        offer(sink, r as u32, x);
    }
}
