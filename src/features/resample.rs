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
    let clock = |f: usize| (1.0 - mix) * (f - start) as f64 / span + mix * (arc[f] as f64 - a0) / total;
    let mut f = start;
    let mut uf = 0.0;
    for (k, o) in out.iter_mut().enumerate() {
        let target = k as f64 / (n - 1) as f64;
        // Advance to the frame interval [f, f+1] whose clock spans the target.
        while f + 1 < end && clock(f + 1) < target {
            f += 1;
            uf = clock(f);
        }
        let un = clock(f + 1);
        let frac = if un > uf { ((target - uf) / (un - uf)).clamp(0.0, 1.0) } else { 0.0 };
        *o = f as f64 + frac;
    }
    out[n - 1] = end as f64;
}

#[cfg(test)]
mod tests {
    use super::*;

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
