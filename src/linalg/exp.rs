//! `exp` over a slice of f32, in a form the compiler vectorises.
//!
//! The RBF kernel map evaluates `m` exponentials per row (a few hundred); libm's
//! `expf`, one call per value, takes about 120 ns each on this machine's build and
//! makes the kernel values cost three times the landmark product itself. This is the
//! classic reduction `exp(x) = 2^n e^r`, `n = round(x log2 e)`, `r = x - n ln 2` with
//! ln 2 split in two parts so `r` is exact to f32 rounding (Cody and Waite), `2^n`
//! built directly in the exponent bits and `e^r` for `|r| <= 0.35` by its degree-6
//! Taylor polynomial (truncation `0.35^7 / 7! < 1.3e-7` relative). Only f32 adds,
//! multiplies and conversions, so the loop runs on the target's vector units.

/// Inputs are clamped to [`MIN_X`, `MAX_X`]: `exp(-87.3)` is about the smallest
/// normal f32 (1.2e-38), `exp(88.7)` about the largest.
const MIN_X: f32 = -87.3;
const MAX_X: f32 = 88.7;

/// `v[i] = exp(v[i])` for every value, within 3e-7 relative of the exact value on
/// [-87.3, 88.7]; below that range about 1.2e-38 (the kernel values it serves are
/// then zero to f32 precision), above it about 3.3e38. A NaN gives a meaningless
/// value: callers check finiteness first.
pub fn exp_in_place(v: &mut [f32]) {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    // Adding then subtracting 1.5 * 2^23 rounds to the nearest integer in f32.
    const ROUND: f32 = 12_582_912.0;
    // ln 2 = LN2_HI + LN2_LO; LN2_HI has few enough bits that n * LN2_HI is exact.
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    const C2: f32 = 1.0 / 2.0;
    const C3: f32 = 1.0 / 6.0;
    const C4: f32 = 1.0 / 24.0;
    const C5: f32 = 1.0 / 120.0;
    const C6: f32 = 1.0 / 720.0;
    for x in v.iter_mut() {
        let xc = x.clamp(MIN_X, MAX_X);
        let n = (xc * LOG2E + ROUND) - ROUND;
        let r = (xc - n * LN2_HI) - n * LN2_LO;
        let p = 1.0 + r * (1.0 + r * (C2 + r * (C3 + r * (C4 + r * (C5 + r * C6)))));
        // n in [-126, 128]: split 2^n in two normal factors so n = 128 stays finite.
        let h = n * 0.5;
        let n1 = (h + ROUND) - ROUND;
        let n2 = n - n1;
        let s1 = f32::from_bits(((n1 as i32 + 127) as u32) << 23);
        let s2 = f32::from_bits(((n2 as i32 + 127) as u32) << 23);
        *x = p * s1 * s2;
    }
}

#[cfg(test)]
mod tests {
    use super::exp_in_place;

    fn worst_relative(xs: &[f32]) -> f64 {
        let mut v = xs.to_vec();
        exp_in_place(&mut v);
        xs.iter()
            .zip(&v)
            .map(|(&x, &y)| {
                let want = (x as f64).exp();
                ((y as f64 - want) / want).abs()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn matches_f64_exp_over_the_normal_range() {
        let xs: Vec<f32> = (0..200_001)
            .map(|i| -87.0 + 175.5 * i as f32 / 200_000.0)
            .collect();
        let w = worst_relative(&xs);
        assert!(w < 3e-7, "worst relative error {w:e}");
        // The kernel's own range, densely: exponents in [-8, 0].
        let xs: Vec<f32> = (0..100_001).map(|i| -8.0 * i as f32 / 100_000.0).collect();
        assert!(worst_relative(&xs) < 3e-7);
        let mut z = [0.0f32, -0.0];
        exp_in_place(&mut z);
        assert!(z.iter().all(|&v| (v - 1.0).abs() < 1e-7), "{z:?}");
    }

    #[test]
    fn far_below_the_range_is_negligible_never_negative_or_nan() {
        let mut v = [-88.0f32, -100.0, -1e4, -1e30, f32::NEG_INFINITY];
        exp_in_place(&mut v);
        assert!(v.iter().all(|&y| (0.0..1.3e-38).contains(&y)), "{v:?}");
    }

    proptest::proptest! {
        #[test]
        fn any_value_in_range_is_within_3e7(x in -87.0f32..88.5) {
            proptest::prop_assert!(worst_relative(&[x]) < 3e-7);
        }
    }
}
