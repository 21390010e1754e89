//! Trained models and identification dictionaries, per body part.
//!
//! A dictionary is stored column by column (`dict_columns`, one blob of f32 per
//! class) with the row -> motion id map (`dict_rows.ids`, i64) and the per-row
//! T-norm statistics (negative column numbers), so that a query loads only the
//! columns of its own classes.

use super::blob;
use super::{Store, StoreError};
use crate::features::Part;
use crate::index::dictionary::{Dictionary, RowStats};
use crate::index::model::Model;
use crate::rank::training::TrainingInfo;
use rusqlite::{Connection, OptionalExtension, params};

pub(crate) const INDEX_TABLES: &str = "
CREATE TABLE IF NOT EXISTS models (
    part TEXT PRIMARY KEY,
    info TEXT NOT NULL,
    blob BLOB NOT NULL
);
CREATE TABLE IF NOT EXISTS dict_rows (
    part TEXT PRIMARY KEY,
    rows INTEGER NOT NULL,
    ids BLOB NOT NULL
);
CREATE TABLE IF NOT EXISTS dict_columns (
    part TEXT NOT NULL,
    col INTEGER NOT NULL,
    data BLOB NOT NULL,
    PRIMARY KEY (part, col)
);
";

/// A part's trained model and its dictionary, ready to be written.
#[derive(Debug, Clone)]
pub struct StoredIndex {
    /// The part.
    pub part: Part,
    /// Training description: parameters, collections, units, counts.
    pub info: TrainingInfo,
    /// The model.
    pub model: Model,
    /// Motion id of each dictionary row, ascending.
    pub ids: Vec<i64>,
    /// The dictionary.
    pub dictionary: Dictionary,
}

