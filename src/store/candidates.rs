//! The auto candidates of the catalogue, read a few takes at a time: what the
//! batch-by-batch indexing (`engine::register::index_part`) reads instead of
//! every motion record at once.

use super::{Store, StoreError};
use crate::features::Part;
use rusqlite::params;

impl Store {
    /// The ids of the auto candidates of parts `parts`, with their take and frames
    /// (`(id, take, start, end)`), of the takes `takes`, by take then id.
    pub fn auto_spans(
        &self,
        parts: &[Part],
        takes: &[i64],
    ) -> Result<Vec<(i64, i64, usize, usize)>, StoreError> {
        let mut stmt = self.conn.prepare_cached(
            "SELECT id, start_frame, end_frame, part FROM motions WHERE take_id = ?1 AND source = 'auto' ORDER BY id",
        )?;
        let mut out = Vec::new();
        for &t in takes {
            let rows = stmt.query_map(params![t], |r| {
                Ok((
                    r.get::<_, i64>(0)?,
                    r.get::<_, i64>(1)?,
                    r.get::<_, i64>(2)?,
                    r.get::<_, String>(3)?,
                ))
            })?;
            for row in rows {
                let (id, s, e, p) = row?;
                if parts.iter().any(|q| q.name() == p) {
                    out.push((id, t, s.max(0) as usize, e.max(0) as usize));
                }
            }
        }
        Ok(out)
    }

    /// How many auto candidates each take has of each part: `(take, part,
    /// count)` by take (one pass over the catalogue for every part's indexing).
    pub fn auto_counts(&self) -> Result<Vec<(i64, Part, usize)>, StoreError> {
        let mut stmt = self.conn.prepare(
            "SELECT take_id, part, COUNT(*) FROM motions WHERE source = 'auto' GROUP BY take_id, part ORDER BY take_id",
        )?;
        let rows = stmt.query_map([], |r| {
            Ok((
                r.get::<_, i64>(0)?,
                r.get::<_, String>(1)?,
                r.get::<_, i64>(2)?,
            ))
        })?;
        let mut out = Vec::new();
        for row in rows {
            let (t, p, c) = row?;
            let part = Part::from_name(&p).ok_or_else(|| {
                StoreError::Corrupt(format!("take {t}: candidates of part `{p}`"))
            })?;
            out.push((t, part, c.max(0) as usize));
        }
        Ok(out)
    }
}
