//! Removing takes and checking the file: the recovery side of the store.

use super::{Store, StoreError};
use rusqlite::params;

impl Store {
    /// Deletes takes with their frames and motions (candidates included), and
    /// collections left empty. The dictionaries are the caller's to rebuild in
    /// the same transaction (see [`Store::atomically`]). Returns (takes, motions)
    /// deleted.
    pub fn remove_takes(&mut self, take_ids: &[i64]) -> Result<(usize, usize), StoreError> {
        let in_atomic = self.in_atomic;
        let tx = self.conn.savepoint()?;
        let mut motions = 0usize;
        let mut takes = 0usize;
        {
            let mut count = tx.prepare("SELECT COUNT(*) FROM motions WHERE take_id = ?1")?;
            let mut del_f = tx.prepare(
                "DELETE FROM features WHERE motion_id IN (SELECT id FROM motions WHERE take_id = ?1)",
            )?;
            let mut del_m = tx.prepare("DELETE FROM motions WHERE take_id = ?1")?;
            let mut del_fr = tx.prepare("DELETE FROM take_frames WHERE take_id = ?1")?;
            let mut del_t = tx.prepare("DELETE FROM takes WHERE id = ?1")?;
            for &t in take_ids {
                motions += count.query_row(params![t], |r| r.get::<_, i64>(0))? as usize;
                del_f.execute(params![t])?;
                del_m.execute(params![t])?;
                del_fr.execute(params![t])?;
                takes += del_t.execute(params![t])?;
            }
        }
        tx.execute(
            "DELETE FROM collections WHERE id NOT IN (SELECT collection_id FROM takes)",
            [],
        )?;
        let later = motions > 0 && Store::motions_written(&tx, in_atomic)?;
        tx.commit()?;
        self.motions_dirty |= later;
        Ok((takes, motions))
    }

    /// Whether the motions' snapshot blob is there and current (readers use
    /// it instead of the table; see `motion_snapshot`).
    pub fn motion_snapshot_is_current(&self) -> Result<bool, StoreError> {
        Ok(super::motion_snapshot::for_each(&self.conn, |_| ())?.is_some())
    }

    /// A current motions' snapshot that differs from the `motions` table (a
    /// file written by another program that bypassed the generation); empty
    /// when it agrees or is not current (then readers use the table).
    pub fn motion_snapshot_problems(&self) -> Result<Vec<String>, StoreError> {
        let key = |m: super::MotionSpan| (m.id, m.take, m.frames, m.part, m.name, m.source);
        let mut snap = Vec::new();
        if super::motion_snapshot::for_each(&self.conn, |m| snap.push(key(m)))?.is_none() {
            return Ok(Vec::new());
        }
        let mut table = Vec::new();
        self.for_each_motion_span_in_table(|m| table.push(key(m)))?;
        if snap == table {
            return Ok(Vec::new());
        }
        let first = snap.iter().zip(&table).position(|(a, b)| a != b);
        Ok(vec![format!(
            "the motions' snapshot ({} motions) differs from the motions table ({} motions){}: \
             run any write (e.g. `buyofu segment` or an import) with this build to rewrite it",
            snap.len(),
            table.len(),
            first.map_or(String::new(), |i| format!(
                ", first at motion {}",
                table[i].0
            ))
        )])
    }

    /// SQLite's own `PRAGMA integrity_check`: empty when the file is sound.
    pub fn integrity_problems(&self) -> Result<Vec<String>, StoreError> {
        let mut stmt = self.conn.prepare("PRAGMA integrity_check")?;
        let rows: Vec<String> = stmt
            .query_map([], |r| r.get(0))?
            .collect::<Result<_, _>>()?;
        Ok(rows.into_iter().filter(|r| r != "ok").collect())
    }

    /// Takes that lack their frames or every basic motion (a take is always
    /// stored with at least one), and motions outside their take's frames.
    pub fn take_problems(&self) -> Result<Vec<String>, StoreError> {
        let mut out = Vec::new();
        let mut stmt = self.conn.prepare(
            "SELECT t.id, t.source_path,
                    EXISTS (SELECT 1 FROM take_frames f WHERE f.take_id = t.id),
                    (SELECT COUNT(*) FROM motions m WHERE m.take_id = t.id AND m.source = 'manual'),
                    (SELECT COUNT(*) FROM motions m WHERE m.take_id = t.id
                        AND (m.start_frame < 0 OR m.end_frame >= t.frames OR m.start_frame > m.end_frame))
             FROM takes t ORDER BY t.id",
        )?;
        let rows = stmt.query_map([], |r| {
            Ok((
                r.get::<_, i64>(0)?,
                r.get::<_, String>(1)?,
                r.get::<_, bool>(2)?,
                r.get::<_, i64>(3)?,
                r.get::<_, i64>(4)?,
            ))
        })?;
        for row in rows {
            let (id, path, frames, manual, outside) = row?;
            if !frames {
                out.push(format!("take {id} ({path}) has no stored frames"));
            }
            if manual == 0 {
                out.push(format!("take {id} ({path}) has no basic motion"));
            }
            if outside > 0 {
                out.push(format!(
                    "take {id} ({path}) has {outside} motion(s) outside its frames"
                ));
            }
        }
        let orphans: i64 = self.conn.query_row(
            "SELECT COUNT(*) FROM motions WHERE take_id NOT IN (SELECT id FROM takes)",
            [],
            |r| r.get(0),
        )?;
        if orphans > 0 {
            out.push(format!("{orphans} motion(s) belong to no take"));
        }
        Ok(out)
    }
}
