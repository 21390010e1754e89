//! Automatic segmentation of long takes into candidate basic motions
//! (method.md section 8).
//!
//! The focused joint's rotation (the wrist for an arm, the head for the head,
//! the waist otherwise; see [`Part::focus_point`]) is followed as a 3x3 matrix in
//! the world frame; each of its 9 elements is smoothed with a Gaussian and the
//! frames of their extrema form the boundary set B. Duplicates go, boundaries
//! closer than `t_min` merge into their mean, and every pair `b_i < b_j` with
//! `f_min <= b_j - b_i <= f_max` is a candidate. Frame parameters are given at
//! 30 fps and scaled to the take's rate.

pub mod boundaries;
pub mod candidates;
pub mod params;
pub mod suppress;

pub use boundaries::{boundaries, focus_rotation_series};
pub use candidates::{Candidate, candidates};
pub use params::{SegmentParams, SegmentParamsError};
pub use suppress::{suppress_overlaps, survivors};

use crate::features::Part;
use crate::standardise::StandardisedTake;

/// Candidates of one take for one part (the simple call).
pub fn segment_take(take: &StandardisedTake, part: Part, params: &SegmentParams) -> Vec<Candidate> {
    let b = boundaries(take, part, params);
    candidates(&b, take.fps, params)
}

/// Interval agreement of eq 15: `2 (min(a2,b2) - max(a1,b1)) / (a2 - a1 + b2 - b1)`;
/// 1 for identical intervals, 0 for touching ones, negative for disjoint ones.
/// Frames are inclusive; both intervals of zero length give 1 when equal.
pub fn agreement(a: (usize, usize), b: (usize, usize)) -> f64 {
    let (a1, a2) = (a.0 as f64, a.1 as f64);
    let (b1, b2) = (b.0 as f64, b.1 as f64);
    let den = a2 - a1 + b2 - b1;
    if den <= 0.0 {
        return if a == b { 1.0 } else { -1.0 };
    }
    2.0 * (a2.min(b2) - a1.max(b1)) / den
}

#[cfg(test)]
mod tests {
    use super::agreement;

    #[test]
    fn agreement_of_eq_15() {
        assert_eq!(agreement((10, 20), (10, 20)), 1.0);
        assert_eq!(agreement((0, 10), (10, 20)), 0.0);
        assert!(agreement((0, 10), (20, 30)) < 0.0);
        assert!((agreement((0, 10), (5, 15)) - 0.5).abs() < 1e-12);
    }
}
