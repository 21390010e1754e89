//! A motion's frames for drawing: `{"fps","skeleton","points","bones","frames"}`,
//! positions in metres, y up, rounded to the millimetre (what a stick figure
//! needs, and a third of the bytes of full floats).
//!
//! `standard` (the default) is the standardised body the index sees: the 20
//! points of `skeleton::standard_body` from `Store::take_frames`, standard bone
//! lengths. `source` re-reads the take's file and runs forward kinematics on
//! its own joints (End Sites included), in metres with the file's up axis
//! turned to +y, as at import.

use super::error::ApiError;
use super::limits;
use crate::engine::export::source_take;
use crate::skeleton::fk::take_global_poses;
use crate::skeleton::standard_body::Point;
use crate::skeleton::up_axis::SignedAxis;
use crate::store::{Store, StoreError};
use glam::DVec3;

/// Which joints to send.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SkeletonKind {
    /// The standardised body's 20 points.
    Standard,
    /// The take's own joints, re-read from its file.
    Source,
}

/// The frames payload.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Frames {
    /// Frames per second of `frames` (the take's rate divided by `step`).
    pub fps: f64,
    /// `standard` or `source`.
    pub skeleton: &'static str,
    /// Every k-th frame of the motion is sent (1: all).
    pub step: usize,
    /// Point (joint) names.
    pub points: Vec<String>,
    /// Bones as `[parent, child]` indices into `points`.
    pub bones: Vec<[usize; 2]>,
    /// `frames[f][p] = [x, y, z]`, metres, y up.
    pub frames: Vec<Vec<[f32; 3]>>,
}

fn mm(v: DVec3) -> [f32; 3] {
    let r = |x: f64| ((x * 1000.0).round() / 1000.0) as f32;
    [r(v.x), r(v.y), r(v.z)]
}

/// The frame step that keeps at most [`limits::MAX_FRAMES`] frames and, with
/// `max_fps`, at most that rate.
fn step_for(n: usize, fps: f64, max_fps: Option<f64>) -> usize {
    let by_rate = max_fps
        .filter(|m| *m > 0.0 && fps > *m)
        .map(|m| (fps / m).round().max(1.0) as usize)
        .unwrap_or(1);
    by_rate.max(n.div_ceil(limits::MAX_FRAMES)).max(1)
}

/// Motion `id`'s frames as `kind` says, at most `max_fps` frames per second.
pub fn motion_frames(
    store: &Store,
    id: i64,
    kind: SkeletonKind,
    max_fps: Option<f64>,
) -> Result<Frames, ApiError> {
    let m = store.motion(id)?.ok_or(StoreError::NoSuchMotion(id))?;
    let t = store.take(m.take)?.ok_or(StoreError::NoSuchTake(m.take))?;
    let start = m.start_frame.max(0) as usize;
    let end = (m.end_frame.max(0) as usize).max(start);
    let n = end + 1 - start;
    let step = step_for(n, t.fps, max_fps);
    let fps = t.fps / step as f64;
    match kind {
        SkeletonKind::Standard => {
            let take = store.take_frames(t.id)?;
            if end >= take.n_frames {
                return Err(ApiError::internal(format!(
                    "motion {id} ends at frame {end}; its take has {} frames",
                    take.n_frames
                )));
            }
            Ok(Frames {
                fps,
                skeleton: "standard",
                step,
                points: Point::ALL.iter().map(|p| p.name().to_string()).collect(),
                bones: Point::ALL
                    .iter()
                    .filter_map(|c| c.parent().map(|p| [p.index(), c.index()]))
                    .collect(),
                frames: (start..=end)
                    .step_by(step)
                    .map(|f| Point::ALL.iter().map(|p| mm(take.point(f, *p))).collect())
                    .collect(),
            })
        }
        SkeletonKind::Source => {
            if t.format == crate::skeleton::SourceFormat::Sensors {
                return Err(ApiError::bad_request(format!(
                    "take {} is a `{}` take: it has no source skeleton; ask for skeleton=standard",
                    t.id, t.format
                )));
            }
            let take = source_take(&t)?;
            if end >= take.motion.n_frames {
                return Err(ApiError::internal(format!(
                    "{}: the source file now has {} frames, motion {id} ends at frame {end}",
                    t.source_path, take.motion.n_frames
                )));
            }
            let poses = take_global_poses(&take, t.metres_per_unit);
            let up = SignedAxis::from_name(&t.up_axis)
                .unwrap_or(SignedAxis::PosY)
                .to_y_up();
            let joints = &take.skeleton.joints[..poses.n_joints];
            Ok(Frames {
                fps,
                skeleton: "source",
                step,
                points: joints.iter().map(|j| j.name.clone()).collect(),
                bones: joints
                    .iter()
                    .enumerate()
                    .filter_map(|(i, j)| j.parent.filter(|p| *p < i).map(|p| [p, i]))
                    .collect(),
                frames: (start..=end)
                    .step_by(step)
                    .map(|f| {
                        (0..poses.n_joints)
                            .map(|j| mm(up * poses.position(f, j)))
                            .collect()
                    })
                    .collect(),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_keeps_rate_and_frame_bounds() {
        assert_eq!(step_for(150, 30.0, None), 1);
        assert_eq!(step_for(600, 120.0, Some(30.0)), 4);
        assert_eq!(step_for(600, 30.0, Some(60.0)), 1);
        assert_eq!(step_for(limits::MAX_FRAMES * 3, 30.0, None), 3);
    }
}
