//! Transactional writes.

use super::blob;
use super::records::{ImportSummary, NewTake};
use super::{Store, StoreError};
use rusqlite::{Connection, OptionalExtension, params};

/// The up axis and unit name each take was read with (takes written before this
/// table read as `+y` and their unit's name, see `records::TAKE_SELECT`).
const TAKE_AXES: &str = "CREATE TABLE IF NOT EXISTS take_axes (
    take_id INTEGER PRIMARY KEY REFERENCES takes(id) ON DELETE CASCADE,
    up_axis TEXT NOT NULL,
    units TEXT NOT NULL
);";

/// Tables that later parts of the pipeline own (model, dictionary); created when
/// missing so that a version-1 file written before them still opens.
pub(crate) fn create_later_tables(tx: &Connection) -> Result<(), StoreError> {
    tx.execute_batch(super::index_tables::INDEX_TABLES)?;
    tx.execute_batch(super::synonyms::SYNONYM_TABLE)?;
    tx.execute_batch(TAKE_AXES)?;
    tx.execute_batch(super::motion_snapshot::SNAPSHOT_TABLE)?;
    tx.execute_batch(super::sensor_fits::SENSOR_FITS_TABLE)?;
    Ok(())
}

impl Store {
    /// The feature parameters of the stored vectors, when any were stored.
    pub fn feature_params(&self) -> Result<Option<crate::features::FeatureParams>, StoreError> {
        match self.meta("feature_params")? {
            None => Ok(None),
            Some(s) => serde_json::from_str(&s)
                .map(Some)
                .map_err(|e| StoreError::Corrupt(format!("meta feature_params: {e}"))),
        }
    }

    /// Records the feature parameters of the stored vectors (first import only).
    pub fn set_feature_params(
        &mut self,
        p: &crate::features::FeatureParams,
    ) -> Result<(), StoreError> {
        let json = serde_json::to_string(p).map_err(|e| StoreError::Corrupt(e.to_string()))?;
        self.conn.execute(
            "INSERT OR IGNORE INTO meta(key, value) VALUES ('feature_params', ?1)",
            params![json],
        )?;
        Ok(())
    }

