//! A motion's frames on the standard body, as one flat array: what analysis
//! code (numpy, the Python package's `hit.frames()`) reads.

use super::EngineError;
use crate::skeleton::standard_body::Point;
use crate::store::{Store, StoreError};

/// The standardised body points of one motion.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionPoints {
    /// Frames per second of the take.
    pub fps: f64,
    /// The point names, in the order of `data`'s second axis.
    pub points: Vec<String>,
    /// Number of frames.
    pub frames: usize,
    /// `frames x points x 3` positions, row-major, metres, y up, in the
    /// standardised take's frame (the standard body the index sees).
    pub data: Vec<f32>,
}

/// Motion `id`'s frames on the standard body (every frame, full precision).
pub fn motion_points(store: &Store, id: i64) -> Result<MotionPoints, EngineError> {
    let m = store.motion(id)?.ok_or(StoreError::NoSuchMotion(id))?;
    let take = store.take_frames(m.take)?;
    let t = store.take(m.take)?.ok_or(StoreError::NoSuchTake(m.take))?;
    let start = m.start_frame.max(0) as usize;
    let end = (m.end_frame.max(0) as usize).max(start);
    if end >= take.n_frames {
        return Err(EngineError::Motion {
            motion: id,
            take: m.take,
            source: crate::features::FeatureError::Range {
                start,
                end,
                n_frames: take.n_frames,
            },
        });
    }
    let mut data = Vec::with_capacity((end + 1 - start) * Point::ALL.len() * 3);
    for f in start..=end {
        for p in Point::ALL {
            let v = take.point(f, p);
            data.extend([v.x as f32, v.y as f32, v.z as f32]);
        }
    }
    Ok(MotionPoints {
        fps: t.fps,
        points: Point::ALL.iter().map(|p| p.name().to_string()).collect(),
        frames: end + 1 - start,
        data,
    })
}
