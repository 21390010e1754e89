//! Pose statistics of a motion: per value of the DTW pose (the 20 standard-body
//! points relative to the waist, in the facing frame, metres; see
//! [`crate::features::dtw`]), its mean and its standard deviation over the
//! motion's poses.
//!
//! Why: the feature vector resamples a motion at a fixed number of points, so
//! an example holding several repetitions of an exercise and a candidate
//! holding one are different vectors, and so are their dictionary rows. Means
//! and spreads over time do not depend on how many cycles a span holds, nor on
//! its speed: they say where the limbs are and how far they travel. They say
//! nothing about order, which DTW, the refining stage, adds.

use super::dtw::{POSE, PoseSeq};

/// Values of a pose-statistics vector: [`POSE`] means, then [`POSE`] standard
/// deviations (metres).
pub const POSE_STATS: usize = 2 * POSE;

/// The mean and the standard deviation (population, over the poses) of each
/// value of `seq`; zeros for an empty sequence.
pub fn pose_stats(seq: &PoseSeq) -> [f32; POSE_STATS] {
    let mut sum = [0f64; POSE];
    let mut sq = [0f64; POSE];
    for pose in seq.data.chunks_exact(POSE) {
        for (k, &v) in pose.iter().enumerate() {
            sum[k] += v as f64;
            sq[k] += v as f64 * v as f64;
        }
    }
    let n = seq.data.len() / POSE;
    let mut out = [0f32; POSE_STATS];
    if n == 0 {
        return out;
    }
    let n = n as f64;
    for k in 0..POSE {
        let mean = sum[k] / n;
        out[k] = mean as f32;
        out[POSE + k] = (sq[k] / n - mean * mean).max(0.0).sqrt() as f32;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cycles(reps: usize) -> PoseSeq {
        // One value swings 0 -> 1 -> 0 per repetition; the others stay still.
        let per = 8;
        let mut data = Vec::new();
        for f in 0..reps * per {
            let phase = (f % per) as f32 / per as f32;
            let v = 1.0 - (2.0 * phase - 1.0).abs();
            let mut pose = [0.25f32; POSE];
            pose[0] = v;
            data.extend_from_slice(&pose);
        }
        PoseSeq {
            frames: reps * per,
            data,
        }
    }

    #[test]
    fn statistics_do_not_depend_on_the_repetitions() {
        let one = pose_stats(&cycles(1));
        let five = pose_stats(&cycles(5));
        for (a, b) in one.iter().zip(&five) {
            assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        }
        assert!((one[0] - 0.5).abs() < 1e-6, "mean of the swing");
        assert!(one[POSE] > 0.2, "the swing's spread");
        assert_eq!(one[1], 0.25);
        assert_eq!(one[POSE + 1], 0.0, "a still value has no spread");
    }

    #[test]
    fn an_empty_sequence_has_zero_statistics() {
        let empty = PoseSeq {
            frames: 0,
            data: Vec::new(),
        };
        assert!(pose_stats(&empty).iter().all(|&v| v == 0.0));
    }
}
