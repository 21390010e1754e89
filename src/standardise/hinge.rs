//! Hinge joints (knees, elbows): placing the centre on the hinge axis.
//!
//! Why: a joint turning about one axis only leaves its centre undetermined
//! along that axis (eqs 1-3 are satisfied by every point of it), and noise then
//! moves the least-squares solution freely along it. The calibration's weakest
//! eigen-direction `(v_c, v_l)` is the axis, seen from both sensors' frames
//! (`R_i v_c = R_j v_l` for an ideal hinge).
//!
//! The centre is placed where the axis meets the plane through the neighbouring
//! ball joint's centre perpendicular to the axis: the bones of a knee or elbow
//! run perpendicular to their flexion axis, so the hip (shoulder) centre, seen
//! from the thigh (upper-arm) sensor, and the ankle (wrist) centre, seen from
//! the shank (forearm) sensor, each give the position along the axis:
//! `t = -(c - h) . v_c / |v_c|^2` with `h` the neighbour's centre in the same
//! sensor frame (metres). Neighbours whose own smallest rotation spread is
//! below [`CalibrationParams::observable_rad`] are not used; with both usable
//! the two positions are averaged. Only the prior's share of the weak
//! direction is moved (the data's share, if any, is kept).

use super::calibration::{CalibrationParams, RawFit};
use super::joint_centres::{N_JOINTS, SensorJoint};
use glam::DVec3;

/// The (proximal, distal) neighbours of a hinge joint.
fn neighbours(j: SensorJoint) -> Option<(SensorJoint, SensorJoint)> {
    use SensorJoint as J;
    match j {
        J::RKnee => Some((J::RHip, J::RAnkle)),
        J::LKnee => Some((J::LHip, J::LAnkle)),
        J::RElbow => Some((J::RShoulder, J::RWrist)),
        J::LElbow => Some((J::LShoulder, J::LWrist)),
        _ => None,
    }
}

/// New `(c, l)` for every hinge joint that can be placed (see the module doc).
pub(crate) fn place_hinges(
    raw: &[RawFit],
    p: &CalibrationParams,
) -> [Option<(DVec3, DVec3)>; N_JOINTS] {
    std::array::from_fn(|i| {
        let j = SensorJoint::ALL[i];
        let (prox, dist) = neighbours(j)?;
        let r = raw.get(i)?;
        let f = &r.fit;
        // A hinge: one weak direction, the next one well spread.
        if f.observability >= p.observable_rad || f.second_observability < p.observable_rad {
            return None;
        }
        let (vc, vl) = r.weak;
        let mut ts = Vec::with_capacity(2);
        if let Some(h) = raw.get(prox.index())
            && h.fit.observability >= p.observable_rad
            && vc.length_squared() > 1e-6
        {
            // Proximal neighbour's centre in sensor i's frame is its `l`.
            ts.push(-(f.c - h.fit.l).dot(vc) / vc.length_squared());
        }
        if let Some(a) = raw.get(dist.index())
            && a.fit.observability >= p.observable_rad
            && vl.length_squared() > 1e-6
        {
            // Distal neighbour's centre in sensor j's frame is its `c`.
            ts.push(-(f.l - a.fit.c).dot(vl) / vl.length_squared());
        }
        if ts.is_empty() {
            return None;
        }
        let t = ts.iter().sum::<f64>() / ts.len() as f64 * (1.0 - r.weak_share);
        let (c, l) = (f.c + vc * t, f.l + vl * t);
        (c.is_finite() && l.is_finite()).then_some((c, l))
    })
}
