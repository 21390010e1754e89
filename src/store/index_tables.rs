//! Trained models and identification dictionaries, per body part.
//!
//! A dictionary is stored as the keyed blobs the index gives
//! ([`Dictionary::to_blobs`]; table `dict_columns`, one row per blob under
//! [`BlobKey::code`]) with the row -> motion id map (`dict_rows.ids`, u32 or
//! i64: [`super::row_map`]), so
//! that a query loads only the blobs of its own classes. What a blob holds is the
//! index's business ([`crate::index::stored`]); the store keeps bytes.

use super::{Store, StoreError};
use crate::features::Part;
use crate::index::dictionary::Dictionary;
use crate::index::model::Model;
use crate::index::stored::{BlobKey, Needed, StoredBlob};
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

/// A part's model with its training description, to be written.
pub type ModelToWrite<'a> = (Part, &'a TrainingInfo, &'a Model);

/// Replaces every model and dictionary by `models` (no dictionaries yet).
fn write_models(tx: &Connection, models: &[ModelToWrite<'_>]) -> Result<(), StoreError> {
    super::generation::bump(tx, super::generation::INDEX)?;
    tx.execute("DELETE FROM models", [])?;
    tx.execute("DELETE FROM dict_rows", [])?;
    tx.execute("DELETE FROM dict_columns", [])?;
    for (part, info, model) in models {
        tx.execute(
            "INSERT INTO models(part, info, blob) VALUES (?1, ?2, ?3)",
            params![
                part.name(),
                serde_json::to_string(info).map_err(|e| StoreError::Corrupt(format!(
                    "training info of part {part}: {e}"
                )))?,
                model.to_bytes()
            ],
        )?;
    }
    Ok(())
}

/// Replaces a part's dictionary: its row map and every blob of `dict`.
fn write_dictionary(
    tx: &Connection,
    part: Part,
    ids: &[i64],
    dict: &Dictionary,
) -> Result<(), StoreError> {
    super::generation::bump(tx, super::generation::INDEX)?;
    tx.execute(
        "DELETE FROM dict_columns WHERE part = ?1",
        params![part.name()],
    )?;
    tx.execute(
        "INSERT OR REPLACE INTO dict_rows(part, rows, ids) VALUES (?1, ?2, ?3)",
        params![part.name(), ids.len() as i64, super::row_map::encode(ids)],
    )?;
    let mut ins = tx.prepare("INSERT INTO dict_columns(part, col, data) VALUES (?1, ?2, ?3)")?;
    for (key, bytes) in dict.to_blobs() {
        ins.execute(params![part.name(), key.code(), bytes])?;
    }
    Ok(())
}

impl Store {
    /// Replaces every part's model and dictionary in one transaction (an
    /// in-memory training; `engine::train` streams its dictionaries instead).
    /// Parts not listed lose their model.
    pub fn replace_indexes(&mut self, indexes: &[StoredIndex]) -> Result<(), StoreError> {
        let tx = self.conn.savepoint()?;
        let models: Vec<_> = indexes
            .iter()
            .map(|ix| (ix.part, &ix.info, &ix.model))
            .collect();
        write_models(&tx, &models)?;
        for ix in indexes {
            write_dictionary(&tx, ix.part, &ix.ids, &ix.dictionary)?;
        }
        tx.commit()?;
        Ok(())
    }

    /// Writes the models of a training, replacing every earlier model and
    /// dictionary (parts not listed lose theirs); the dictionaries follow
    /// through [`Store::begin_dictionary`]. Inside [`Store::atomically`] only.
    pub fn replace_models(&mut self, models: &[ModelToWrite<'_>]) -> Result<(), StoreError> {
        super::dictionary_sink::in_transaction(&self.conn, "replace_models")?;
        write_models(&self.conn, models)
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
        Ok(self.dictionary_ids_direct(part)?.unwrap_or_default())
    }

    /// The blob of a part's dictionary filed under `key`.
    fn dictionary_blob(&self, part: Part, key: BlobKey) -> Result<Option<Vec<u8>>, StoreError> {
        let mut stmt = self
            .conn
            .prepare_cached("SELECT data FROM dict_columns WHERE part = ?1 AND col = ?2")?;
        Ok(stmt
            .query_row(params![part.name(), key.code()], |r| r.get(0))
            .optional()?)
    }

    /// Loads a part's dictionary with only the columns and statistics `needed`
    /// (all when `None`).
    pub fn dictionary(
        &self,
        part: Part,
        model: &Model,
        needed: Option<Needed<'_>>,
    ) -> Result<(Dictionary, Vec<i64>), StoreError> {
        let ids = self.dictionary_ids(part)?;
        let d = self.dictionary_of_rows(part, model, ids.len(), needed)?;
        Ok((d, ids))
    }

    /// [`Store::dictionary`] without its row map, for a caller that read
    /// [`Store::dictionary_ids`] (`rows` long) itself.
    pub fn dictionary_of_rows(
        &self,
        part: Part,
        model: &Model,
        rows: usize,
        needed: Option<Needed<'_>>,
    ) -> Result<Dictionary, StoreError> {
        // Each blob is read when the dictionary asks for it: f32 columns and
        // statistics straight into their vectors, so at most one column's
        // bytes are in flight (the first error is kept and returned).
        let mut failed: Option<StoreError> = None;
        let d = Dictionary::from_blobs(model, rows, needed, |key, limit| {
            if failed.is_some() {
                return None;
            }
            let read = match key {
                BlobKey::Cohort(_) => self
                    .dictionary_blob(part, key)
                    .map(|b| b.map(StoredBlob::Bytes)),
                _ => self
                    .dictionary_floats(part, key, limit)
                    .map(|v| v.map(StoredBlob::Floats)),
            };
            read.unwrap_or_else(|e| {
                failed = Some(e);
                None
            })
        });
        if let Some(e) = failed {
            return Err(e);
        }
        d.map_err(|e| StoreError::Corrupt(format!("dictionary of part {part}: {e}")))
    }
}
