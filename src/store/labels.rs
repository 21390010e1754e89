//! Label writes: one labelled basic motion added, renamed, moved or deleted,
//! each in its own savepoint (inside [`Store::atomically`] it commits with the
//! re-indexing), and the record of which labels the last training saw.

use super::{MotionRecord, Store, StoreError};
use crate::features::Part;
use rusqlite::{OptionalExtension, params};

/// `meta` key of the labels the last training learned from (see
/// [`Store::set_trained_labels`]).
const TRAINED_LABELS: &str = "trained_labels";

/// A labelled motion as a training saw it: id, take, first and last frame,
/// part and name. Two equal keys mean the label is unchanged.
pub type LabelKey = (i64, i64, i64, i64, String, String);

/// The key of a stored motion.
pub fn label_key(m: &MotionRecord) -> LabelKey {
    (
        m.id,
        m.take,
        m.start_frame,
        m.end_frame,
        m.part.name().to_string(),
        m.name.clone().unwrap_or_default(),
    )
}

/// A name's words as the `words` column stores them.
fn words_json(words: &[String]) -> String {
    serde_json::to_string(words).unwrap_or_else(|_| "[]".into())
}

impl Store {
    /// Runs one write to `motions` in a savepoint: `write` returns what the
    /// caller gets; the generation is bumped and the snapshot kept current.
    fn motions_write<T>(
        &mut self,
        write: impl FnOnce(&rusqlite::Connection) -> Result<T, StoreError>,
    ) -> Result<T, StoreError> {
        let in_atomic = self.in_atomic;
        let tx = self.conn.savepoint()?;
        let out = write(&tx)?;
        let later = Store::motions_written(&tx, in_atomic)?;
        tx.commit()?;
        self.motions_dirty |= later;
        Ok(out)
    }

    /// Adds a labelled (manual) motion of `take` over frames `start..=end`
    /// (0-based, inclusive) and returns its id. The caller checks the span.
    pub fn insert_label(
        &mut self,
        take: i64,
        (start, end): (i64, i64),
        part: Part,
        name: &str,
        words: &[String],
    ) -> Result<i64, StoreError> {
        let words = words_json(words);
        self.motions_write(|tx| {
            tx.execute(
                "INSERT INTO motions(take_id, start_frame, end_frame, part, name, words, source) VALUES (?1, ?2, ?3, ?4, ?5, ?6, 'manual')",
                params![take, start, end, part.name(), name, words],
            )?;
            Ok(tx.last_insert_rowid())
        })
    }

    /// Rewrites a manual motion's span, part, name and words.
    pub fn update_label(
        &mut self,
        id: i64,
        (start, end): (i64, i64),
        part: Part,
        name: &str,
        words: &[String],
    ) -> Result<(), StoreError> {
        let words = words_json(words);
        self.motions_write(|tx| {
            let n = tx.execute(
                "UPDATE motions SET start_frame = ?2, end_frame = ?3, part = ?4, name = ?5, words = ?6 WHERE id = ?1 AND source = 'manual'",
                params![id, start, end, part.name(), name, words],
            )?;
            if n == 0 {
                return Err(StoreError::NoSuchMotion(id));
            }
            Ok(())
        })
    }

    /// Deletes a manual motion.
    pub fn delete_label(&mut self, id: i64) -> Result<(), StoreError> {
        self.motions_write(|tx| {
            tx.execute("DELETE FROM features WHERE motion_id = ?1", params![id])?;
            let n = tx.execute(
                "DELETE FROM motions WHERE id = ?1 AND source = 'manual'",
                params![id],
            )?;
            if n == 0 {
                return Err(StoreError::NoSuchMotion(id));
            }
            Ok(())
        })
    }

    /// Records the labels a training learned from (inside its transaction),
    /// so that the labels added, changed or removed since can be counted.
    pub fn set_trained_labels(&mut self, labels: &[LabelKey]) -> Result<(), StoreError> {
        let json = serde_json::to_string(labels).map_err(|e| StoreError::Corrupt(e.to_string()))?;
        self.conn.execute(
            "INSERT INTO meta(key, value) VALUES (?1, ?2) ON CONFLICT(key) DO UPDATE SET value = ?2",
            params![TRAINED_LABELS, json],
        )?;
        Ok(())
    }

    /// The labels the last training learned from; `None` when no training
    /// recorded them.
    pub fn trained_labels(&self) -> Result<Option<Vec<LabelKey>>, StoreError> {
        let text: Option<String> = self
            .conn
            .query_row(
                "SELECT value FROM meta WHERE key = ?1",
                params![TRAINED_LABELS],
                |r| r.get(0),
            )
            .optional()?;
        match text {
            None => Ok(None),
            Some(t) => serde_json::from_str(&t)
                .map(Some)
                .map_err(|e| StoreError::Corrupt(format!("meta {TRAINED_LABELS}: {e}"))),
        }
    }

    /// Sets how long this connection waits for another's write lock before a
    /// write is refused as [`StoreError::Busy`] (the server waits less than
    /// its request time limit, so a refused write is never applied later).
    pub fn set_busy_timeout(&self, wait: std::time::Duration) -> Result<(), StoreError> {
        self.conn.busy_timeout(wait)?;
        Ok(())
    }
}
