//! AVX2 (with FMA) versions of every kernel: the portable loops of `scalar.rs`
//! recompiled for 256-bit vectors, and explicit intrinsics where the compiler's own
//! vectorisation was poor. Callers must have checked that the CPU has AVX2 and FMA
//! (`Isa::usable`).

use super::scalar;
use super::scan::{ColumnScan, TopSink};
use super::{TileRows, accumulate_vectors};

/// [`scalar::any_non_finite`] for 256-bit vectors.
#[target_feature(enable = "avx2,fma")]
pub(super) fn any_non_finite(v: &[f32]) -> bool {
    scalar::any_non_finite(v)
}

/// [`scalar::max_ordered`] for 256-bit vectors.
#[target_feature(enable = "avx2")]
pub(super) fn max_ordered(v: &[f32]) -> u32 {
    scalar::max_ordered(v)
}

/// [`scalar::norm2_f64`] for 256-bit vectors (same lanes, same sums).
#[target_feature(enable = "avx2,fma")]
pub(super) fn norm2_f64(v: &[f32]) -> f64 {
    scalar::norm2_f64(v)
}

/// [`scalar::pack_lhs_tiles`] for 256-bit vectors.
#[target_feature(enable = "avx2,fma")]
pub(super) fn pack_lhs_tiles(rows: &TileRows<'_>, dst: &mut [u16], sumsq: &mut [f64]) {
    scalar::pack_lhs_tiles(rows, dst, sumsq)
}

/// [`scalar::scan`] for 256-bit vectors.
#[target_feature(enable = "avx2,fma")]
pub(super) fn scan<S: TopSink>(k: &ColumnScan<'_>, from: usize, to: usize, top: &mut S) {
    scalar::scan(k, from, to, top)
}

/// `y = sum w * row` with explicit 8-float vectors, 64 floats per pass over the rows
/// (see `accumulate_vectors`).
#[target_feature(enable = "avx2,fma")]
#[allow(unused_assignments)] // the last pass's `i +=` is never read
pub(super) fn accumulate(table: &[f32], list: &[(f32, usize)], y: &mut [f32]) {
    use std::arch::x86_64::*;
    accumulate_vectors!(
        table,
        list,
        y,
        8,
        _mm256_setzero_ps,
        _mm256_set1_ps,
        _mm256_loadu_ps,
        _mm256_fmadd_ps,
        _mm256_storeu_ps,
        [8, 2]
    )
}

/// [`scalar::fuse_block`] for 256-bit vectors.
#[target_feature(enable = "avx2,fma")]
pub(super) fn fuse_block(
    parts: &[(f32, &[f32])],
    prior: Option<super::PenaltyPrior>,
    ln: &[f32],
    out: &mut [f32],
) {
    scalar::fuse_block(parts, prior, ln, out)
}

/// [`scalar::moments8`] for 256-bit vectors.
#[target_feature(enable = "avx2,fma")]
pub(super) fn moments8(first: usize, scores: &[f32], sum: &mut [f64; 8], sq: &mut [f64; 8]) {
    scalar::moments8(first, scores, sum, sq)
}
