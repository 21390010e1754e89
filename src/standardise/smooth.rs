//! Smoothing of sensor-derived point trajectories before features.
//!
//! Why: sensor jitter (millimetres of position noise, a degree of orientation
//! noise) adds frame-to-frame wiggle that the features' arc-length clock counts
//! as motion, so a noisy take looks longer and busier than its skeleton. The
//! skeletal path has no such noise, so smoothing is sized by the noise
//! measured in the file itself and is nil on clean input.
//!
//! Noise estimate: the median absolute second difference of the waist, chest
//! and head sensor positions (slow segments, so the motion's own acceleration
//! contributes little), per axis; for white noise of standard deviation sigma
//! that median is `0.6745 * sqrt(6) * sigma`. Smoothing
//! ([`smooth_points_adaptive`]) picks, per point and frame, the widest kernel
//! whose estimate the noise cannot tell from the narrower ones': a still limb is
//! averaged over up to a second either side, a waving hand over a frame or two. (One
//! Gaussian of 0.4 frames per mm of noise, at most 0.1 s, for every point
//! halves a 3 Hz wave and still leaves a slow take's jitter; measured in
//! docs/performance.md, "Sensor sessions".)

use crate::formats::sensors::{Segment, SensorTake};
use crate::skeleton::standard_body::N_POINTS;
use glam::DVec3;

/// Noise below this (mm) is not smoothed.
pub const MIN_NOISE_MM: f64 = 1.0;

/// Estimated position noise of the take's sensors, mm (see the module doc).
pub fn noise_mm(take: &SensorTake) -> f64 {
    let n = take.n_frames;
    if n < 3 {
        return 0.0;
    }
    let mut d = Vec::with_capacity((n - 2) * 9);
    for s in [Segment::Waist, Segment::Chest, Segment::Head] {
        for f in 1..n - 1 {
            if take.interpolated.get(f).copied().unwrap_or(false) {
                continue;
            }
            let a = take.position(f - 1, s) - 2.0 * take.position(f, s) + take.position(f + 1, s);
            d.extend([a.x.abs(), a.y.abs(), a.z.abs()]);
        }
    }
    if d.is_empty() {
        return 0.0;
    }
    let m = d.len() / 2;
    let (_, med, _) = d.select_nth_unstable_by(m, |a, b| a.total_cmp(b));
    let v = *med / (0.6745 * 6f64.sqrt()) * 1000.0;
    if v.is_finite() { v } else { 0.0 }
}

/// Threshold of the intersection-of-confidence-intervals rule, standard errors
/// (2: the rule's usual value; 1.5 and 3 measured on the development takes of
/// `tests/sensors_dev.rs` gave the same or worse).
pub const ICI_GAMMA: f64 = 2.0;

/// Half-widths of the ladder of triangular kernels, frames at 30 fps (a
/// half-width h weights frame offsets i by h - |i|; h = 1 is the raw sample).
/// Doubling steps: on the development takes (`tests/sensors_dev.rs`) as good as
/// ten steps (1, 2, 3, 4, 6, 8, 12, 16, 24, 32: noisy mean 0.197 both, worst
/// 0.384 against 0.360) at 60 % of the cost.
const LADDER_30FPS: [f64; 6] = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0];

/// Frames smoothed per block: the prefix sums restart in each block, relative to
/// its first frame, so their rounding does not grow with the take's length.
const BLOCK_FRAMES: usize = 4096;

