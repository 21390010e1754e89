//! `C = A B` with f32 inputs and outputs on AMX bf16 tiles, about 16-bit accurate
//! ("bf16x3": `A_hi B_hi + A_hi B_lo + A_lo B_hi`, written as one product over a
//! tripled inner dimension: `[A_hi | A_hi | A_lo] [B_hi; B_lo; B_hi]`).
//!
//! The right operand is packed once ([`PackedRhs`], the model's side); the left one is
//! packed per call into caller-owned scratch ([`TileScratch`]). The kernel keeps a 32 x
//! 32 block of C in four accumulator tiles and walks the inner dimension 32 at a time.

use super::{amx, bf16, simd};

/// Inner-dimension granule: one bf16 operand tile row holds 32 values.
const KG: usize = 32;
/// Columns per accumulator tile (16 f32 = 64 bytes).
const NT: usize = 16;
/// Rows per accumulator tile.
const MT: usize = 16;

/// A right operand (`k x m`) split into bf16 parts `[B_hi; B_lo]` in the tiles'
/// pair-interleaved ("VNNI") layout: column tile `t`, row pair `p`, column `j`,
/// element `e` at `data[t * 2 kp * 16 + p * 32 + j * 2 + e]`, where `kp` is `k`
/// rounded up to 32. The product reads the `hi` half twice, so the operand is 2/3 of
/// the tripled size and stays in L2 better (1 MiB for the whole body's factor). Only
/// built where AMX runs: holding one proves the route is usable.
#[derive(Debug, Clone)]
pub struct PackedRhs {
    k: usize,
    kp: usize,
    m: usize,
    m_tiles: usize,
    data: Vec<u16>,
}

impl PackedRhs {
    /// Packs `b`, `k x m` column-major (`b[j * k + i]`). `None` when the CPU or OS
    /// lacks AMX ([`amx::supported`]; [`amx::set_enabled`] does not matter here, it only
    /// sets the default route), or the shapes do not match.
    pub fn from_column_major(b: &[f32], k: usize, m: usize) -> Option<Self> {
        if !amx::supported() || k == 0 || m == 0 || b.len() != k * m {
            return None;
        }
        let kp = k.div_ceil(KG) * KG;
        let ka = 2 * kp;
        let m_tiles = m.div_ceil(NT);
        let mut data = vec![0u16; m_tiles * ka * NT];
        for j in 0..m {
            let (t, jj) = (j / NT, j % NT);
            let col = &b[j * k..(j + 1) * k];
            for (i, &x) in col.iter().enumerate() {
                let (hi, lo) = bf16::split(x);
                for (q, v) in [(i, hi), (kp + i, lo)] {
                    data[t * ka * NT + (q / 2) * 2 * NT + jj * 2 + (q % 2)] = v;
                }
            }
        }
        Some(Self {
            k,
            kp,
            m,
            m_tiles,
            data,
        })
    }

    /// Inner dimension k.
    pub fn k(&self) -> usize {
        self.k
    }

    /// Output columns m.
    pub fn m(&self) -> usize {
        self.m
    }

    /// Row stride of the product written by [`tile_gemm`]: m rounded up to 16.
    pub fn out_stride(&self) -> usize {
        self.m_tiles * NT
    }
}

/// Caller-owned scratch for [`tile_gemm`]: one 32-row block of the packed left operand
/// `[A_hi | A_lo]`, tile-major (row tile, inner chunk, then the 16 x 32 bf16 of that
/// tile) so that every tile load reads one contiguous KiB, and the rows' sums of
/// squares from the packing pass.
#[derive(Debug, Clone, Default)]
pub struct TileScratch {
    lhs: Vec<u16>,
    sumsq: Vec<f64>,
}

impl TileScratch {
    /// Sums of squares (f64) of the rows of the last [`tile_gemm`] call's `a`.
    pub fn row_sumsq(&self) -> &[f64] {
        &self.sumsq
    }
}

/// Rows of the product that [`tile_gemm`] writes for `n` input rows: n rounded up to 32.
pub fn padded_rows(n: usize) -> usize {
    n.div_ceil(2 * MT) * 2 * MT
}

