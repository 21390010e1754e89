//! The motions' metadata of one committed state of a store, compact and
//! indexed: what a ranking needs per row (source, take, frames, seconds) and
//! what a hit shows (names, take, collection), without a query per hit.
//!
//! Takes' strings are held once per take (a million candidates of a few hundred
//! takes share them); each take lists its labelled motions, so naming the
//! labelled motion an auto candidate lies within reads one take, not the store.

use super::EngineError;
use super::search::{SearchHit, motion_label};
use crate::features::Part;
use crate::rank::{MotionSource, RowInfo};
use crate::store::Store;
use std::collections::HashMap;

/// Frames per second assumed for a take that stores none (never after import).
const DEFAULT_FPS: f64 = 30.0;

/// One take.
#[derive(Debug, Clone)]
struct TakeEntry {
    id: i64,
    path: String,
    collection: u32,
    performer: Option<String>,
    stem: String,
    fps: f64,
    /// The take's labelled motions (indices into [`Catalogue::motions`]).
    labelled: Vec<u32>,
}

/// One basic motion (labelled or candidate).
#[derive(Debug, Clone)]
struct MotionEntry {
    id: i64,
    /// Index into [`Catalogue::takes`].
    take: u32,
    start: i64,
    end: i64,
    part: Part,
    source: MotionSource,
}

/// Motion id -> catalogue index. SQLite row ids grow by one per insert, so
/// after imports and re-segmenting they are mostly dense: then a table indexed
/// by `id - first` (`u32::MAX`: no motion), else a hash map.
#[derive(Debug, Clone)]
enum IdIndex {
    Dense { first: i64, slots: Vec<u32> },
    Sparse(HashMap<i64, u32>),
}

impl Default for IdIndex {
    fn default() -> Self {
        IdIndex::Sparse(HashMap::new())
    }
}

impl IdIndex {
    /// The index of distinct `ids` (position i holds the i-th id).
    fn new(ids: impl ExactSizeIterator<Item = i64> + Clone) -> IdIndex {
        let n = ids.len();
        let (Some(first), Some(last)) = (ids.clone().min(), ids.clone().max()) else {
            return IdIndex::default();
        };
        let span = last.saturating_sub(first).saturating_add(1);
        if span > 0 && (span as u64) <= 8 * n as u64 + 1024 {
            let mut slots = vec![u32::MAX; span as usize];
            for (i, id) in ids.enumerate() {
                slots[(id - first) as usize] = i as u32;
            }
            IdIndex::Dense { first, slots }
        } else {
            IdIndex::Sparse(ids.enumerate().map(|(i, id)| (id, i as u32)).collect())
        }
    }

    fn get(&self, id: i64) -> Option<u32> {
        match self {
            IdIndex::Dense { first, slots } => {
                let i = usize::try_from(id.checked_sub(*first)?).ok()?;
                slots.get(i).copied().filter(|&s| s != u32::MAX)
            }
            IdIndex::Sparse(m) => m.get(&id).copied(),
        }
    }
}

/// Motion metadata of a whole store.
#[derive(Debug, Clone, Default)]
pub(crate) struct Catalogue {
    takes: Vec<TakeEntry>,
    motions: Vec<MotionEntry>,
    /// `(index into motions, name)` of every named motion (the labelled
    /// ones), by index: a million candidates carry no name field.
    names: Vec<(u32, Box<str>)>,
    by_id: IdIndex,
    /// Every collection's name (also those without motions), by index.
    collections: Vec<String>,
}

