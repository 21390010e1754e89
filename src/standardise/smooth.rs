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
//! averaged over up to a second either side, a waving hand over a frame or two. (Before
//! 2026-12-23 one Gaussian of 0.4 frames per mm of noise, at most 0.1 s, for
//! every point: it halved a 3 Hz wave and still left a slow take's jitter to
//! the clock; measured in the README, "Sensor sessions".)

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
const LADDER_30FPS: [f64; 10] = [1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0, 24.0, 32.0];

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
// `p` indexes the inner array of every frame, not `points` itself.
#[allow(clippy::needless_range_loop)]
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
    let pad = (*ladder.last().unwrap()).min(n - 1);
    let ladder: Vec<usize> = ladder.into_iter().filter(|&h| h <= pad + 1).collect();
    let se: Vec<f64> = ladder
        .iter()
        .map(|&h| {
            let h = h as f64;
            noise_m * ((2.0 * h * h + 1.0) / (3.0 * h * h * h)).sqrt()
        })
        .collect();
    let m = n + 2 * pad;
    let nl = ladder.len();
    let mut y = vec![0.0f64; m];
    let mut s1 = vec![0.0f64; m + 1];
    let mut s2 = vec![0.0f64; m + 1];
    // est[(axis * nl + k) * n + f]: level k's local mean of one axis at frame f.
    let mut est = vec![0.0f64; 3 * nl * n];
    let mut level = vec![0usize; n];
    for p in 0..N_POINTS {
        level.iter_mut().for_each(|l| *l = nl - 1);
        for axis in 0..3 {
            let x = |f: usize| points[f][p].to_array()[axis];
            for (i, v) in y.iter_mut().enumerate() {
                *v = if i < pad {
                    2.0 * x(0) - x(pad - i)
                } else if i >= pad + n {
                    2.0 * x(n - 1) - x(2 * (n - 1) + pad - i)
                } else {
                    x(i - pad)
                };
            }
            for i in 0..m {
                s1[i + 1] = s1[i] + y[i];
            }
            for (k, &h) in ladder.iter().enumerate() {
                // b[i]: the box of length h ending at i; s2: the prefix of b.
                for i in 0..m {
                    let b = if i + 1 >= h {
                        s1[i + 1] - s1[i + 1 - h]
                    } else {
                        0.0
                    };
                    s2[i + 1] = s2[i] + b;
                }
                let inv = 1.0 / (h * h) as f64;
                let row = &mut est[(axis * nl + k) * n..(axis * nl + k + 1) * n];
                for (f, e) in row.iter_mut().enumerate() {
                    let c = f + pad;
                    *e = (s2[c + h] - s2[c]) * inv;
                }
            }
            for (f, l) in level.iter_mut().enumerate() {
                let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
                let mut chosen = 0;
                for k in 0..nl {
                    let e = est[(axis * nl + k) * n + f];
                    lo = lo.max(e - gamma * se[k]);
                    hi = hi.min(e + gamma * se[k]);
                    if lo > hi {
                        break;
                    }
                    chosen = k;
                }
                *l = (*l).min(chosen);
            }
        }
        for (f, &l) in level.iter().enumerate() {
            points[f][p] = DVec3::new(
                est[l * n + f],
                est[(nl + l) * n + f],
                est[(2 * nl + l) * n + f],
            );
        }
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

    /// The bug this smoother fixes: a slow take's jitter ran its arc-length
    /// clock (dance-short's noisy features 0.328 from its BVH import).
    #[test]
    fn a_slow_noisy_point_keeps_its_arc_length() {
        // 10 cm over 10 s at 30 fps, 5 mm noise per axis: the raw arc is about
        // 300 x 11 mm = 3.3 m.
        let clean = track(300, |f| DVec3::new(0.1 * f as f64 / 300.0, 1.0, 0.0));
        let mut pts = noisy(&clean, 0.005, 7);
        assert!(arc(&pts, 0) > 2.0);
        smooth_points_adaptive(&mut pts, 0.005, 30.0, ICI_GAMMA);
        let a = arc(&pts, 0);
        assert!(a < 0.2, "arc {a} m against the clean 0.1 m");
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
        // The wave is not flattened: a Gaussian of 2 frames (the smoothing this
        // replaced) halves it, about 0.04 m rms off. Measured 0.010 m (the raw
        // samples: 0.0087 m, so the peaks' bias is about the noise).
        let after = rms(&pts, &clean, 0);
        assert!(after < 0.015, "rms {after}");
        let peak = pts.iter().map(|p| p[0].x).fold(f64::MIN, f64::max);
        assert!(peak > 0.09, "peak {peak}");
    }
}