    /// Adds takes with their motions and features to a collection (created when
    /// new), in ONE transaction: on any error nothing is written.
    ///
    /// `on_take` is called after each take is written (progress).
    pub fn import(
        &mut self,
        collection: &str,
        takes: &[NewTake],
        mut on_take: impl FnMut(usize),
    ) -> Result<ImportSummary, StoreError> {
        let fail = super::failpoint::armed("import-take");
        let in_atomic = self.in_atomic;
        let tx = self.conn.savepoint()?;
        tx.execute(
            "INSERT OR IGNORE INTO collections(name) VALUES (?1)",
            params![collection],
        )?;
        let cid: i64 = tx.query_row(
            "SELECT id FROM collections WHERE name = ?1",
            params![collection],
            |r| r.get(0),
        )?;
        let mut summary = ImportSummary {
            collection: collection.to_string(),
            ..Default::default()
        };
        {
            let mut dup =
                tx.prepare("SELECT id FROM takes WHERE collection_id = ?1 AND source_path = ?2")?;
            let mut ins_take = tx.prepare(
                "INSERT INTO takes(collection_id, source_path, stem, format, fps, frames, performer, skeleton, body_map, metres_per_unit, own_leg_m)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)",
            )?;
            let mut ins_axes =
                tx.prepare("INSERT INTO take_axes(take_id, up_axis, units) VALUES (?1, ?2, ?3)")?;
            let mut ins_fits =
                tx.prepare("INSERT INTO sensor_fits(take_id, fits) VALUES (?1, ?2)")?;
            let mut ins_frames =
                tx.prepare("INSERT INTO take_frames(take_id, points, rest) VALUES (?1, ?2, ?3)")?;
            let mut ins_motion = tx.prepare(
                "INSERT INTO motions(take_id, start_frame, end_frame, part, name, words, source) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
            )?;
            for (i, t) in takes.iter().enumerate() {
                if let Some(existing) = dup
                    .query_row(params![cid, t.source_path], |r| r.get::<_, i64>(0))
                    .optional()?
                {
                    return Err(StoreError::Duplicate {
                        path: t.source_path.clone(),
                        collection: collection.to_string(),
                        take: existing,
                    });
                }
                let f = &t.frames;
                ins_take.execute(params![
                    cid,
                    t.source_path,
                    t.stem,
                    t.format.as_str(),
                    f.fps,
                    f.n_frames as i64,
                    t.performer,
                    t.skeleton,
                    f.body_map,
                    f.metres_per_unit,
                    f.own_leg_m
                ])?;
                let tid = tx.last_insert_rowid();
                ins_axes.execute(params![tid, f.up_axis, f.units])?;
                if let Some(fits) = &t.sensor_fits {
                    ins_fits.execute(params![tid, fits])?;
                }
                ins_frames.execute(params![
                    tid,
                    blob::points_to_bytes(&f.points),
                    blob::points_to_bytes(&f.rest)
                ])?;
                for m in &t.motions {
                    ins_motion.execute(params![
                        tid,
                        m.start_frame as i64,
                        m.end_frame as i64,
                        m.part.name(),
                        m.name,
                        serde_json::to_string(&m.words).unwrap_or_else(|_| "[]".into()),
                        m.source.as_str()
                    ])?;
                    summary.basic_motions_added += 1;
                }
                summary.takes_added += 1;
                summary.frames_added += f.n_frames as u64;
                summary.take_ids.push(tid);
                super::failpoint::hit(fail, summary.takes_added);
                super::failpoint::pause("import-take");
                on_take(i);
            }
        }
        let later = summary.basic_motions_added > 0 && Store::motions_written(&tx, in_atomic)?;
        tx.commit()?;
        self.motions_dirty |= later;
        Ok(summary)
    }
}

impl Store {
    /// Deletes the auto candidates of `take_ids` (before a segmentation writes
    /// new ones; inside the same transaction).
    pub fn delete_auto_motions(&mut self, take_ids: &[i64]) -> Result<usize, StoreError> {
        let in_atomic = self.in_atomic;
        let tx = self.conn.savepoint()?;
        let mut n = 0;
        {
            let mut del_f = tx.prepare("DELETE FROM features WHERE motion_id IN (SELECT id FROM motions WHERE take_id = ?1 AND source = 'auto')")?;
            let mut del =
                tx.prepare("DELETE FROM motions WHERE take_id = ?1 AND source = 'auto'")?;
            for t in take_ids {
                del_f.execute(params![t])?;
                n += del.execute(params![t])?;
            }
        }
        let later = n > 0 && Store::motions_written(&tx, in_atomic)?;
        tx.commit()?;
        self.motions_dirty |= later;
        Ok(n)
    }

    /// Adds auto candidates `(take, first frame, last frame, part)`, in order
    /// (ids ascending).
    pub fn insert_auto_motions(
        &mut self,
        rows: &[(i64, usize, usize, crate::features::Part)],
    ) -> Result<usize, StoreError> {
        let in_atomic = self.in_atomic;
        let tx = self.conn.savepoint()?;
        {
            let mut ins = tx.prepare_cached(
                "INSERT INTO motions(take_id, start_frame, end_frame, part, name, words, source) VALUES (?1, ?2, ?3, ?4, NULL, '[]', 'auto')",
            )?;
            for (t, s, e, p) in rows {
                ins.execute(params![t, *s as i64, *e as i64, p.name()])?;
            }
        }
        let later = !rows.is_empty() && Store::motions_written(&tx, in_atomic)?;
        tx.commit()?;
        self.motions_dirty |= later;
        Ok(rows.len())
    }
}