/// Noise-adaptive smoothing: each point's trajectory, frame by frame, takes the
/// widest triangular kernel of the ladder whose local mean still agrees with
/// every narrower one within `gamma` standard errors (the ICI rule of
/// Goldenshluger and Nemirovski / Katkovnik), per axis, the narrowest of the
/// three axes' choices for the point.
///
/// Why: a fixed kernel either leaves the jitter of a still limb, which the
/// arc-length clock counts as motion, or flattens a fast wave. Here a still or
/// slowly moving point is averaged over up to a second, a waving hand over a
/// frame or two. `noise_m` is the position noise's standard deviation per axis,
/// metres; at or below zero nothing changes. The ends are padded by odd
/// reflection (a straight line continues).
///
/// Cost: a triangle of any width is three reads of the second prefix sum
/// (`P[c+h+1] - 2 P[c+1] + P[c+1-h]`), so each frame pays only for the levels the
/// rule visits; memory is one block's sums.
pub fn smooth_points_adaptive(
    points: &mut [[DVec3; N_POINTS]],
    noise_m: f64,
    fps: f64,
    gamma: f64,
) {
    let n = points.len();
    if noise_m.is_nan() || noise_m <= 0.0 || !fps.is_finite() || fps <= 0.0 || n < 3 {
        return;
    }
    let mut ladder: Vec<usize> = Vec::with_capacity(LADDER_30FPS.len());
    for h in LADDER_30FPS {
        let h = ((h * fps / 30.0).round() as usize).max(1);
        if ladder.last() != Some(&h) {
            ladder.push(h);
        }
    }
    let pad = ladder.last().map_or(0, |&h| h - 1).min(n - 1);
    ladder.retain(|&h| h <= pad + 1);
    // Per level: half-width, 1 / (sum of weights) = 1 / h^2, and the
    // interval's half-length gamma * se.
    let inv: Vec<f64> = ladder.iter().map(|&h| 1.0 / (h * h) as f64).collect();
    let half: Vec<f64> = ladder
        .iter()
        .map(|&h| {
            let h = h as f64;
            gamma * noise_m * ((2.0 * h * h + 1.0) / (3.0 * h * h * h)).sqrt()
        })
        .collect();
    let block = BLOCK_FRAMES.min(n);
    let src = points.to_vec();
    let x = |e: isize, p: usize| -> DVec3 {
        // Point p at frame e of the trajectory extended by odd reflection.
        let last = n as isize - 1;
        if e < 0 {
            2.0 * src[0][p] - src[(-e) as usize][p]
        } else if e > last {
            2.0 * src[n - 1][p] - src[(2 * last - e) as usize][p]
        } else {
            src[e as usize][p]
        }
    };
    // prefix[axis][k + 1] = sum of s1[0..=k], s1[t + 1] = sum of y[0..=t], y the
    // block's extended trajectory minus its first frame.
    let mut prefix = [(); 3].map(|_| vec![0.0f64; block + 2 * pad + 2]);
    let mut a = 0;
    while a < n {
        let b = (a + block).min(n);
        let w = b - a + 2 * pad;
        for p in 0..N_POINTS {
            let origin = src[a][p];
            let mut s1 = DVec3::ZERO;
            for t in 0..w {
                s1 += x((a + t) as isize - pad as isize, p) - origin;
                for (axis, pre) in prefix.iter_mut().enumerate() {
                    pre[t + 2] = pre[t + 1] + s1[axis];
                }
            }
            if !prefix.iter().all(|pre| pre[w + 1].is_finite()) {
                // A non-finite sample would spread through every sum after it:
                // this point keeps its raw samples in this block.
                continue;
            }
            for (f, out) in points[a..b].iter_mut().enumerate() {
                let c = f + pad;
                let mut lo = [f64::NEG_INFINITY; 3];
                let mut hi = [f64::INFINITY; 3];
                let mut kept = [0.0f64; 3];
                'levels: for (k, (&h, (&scale, &r))) in
                    ladder.iter().zip(inv.iter().zip(&half)).enumerate()
                {
                    let mut e = [0.0f64; 3];
                    for axis in 0..3 {
                        let pre = &prefix[axis];
                        e[axis] = (pre[c + h + 1] - 2.0 * pre[c + 1] + pre[c + 1 - h]) * scale;
                        lo[axis] = lo[axis].max(e[axis] - r);
                        hi[axis] = hi[axis].min(e[axis] + r);
                        if lo[axis] > hi[axis] && k > 0 {
                            break 'levels;
                        }
                    }
                    kept = e;
                }
                out[p] = origin + DVec3::from_array(kept);
            }
        }
        a = b;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic normal generator (Box-Muller over an LCG), so the
    /// tests need nothing above this layer.
    struct Normal(u64);

    impl Normal {
        fn uniform(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }

        fn sample(&mut self) -> f64 {
            let (u, v) = (self.uniform(), self.uniform());
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        }
    }

    fn track(n: usize, f: impl Fn(usize) -> DVec3) -> Vec<[DVec3; N_POINTS]> {
        (0..n).map(|i| [f(i); N_POINTS]).collect()
    }

    fn noisy(clean: &[[DVec3; N_POINTS]], sigma: f64, seed: u64) -> Vec<[DVec3; N_POINTS]> {
        let mut rng = Normal(seed);
        clean
            .iter()
            .map(|pts| {
                pts.map(|p| p + DVec3::new(rng.sample(), rng.sample(), rng.sample()) * sigma)
            })
            .collect()
    }

    fn arc(pts: &[[DVec3; N_POINTS]], p: usize) -> f64 {
        pts.windows(2).map(|w| (w[1][p] - w[0][p]).length()).sum()
    }

    fn rms(a: &[[DVec3; N_POINTS]], b: &[[DVec3; N_POINTS]], p: usize) -> f64 {
        let s: f64 = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x[p] - y[p]).length_squared())
            .sum();
        (s / a.len() as f64).sqrt()
    }

    #[test]
    fn a_straight_line_is_kept_to_the_ends() {
        let mut pts = track(80, |f| DVec3::new(f as f64 * 0.01, 1.0, -0.002 * f as f64));
        let before = pts.clone();
        smooth_points_adaptive(&mut pts, 0.005, 30.0, ICI_GAMMA);
        for (a, b) in pts.iter().zip(&before) {
            assert!((a[3] - b[3]).length() < 1e-9, "{:?} vs {:?}", a[3], b[3]);
        }
    }

    /// Blocks restart their sums: a take longer than a block is smoothed as
    /// the same frames are when they fit in one.
    #[test]
    fn a_take_longer_than_a_block_is_smoothed_the_same() {
        let n = BLOCK_FRAMES + 700;
        let clean = track(n, |f| {
            let t = f as f64 / 30.0;
            DVec3::new(
                (0.7 * t).sin() * 0.3,
                1.0 + 0.05 * (2.1 * t).cos(),
                0.001 * f as f64,
            )
        });
        let raw = noisy(&clean, 0.005, 5);
        let mut long = raw.clone();
        smooth_points_adaptive(&mut long, 0.005, 30.0, ICI_GAMMA);
        // The frames around the block boundary, smoothed within a short take
        // cut well inside: only rounding may differ.
        let (lo, hi) = (BLOCK_FRAMES - 300, BLOCK_FRAMES + 300);
        let mut short = raw[lo - 100..hi + 100].to_vec();
        smooth_points_adaptive(&mut short, 0.005, 30.0, ICI_GAMMA);
        for f in lo..hi {
            let d = (long[f][2] - short[f - lo + 100][2]).length();
            assert!(d < 1e-9, "frame {f}: {d}");
        }
        let e = rms(&long, &clean, 2);
        // Measured 0.0048 m (the raw samples 0.0087 m).
        assert!(e < 0.006, "rms {e}");
    }

    #[test]
    fn a_non_finite_sample_leaves_its_point_raw_and_the_others_smoothed() {
        let clean = track(120, |_| DVec3::new(0.0, 1.0, 0.0));
        let mut pts = noisy(&clean, 0.005, 9);
        pts[50][4].x = f64::NAN;
        let raw = pts.clone();
        smooth_points_adaptive(&mut pts, 0.005, 30.0, ICI_GAMMA);
        assert!(pts[50][4].x.is_nan());
        assert_eq!(pts[10][4], raw[10][4]);
        assert!(pts.iter().all(|f| f[5].is_finite()));
        assert!(rms(&pts, &clean, 5) < rms(&raw, &clean, 5) / 2.0);
    }

    #[test]
    fn no_noise_changes_nothing() {
        let mut pts = noisy(&track(40, |_| DVec3::ONE), 0.01, 3);
        let before = pts.clone();
        smooth_points_adaptive(&mut pts, 0.0, 30.0, ICI_GAMMA);
        assert_eq!(pts, before);
        smooth_points_adaptive(&mut pts, f64::NAN, 30.0, ICI_GAMMA);
        assert_eq!(pts, before);
        let mut two = pts[..2].to_vec();
        smooth_points_adaptive(&mut two, 0.005, 30.0, ICI_GAMMA);
        assert_eq!(two, before[..2]);
    }

    /// Regression: a slow take's jitter must not run its arc-length clock
    /// (where it does, dance-short's noisy features are 0.328 from its BVH
    /// import).
    #[test]
    fn a_slow_noisy_point_keeps_its_arc_length() {
        // 10 cm over 10 s at 30 fps, 5 mm noise per axis: the raw arc is about
        // 300 x 11 mm = 3.3 m.
        let clean = track(300, |f| DVec3::new(0.1 * f as f64 / 300.0, 1.0, 0.0));
        let mut pts = noisy(&clean, 0.005, 7);
        assert!(arc(&pts, 0) > 2.0);
        smooth_points_adaptive(&mut pts, 0.005, 30.0, ICI_GAMMA);
        let a = arc(&pts, 0);
        // Measured 0.206 m: the steps between kernel widths are most of it.
        assert!(a < 0.25, "arc {a} m against the clean 0.1 m");
        assert!(rms(&pts, &clean, 0) < 0.002);
    }

    #[test]
    fn a_fast_wave_keeps_its_amplitude() {
        // 3 Hz, 10 cm amplitude at 30 fps (a waving hand), 5 mm noise.
        let clean = track(240, |f| {
            let t = f as f64 / 30.0;
            DVec3::new(0.1 * (std::f64::consts::TAU * 3.0 * t).sin(), 1.2, 0.0)
        });
        let mut pts = noisy(&clean, 0.005, 11);
        smooth_points_adaptive(&mut pts, 0.005, 30.0, ICI_GAMMA);
        // The wave is not flattened: a fixed Gaussian of 2 frames (one width for
        // every point) halves it, about 0.04 m rms off. Measured 0.010 m (the raw
        // samples: 0.0087 m, so the peaks' bias is about the noise).
        let after = rms(&pts, &clean, 0);
        assert!(after < 0.015, "rms {after}");
        let peak = pts.iter().map(|p| p[0].x).fold(f64::MIN, f64::max);
        assert!(peak > 0.09, "peak {peak}");
    }
}
