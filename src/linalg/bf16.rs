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

/// Writes one packed left-operand row: `[hi | lo]`, each part `kp` long (zero past
/// `src.len()`), into `dst` (`2 kp` long). The product reads the `hi` half twice.
pub fn pack_lhs_row(src: &[f32], kp: usize, dst: &mut [u16]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512bw") {
            // SAFETY: the feature was just detected.
            return unsafe { pack_lhs_row_avx512(src, kp, dst) };
        }
    }
    pack_lhs_row_portable(src, kp, dst)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw")]
fn pack_lhs_row_avx512(src: &[f32], kp: usize, dst: &mut [u16]) {
    pack_lhs_row_portable(src, kp, dst)
}

#[inline(always)]
fn pack_lhs_row_portable(src: &[f32], kp: usize, dst: &mut [u16]) {
    let k = src.len();
    let (hi, lo) = dst.split_at_mut(kp);
    for ((h, l), &x) in hi.iter_mut().zip(lo.iter_mut()).zip(src) {
        let b = x.to_bits();
        let hb = b.wrapping_add(0x7fff + ((b >> 16) & 1)) & 0xffff_0000;
        *h = (hb >> 16) as u16;
        let r = (x - f32::from_bits(hb)).to_bits();
        *l = (r.wrapping_add(0x7fff + ((r >> 16) & 1)) >> 16) as u16;
    }
    hi[k..].fill(0);
    lo[k..kp].fill(0);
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
    fn packed_row_matches_scalar_split_and_pads_with_zeros() {
        let src: Vec<f32> = (0..45).map(|i| (i as f32 * 0.37).cos() * 3.0).collect();
        let kp = 64;
        let mut dst = vec![7u16; 2 * kp];
        pack_lhs_row(&src, kp, &mut dst);
        for (i, &x) in src.iter().enumerate() {
            let (h, l) = split(x);
            assert_eq!((dst[i], dst[kp + i]), (h, l), "element {i}");
        }
        assert!(dst[45..kp].iter().all(|&v| v == 0));
        assert!(dst[kp + 45..].iter().all(|&v| v == 0));
    }
}
