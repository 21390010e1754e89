//! A loaded searcher: the motions' metadata and each trained part's model and
//! dictionary of one committed state of a store, held in memory, so that a
//! word query only parses, filters and ranks.
//!
//! [`crate::engine::search`] builds one per call with only the columns the
//! query reads (a CLI process); a long-lived reader (the server) loads one with
//! every column of every part ([`Searcher::load`]) and keeps it until the
//! store changes. Both rank through [`crate::rank::rank`], so they answer the
//! same ids in the same order.

use super::EngineError;
use super::catalogue::Catalogue;
use super::reading::{StrengthScale, matched_names};
use super::search::{
    ClassUsed, ExplainItem, FoldedCandidate, NamesUsed, PriorUsed, Ranked, SearchOptions,
    SearchOutput, key_words,
};
use crate::features::Part;
use crate::index::model::Model;
use crate::index::query::Weight;
use crate::index::stored::Needed;
use crate::index::{BlockBounds, Dictionary};
use crate::rank::rows::{intersect_ranges, merge_ranges, push_row};
use crate::rank::{
    self, MotionSource, PartIndex, RankInput, RowIndex, RowInfo, RowNames, RowSet, Scorer,
    ValidRankParams, training::TrainingInfo,
};
use crate::store::Store;
use crate::words::{ClassMode, Synonyms};
use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};
use std::ops::Range;
use std::sync::{Arc, Mutex, PoisonError};

/// One part's model, training description and dictionary, with the ranking's
/// view of each dictionary row.
#[derive(Debug)]
struct LoadedPart {
    model: Model,
    info: TrainingInfo,
    dict: Dictionary,
    /// Motion id of each dictionary row.
    ids: Vec<i64>,
    /// The ranking's view of each row.
    rows: Vec<RowInfo>,
    /// The rows of each source as ranges, and their log durations.
    index: RowIndex,
    /// The rows' stored names (name tiers, folded candidates).
    names: RowNames,
    /// The rows of each collection (by catalogue collection index) as ranges:
    /// a collection filter reads these, not a row at a time.
    collections: Vec<Vec<Range<u32>>>,
    /// Per-block score bounds of `dict` (a loaded searcher's; `None` for a
    /// one-query load, which would spend more building them than they save).
    bounds: Option<BlockBounds>,
}

/// What [`LoadedPart::read`] loads of a dictionary: these columns for every
/// row, those only for the labelled motions' rows, and these modes'
/// statistics.
struct Wanted {
    columns: Vec<usize>,
    labelled_only: Vec<usize>,
    modes: Vec<ClassMode>,
}

impl LoadedPart {
    /// Reads part `part`'s model and dictionary (`columns`: which columns and
    /// class modes' statistics, `None` all). `Ok(None)` when the part has no model.
    ///
    /// `ranked: false` for a part whose rows only add to another part's
    /// candidates (a fused part of a cold query): its rows' ranking view,
    /// source and collection ranges are left empty (at 10^6 rows they cost
    /// about 20 ms), so such a part must never be searched as the primary.
    fn read(
        store: &Store,
        cat: &Catalogue,
        part: Part,
        ranked: bool,
        columns: impl FnOnce(&Model) -> Option<Wanted>,
    ) -> Result<Option<LoadedPart>, EngineError> {
        let Some((model, info)) = store.model(part)? else {
            return Ok(None);
        };
        let ids = store.dictionary_ids(part)?;
        let rows: Vec<RowInfo> = if ranked {
            ids.iter().map(|&id| cat.row(id)).collect()
        } else {
            Vec::new()
        };
        let wanted = columns(&model);
        // Columns read for labelled motions only are loaded up to the last
        // labelled row (labelled motions are usually imported before long
        // takes are segmented, so that is a short prefix).
        let labelled_end = rows
            .iter()
            .rposition(|r| r.source == MotionSource::Manual)
            .map_or(0, |r| r + 1);
        let needed = wanted.as_ref().map(|w| Needed {
            columns: &w.columns,
            modes: &w.modes,
            prefix_columns: &w.labelled_only,
            prefix_rows: labelled_end,
        });
        let dict = store.dictionary_of_rows(part, &model, ids.len(), needed)?;
        let mut collections = vec![Vec::new(); cat.collection_names().len()];
        for (r, &id) in ids.iter().enumerate().filter(|_| ranked) {
            if let Some(list) = cat
                .collection_of(id)
                .and_then(|c| collections.get_mut(c as usize))
            {
                push_row(list, r as u32);
            }
        }
        let names = if ranked {
            RowNames::new(
                &rows,
                // Candidates have no name: no look-up for them.
                ids.iter().zip(&rows).map(|(&id, r)| match r.source {
                    MotionSource::Manual => cat.name_of(id),
                    MotionSource::Auto => None,
                }),
                model.vocabulary(),
            )
        } else {
            RowNames::default()
        };
        Ok(Some(LoadedPart {
            model,
            info,
            dict,
            ids,
            names,
            index: RowIndex::new(&rows),
            rows,
            collections,
            bounds: None,
        }))
    }
}

