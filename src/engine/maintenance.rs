//! Recovery: removing takes (with their dictionary rows) and checking that a
//! database is whole.

use super::EngineError;
use super::register::{dictionary_motions, reindex};
use crate::store::{MotionFilter, Store, StoreError};

/// What to remove.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Removal {
    /// One take (by id), its frames, basic motions and candidates.
    Take(i64),
    /// Every take of a collection, and the collection.
    Collection(String),
}

/// What a removal deleted (the JSON of `buyofu remove`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RemoveSummary {
    /// Takes deleted.
    pub takes_removed: usize,
    /// Basic motions and candidates deleted.
    pub motions_removed: usize,
    /// Dictionary rows left over every trained part.
    pub indexed_motions: usize,
}

/// Removes takes and rebuilds every trained part's dictionary without them, in
/// ONE transaction.
pub fn remove(store: &mut Store, what: &Removal) -> Result<RemoveSummary, EngineError> {
    let ids: Vec<i64> = match what {
        Removal::Take(id) => {
            store.take(*id)?.ok_or(StoreError::NoSuchTake(*id))?;
            vec![*id]
        }
        Removal::Collection(name) => {
            super::check_collections(store, std::slice::from_ref(name))?;
            store
                .takes(std::slice::from_ref(name))?
                .iter()
                .map(|t| t.id)
                .collect()
        }
    };
    store.atomically(|store| {
        let (takes, motions) = store.remove_takes(&ids)?;
        let indexed = reindex(store)?;
        Ok(RemoveSummary {
            takes_removed: takes,
            motions_removed: motions,
            indexed_motions: indexed,
        })
    })
}

/// What `check` found (the JSON of `buyofu check`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CheckReport {
    /// True when nothing is wrong.
    pub ok: bool,
    /// Takes in the file.
    pub takes: usize,
    /// Basic motions and candidates.
    pub motions: usize,
    /// Parts with a trained model.
    pub indexed_parts: Vec<String>,
    /// Everything wrong, one sentence each.
    pub problems: Vec<String>,
}

/// Checks a database: SQLite's integrity check, every take with its frames and
/// motions, every trained part's model decoding and its dictionary holding
/// exactly one row per motion it should index, with one column per class.
pub fn check(store: &Store) -> Result<CheckReport, EngineError> {
    let mut problems = store.integrity_problems()?;
    problems.extend(store.take_problems()?);
    problems.extend(store.motion_snapshot_problems()?);
    let takes = store.takes(&[])?;
    for t in &takes {
        if let Err(e) = store.take_frames(t.id) {
            problems.push(format!("take {} ({}): {e}", t.id, t.source_path));
        }
    }
    let all = store.motions(&MotionFilter::default())?;
    let mut indexed_parts = Vec::new();
    for part in store.indexed_parts()? {
        indexed_parts.push(part.name().to_string());
        let model = match store.model(part) {
            Ok(Some((m, _))) => m,
            Ok(None) => continue,
            Err(e) => {
                problems.push(format!("part {part}: {e}"));
                continue;
            }
        };
        let mut want: Vec<i64> = dictionary_motions(&all, part)
            .iter()
            .map(|m| m.id)
            .collect();
        want.sort_unstable();
        match store.dictionary(part, &model, None) {
            Ok((dict, ids)) => {
                let mut have = ids.clone();
                have.sort_unstable();
                if have != want {
                    let missing = want
                        .iter()
                        .filter(|i| have.binary_search(i).is_err())
                        .count();
                    let extra = have
                        .iter()
                        .filter(|i| want.binary_search(i).is_err())
                        .count();
                    problems.push(format!(
                        "part {part}: the dictionary lacks {missing} motion(s) and holds {extra} unknown row(s); run `buyofu train` to rebuild it"
                    ));
                }
                if dict.rows() != ids.len() {
                    problems.push(format!(
                        "part {part}: the dictionary has {} rows for {} ids",
                        dict.rows(),
                        ids.len()
                    ));
                }
            }
            Err(e) => problems.push(format!("part {part}: {e}")),
        }
    }
    Ok(CheckReport {
        ok: problems.is_empty(),
        takes: takes.len(),
        motions: all.len(),
        indexed_parts,
        problems,
    })
}
