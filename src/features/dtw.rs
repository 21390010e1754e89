//! Dynamic time warping over standardised joint positions: the classic
//! query-by-example baseline that the shipped similarities are measured against,
//! and the distance of the shipped query by example's refining stage
//! (`index::refine`): DTW over every motion is far too slow for a library (a few
//! ms per pair for a long example), but over the few best hits of the compact
//! scan it is cheap.
//!
//! A clip becomes a sequence of poses sampled at [`DTW_FPS`]: the 20 standard-body
//! points of each frame relative to that frame's waist, turned about the vertical
//! into that frame's facing (so where and which way the performer stands does not
//! count), metres. Frames are compared by Euclidean distance; the warping path is
//! kept within a Sakoe-Chiba band; the cost is the path's summed distance divided
//! by `n + m`, so clips of different lengths compare.

use crate::features::rotation::facing_yaw;
use crate::skeleton::standard_body::{N_POINTS, Point};
use crate::standardise::StandardisedTake;
use glam::{DMat3, DVec3};

/// Pose samples per second of a DTW sequence (fixed before measuring).
pub const DTW_FPS: f64 = 10.0;

/// Sakoe-Chiba band radius as a share of the longer sequence (fixed before
/// measuring); the band is widened to the length difference when that is larger.
pub const BAND: f64 = 0.1;

/// Values per pose.
pub const POSE: usize = 3 * N_POINTS;

/// Most poses a sequence has: a span longer than 60 s at [`DTW_FPS`] is
/// sampled at this many evenly spaced frames instead, so one comparison costs
/// at most `MAX_POSES^2` frame distances whatever a library's takes hold (an
/// unnamed take is one motion as long as the take). Every clip of the
/// query-by-example protocols is shorter (the longest, a mocap6 segment, is
/// 10.8 s).
pub const MAX_POSES: usize = 600;

/// A pose sequence (`frames x POSE`, metres).
#[derive(Debug, Clone, PartialEq)]
pub struct PoseSeq {
    /// Poses.
    pub frames: usize,
    /// Row-major values.
    pub data: Vec<f32>,
}

/// The pose sequence of frames `start..=end` of `take`, sampled at `fps`
/// (nearest frames; at least one pose). Frames past the take are clamped.
pub fn pose_sequence(take: &StandardisedTake, start: usize, end: usize, fps: f64) -> PoseSeq {
    let last = take.n_frames.saturating_sub(1);
    let (start, end) = (start.min(last), end.min(last).max(start.min(last)));
    let step = if fps > 0.0 && take.fps > 0.0 {
        (take.fps / fps).max(1.0)
    } else {
        1.0
    };
    let n = ((end - start) as f64 / step).floor() as usize + 1;
    let (n, step) = if n > MAX_POSES {
        (MAX_POSES, (end - start) as f64 / (MAX_POSES - 1) as f64)
    } else {
        (n, step)
    };
    let mut data = Vec::with_capacity(n * POSE);
    for k in 0..n {
        let f = (start + (k as f64 * step).round() as usize).min(end);
        let w = take.point(f, Point::Waist);
        let yaw = facing_yaw(take.point(f, Point::LHip), take.point(f, Point::RHip));
        let r = DMat3::from_rotation_y(-yaw);
        for p in Point::ALL {
            let v: DVec3 = r * (take.point(f, p) - w);
            data.extend([v.x as f32, v.y as f32, v.z as f32]);
        }
    }
    PoseSeq { frames: n, data }
}

fn frame_distance(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0f32; 4];
    for (x, y) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        for l in 0..4 {
            let d = x[l] - y[l];
            acc[l] += d * d;
        }
    }
    (acc[0] + acc[1] + acc[2] + acc[3]).sqrt()
}

/// DTW cost of two sequences (lower is more alike) with a band of `band` times
/// the longer length (at least the length difference, at least 1).
pub fn dtw(a: &PoseSeq, b: &PoseSeq, band: f64) -> f64 {
    let (n, m) = (a.frames, b.frames);
    if n == 0 || m == 0 {
        return f64::INFINITY;
    }
    let r = ((band * n.max(m) as f64).ceil() as usize)
        .max(n.abs_diff(m))
        .max(1);
    let inf = f32::INFINITY;
    let mut prev = vec![inf; m + 1];
    let mut cur = vec![inf; m + 1];
    prev[0] = 0.0;
    for i in 1..=n {
        cur.fill(inf);
        // Column j is matched to row i along the diagonal i * m / n.
        let centre = (i * m).div_ceil(n);
        let lo = centre.saturating_sub(r).max(1);
        let hi = (centre + r).min(m);
        let ai = &a.data[(i - 1) * POSE..i * POSE];
        for j in lo..=hi {
            let d = frame_distance(ai, &b.data[(j - 1) * POSE..j * POSE]);
            let best = prev[j - 1].min(prev[j]).min(cur[j - 1]);
            cur[j] = d + best;
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[m] as f64 / (n + m) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seq(values: &[f32]) -> PoseSeq {
        PoseSeq {
            frames: values.len(),
            data: values
                .iter()
                .flat_map(|&v| std::iter::repeat_n(v, POSE))
                .collect(),
        }
    }

    /// Regression: a like query compares the example with up to 100 hits by
    /// DTW, and an unnamed take's motion spans the whole take, so an hour at
    /// 10 fps would be 36,000 poses a side uncapped.
    #[test]
    fn long_spans_are_capped_short_ones_kept() {
        let n_frames = 120 * 60 * 10; // ten minutes at 120 fps
        let take = StandardisedTake {
            fps: 120.0,
            n_frames,
            points: (0..n_frames * N_POINTS)
                .map(|i| {
                    [
                        (i / N_POINTS) as f32 * 1e-3,
                        1.0,
                        (i % N_POINTS) as f32 * 0.01,
                    ]
                })
                .collect(),
            rest: Vec::new(),
            own_leg_m: 0.9,
            metres_per_unit: 1.0,
            body_map: String::new(),
            up_axis: "+y".into(),
            units: "m".into(),
            warnings: Vec::new(),
        };
        let long = pose_sequence(&take, 0, n_frames - 1, DTW_FPS);
        assert_eq!(long.frames, MAX_POSES);
        assert_eq!(long.data.len(), MAX_POSES * POSE);
        // Two seconds: 21 poses at 10 fps, as before.
        assert_eq!(pose_sequence(&take, 0, 240, DTW_FPS).frames, 21);
    }

    #[test]
    fn warping_absorbs_a_slower_copy() {
        let a = seq(&[0.0, 1.0, 2.0, 3.0, 2.0, 1.0]);
        let slow = seq(&[0.0, 0.0, 1.0, 1.0, 2.0, 2.0, 3.0, 3.0, 2.0, 2.0, 1.0, 1.0]);
        let other = seq(&[3.0, 3.0, 3.0, 0.0, 0.0, 0.0]);
        assert_eq!(dtw(&a, &a, BAND), 0.0);
        assert_eq!(dtw(&a, &slow, BAND), 0.0);
        assert!(dtw(&a, &other, BAND) > 0.5);
        // Symmetric for equal lengths.
        assert!((dtw(&a, &other, BAND) - dtw(&other, &a, BAND)).abs() < 1e-9);
    }
}
