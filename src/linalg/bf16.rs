//! f32 -> bf16 splitting: `x ~ hi + lo` with both parts bf16, so that the products of
//! the parts recover about 16 significant bits (see the module docs of `linalg`).

/// bf16 bits of `x`, rounded to nearest-even (finite inputs; the callers check rows).
#[inline]
pub fn to_bf16(x: f32) -> u16 {
    let b = x.to_bits();
    (b.wrapping_add(0x7fff + ((b >> 16) & 1)) >> 16) as u16
}

/// The f32 value of bf16 bits.
#[inline]
pub fn from_bf16(h: u16) -> f32 {
    f32::from_bits((h as u32) << 16)
}

/// `(hi, lo)` with `hi = bf16(x)` and `lo = bf16(x - hi)`.
#[inline]
pub fn split(x: f32) -> (u16, u16) {
    let hi = to_bf16(x);
    (hi, to_bf16(x - from_bf16(hi)))
}

/// Values per operand-tile row (one k chunk).
const KG: usize = 32;
/// Rows per operand tile.
const MT: usize = 16;

/// Packs `n` rows of `a` (row stride `lda`, `k` used values each) as the tile product's
/// left operand `[A_hi | A_lo]`, tile-major: row tile `rt`, chunk `q` (`c1 = kp / 32`
/// chunks of hi, then `c1` of lo), then the tile's 16 rows of 32 bf16, at
/// `dst[((rt * 2 c1 + q) * 16 + r) * 32 ..]`. Values past k and rows past n (up to
/// `dst.len() / (2 kp)`) are zero. `sumsq[i]` gets row i's sum of squares in f64 (the
/// same pass, so the caller need not read the rows again for norms or a finiteness
/// check: a sum of squared finite f32 values cannot overflow f64).
pub fn pack_lhs_tiles(
    a: &[f32],
    n: usize,
    lda: usize,
    k: usize,
    kp: usize,
    dst: &mut [u16],
    sumsq: &mut [f64],
) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512bw") {
            // SAFETY: the feature was just detected.
            return unsafe { pack_lhs_tiles_avx512(a, n, lda, k, kp, dst, sumsq) };
        }
    }
    pack_lhs_tiles_portable(a, n, lda, k, kp, dst, sumsq)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw")]
fn pack_lhs_tiles_avx512(
    a: &[f32],
    n: usize,
    lda: usize,
    k: usize,
    kp: usize,
    dst: &mut [u16],
    sumsq: &mut [f64],
) {
    pack_lhs_tiles_portable(a, n, lda, k, kp, dst, sumsq)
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

#[inline(always)]
fn pack_lhs_tiles_portable(
    a: &[f32],
    n: usize,
    lda: usize,
    k: usize,
    kp: usize,
    dst: &mut [u16],
    sumsq: &mut [f64],
) {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_keeps_about_16_bits() {
        let mut worst = 0.0f64;
        for i in 0..10_000 {
            let x = ((i as f32) * 0.618_034).sin() * 10f32.powi((i % 7) - 3);
            let (h, l) = split(x);
            let back = from_bf16(h) as f64 + from_bf16(l) as f64;
            if x != 0.0 {
                worst = worst.max(((back - x as f64) / x as f64).abs());
            }
        }
        assert!(worst < 2f64.powi(-16), "worst relative error {worst:e}");
    }

    #[test]
    fn packed_tiles_match_scalar_split_and_pad_with_zeros() {
        let (n, lda, k, kp) = (19, 50, 45, 64);
        let a: Vec<f32> = (0..n * lda)
            .map(|i| (i as f32 * 0.37).cos() * 3.0)
            .collect();
        let np = 32;
        let mut dst = vec![7u16; np * 2 * kp];
        let mut sumsq = vec![0f64; n];
        pack_lhs_tiles(&a, n, lda, k, kp, &mut dst, &mut sumsq);
        for (i, &got) in sumsq.iter().enumerate() {
            let want: f64 = a[i * lda..i * lda + k]
                .iter()
                .map(|&v| v as f64 * v as f64)
                .sum();
            assert!(
                (got - want).abs() <= 1e-12 * want,
                "row {i}: {got} vs {want}"
            );
        }
        let c1 = kp / 32;
        for i in 0..np {
            for j in 0..kp {
                let (rt, r, q, e) = (i / 16, i % 16, j / 32, j % 32);
                let hi = dst[((rt * 2 * c1 + q) * 16 + r) * 32 + e];
                let lo = dst[((rt * 2 * c1 + c1 + q) * 16 + r) * 32 + e];
                let want = if i < n && j < k {
                    split(a[i * lda + j])
                } else {
                    (0, 0)
                };
                assert_eq!((hi, lo), want, "row {i} value {j}");
            }
        }
    }
}