/// (primary part, other part) -> the other's row of each primary row.
type RowMaps = HashMap<(Part, Part), Arc<RowMap>>;

/// The other part's row of each primary row (`u32::MAX`: not indexed there)
/// and its [`crate::rank::consecutive_runs`].
#[derive(Debug)]
struct RowMap {
    rows: Vec<u32>,
    runs: Vec<u32>,
}

/// Motions, models and dictionaries in memory; see the module doc.
#[derive(Debug)]
pub struct Searcher {
    catalogue: Catalogue,
    parts: BTreeMap<Part, LoadedPart>,
    synonyms: Synonyms,
    /// Row maps between parts' dictionaries, (primary, other) -> the other's
    /// row of each primary row (`u32::MAX`: not indexed there), made on first use.
    maps: Mutex<RowMaps>,
    /// Milliseconds the load took.
    load_ms: f64,
}

impl Searcher {
    /// Loads every trained part with every column, inside one read snapshot
    /// (so an import that commits meanwhile is seen whole or not at all).
    pub fn load(store: &Store) -> Result<Searcher, EngineError> {
        store.read_snapshot(|s| {
            let t0 = std::time::Instant::now();
            let mut me = Searcher::empty(s)?;
            for part in s.indexed_parts()? {
                if let Some(p) = LoadedPart::read(s, &me.catalogue, part, true, |_| None)? {
                    me.parts.insert(part, p);
                }
            }
            // Kept loaded: each part's block bounds let the candidates' pass
            // skip blocks that cannot reach the top.
            for p in me.parts.values_mut() {
                p.bounds = Some(BlockBounds::build(&p.model, &p.dict));
            }
            me.load_ms = ms(t0);
            Ok(me)
        })
    }

    /// Loads what `query` reads under `opts`: the primary part's columns of the
    /// query, and the fused parts' when the filters leave any auto candidate.
    /// Errors as [`Searcher::search`] (unknown collection, part not trained).
    pub(crate) fn load_for_query(
        store: &Store,
        query: &str,
        opts: &SearchOptions,
        params: &ValidRankParams,
    ) -> Result<Searcher, EngineError> {
        let t0 = std::time::Instant::now();
        let mut me = Searcher::empty(store)?;
        me.check_collections(&opts.collections)?;
        // The columns a part's score reads. The other fused parts score
        // candidates only, which rank without sub-query rivals: their rival
        // names' columns are never read (for "mae geri" on the scale library,
        // 41 of the legs' 55 columns).
        let columns = |m: &Model, rivals: bool| {
            let w = rank::parse_query(m, query, params, &me.synonyms);
            let (all, modes) = (w.columns(), w.modes());
            let plain = w.without_rivals();
            let columns = plain.columns();
            let (labelled_only, modes) = if rivals {
                (
                    all.into_iter().filter(|j| !columns.contains(j)).collect(),
                    modes,
                )
            } else {
                (Vec::new(), plain.modes())
            };
            Some(Wanted {
                columns,
                labelled_only,
                modes,
            })
        };
        // Labelled motions rank with their rival names; with `--source auto`
        // none is ranked, so none of those columns is read.
        let rivals = opts.source != Some(MotionSource::Auto);
        let primary = LoadedPart::read(store, &me.catalogue, opts.part, true, |m| {
            columns(m, rivals)
        })?
        .ok_or(EngineError::NoModel(opts.part))?;
        let (_, any_auto) = me.allowed(&primary, opts);
        let mut others = Vec::new();
        for p in fused_others(opts, params, any_auto) {
            if let Some(lp) =
                LoadedPart::read(store, &me.catalogue, p, false, |m| columns(m, false))?
            {
                others.push((p, lp));
            }
        }
        me.parts.insert(opts.part, primary);
        me.parts.extend(others);
        me.load_ms = ms(t0);
        Ok(me)
    }

    fn empty(store: &Store) -> Result<Searcher, EngineError> {
        Ok(Searcher {
            catalogue: Catalogue::load(store)?,
            parts: BTreeMap::new(),
            synonyms: Synonyms::from_pairs(
                store
                    .synonyms()?
                    .iter()
                    .map(|(k, v)| (k.as_str(), v.as_str())),
            )?,
            maps: Mutex::new(HashMap::new()),
            load_ms: 0.0,
        })
    }