/// `out = A B`: A is `n x rhs.k()` row-major with row stride `lda >= k`; `out` becomes
/// `padded_rows(n) x rhs.out_stride()` row-major (rows past n and columns past m are
/// zero-padding products). Panics if `a` is shorter than its shape says (callers own
/// the shapes; this is not an input-validation boundary).
pub fn tile_gemm(
    a: &[f32],
    n: usize,
    lda: usize,
    rhs: &PackedRhs,
    out: &mut Vec<f32>,
    scratch: &mut TileScratch,
) {
    let (k, kp) = (rhs.k, rhs.kp);
    assert!(lda >= k && (n == 0 || a.len() >= (n - 1) * lda + k));
    let np = padded_rows(n);
    let ldc = rhs.out_stride();

    // Rows are packed one 32-row block at a time, right before the kernel uses them, so
    // the packed block (2 x 32 x 2 kp bytes, 220 KiB for the whole body) is written and
    // read in L2; packing all rows first (1.8 MiB per 512) spilled to L3.
    let block = 2 * MT;
    scratch.lhs.resize(block * 2 * kp, 0);
    scratch.sumsq.resize(n, 0.0);
    out.resize(np * ldc, 0.0);
    for rb in (0..np).step_by(block) {
        let rows = n.saturating_sub(rb).min(block);
        simd::pack_lhs_tiles(
            &simd::TileRows {
                a: &a[(rb * lda).min(a.len())..],
                n: rows,
                lda,
                k,
                kp,
            },
            &mut scratch.lhs,
            &mut scratch.sumsq[rb.min(n)..rb.min(n) + rows],
        );
        #[cfg(target_arch = "x86_64")]
        // SAFETY: a PackedRhs exists only where `amx::supported()`; every tile address
        // in the kernel stays inside `scratch.lhs` (32 x 2kp u16), `rhs.data`
        // (m_tiles x 2kp x 16) and `out` rows rb..rb+32 (ldc f32 each), as its loop
        // bounds show.
        unsafe {
            kernel(
                scratch.lhs.as_ptr(),
                block,
                rhs.data.as_ptr(),
                kp / KG,
                rhs.m_tiles,
                out.as_mut_ptr().add(rb * ldc),
                ldc * 4,
            )
        };
    }
}

/// Chunks ahead that the inner loop prefetches into L1. Tile registers are not
/// renamed, so a tile load cannot start before the product reading its register has
/// finished, and a load that misses L1 stalls the tile unit (measured here: about 7 ns
/// per tile product with operands in L1, 11-13 ns from L2 and 22-44 ns from L3).
const PREFETCH: usize = 2;

/// Prefetches one contiguous 1 KiB operand tile into L1.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn prefetch_tile(p: *const u8) {
    use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
    for line in 0..16 {
        // SAFETY: prefetching never faults; the address is within the operand.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(p.add(line * 64) as *const i8) };
    }
}

