//! Scale standardisation (method.md section 2, "Scale").
//!
//! Every bone keeps its current direction and gets the standard body's length;
//! positions are rebuilt outward from the waist along [`Point::parent`]. The waist
//! trajectory itself is scaled by (standard leg length / own leg length), so a tall
//! performer's strides and jumps shrink to the standard body's.

use crate::skeleton::standard_body::{N_POINTS, Point, standard_leg_length};
use glam::DVec3;

/// Own leg length of one frame: hip-knee-ankle path, mean of both sides, metres.
pub fn leg_length(points: &[DVec3; N_POINTS]) -> f64 {
    let side = |h: Point, k: Point, a: Point| {
        (points[k.index()] - points[h.index()]).length()
            + (points[a.index()] - points[k.index()]).length()
    };
    0.5 * (side(Point::RHip, Point::RKnee, Point::RAnkle)
        + side(Point::LHip, Point::LKnee, Point::LAnkle))
}

/// Rebuilds one frame on the standard body. `waist_scale` multiplies the waist
/// position (standard leg / own leg). A zero-length bone takes the standard
/// body's rest direction.
pub fn rebuild_standard(points: &[DVec3; N_POINTS], waist_scale: f64) -> [DVec3; N_POINTS] {
    let mut out = [DVec3::ZERO; N_POINTS];
    for p in Point::ALL {
        out[p.index()] = match p.parent() {
            None => points[p.index()] * waist_scale,
            Some(q) => {
                let d = points[p.index()] - points[q.index()];
                let dir = d
                    .try_normalize()
                    .unwrap_or_else(|| (p.standard_position() - q.standard_position()).normalize());
                out[q.index()] + dir * p.standard_bone_length()
            }
        };
    }
    out
}

/// Waist scale for a take whose median leg length is `own_leg_m`.
pub fn waist_scale(own_leg_m: f64) -> f64 {
    if own_leg_m.is_finite() && own_leg_m > 1e-6 {
        standard_leg_length() / own_leg_m
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rebuilt_bones_have_standard_lengths_and_directions() {
        // A body twice the standard size, everything else equal.
        let mut big = [DVec3::ZERO; N_POINTS];
        for p in Point::ALL {
            big[p.index()] = p.standard_position() * 2.0;
        }
        let s = waist_scale(leg_length(&big));
        assert!((s - 0.5).abs() < 1e-12);
        let out = rebuild_standard(&big, s);
        for p in Point::ALL {
            assert!(
                (out[p.index()] - p.standard_position()).length() < 1e-9,
                "{p:?}"
            );
        }
    }
}
