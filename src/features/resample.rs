//! Sampling times of a basic motion: evenly in time, in pose arc length, or a mix.

/// Fills `out` (length n >= 1) with fractional frame times in `start..=end`.
///
/// The clock is `u(t) = (1 - mix) (t - start)/(end - start) + mix (C(t) - C(start))/(C(end) - C(start))`,
/// `C` the cumulative arc length per frame (`arc[f]`, non-decreasing); sample k sits
/// where `u = k / (n - 1)`. With `mix = 0` or no movement the samples are even in time.
pub fn sample_times(start: usize, end: usize, arc: &[f32], mix: f64, out: &mut [f64]) {
    let n = out.len();
    if n == 0 {
        return;
    }
    if end <= start || n == 1 {
        out.fill(start as f64);
        if n > 1 {
            out[n - 1] = end as f64;
        }
        return;
    }
    let span = (end - start) as f64;
    let a0 = arc[start] as f64;
    let total = arc[end] as f64 - a0;
    let mix = if total > 1e-9 { mix } else { 0.0 };
    if mix == 0.0 {
        for (k, o) in out.iter_mut().enumerate() {
            *o = start as f64 + span * k as f64 / (n - 1) as f64;
        }
        return;
    }
    // Multiplications by precomputed factors: the clock is evaluated O(n log len) times
    // per motion, and segmentation cuts thousands of motions per take.
    let (ct, ca) = ((1.0 - mix) / span, mix / total);
    let clock = |f: usize| ct * (f - start) as f64 + ca * (arc[f] as f64 - a0);
    let mut f = start;
    let mut uf = 0.0;
    for (k, o) in out.iter_mut().enumerate() {
        let target = k as f64 / (n - 1) as f64;
        // Advance to the frame interval [f, f+1] whose clock spans the target: the
        // smallest g in f+1..=end-1 with clock(g) >= target (else end), minus one. The
        // clock is monotone (every rounding step is), so a binary search finds the same
        // frame as a linear scan in O(log) clock evaluations instead of O(end - start).
        if f + 1 < end && clock(f + 1) < target {
            let (mut lo, mut hi) = (f + 1, end);
            // Invariant: clock(lo) < target; hi == end or clock(hi) >= target.
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                if clock(mid) < target {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            f = lo;
            uf = clock(f);
        }
        *o = between(f, uf, clock(f + 1), target);
    }
    out[n - 1] = end as f64;
}

/// The fractional time in frame interval `[f, f + 1]` whose clock runs from `uf`
/// to `un` where the clock reaches `target`.
fn between(f: usize, uf: f64, un: f64, target: f64) -> f64 {
    let frac = if un > uf {
        ((target - uf) / (un - uf)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    f as f64 + frac
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A linear scan, the reference the binary search must equal.
    fn reference(start: usize, end: usize, arc: &[f32], mix: f64, out: &mut [f64]) {
        let n = out.len();
        let span = (end - start) as f64;
        let a0 = arc[start] as f64;
        let total = arc[end] as f64 - a0;
        let mix = if total > 1e-9 { mix } else { 0.0 };
        if mix == 0.0 {
            // Same closed form as `sample_times` (no scan at all).
            return sample_times(start, end, arc, 0.0, out);
        }
        let (ct, ca) = ((1.0 - mix) / span, mix / total);
        let clock = |f: usize| ct * (f - start) as f64 + ca * (arc[f] as f64 - a0);
        let (mut f, mut uf) = (start, 0.0);
        for (k, o) in out.iter_mut().enumerate() {
            let target = k as f64 / (n - 1) as f64;
            while f + 1 < end && clock(f + 1) < target {
                f += 1;
                uf = clock(f);
            }
            *o = between(f, uf, clock(f + 1), target);
        }
        out[n - 1] = end as f64;
    }

    #[test]
    fn binary_search_equals_linear_scan() {
        let mut s = 12345u64;
        let mut arc = vec![0.0f32];
        for _ in 0..400 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            // Bursts of movement and still stretches.
            let step = if (s >> 40).is_multiple_of(3) {
                0.0
            } else {
                ((s >> 33) % 1000) as f32 * 1e-3
            };
            arc.push(arc.last().unwrap() + step);
        }
        for (start, end) in [(0, 399), (10, 28), (100, 280), (5, 6), (200, 230)] {
            for mix in [0.0, 0.3, 0.5, 1.0] {
                for n in [2, 5, 9, 15] {
                    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
                    sample_times(start, end, &arc, mix, &mut a);
                    reference(start, end, &arc, mix, &mut b);
                    assert_eq!(a, b, "{start}..{end} mix {mix} n {n}");
                }
            }
        }
    }

    #[test]
    fn even_in_time_without_arc() {
        let arc = vec![0.0; 11];
        let mut t = [0.0; 5];
        sample_times(2, 10, &arc, 0.5, &mut t);
        assert_eq!(t, [2.0, 4.0, 6.0, 8.0, 10.0]);
    }

    #[test]
    fn pure_arc_follows_movement() {
        // All movement happens between frames 0 and 1; frames 1..=4 are still.
        let arc = vec![0.0, 1.0, 1.0, 1.0, 1.0];
        let mut t = [0.0; 3];
        sample_times(0, 4, &arc, 1.0, &mut t);
        assert!((t[1] - 0.5).abs() < 1e-12, "{t:?}");
        assert_eq!(t[2], 4.0);
        let mut m = [0.0; 3];
        sample_times(0, 4, &arc, 0.5, &mut m);
        assert!(m[1] > 0.5 && m[1] < 2.0, "{m:?}");
        assert!(m.windows(2).all(|w| w[0] <= w[1]));
    }
}
