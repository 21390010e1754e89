//! The hand axes from a reference-pose take (part of a session's calibration).
//!
//! A hand is a leaf segment: no joint centre lies beyond it, so the direction
//! from the wrist centre to the hand point, fixed in the hand sensor's frame,
//! cannot be seen from any motion. Without help it is taken as the forearm
//! direction seen from the hand sensor, weighted to hanging arms
//! (`from_sensors`); a performer whose wrists stay bent in every take (a raise
//! of both hands with the wrists cocked back) then gets hands a few degrees
//! off. Suits solve this with a calibration pose: the performer stands still
//! with straight wrists, so in those frames the hand continues the forearm
//! (elbow centre -> wrist centre). The axis is the mean of that direction seen
//! from the hand sensor over the pose's frames.
//!
//! Units and frames: unit vectors in the hand sensors' frames; the spread is in
//! degrees.

use super::from_sensors::ExtremityAxesFit;
use super::joint_centres::{JointCentres, SensorJoint};
use crate::formats::sensors::{Segment, SensorTake};
use glam::DVec3;

/// A pose whose hand directions spread more than this (mean angle to their
/// mean, degrees) was not held still, or the wrists moved: it is still used,
/// with a warning. Measured through `sensors-sim` on Bandai takes (seed 16,
/// 3-8 cm offsets): a held pose 0.0 clean and 2.3 with 5 mm / 1 degree noise;
/// a wave of both hands 9.4; a walk 4.7 and a raise of both hands 4.0 (their
/// wrists barely bend, so they pass: the check sees the wrists, not the body).
pub const STILL_SPREAD_DEG: f64 = 5.0;

/// Hand axes read from reference-pose takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseHands {
    /// Right hand sensor frame: wrist -> hand, unit.
    pub r_hand: DVec3,
    /// Left hand sensor frame: wrist -> hand, unit.
    pub l_hand: DVec3,
    /// Frames used.
    pub frames: usize,
    /// The larger of the two hands' mean angle between a frame's direction and
    /// the axis, degrees: near 0 for a pose held still.
    pub spread_deg: f64,
}

impl PoseHands {
    /// `axes` with its hand axes replaced by the pose's.
    pub fn apply(&self, axes: &ExtremityAxesFit) -> ExtremityAxesFit {
        ExtremityAxesFit {
            r_hand: self.r_hand,
            l_hand: self.l_hand,
            ..*axes
        }
    }

    /// True when the pose was not held still (see [`STILL_SPREAD_DEG`]).
    pub fn moved(&self) -> bool {
        self.spread_deg > STILL_SPREAD_DEG
    }
}

fn forearm_in_hand(
    take: &SensorTake,
    c: &JointCentres,
    f: usize,
    elbow: SensorJoint,
    wrist: SensorJoint,
    hand: Segment,
) -> Option<DVec3> {
    let fore = (c.position(f, wrist) - c.position(f, elbow)).try_normalize()?;
    let v = take.orientation(f, hand).inverse() * fore;
    v.is_finite().then_some(v)
}

/// The hand axes over the frames of the pose takes (each with its joint
/// centres from the session's offsets). `None` when no frame gives both
/// forearms (no takes, or degenerate centres).
pub fn hand_axes_from_pose(takes: &[(&SensorTake, &JointCentres)]) -> Option<PoseHands> {
    use SensorJoint as J;
    let sides = [
        (J::RElbow, J::RWrist, Segment::RHand),
        (J::LElbow, J::LWrist, Segment::LHand),
    ];
    let mut dirs: [Vec<DVec3>; 2] = [Vec::new(), Vec::new()];
    for (t, c) in takes {
        for f in 0..c.n_frames.min(t.n_frames) {
            let both: Option<Vec<DVec3>> = sides
                .iter()
                .map(|&(e, w, h)| forearm_in_hand(t, c, f, e, w, h))
                .collect();
            if let Some(both) = both {
                for (d, v) in dirs.iter_mut().zip(both) {
                    d.push(v);
                }
            }
        }
    }
    let frames = dirs[0].len();
    if frames == 0 {
        return None;
    }
    let mut axis = [DVec3::ZERO; 2];
    let mut spread_deg: f64 = 0.0;
    for (a, d) in axis.iter_mut().zip(&dirs) {
        *a = d.iter().copied().sum::<DVec3>().try_normalize()?;
        let mean_angle = d
            .iter()
            .map(|v| v.dot(*a).clamp(-1.0, 1.0).acos())
            .sum::<f64>()
            / frames as f64;
        spread_deg = spread_deg.max(mean_angle.to_degrees());
    }
    Some(PoseHands {
        r_hand: axis[0],
        l_hand: axis[1],
        frames,
        spread_deg,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_pose_frames_give_no_axes() {
        assert!(hand_axes_from_pose(&[]).is_none());
    }
}