    /// The parts loaded (those trained, for [`Searcher::load`]).
    pub fn parts(&self) -> Vec<Part> {
        self.parts.keys().copied().collect()
    }

    /// Milliseconds the load took.
    pub fn load_ms(&self) -> f64 {
        self.load_ms
    }

    /// Rows of `part`'s dictionary (0 when it is not loaded).
    pub fn rows(&self, part: Part) -> usize {
        self.parts.get(&part).map_or(0, |p| p.ids.len())
    }

    /// Answers a word query with the CLAFIC ranking of `opts` (the baseline
    /// method re-trains from frames: use [`crate::engine::search`]).
    pub fn search(&self, query: &str, opts: &SearchOptions) -> Result<SearchOutput, EngineError> {
        let params = opts.check()?;
        if params.method != rank::Method::Clafic {
            return Err(EngineError::Param {
                name: "method",
                expected: "clafic for a loaded searcher (the baseline re-trains from the store)"
                    .into(),
            });
        }
        self.check_collections(&opts.collections)?;
        self.search_checked(query, opts, &params, 0.0)
    }

    fn check_collections(&self, names: &[String]) -> Result<(), EngineError> {
        match names.iter().find(|n| !self.catalogue.has_collection(n)) {
            Some(n) => Err(EngineError::UnknownCollection {
                name: n.clone(),
                known: self.catalogue.collection_names().to_vec(),
            }),
            None => Ok(()),
        }
    }

