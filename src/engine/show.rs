//! One basic motion with its take: the object `buyofu show --json` prints and
//! `GET /api/motions/{id}` answers (one function, so the two cannot drift).

use super::EngineError;
use crate::store::{MotionRecord, Store, StoreError, TakeRecord};

/// A basic motion and the take it lies in.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MotionDetail {
    /// The motion.
    pub motion: MotionRecord,
    /// Its take.
    pub take: TakeRecord,
}

/// Motion `id` with its take; [`StoreError::NoSuchMotion`] when there is none.
pub fn motion_detail(store: &Store, id: i64) -> Result<MotionDetail, EngineError> {
    let motion = store.motion(id)?.ok_or(StoreError::NoSuchMotion(id))?;
    let take = store
        .take(motion.take)?
        .ok_or(StoreError::NoSuchTake(motion.take))?;
    Ok(MotionDetail { motion, take })
}
