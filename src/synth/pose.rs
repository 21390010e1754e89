//! A reference-pose take for sensor calibration, made from a skeletal take.
//!
//! Motion-capture suits are calibrated by having the performer stand still in a
//! known posture (an N- or T-pose) at the start of a session. The posture
//! matters for one thing the moving takes cannot show: where a hand points in
//! its sensor's frame. A hand is a leaf segment, so no joint centre fixes it;
//! in the reference pose the wrist is straight, i.e. the hand continues the
//! forearm. [`reference_pose`] makes that take for the simulator: the take's
//! first frame with the wrists at the skeleton's rest rotation (straight, as
//! the skeletal body maps extrapolate the hand point along the wrist joint's
//! own bone), held still for a number of frames. Feed it to `simulate` with the
//! session's seed to get the session's calibration take.
//!
//! Units and frames: those of the take (file units, its world frame).

use super::sensors::{SimError, checked_take_map};
use crate::skeleton::Take;
use crate::skeleton::body_map::{BodyMap, PointSource};
use crate::skeleton::standard_body::Point;
use glam::DQuat;

/// Default length of a reference-pose take, seconds.
pub const DEFAULT_POSE_SECONDS: f64 = 2.0;

/// The reference pose of `take`'s performer held for `frames` frames: frame 0
/// with the wrist joints' local rotations set to identity (their rest).
/// `map` places the wrists (`None`: the built-in maps).
pub fn reference_pose(take: &Take, map: Option<&BodyMap>, frames: usize) -> Result<Take, SimError> {
    if frames == 0 {
        return Err(SimError::Empty);
    }
    let mut detected = None;
    let map = checked_take_map(take, map, &mut detected)?;
    let m = &take.motion;
    let nj = take.skeleton.joints.len();
    let mut rotations = m.rotations[..nj].to_vec();
    for p in [Point::RWrist, Point::LWrist] {
        match map.sources[p.index()] {
            PointSource::Joint(j) => rotations[j] = DQuat::IDENTITY,
            PointSource::Extrapolate { .. } => return Err(SimError::CannotAttach(p.name())),
        }
    }
    let translations = &m.translations[..nj];
    let mut out = take.clone();
    out.motion.n_frames = frames;
    out.motion.rotations = (0..frames)
        .flat_map(|_| rotations.iter().copied())
        .collect();
    out.motion.translations = (0..frames)
        .flat_map(|_| translations.iter().copied())
        .collect();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::fk::forward_kinematics;
    use crate::synth::postures::TRANSITIONS;
    use crate::synth::rng::Rng;
    use crate::synth::{Performer, RestPose, takes};

    fn demo_take(rest: RestPose) -> Take {
        let p = Performer::random("p", &mut Rng::new(3), rest);
        let plan = takes::plan_sequence(&mut Rng::new(4), 2, &mut vec![0; TRANSITIONS.len()]);
        takes::perform(&p, &plan, 30.0, &mut Rng::new(5)).0
    }

    #[test]
    fn the_pose_is_still_and_its_hands_continue_the_forearms() {
        for rest in [RestPose::ArmsDown, RestPose::TPose] {
            let take = demo_take(rest);
            let pose = reference_pose(&take, None, 5).expect("pose");
            assert_eq!(pose.motion.n_frames, 5);
            let map = BodyMap::detect(&pose.skeleton).expect("map");
            let poses = forward_kinematics(&pose.skeleton, &pose.motion, 0.01);
            let first = map.points_at(&poses, 0);
            for f in 1..5 {
                assert_eq!(map.points_at(&poses, f), first, "frame {f} moved");
            }
            for (elbow, wrist, hand) in [
                (Point::RElbow, Point::RWrist, Point::RHand),
                (Point::LElbow, Point::LWrist, Point::LHand),
            ] {
                let fore = (first[wrist.index()] - first[elbow.index()]).normalize();
                let h = (first[hand.index()] - first[wrist.index()]).normalize();
                assert!(fore.dot(h) > 0.999, "{}: cos {}", hand.name(), fore.dot(h));
            }
        }
    }

    #[test]
    fn an_empty_request_is_refused() {
        let take = demo_take(RestPose::TPose);
        assert!(matches!(
            reference_pose(&take, None, 0),
            Err(SimError::Empty)
        ));
    }
}
