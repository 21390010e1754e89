//! Dynamic time warping over standardised joint positions: the classic
//! query-by-example baseline that the shipped similarities are measured against,
//! and the refining stage of the shipped query by example ([`refine`]): DTW over
//! every motion is far too slow for a library (a few ms per pair for a long
//! example), but over the few best hits of the compact scan it is cheap.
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

/// Hits of the compact scan that DTW re-orders (fixed before measuring).
pub const REFINE_TOP: usize = 100;

/// The refinement the shipped query by example uses (`None`: the scan alone),
/// chosen by the rule of [`crate::index::similar::DEFAULT_METHOD`].
pub const DEFAULT_REFINE: Option<Refine> = Some(Refine::Sum);

/// How a refined ranking orders the scan's best hits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refine {
    /// By DTW cost alone (lowest first).
    Dtw,
    /// By the sum of the scan score and minus the DTW cost, each standardised
    /// (mean 0, sd 1) over the refined hits.
    Sum,
}

impl Refine {
    /// Name used in reports.
    pub fn name(self) -> &'static str {
        match self {
            Refine::Dtw => "dtw",
            Refine::Sum => "sum",
        }
    }
}

/// Values standardised to mean 0 and sd 1 over their finite members (sd 1
/// when they are all equal); infinities stay infinite.
fn standardised(v: &[f64]) -> Vec<f64> {
    let fin: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    let n = fin.len().max(1) as f64;
    let mean = fin.iter().sum::<f64>() / n;
    let var = fin.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    let sd = if var > 0.0 { var.sqrt() } else { 1.0 };
    v.iter().map(|x| (x - mean) / sd).collect()
}

/// The refined order of `hits` (scan score, DTW cost), the scan's best first:
/// (index into `hits`, key), highest key first. The key is minus the cost
/// ([`Refine::Dtw`]) or the scan score plus minus the cost ([`Refine::Sum`]),
/// each standardised over `hits`. Ties keep the scan order; costs that are not
/// finite go last.
pub fn refine(hits: &[(f32, f64)], how: Refine) -> Vec<(usize, f64)> {
    let cost = standardised(&hits.iter().map(|h| -h.1).collect::<Vec<_>>());
    let key: Vec<f64> = match how {
        Refine::Dtw => cost,
        Refine::Sum => {
            let scan = standardised(&hits.iter().map(|h| h.0 as f64).collect::<Vec<_>>());
            scan.iter().zip(cost).map(|(a, b)| a + b).collect()
        }
    };
    let key: Vec<f64> = key
        .into_iter()
        .map(|k| if k.is_nan() { f64::NEG_INFINITY } else { k })
        .collect();
    let mut order: Vec<usize> = (0..hits.len()).collect();
    order.sort_by(|&a, &b| key[b].total_cmp(&key[a]).then(a.cmp(&b)));
    order.into_iter().map(|i| (i, key[i])).collect()
}

/// Keys for the scan's hits past the refined ones (`rest`: their scan
/// scores, best first), so that one ranking's keys never rise: each gets the
/// lowest finite refined key, lowered by how far its scan score sits below the
/// last refined hit's, in the refined hits' scan-score sd (its DTW term is
/// taken as no better than the worst refined one's).
pub fn keys_past_refined(refined: &[(f32, f64)], keys: &[(usize, f64)], rest: &[f32]) -> Vec<f64> {
    let floor = keys
        .iter()
        .map(|k| k.1)
        .filter(|k| k.is_finite())
        .fold(f64::INFINITY, f64::min);
    let floor = if floor.is_finite() { floor } else { 0.0 };
    let scan: Vec<f64> = refined.iter().map(|h| h.0 as f64).collect();
    let n = scan.len().max(1) as f64;
    let mean = scan.iter().sum::<f64>() / n;
    let var = scan.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    let sd = if var > 0.0 { var.sqrt() } else { 1.0 };
    let last = scan.last().copied().unwrap_or(0.0);
    rest.iter()
        .map(|&s| floor - (last - s as f64).max(0.0) / sd)
        .collect()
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

    #[test]
    fn refine_orders_by_cost_or_by_the_standardised_sum() {
        // (scan score, DTW cost): the scan prefers 0, DTW prefers 2.
        let hits = [(0.9f32, 0.5), (0.5, 0.4), (0.1, 0.1), (0.8, f64::INFINITY)];
        let order = |v: Vec<(usize, f64)>| v.into_iter().map(|x| x.0).collect::<Vec<_>>();
        assert_eq!(order(refine(&hits, Refine::Dtw)), vec![2, 1, 0, 3]);
        let sum = refine(&hits, Refine::Sum);
        assert_eq!(
            sum.last().map(|x| x.0),
            Some(3),
            "an infinite cost goes last"
        );
        assert!(sum.windows(2).all(|w| w[0].1 >= w[1].1), "keys fall");
        // Equal costs: the scan decides.
        let tie = [(0.2f32, 0.3), (0.7, 0.3)];
        assert_eq!(order(refine(&tie, Refine::Sum)), vec![1, 0]);
        assert_eq!(order(refine(&tie, Refine::Dtw)), vec![0, 1]);
    }

    #[test]
    fn keys_past_the_refined_hits_never_rise() {
        let hits = [(0.9f32, 0.5), (0.8, 0.1), (0.6, 0.3)];
        let keys = refine(&hits, Refine::Sum);
        let rest = keys_past_refined(&hits, &keys, &[0.6, 0.5, 0.1]);
        let low = keys.iter().map(|k| k.1).fold(f64::INFINITY, f64::min);
        assert!(
            rest[0] <= low && rest.windows(2).all(|w| w[0] >= w[1]),
            "{rest:?}"
        );
        assert!(rest[1] < rest[0] && rest[2] < rest[1]);
    }
}