    /// Rows of `part` under the filters of `opts` as ascending ranges (`None`:
    /// no filter), and whether any of them is an auto candidate.
    fn allowed<'p>(
        &self,
        part: &'p LoadedPart,
        opts: &SearchOptions,
    ) -> (Option<Cow<'p, [Range<u32>]>>, bool) {
        let ix = &part.index;
        let by_source = match opts.source {
            None => None,
            Some(MotionSource::Auto) => Some(&ix.auto[..]),
            Some(MotionSource::Manual) => Some(&ix.manual[..]),
        };
        let allowed: Option<Cow<'p, [Range<u32>]>> = if opts.collections.is_empty() {
            by_source.map(Cow::Borrowed)
        } else {
            let rows: Vec<Range<u32>> = self
                .catalogue
                .collection_indices(&opts.collections)
                .into_iter()
                .filter_map(|c| part.collections.get(c as usize))
                .flatten()
                .cloned()
                .collect();
            let rows = merge_ranges(rows);
            Some(Cow::Owned(match by_source {
                Some(src) => intersect_ranges(&rows, src),
                None => rows,
            }))
        };
        let any_auto = match &allowed {
            None => !ix.auto.is_empty(),
            Some(a) => !intersect_ranges(a, &ix.auto).is_empty(),
        };
        (allowed, any_auto)
    }

    /// `other`'s row of each of `primary`'s rows.
    fn map(&self, primary: Part, other: Part) -> Arc<RowMap> {
        let mut maps = self.maps.lock().unwrap_or_else(PoisonError::into_inner);
        Arc::clone(maps.entry((primary, other)).or_insert_with(|| {
            let (p, o) = (&self.parts[&primary].ids, &self.parts[&other].ids);
            // Stored row maps list their ids ascending: one merge of the two
            // lists, no lookup per row.
            if let Some(rows) = merge_rows(p, o) {
                let runs = crate::rank::consecutive_runs(&rows);
                return Arc::new(RowMap { rows, runs });
            }
            // Through the catalogue's dense motion numbers, not a hash per row.
            let mut at = vec![u32::MAX; self.catalogue.len()];
            for (r, &id) in self.parts[&other].ids.iter().enumerate() {
                if let Some(i) = self.catalogue.index_of(id) {
                    at[i as usize] = r as u32;
                }
            }
            let rows: Vec<u32> = self.parts[&primary]
                .ids
                .iter()
                .map(|&id| {
                    self.catalogue
                        .index_of(id)
                        .map_or(u32::MAX, |i| at[i as usize])
                })
                .collect();
            let runs = crate::rank::consecutive_runs(&rows);
            Arc::new(RowMap { rows, runs })
        }))
    }

    /// The query, with checked parameters and collections.
    pub(crate) fn search_checked(
        &self,
        query: &str,
        opts: &SearchOptions,
        params: &ValidRankParams,
        load_ms: f64,
    ) -> Result<SearchOutput, EngineError> {
        let primary = self
            .parts
            .get(&opts.part)
            .ok_or(EngineError::NoModel(opts.part))?;
        let t0 = std::time::Instant::now();
        let (allowed, any_auto) = self.allowed(primary, opts);
        let maps: Vec<(Part, Arc<RowMap>)> = fused_others(opts, params, any_auto)
            .into_iter()
            .filter(|p| self.parts.contains_key(p))
            .map(|p| (p, self.map(opts.part, p)))
            .collect();
        let mut parts = vec![PartIndex {
            part: opts.part,
            model: &primary.model,
            dict: &primary.dict,
            rows: None,
            runs: None,
            bounds: primary.bounds.as_ref(),
        }];
        parts.extend(maps.iter().map(|(p, map)| {
            let lp = &self.parts[p];
            PartIndex {
                part: *p,
                model: &lp.model,
                dict: &lp.dict,
                rows: Some(&map.rows[..]),
                runs: Some(&map.runs[..]),
                bounds: lp.bounds.as_ref(),
            }
        }));
        let input = RankInput {
            rows: &primary.rows,
            allowed: allowed.as_deref().map_or(RowSet::All, RowSet::Ranges),
            index: Some(&primary.index),
            scorer: Scorer::Clafic(parts),
            training: &primary.info.units,
            synonyms: &self.synonyms,
            names: Some(&primary.names),
        };
        let ranking = rank::rank(query, &input, params, opts.top)?;
        // The ranking parsed the query for the primary part already.
        let weight = match ranking.weight {
            Some(w) => w,
            None => rank::parse_query(&primary.model, query, params, &self.synonyms),
        };
        // Candidates rank without rival names: where those columns were not
        // loaded (none, or only the labelled motions' rows), a hit is
        // explained by the query's own classes (the shares are the same).
        let plain = weight.clone().without_rivals();
        let rival_columns = weight.columns();
        let mut ranked: Vec<Ranked> = Vec::with_capacity(ranking.hits.len());
        for h in &ranking.hits {
            let ex = if opts.explain {
                let row = h.row as usize;
                let w = if primary.dict.has_columns_at(&rival_columns, row) {
                    &weight
                } else {
                    &plain
                };
                Some(explain(w, &primary.dict, row)?)
            } else {
                None
            };
            ranked.push((primary.ids[h.row as usize], h.score as f64, ex));
        }
        // How a person reads the hits: strength, tiers, folded candidates.
        let known = weight.known_words();
        let scale = StrengthScale::of(
            &plain,
            &primary.dict,
            &primary.names,
            &primary.index.manual,
            &known,
        );
        let raw: Vec<u32> = ranking.hits.iter().map(|h| h.row).collect();
        let raw = plain.score_rows(&primary.dict, &raw)?;
        let mut hits = self.catalogue.hits(ranked);
        for (i, hit) in hits.iter_mut().enumerate() {
            let h = &ranking.hits[i];
            hit.strength = scale.map(|s| s.strength(raw[i] as f64));
            hit.tier = ranking.tiers.get(i).copied();
            hit.candidate = ranking
                .folded
                .iter()
                .find(|f| f.0 == h.row)
                .and_then(|(_, c)| {
                    let id = primary.ids[c.row as usize];
                    let row = &primary.rows[c.row as usize];
                    (self.catalogue.index_of(id).is_some()).then_some(FoldedCandidate {
                        motion: id,
                        start_frame: row.start as i64,
                        end_frame: row.end as i64,
                        score: c.score as f64,
                    })
                });
        }
        let took_ms = ms(t0);
        let prior = ranking.prior.map(|p| PriorUsed {
            strength: params.fusion.duration_prior,
            mean_ln_s: p.mean,
            sd_ln_s: p.sd,
        });
        let mut out = output(
            query,
            &weight,
            Answer {
                hits,
                per_source: ranking.per_source,
                fused_parts: ranking.fused,
                prior,
                took_ms,
                load_ms,
            },
        );
        let named = primary
            .index
            .manual
            .iter()
            .cloned()
            .flatten()
            .filter_map(|r| {
                let id = primary.ids[r as usize];
                let words = primary.names.words(r)?;
                let name = self.catalogue.name_of(id)?;
                let c = self.catalogue.collection_of(id)?;
                let coll = self.catalogue.collection_names().get(c as usize)?;
                Some((name, words, coll.as_str()))
            });
        (out.matched_names, out.matched_names_total) = matched_names(named, &known, 10);
        Ok(out)
    }
}