/// The tile loop. `a`: tile-major packed left operand (`np / 16` row tiles of `2 c1`
/// KiB, `[hi | lo]`); `b`: packed right operand (`2 c1` chunks per column tile,
/// `[hi; lo]`); `c`: `np x (m_tiles 16)` f32 rows of `c_stride` bytes. Inner chunk
/// `kc` of the tripled product reads left chunk `kc` for `kc < c1` and `kc - c1`
/// after (hi, hi, lo), and right chunk `kc` for `kc < 2 c1` and `kc - 2 c1` after
/// (hi, lo, hi). Accumulators: a 32 x 32 block of C in tmm0-3 (tmm0/tmm1 = upper
/// row tile, tmm2/tmm3 = lower), operands in tmm4-7. A lone last column tile uses
/// tmm0/tmm2 only.
#[cfg(target_arch = "x86_64")]
unsafe fn kernel(
    a: *const u16,
    np: usize,
    b: *const u16,
    c1: usize,
    m_tiles: usize,
    c: *mut f32,
    c_stride: usize,
) {
    use std::arch::asm;
    const TILE: usize = MT * KG * 2; // bytes of one operand tile
    let cfg = amx::TileConfig::full();
    let chunks = 3 * c1;
    let lhs_chunk = |kc: usize| if kc < c1 { kc } else { kc - c1 };
    let rhs_chunk = |kc: usize| if kc < 2 * c1 { kc } else { kc - 2 * c1 };
    // SAFETY (whole body): see `tile_gemm`; pointers are offset within their buffers.
    unsafe {
        amx::configure(&cfg);
        let a_tile_bytes = 2 * c1 * TILE; // one row tile of the packed lhs
        let b_tile_bytes = 2 * c1 * TILE; // one column tile of the packed rhs
        for rb in (0..np).step_by(2 * MT) {
            let a0 = (a as *const u8).add((rb / MT) * a_tile_bytes);
            let a1 = a0.add(a_tile_bytes);
            let c0 = (c as *mut u8).add(rb * c_stride);
            let c1p = c0.add(MT * c_stride);
            let mut t = 0;
            while t < m_tiles {
                let pair = t + 1 < m_tiles;
                let b0 = (b as *const u8).add(t * b_tile_bytes);
                let b1 = if pair { b0.add(b_tile_bytes) } else { b0 };
                let (p00, p10) = (c0.add(t * 64), c1p.add(t * 64));
                // With a lone column tile, tmm1/tmm3 stay zero and are stored to
                // the same places as tmm0/tmm2 first; the stores of tmm0/tmm2 come
                // last, so they win.
                let (p01, p11) = if pair {
                    (p00.add(64), p10.add(64))
                } else {
                    (p00, p10)
                };
                asm!(
                    "tilezero tmm0",
                    "tilezero tmm1",
                    "tilezero tmm2",
                    "tilezero tmm3",
                    options(nostack)
                );
                for kc in 0..chunks {
                    let next = kc + PREFETCH;
                    if next < chunks {
                        let lb = rhs_chunk(next) * TILE;
                        prefetch_tile(b0.add(lb));
                        if pair {
                            prefetch_tile(b1.add(lb));
                        }
                        let la = lhs_chunk(next) * TILE;
                        prefetch_tile(a0.add(la));
                        prefetch_tile(a1.add(la));
                    }
                    let (la, lb) = (lhs_chunk(kc) * TILE, rhs_chunk(kc) * TILE);
                    if pair {
                        asm!(
                            "tileloadd tmm4, [{a0} + {s} * 1]",
                            "tileloadd tmm6, [{b0} + {s} * 1]",
                            "tdpbf16ps tmm0, tmm4, tmm6",
                            "tileloadd tmm7, [{b1} + {s} * 1]",
                            "tdpbf16ps tmm1, tmm4, tmm7",
                            "tileloadd tmm5, [{a1} + {s} * 1]",
                            "tdpbf16ps tmm2, tmm5, tmm6",
                            "tdpbf16ps tmm3, tmm5, tmm7",
                            a0 = in(reg) a0.add(la),
                            a1 = in(reg) a1.add(la),
                            b0 = in(reg) b0.add(lb),
                            b1 = in(reg) b1.add(lb),
                            s = in(reg) 64usize,
                            options(nostack, readonly)
                        );
                    } else {
                        asm!(
                            "tileloadd tmm4, [{a0} + {s} * 1]",
                            "tileloadd tmm6, [{b0} + {s} * 1]",
                            "tdpbf16ps tmm0, tmm4, tmm6",
                            "tileloadd tmm5, [{a1} + {s} * 1]",
                            "tdpbf16ps tmm2, tmm5, tmm6",
                            a0 = in(reg) a0.add(la),
                            a1 = in(reg) a1.add(la),
                            b0 = in(reg) b0.add(lb),
                            s = in(reg) 64usize,
                            options(nostack, readonly)
                        );
                    }
                }
                asm!(
                    "tilestored [{p01} + {sc} * 1], tmm1",
                    "tilestored [{p11} + {sc} * 1], tmm3",
                    "tilestored [{p00} + {sc} * 1], tmm0",
                    "tilestored [{p10} + {sc} * 1], tmm2",
                    p00 = in(reg) p00, p01 = in(reg) p01,
                    p10 = in(reg) p10, p11 = in(reg) p11,
                    sc = in(reg) c_stride,
                    options(nostack)
                );
                t += if pair { 2 } else { 1 };
            }
        }
        amx::release();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seeded random shapes (odd sizes exercise every padding path) against an f64
    /// reference; tolerance 2^-14 of `|a_i| |b_j|`, the scale a dot product's rounding
    /// is measured against.
    #[test]
    fn tile_product_matches_f64_reference() {
        let mut rng = crate::synth::rng::Rng::new(7);
        for &(n, k, m, lda) in &[
            (1, 1, 1, 1),
            (33, 45, 17, 50),
            (70, 1755, 144, 1755),
            (5, 144, 744, 160),
        ] {
            let a: Vec<f32> = (0..n * lda)
                .map(|_| rng.uniform(-1.0, 1.0) as f32)
                .collect();
            let b: Vec<f32> = (0..k * m).map(|_| rng.uniform(-1.0, 1.0) as f32).collect();
            let Some(rhs) = PackedRhs::from_column_major(&b, k, m) else {
                eprintln!("tile_product_matches_f64_reference: skipped, AMX is not available here");
                return;
            };
            let mut out = Vec::new();
            tile_gemm(&a, n, lda, &rhs, &mut out, &mut TileScratch::default());
            let ldc = rhs.out_stride();
            assert_eq!(out.len(), padded_rows(n) * ldc);
            for i in 0..n {
                let ai = &a[i * lda..i * lda + k];
                let na = ai.iter().map(|&v| (v as f64).powi(2)).sum::<f64>().sqrt();
                for j in 0..m {
                    let bj = &b[j * k..(j + 1) * k];
                    let nb = bj.iter().map(|&v| (v as f64).powi(2)).sum::<f64>().sqrt();
                    let exact: f64 = ai.iter().zip(bj).map(|(&x, &y)| x as f64 * y as f64).sum();
                    let err = (out[i * ldc + j] as f64 - exact).abs();
                    assert!(
                        err <= 2f64.powi(-14) * na * nb,
                        "n {n} k {k} m {m}: C[{i}][{j}] = {} vs {exact}",
                        out[i * ldc + j]
                    );
                }
            }
        }
    }
}