impl Catalogue {
    /// Reads every take and motion of `store` (call inside one read snapshot).
    pub(crate) fn load(store: &Store) -> Result<Catalogue, EngineError> {
        let mut cat = Catalogue {
            collections: store.collection_names()?,
            ..Catalogue::default()
        };
        let coll: HashMap<String, u32> = cat
            .collections
            .iter()
            .enumerate()
            .map(|(i, n)| (n.clone(), i as u32))
            .collect();
        let mut take_at = HashMap::new();
        for t in store.takes(&[])? {
            let collection = match coll.get(&t.collection) {
                Some(&c) => c,
                None => {
                    cat.collections.push(t.collection.clone());
                    (cat.collections.len() - 1) as u32
                }
            };
            take_at.insert(t.id, cat.takes.len() as u32);
            cat.takes.push(TakeEntry {
                id: t.id,
                path: t.source_path,
                collection,
                performer: t.performer,
                stem: t.stem,
                fps: if t.fps > 0.0 { t.fps } else { DEFAULT_FPS },
                labelled: Vec::new(),
            });
        }
        // Motions come in id order, mostly in runs of one take's: the last
        // take's index is reused instead of hashing its id again.
        let mut last: Option<(i64, u32)> = None;
        let motions = std::cell::RefCell::new(Vec::new());
        let names = std::cell::RefCell::new(Vec::new());
        let labelled = std::cell::RefCell::new(vec![Vec::new(); cat.takes.len()]);
        // (Re)start: what an earlier attempt handed over is dropped.
        let start = |n: Option<usize>| {
            let mut m = motions.borrow_mut();
            m.clear();
            m.reserve_exact(n.unwrap_or(0));
            names.borrow_mut().clear();
            labelled.borrow_mut().iter_mut().for_each(Vec::clear);
        };
        store.for_each_motion_span_restartable(start, |m| {
            let take = match last {
                Some((id, at)) if id == m.take => at,
                _ => match take_at.get(&m.take) {
                    Some(&at) => {
                        last = Some((m.take, at));
                        at
                    }
                    // A motion without its take (never after a committed write).
                    None => return,
                },
            };
            let mut motions = motions.borrow_mut();
            let at = motions.len() as u32;
            if m.source == MotionSource::Manual {
                labelled.borrow_mut()[take as usize].push(at);
            }
            if let Some(name) = m.name {
                names.borrow_mut().push((at, name.into_boxed_str()));
            }
            motions.push(MotionEntry {
                id: m.id,
                take,
                start: m.frames.0,
                end: m.frames.1,
                part: m.part,
                source: m.source,
            });
        })?;
        cat.motions = motions.into_inner();
        cat.names = names.into_inner();
        for (t, l) in cat.takes.iter_mut().zip(labelled.into_inner()) {
            t.labelled = l;
        }
        cat.by_id = IdIndex::new(cat.motions.iter().map(|m| m.id));
        Ok(cat)
    }

    /// Whether a collection of this name exists.
    pub(crate) fn has_collection(&self, name: &str) -> bool {
        self.collections.iter().any(|c| c == name)
    }

    /// Every collection's name.
    pub(crate) fn collection_names(&self) -> &[String] {
        &self.collections
    }

    fn entry(&self, id: i64) -> Option<&MotionEntry> {
        self.by_id.get(id).map(|i| &self.motions[i as usize])
    }

    /// The name of the motion at catalogue index `at`, if it has one.
    fn name_at(&self, at: u32) -> Option<&str> {
        self.names
            .binary_search_by_key(&at, |(i, _)| *i)
            .ok()
            .map(|k| &*self.names[k].1)
    }

    /// The stored name of motion `id`, if it has one.
    pub(crate) fn name_of(&self, id: i64) -> Option<&str> {
        self.name_at(self.by_id.get(id)?)
    }

    /// The catalogue index of motion `id` (dense: `0..len`).
    pub(crate) fn index_of(&self, id: i64) -> Option<u32> {
        self.by_id.get(id)
    }

    /// Number of motions.
    pub(crate) fn len(&self) -> usize {
        self.motions.len()
    }

    fn seconds(&self, m: &MotionEntry) -> f64 {
        (m.end + 1 - m.start).max(1) as f64 / self.takes[m.take as usize].fps
    }

    /// The ranking's view of motion `id`.
    pub(crate) fn row(&self, id: i64) -> RowInfo {
        match self.entry(id) {
            Some(m) => RowInfo {
                source: m.source,
                take: self.takes[m.take as usize].id,
                start: m.start.max(0) as usize,
                end: m.end.max(0) as usize,
                seconds: self.seconds(m),
            },
            // A dictionary row without a motion (never after a committed write).
            None => RowInfo {
                source: MotionSource::Manual,
                take: -1,
                start: 0,
                end: 0,
                seconds: 1.0,
            },
        }
    }

    /// Whether motion `id` passes a source filter and a collection filter
    /// (collection indices, empty: every collection).
    pub(crate) fn passes(
        &self,
        id: i64,
        source: Option<MotionSource>,
        collections: &[u32],
    ) -> bool {
        self.entry(id).is_some_and(|m| {
            source.is_none_or(|s| m.source == s)
                && (collections.is_empty()
                    || collections.contains(&self.takes[m.take as usize].collection))
        })
    }