fn i64s_to_bytes(v: &[i64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn i64s_from_bytes(b: &[u8]) -> Option<Vec<i64>> {
    if !b.len().is_multiple_of(8) {
        return None;
    }
    Some(
        b.chunks_exact(8)
            .map(|c| i64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
            .collect(),
    )
}

/// Stats columns: -1 - 2*mode is the mean, -2 - 2*mode is M2; -100 - mode the cohort size.
fn write_dictionary(
    tx: &Connection,
    part: Part,
    ids: &[i64],
    dict: &Dictionary,
) -> Result<(), StoreError> {
    tx.execute(
        "DELETE FROM dict_columns WHERE part = ?1",
        params![part.name()],
    )?;
    tx.execute(
        "INSERT OR REPLACE INTO dict_rows(part, rows, ids) VALUES (?1, ?2, ?3)",
        params![part.name(), ids.len() as i64, i64s_to_bytes(ids)],
    )?;
    let mut ins = tx.prepare("INSERT INTO dict_columns(part, col, data) VALUES (?1, ?2, ?3)")?;
    for j in 0..dict.cols() {
        ins.execute(params![
            part.name(),
            j as i64,
            blob::f32_to_bytes(dict.column(j))
        ])?;
    }
    for (mode, s) in dict.all_stats().iter().enumerate() {
        let m = mode as i64;
        ins.execute(params![
            part.name(),
            -1 - 2 * m,
            blob::f32_to_bytes(&s.mean)
        ])?;
        ins.execute(params![part.name(), -2 - 2 * m, blob::f32_to_bytes(&s.m2)])?;
        ins.execute(params![
            part.name(),
            -100 - m,
            (s.cohort as u64).to_le_bytes().to_vec()
        ])?;
    }
    Ok(())
}

impl Store {
    /// Replaces every part's model and dictionary in one transaction (training).
    /// Parts not listed lose their model.
    pub fn replace_indexes(&mut self, indexes: &[StoredIndex]) -> Result<(), StoreError> {
        let tx = self.conn.savepoint()?;
        tx.execute("DELETE FROM models", [])?;
        tx.execute("DELETE FROM dict_rows", [])?;
        tx.execute("DELETE FROM dict_columns", [])?;
        for ix in indexes {
            tx.execute(
                "INSERT INTO models(part, info, blob) VALUES (?1, ?2, ?3)",
                params![
                    ix.part.name(),
                    serde_json::to_string(&ix.info).map_err(|e| StoreError::Corrupt(format!(
                        "training info of part {}: {e}",
                        ix.part
                    )))?,
                    ix.model.to_bytes()
                ],
            )?;
            write_dictionary(&tx, ix.part, &ix.ids, &ix.dictionary)?;
        }
        tx.commit()?;
        Ok(())
    }

    /// The parts that have a trained model.
    pub fn indexed_parts(&self) -> Result<Vec<Part>, StoreError> {
        let mut stmt = self.conn.prepare("SELECT part FROM models ORDER BY part")?;
        let names: Vec<String> = stmt
            .query_map([], |r| r.get(0))?
            .collect::<Result<_, _>>()?;
        Ok(names.iter().filter_map(|n| Part::from_name(n)).collect())
    }

    /// A part's model and its training description.
    pub fn model(&self, part: Part) -> Result<Option<(Model, TrainingInfo)>, StoreError> {
        let row: Option<(String, Vec<u8>)> = self
            .conn
            .query_row(
                "SELECT info, blob FROM models WHERE part = ?1",
                params![part.name()],
                |r| Ok((r.get(0)?, r.get(1)?)),
            )
            .optional()?;
        let Some((info, b)) = row else {
            return Ok(None);
        };
        let model = Model::from_bytes(&b)
            .map_err(|e| StoreError::Corrupt(format!("model of part {part}: {e}")))?;
        let info: TrainingInfo = serde_json::from_str(&info).map_err(|e| {
            StoreError::Corrupt(format!(
                "training info of part {part} (written by another buyofu version? train again): {e}"
            ))
        })?;
        if info.version != TrainingInfo::VERSION {
            return Err(StoreError::Corrupt(format!(
                "training info of part {part} has version {}, this buyofu reads {}; train again",
                info.version,
                TrainingInfo::VERSION
            )));
        }
        Ok(Some((model, info)))
    }

    /// The row -> motion id map of a part's dictionary.
    pub fn dictionary_ids(&self, part: Part) -> Result<Vec<i64>, StoreError> {
        let b: Option<Vec<u8>> = self
            .conn
            .query_row(
                "SELECT ids FROM dict_rows WHERE part = ?1",
                params![part.name()],
                |r| r.get(0),
            )
            .optional()?;
        match b {
            None => Ok(Vec::new()),
            Some(b) => i64s_from_bytes(&b)
                .ok_or_else(|| StoreError::Corrupt(format!("dictionary ids of part {part}"))),
        }
    }

    fn column_blob(&self, part: Part, col: i64) -> Result<Option<Vec<u8>>, StoreError> {
        let mut stmt = self
            .conn
            .prepare_cached("SELECT data FROM dict_columns WHERE part = ?1 AND col = ?2")?;
        Ok(stmt
            .query_row(params![part.name(), col], |r| r.get(0))
            .optional()?)
    }

    /// Loads a part's dictionary with only the columns `needed` (all when `None`).
    pub fn dictionary(
        &self,
        part: Part,
        model: &Model,
        needed: Option<&[usize]>,
    ) -> Result<(Dictionary, Vec<i64>), StoreError> {
        let ids = self.dictionary_ids(part)?;
        let rows = ids.len();
        let corrupt =
            |what: &str| StoreError::Corrupt(format!("dictionary of part {part}: {what}"));
        let n = model.classes().len();
        let mut columns: Vec<Option<Vec<f32>>> = vec![None; n];
        for (j, slot) in columns.iter_mut().enumerate() {
            if needed.is_some_and(|s| !s.contains(&j)) {
                continue;
            }
            if rows == 0 {
                *slot = Some(Vec::new());
                continue;
            }
            let b = self
                .column_blob(part, j as i64)?
                .ok_or_else(|| corrupt("missing column"))?;
            *slot = Some(blob::f32_from_bytes(&b).ok_or_else(|| corrupt("column blob"))?);
        }
        let mut stats: [RowStats; 3] = Default::default();
        for (mode, s) in stats.iter_mut().enumerate() {
            let m = mode as i64;
            let get = |col: i64| -> Result<Vec<f32>, StoreError> {
                match self.column_blob(part, col)? {
                    Some(b) => blob::f32_from_bytes(&b).ok_or_else(|| corrupt("stats blob")),
                    None => Ok(Vec::new()),
                }
            };
            s.mean = get(-1 - 2 * m)?;
            s.m2 = get(-2 - 2 * m)?;
            s.cohort = match self.column_blob(part, -100 - m)? {
                Some(b) if b.len() == 8 => {
                    u64::from_le_bytes(b.try_into().unwrap_or([0; 8])) as usize
                }
                _ => 0,
            };
        }
        let d = Dictionary::from_stored(model, rows, columns, stats)
            .map_err(|e| corrupt(&e.to_string()))?;
        Ok((d, ids))
    }
}
