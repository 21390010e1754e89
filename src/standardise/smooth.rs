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
//! that median is `0.6745 * sqrt(6) * sigma`. Smoothing is a zero-phase
//! Gaussian of `KERNEL_FRAMES_PER_MM * sigma_mm` frames at 30 fps (scaled with
//! the frame rate, capped at [`MAX_SIGMA_S`]), renormalised at the ends.

use crate::formats::sensors::{Segment, SensorTake};
use crate::skeleton::standard_body::N_POINTS;
use glam::DVec3;

/// Kernel standard deviation, frames at 30 fps, per mm of estimated noise.
pub const KERNEL_FRAMES_PER_MM: f64 = 0.4;
/// Noise below this (mm) is not smoothed.
pub const MIN_NOISE_MM: f64 = 1.0;
/// Largest kernel standard deviation, seconds.
pub const MAX_SIGMA_S: f64 = 0.1;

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

/// Kernel standard deviation in frames for `noise_mm` at `fps` (0: none).
pub fn kernel_frames(noise_mm: f64, fps: f64) -> f64 {
    if noise_mm.is_nan() || noise_mm < MIN_NOISE_MM || !fps.is_finite() || fps <= 0.0 {
        return 0.0;
    }
    (KERNEL_FRAMES_PER_MM * noise_mm * fps / 30.0).min(MAX_SIGMA_S * fps)
}

/// Smooths every point's trajectory with a Gaussian of `sigma` frames.
pub fn smooth_points(points: &mut [[DVec3; N_POINTS]], sigma: f64) {
    if sigma.is_nan() || sigma <= 0.05 || points.len() < 2 {
        return;
    }
    let half = (3.0 * sigma).ceil() as isize;
    let kernel: Vec<f64> = (-half..=half)
        .map(|i| (-(i as f64).powi(2) / (2.0 * sigma * sigma)).exp())
        .collect();
    let src = points.to_vec();
    let n = src.len() as isize;
    for (f, out) in points.iter_mut().enumerate() {
        let mut acc = [DVec3::ZERO; N_POINTS];
        let mut wsum = 0.0;
        for (k, w) in kernel.iter().enumerate() {
            let g = f as isize + k as isize - half;
            if g < 0 || g >= n {
                continue;
            }
            for (a, p) in acc.iter_mut().zip(&src[g as usize]) {
                *a += *p * *w;
            }
            wsum += w;
        }
        for (o, a) in out.iter_mut().zip(acc) {
            *o = a / wsum;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothing_keeps_a_line_and_a_constant() {
        let mut pts: Vec<[DVec3; N_POINTS]> = (0..50)
            .map(|f| [DVec3::new(f as f64 * 0.01, 1.0, 0.0); N_POINTS])
            .collect();
        let before = pts.clone();
        smooth_points(&mut pts, 2.0);
        for f in 8..42 {
            assert!((pts[f][0] - before[f][0]).length() < 1e-12);
        }
        assert_eq!(kernel_frames(0.2, 30.0), 0.0);
        assert!((kernel_frames(5.0, 30.0) - 2.0).abs() < 1e-12);
    }
}