    /// The collection index of motion `id`'s take.
    pub(crate) fn collection_of(&self, id: i64) -> Option<u32> {
        self.entry(id)
            .map(|m| self.takes[m.take as usize].collection)
    }

    /// The indices of these collection names (unknown names are skipped).
    pub(crate) fn collection_indices(&self, names: &[String]) -> Vec<u32> {
        names
            .iter()
            .filter_map(|n| self.collections.iter().position(|c| c == n))
            .map(|i| i as u32)
            .collect()
    }

    /// The name of the labelled motion of the same take that overlaps an auto
    /// candidate most (at least half of the candidate), if any.
    fn within(&self, m: &MotionEntry) -> Option<&str> {
        let len = (m.end + 1 - m.start).max(1);
        self.takes[m.take as usize]
            .labelled
            .iter()
            .filter_map(|&i| {
                let l = &self.motions[i as usize];
                let o = l.end.min(m.end) + 1 - l.start.max(m.start);
                Some((o, l.id, self.name_at(i)?))
            })
            .filter(|(o, _, _)| 2 * o >= len)
            .max_by_key(|(o, id, _)| (*o, *id))
            .map(|b| b.2)
    }

    /// Hits for ranked (motion id, score, explanation), in order; an id
    /// without a motion is skipped.
    pub(crate) fn hits(&self, ranked: Vec<super::search::Ranked>) -> Vec<SearchHit> {
        let mut out = Vec::with_capacity(ranked.len());
        for (id, score, explain) in ranked {
            let Some(at) = self.by_id.get(id) else {
                continue;
            };
            let m = &self.motions[at as usize];
            let name = self.name_at(at);
            let t = &self.takes[m.take as usize];
            let within = match m.source {
                MotionSource::Auto => self.within(m),
                MotionSource::Manual => None,
            };
            out.push(SearchHit {
                rank: out.len() + 1,
                label: motion_label(name, m.source, within),
                take_stem: t.stem.clone(),
                seconds: self.seconds(m),
                motion: m.id,
                take: t.id,
                take_path: t.path.clone(),
                collection: self.collections[t.collection as usize].clone(),
                performer: t.performer.clone(),
                start_frame: m.start,
                end_frame: m.end,
                part: m.part,
                name: name.map(str::to_string),
                source: m.source,
                score,
                explain,
                strength: None,
                tier: None,
                candidate: None,
            });
        }
        out
    }

    /// The span by which suppression compares motion `id`: an auto candidate's
    /// (take, first, last frame); `None` for anything else (never suppressed).
    pub(crate) fn span(&self, id: i64) -> Option<(i64, usize, usize)> {
        match self.entry(id) {
            Some(m) if m.source == MotionSource::Auto => Some((
                self.takes[m.take as usize].id,
                m.start.max(0) as usize,
                m.end.max(0) as usize,
            )),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::IdIndex;

    /// Dense and sparse indices answer alike: every id its position, ids in
    /// gaps, before, after or far away none (no panic on any id).
    #[test]
    fn id_index_dense_and_sparse_agree() {
        let cases: Vec<Vec<i64>> = vec![
            vec![],
            vec![7],
            (1..=1000).collect(),
            (1..=1000).filter(|i| i % 3 != 0).collect(),
            vec![5, 3, 9, 1],
            vec![1, 2, 3, 1 << 40],
            vec![i64::MIN, 0, i64::MAX],
        ];
        for ids in cases {
            let idx = IdIndex::new(ids.iter().copied());
            for (i, &id) in ids.iter().enumerate() {
                assert_eq!(idx.get(id), Some(i as u32), "{ids:?}");
            }
            for probe in [i64::MIN, -1, 0, 4, 6, 999, 1001, 1 << 41, i64::MAX] {
                let want = ids.iter().position(|&x| x == probe).map(|p| p as u32);
                assert_eq!(idx.get(probe), want, "{probe} in {ids:?}");
            }
        }
        assert!(matches!(
            IdIndex::new(
                (1..=1000i64)
                    .filter(|i| i % 3 != 0)
                    .collect::<Vec<_>>()
                    .into_iter()
            ),
            IdIndex::Dense { .. }
        ));
        assert!(matches!(
            IdIndex::new([1i64, 1 << 40].into_iter()),
            IdIndex::Sparse(_)
        ));
    }
}
