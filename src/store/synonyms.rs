//! The user's synonyms table (`buyofu synonyms set FILE.toml`): phrase -> words.
//! Created when missing, like the index tables, so older files gain it on open.

use super::{Store, StoreError};
use rusqlite::params;

/// The table (created if missing).
pub(crate) const SYNONYM_TABLE: &str = "
CREATE TABLE IF NOT EXISTS synonyms (key TEXT PRIMARY KEY, value TEXT NOT NULL);
";

impl Store {
    /// The stored synonyms as (key, value) texts, sorted by key.
    /// A database written before the table existed and opened read-only has
    /// none: no synonyms.
    pub fn synonyms(&self) -> Result<Vec<(String, String)>, StoreError> {
        if !super::schema::has_table(&self.conn, "synonyms")? {
            return Ok(Vec::new());
        }
        let mut stmt = self
            .conn
            .prepare("SELECT key, value FROM synonyms ORDER BY key")?;
        let rows = stmt.query_map([], |r| Ok((r.get(0)?, r.get(1)?)))?;
        Ok(rows.collect::<Result<Vec<_>, _>>()?)
    }

    /// Replaces every stored synonym with `pairs`, in one transaction.
    pub fn set_synonyms(&mut self, pairs: &[(String, String)]) -> Result<(), StoreError> {
        let tx = self.conn.savepoint()?;
        tx.execute("DELETE FROM synonyms", [])?;
        for (k, v) in pairs {
            tx.execute(
                "INSERT OR REPLACE INTO synonyms(key, value) VALUES (?1, ?2)",
                params![k, v],
            )?;
        }
        tx.commit()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn synonyms_round_trip_and_replace() {
        let mut s = Store::open_in_memory().unwrap();
        assert!(s.synonyms().unwrap().is_empty());
        s.set_synonyms(&[("stroll".into(), "walk".into())]).unwrap();
        assert_eq!(
            s.synonyms().unwrap(),
            vec![("stroll".into(), "walk".into())]
        );
        s.set_synonyms(&[("hop".into(), "jump".into())]).unwrap();
        assert_eq!(s.synonyms().unwrap(), vec![("hop".into(), "jump".into())]);
    }
}
