//! f32 -> bf16 splitting: `x ~ hi + lo` with both parts bf16, so that the products of
//! the parts recover about 16 significant bits (see the module docs of `linalg`). The
//! packing of whole tiles is a kernel of [`super::simd`] (`pack_lhs_tiles`).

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
pub(crate) const KG: usize = 32;
/// Rows per operand tile.
pub(crate) const MT: usize = 16;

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
}
