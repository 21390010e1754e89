//! The boundary set B: extrema of the smoothed rotation elements.

use super::params::SegmentParams;
use crate::features::Part;
use crate::features::rotation::{swing, waist_frame};
use crate::skeleton::standard_body::Point;
use crate::standardise::StandardisedTake;

/// The joints whose rotations give a part's boundaries: the part's focus joint
/// ([`Part::focus_point`]); with `multi_focus`, the whole body also follows both
/// wrists and both ankles, so that arm-only and leg-only motions get boundaries.
pub fn focus_points(part: Part, multi_focus: bool) -> Vec<Point> {
    if multi_focus && part == Part::Whole {
        vec![
            Point::Waist,
            Point::RWrist,
            Point::LWrist,
            Point::RAnkle,
            Point::LAnkle,
        ]
    } else {
        vec![part.focus_point()]
    }
}

/// A joint's world rotation per frame, row-major 3x3 (the waist: its full frame;
/// other joints: the swing of their bone from the standard rest direction).
pub fn focus_rotation_series(take: &StandardisedTake, p: Point) -> Vec<[f64; 9]> {
    let child = match p {
        Point::Head => Some(Point::HeadTop),
        Point::RWrist => Some(Point::RHand),
        Point::LWrist => Some(Point::LHand),
        Point::RAnkle => Some(Point::RToe),
        Point::LAnkle => Some(Point::LToe),
        Point::RElbow => Some(Point::RWrist),
        Point::LElbow => Some(Point::LWrist),
        Point::RKnee => Some(Point::RAnkle),
        Point::LKnee => Some(Point::LAnkle),
        _ => None,
    };
    (0..take.n_frames)
        .map(|f| {
            let m = match child {
                Some(c) => swing(
                    c.standard_position() - p.standard_position(),
                    take.point(f, c) - take.point(f, p),
                ),
                None => waist_frame(
                    take.point(f, Point::NeckBase) - take.point(f, Point::Waist),
                    take.point(f, Point::LHip) - take.point(f, Point::RHip),
                ),
            };
            let r = m.transpose();
            [
                r.x_axis.x, r.x_axis.y, r.x_axis.z, r.y_axis.x, r.y_axis.y, r.y_axis.z, r.z_axis.x,
                r.z_axis.y, r.z_axis.z,
            ]
        })
        .collect()
}

/// Gaussian smoothing with edge clamping; sigma in frames (0 copies).
pub fn gaussian_smooth(x: &[f64], sigma: f64) -> Vec<f64> {
    if sigma <= 0.0 || x.len() < 2 {
        return x.to_vec();
    }
    let half = (3.0 * sigma).ceil() as isize;
    let w: Vec<f64> = (-half..=half)
        .map(|k| (-0.5 * (k as f64 / sigma).powi(2)).exp())
        .collect();
    let sum: f64 = w.iter().sum();
    let n = x.len() as isize;
    (0..n)
        .map(|i| {
            let mut acc = 0.0;
            for (k, wk) in (-half..=half).zip(&w) {
                let j = (i + k).clamp(0, n - 1) as usize;
                acc += wk * x[j];
            }
            acc / sum
        })
        .collect()
}

/// Frames of the strict local extrema of `x` (plateaus count once, at their middle).
pub fn extrema(x: &[f64]) -> Vec<usize> {
    let mut out = Vec::new();
    let n = x.len();
    if n < 3 {
        return out;
    }
    let eps = 1e-9;
    let mut prev_sign = 0i8;
    let mut plateau_start = 0usize;
    for i in 1..n {
        let d = x[i] - x[i - 1];
        let s = if d > eps {
            1
        } else if d < -eps {
            -1
        } else {
            0
        };
        if s == 0 {
            continue;
        }
        if prev_sign != 0 && s != prev_sign {
            out.push((plateau_start + i - 1) / 2);
        }
        prev_sign = s;
        plateau_start = i;
    }
    out
}

/// Sorted, de-duplicated boundaries; runs spanning less than `t_min` frames
/// merge into their mean (repeated until no two are that close).
pub fn merge_close(mut b: Vec<usize>, t_min: f64) -> Vec<usize> {
    b.sort_unstable();
    b.dedup();
    loop {
        let mut out: Vec<usize> = Vec::with_capacity(b.len());
        let mut changed = false;
        let mut i = 0;
        while i < b.len() {
            let mut j = i;
            // A cluster spans less than t_min from its first member (no chaining:
            // dense boundaries must not collapse into one).
            while j + 1 < b.len() && ((b[j + 1] - b[i]) as f64) < t_min {
                j += 1;
            }
            if j > i {
                changed = true;
                let mean = b[i..=j].iter().sum::<usize>() as f64 / (j - i + 1) as f64;
                out.push(mean.round() as usize);
            } else {
                out.push(b[i]);
            }
            i = j + 1;
        }
        out.dedup();
        if !changed {
            return out;
        }
        b = out;
    }
}

/// The boundary set B of a take for one part.
pub fn boundaries(take: &StandardisedTake, part: Part, params: &SegmentParams) -> Vec<usize> {
    let sigma = SegmentParams::scaled(params.sigma, take.fps);
    let mut b = Vec::new();
    for p in focus_points(part, params.multi_focus) {
        let series = focus_rotation_series(take, p);
        for e in 0..9 {
            let x: Vec<f64> = series.iter().map(|m| m[e]).collect();
            b.extend(extrema(&gaussian_smooth(&x, sigma)));
        }
    }
    if params.take_ends && take.n_frames > 0 {
        b.push(0);
        b.push(take.n_frames - 1);
    }
    merge_close(b, SegmentParams::scaled(params.t_min, take.fps))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extrema_of_a_sine() {
        let x: Vec<f64> = (0..100)
            .map(|i| (i as f64 * std::f64::consts::PI / 25.0).sin())
            .collect();
        let e = extrema(&x);
        assert_eq!(e.len(), 4, "{e:?}");
        assert!((e[0] as i64 - 12).abs() <= 1);
    }

    #[test]
    fn close_boundaries_merge() {
        assert_eq!(
            merge_close(vec![10, 12, 11, 40, 40, 90], 5.0),
            vec![11, 40, 90]
        );
        // No chaining: evenly dense boundaries stay t_min apart.
        let m = merge_close((0..100).step_by(2).collect(), 5.0);
        assert!(
            m.len() > 10 && m.windows(2).all(|w| w[1] - w[0] >= 5),
            "{m:?}"
        );
    }

    #[test]
    fn smoothing_keeps_constants() {
        let s = gaussian_smooth(&[2.0; 20], 3.0);
        assert!(s.iter().all(|v| (v - 2.0).abs() < 1e-12));
    }
}