/// The parts other than the primary whose scores the candidates' ranking
/// fuses: none unless auto candidates are ranked and the fusion starts with
/// the primary part.
fn fused_others(opts: &SearchOptions, params: &ValidRankParams, any_auto: bool) -> Vec<Part> {
    if !any_auto || params.fusion.primary() != opts.part {
        return Vec::new();
    }
    params
        .fusion
        .parts()
        .into_iter()
        .filter(|&p| p != opts.part)
        .collect()
}

/// What a ranking produced, beside the parsed query.
pub(crate) struct Answer {
    pub(crate) hits: Vec<super::search::SearchHit>,
    pub(crate) per_source: bool,
    pub(crate) fused_parts: Vec<Part>,
    pub(crate) prior: Option<PriorUsed>,
    pub(crate) took_ms: f64,
    pub(crate) load_ms: f64,
}

/// The JSON contract's answer for a parsed query.
pub(crate) fn output(query: &str, weight: &Weight, a: Answer) -> SearchOutput {
    let classes = weight
        .classes
        .iter()
        .map(|c| ClassUsed {
            words: key_words(&c.key),
            kind: match c.key.mode() {
                ClassMode::Words => "word",
                ClassMode::Pairs => "pair",
                ClassMode::DirectedPairs => "directed",
            }
            .to_string(),
        })
        .collect();
    SearchOutput {
        query: query.to_string(),
        words: weight.words.iter().map(|w| w.text.clone()).collect(),
        pairs: weight.classes.iter().map(|c| key_words(&c.key)).collect(),
        unknown_words: weight.unknown_words.clone(),
        classes,
        corrections: weight.corrections.clone(),
        suggestions: weight.suggestions.clone(),
        related: weight.related.clone(),
        names: weight.specific.as_ref().map(|s| NamesUsed {
            own: s.own.len(),
            rivals: s.rivals.len(),
        }),
        score_scale: if a.per_source { "per-source" } else { "raw" }.to_string(),
        fused_parts: a.fused_parts,
        duration_prior: a.prior,
        took_ms: a.took_ms,
        load_ms: a.load_ms,
        matched_names: Vec::new(),
        matched_names_total: 0,
        hits: a.hits,
        like: None,
        refine: None,
    }
}

/// One row's per-class shares.
fn explain(
    weight: &Weight,
    dict: &Dictionary,
    row: usize,
) -> Result<Vec<ExplainItem>, EngineError> {
    let e = weight.explain(dict, row)?;
    Ok(e.parts
        .iter()
        .map(|p| ExplainItem {
            pair: key_words(&p.key),
            weight: p.weight,
            similarity: p.similarity,
            normalised: p.z.map(|_| p.value),
        })
        .collect())
}

/// `other`'s row of each of `primary`'s ids (`u32::MAX`: not there), by
/// merging the two lists; `None` unless both are strictly ascending (then the
/// caller maps through the catalogue).
fn merge_rows(primary: &[i64], other: &[i64]) -> Option<Vec<u32>> {
    let ascending = |v: &[i64]| v.windows(2).all(|w| w[0] < w[1]);
    if !ascending(primary) || !ascending(other) || other.len() > u32::MAX as usize {
        return None;
    }
    let mut out = Vec::with_capacity(primary.len());
    let mut j = 0;
    for &id in primary {
        while j < other.len() && other[j] < id {
            j += 1;
        }
        out.push(if other.get(j) == Some(&id) {
            j as u32
        } else {
            u32::MAX
        });
    }
    Some(out)
}

fn ms(t0: std::time::Instant) -> f64 {
    t0.elapsed().as_secs_f64() * 1e3
}

#[cfg(test)]
mod tests {
    use super::merge_rows;
    use proptest::prelude::*;
    use std::collections::HashMap;

    proptest! {
        /// The merge maps each id to its row in the other list exactly as a
        /// lookup by id does, and refuses lists that are not ascending.
        #[test]
        fn merged_row_map_equals_a_lookup(
            a in proptest::collection::btree_set(0i64..400, 0..200),
            b in proptest::collection::btree_set(0i64..400, 0..200),
        ) {
            let (a, b): (Vec<i64>, Vec<i64>) = (a.into_iter().collect(), b.into_iter().collect());
            let at: HashMap<i64, u32> = b.iter().enumerate().map(|(r, &id)| (id, r as u32)).collect();
            let want: Vec<u32> = a.iter().map(|id| at.get(id).copied().unwrap_or(u32::MAX)).collect();
            prop_assert_eq!(merge_rows(&a, &b), Some(want));
            if b.len() > 1 {
                let mut shuffled = b.clone();
                shuffled.swap(0, 1);
                prop_assert_eq!(merge_rows(&a, &shuffled), None);
            }
        }
    }
}
