//! The stored names of the ranked rows: what a labelled motion is called decides
//! whether it is what a word query asks for, before any subspace score.
//!
//! A user who types `kick` means every motion named with the word `kick`, in
//! whatever collection and whoever named it (`kick normal`, `kickLFront1Reps`).
//! A labelled motion's name is known, so its subspace score should only order
//! motions among those the name already says the same of. The ranking therefore
//! puts the rows in tiers ([`Tier`]), each ranked by its scores:
//! 1. labelled motions whose name holds every known query word and holds no
//!    other such name as a strict subset (`walk normal` for `walk`: the most
//!    specific names);
//! 2. the other labelled motions whose name holds every query word
//!    (`walk turn left normal` for `walk`);
//! 3. rows without a name: unnamed takes and automatic candidates, which only
//!    the scores can rank (their order among themselves is exactly what it is
//!    without names);
//! 4. labelled motions whose name lacks a query word: their name says they are
//!    not what was asked for.
//!
//! Names are compared as sets of normalised words (the training names' own
//! normalisation, [`crate::words::tokenize_with`] over the model's vocabulary),
//! so `Kick_Left` and `kick left` are one name and `bow` is never found inside
//! `elbowToKnee` (whose words are `elbow`, `to`, `knee`).
//!
//! A candidate that lies within a labelled motion (at least half of it inside
//! one of the same take, the rule of the `auto: within NAME` label) is that
//! motion to the user: when that motion may be returned too, the candidate is
//! *folded* into it instead of being ranked on its own.

use super::rows::{MotionSource, RowInfo};
use crate::words::{Vocabulary, distinct_words, tokenize_with};
use std::collections::HashMap;
use std::ops::Range;

/// No name (an index into [`RowNames::names`] otherwise).
const NONE: u32 = u32::MAX;

/// The rank tiers of a word query, best first (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Tier {
    /// Named with every query word, and no other such name is a strict subset.
    Specific,
    /// Named with every query word.
    Holds,
    /// No name: the scores alone rank it.
    Unnamed,
    /// Named, and the name lacks a query word.
    Other,
}

impl Tier {
    /// Every tier, best first.
    pub const ALL: [Tier; 4] = [Tier::Specific, Tier::Holds, Tier::Unnamed, Tier::Other];
}

/// The names of the ranked rows (one entry per row) and the candidates folded
/// into labelled motions; built once per set of rows, read by every query.
#[derive(Debug, Clone, Default)]
pub struct RowNames {
    /// Per row: its name's index into `names`, or `NONE`.
    of_row: Vec<u32>,
    /// Distinct names, each as its sorted distinct words.
    names: Vec<Vec<String>>,
    /// Candidate rows inside a named labelled motion, as ascending disjoint
    /// ranges, each with the row of that motion.
    folded: Vec<(Range<u32>, u32)>,
}

impl RowNames {
    /// The names of `rows` (`names[i]`: row i's stored name; `None` for
    /// candidates and unnamed takes), normalised with `vocab`.
    pub fn new<'s>(
        rows: &[RowInfo],
        names: impl IntoIterator<Item = Option<&'s str>>,
        vocab: &Vocabulary,
    ) -> RowNames {
        let mut ids: HashMap<Vec<String>, u32> = HashMap::new();
        let mut out = RowNames::default();
        let mut by_text: HashMap<&str, u32> = HashMap::new();
        for (r, name) in names.into_iter().enumerate().take(rows.len()) {
            let named = rows[r].source == MotionSource::Manual;
            let id = match name.filter(|_| named) {
                None => NONE,
                Some(text) => *by_text.entry(text).or_insert_with(|| {
                    let words = distinct_words(&tokenize_with(text, Some(vocab)));
                    if words.is_empty() {
                        return NONE;
                    }
                    let next = out.names.len() as u32;
                    *ids.entry(words.clone()).or_insert_with(|| {
                        out.names.push(words);
                        next
                    })
                }),
            };
            out.of_row.push(id);
        }
        out.of_row.resize(rows.len(), NONE);
        out.folded = folded_candidates(rows, &out.of_row);
        out
    }

    /// Rows this was made for.
    pub fn len(&self) -> usize {
        self.of_row.len()
    }

    /// Whether it names no row.
    pub fn is_empty(&self) -> bool {
        self.of_row.is_empty()
    }

    /// The sorted distinct words of row `row`'s name (`None`: no name).
    pub fn words(&self, row: u32) -> Option<&[String]> {
        let id = *self.of_row.get(row as usize)?;
        self.names.get(id as usize).map(Vec::as_slice)
    }

    /// Whether row `row` has a name.
    pub fn is_named(&self, row: u32) -> bool {
        self.of_row.get(row as usize).is_some_and(|&i| i != NONE)
    }

    /// The candidate rows inside named labelled motions, with those motions' rows.
    pub fn folded(&self) -> &[(Range<u32>, u32)] {
        &self.folded
    }

    /// Each named row of `rows` with its tier for the query's known words
    /// `query` (sorted, distinct). Unnamed rows are left out. With no query
    /// word every name is [`Tier::Other`].
    pub fn tiers(&self, rows: &[u32], query: &[String]) -> Vec<(u32, Tier)> {
        // Per distinct name among `rows`: does it hold the query?
        let mut holds: HashMap<u32, bool> = HashMap::new();
        for &r in rows {
            if let Some(&id) = self.of_row.get(r as usize).filter(|&&i| i != NONE) {
                holds.entry(id).or_insert_with(|| {
                    !query.is_empty() && holds_all(&self.names[id as usize], query)
                });
            }
        }
        let holders: Vec<u32> = holds.iter().filter(|e| *e.1).map(|e| *e.0).collect();
        // A holder that strictly contains another holder is less specific than
        // a name the user could equally have meant.
        let specific: HashMap<u32, bool> = holders
            .iter()
            .map(|&a| {
                let na = &self.names[a as usize];
                let contains_other = holders.iter().any(|&b| {
                    let nb = &self.names[b as usize];
                    b != a && nb.len() < na.len() && holds_all(na, nb)
                });
                (a, !contains_other)
            })
            .collect();
        rows.iter()
            .filter_map(|&r| {
                let id = *self.of_row.get(r as usize).filter(|&&i| i != NONE)?;
                let tier = match (holds[&id], specific.get(&id)) {
                    (true, Some(true)) => Tier::Specific,
                    (true, _) => Tier::Holds,
                    (false, _) => Tier::Other,
                };
                Some((r, tier))
            })
            .collect()
    }
}

/// Whether the sorted words `name` hold every word of the sorted `words`.
pub fn holds_all(name: &[String], words: &[String]) -> bool {
    words.iter().all(|w| name.binary_search(w).is_ok())
}

/// The candidates of `rows` that lie at least half inside a named labelled
/// motion of the same take (the one overlapping most; ties: the lower row),
/// as ranges of consecutive candidate rows with the same motion.
fn folded_candidates(rows: &[RowInfo], of_row: &[u32]) -> Vec<(Range<u32>, u32)> {
    let mut labelled: HashMap<i64, Vec<u32>> = HashMap::new();
    for (r, info) in rows.iter().enumerate() {
        if info.source == MotionSource::Manual && of_row[r] != NONE {
            labelled.entry(info.take).or_default().push(r as u32);
        }
    }
    let mut out: Vec<(Range<u32>, u32)> = Vec::new();
    if labelled.is_empty() {
        return out;
    }
    // Rows come take by take: one look-up per run of a take's rows.
    let mut current: Option<(i64, Option<&Vec<u32>>)> = None;
    for (r, info) in rows.iter().enumerate() {
        if info.source != MotionSource::Auto || info.end < info.start {
            continue;
        }
        let list = match current {
            Some((take, list)) if take == info.take => list,
            _ => {
                let list = labelled.get(&info.take);
                current = Some((info.take, list));
                list
            }
        };
        let Some(list) = list else {
            continue;
        };
        let len = info.end - info.start + 1;
        let best = list
            .iter()
            .filter_map(|&l| {
                let m = &rows[l as usize];
                let lo = m.start.max(info.start);
                let hi = m.end.min(info.end);
                (hi >= lo && 2 * (hi - lo + 1) >= len).then_some((hi - lo + 1, l))
            })
            .max_by(|a, b| a.0.cmp(&b.0).then(b.1.cmp(&a.1)));
        if let Some((_, l)) = best {
            let r = r as u32;
            match out.last_mut() {
                Some((range, m)) if range.end == r && *m == l => range.end = r + 1,
                _ => out.push((r..r + 1, l)),
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(source: MotionSource, take: i64, start: usize, end: usize) -> RowInfo {
        RowInfo {
            source,
            take,
            start,
            end,
            seconds: 1.0,
        }
    }

    fn q(words: &[&str]) -> Vec<String> {
        words.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn a_word_finds_every_name_that_holds_it() {
        use MotionSource::*;
        let vocab = Vocabulary::learn([
            "kick normal",
            "kickLFront1Reps",
            "walk normal",
            "walk turn left normal",
            "elbowToKnee",
        ]);
        // One motion a take; the last row a candidate.
        let rows: Vec<RowInfo> = (1..=7)
            .map(|t| row(if t < 7 { Manual } else { Auto }, t, 0, 10))
            .collect();
        let names = [
            Some("kick normal"),
            Some("kickLFront1Reps"),
            Some("walk normal"),
            Some("Walk_Turn-Left normal"),
            Some("elbowToKnee"),
            None,
            None,
        ];
        let rn = RowNames::new(&rows, names, &vocab);
        let all: Vec<u32> = (0..7).collect();
        let kick = rn.tiers(&all, &q(&["kick"]));
        assert_eq!(
            kick,
            vec![
                (0, Tier::Specific),
                (1, Tier::Specific),
                (2, Tier::Other),
                (3, Tier::Other),
                (4, Tier::Other)
            ],
            "both kick names are kicks, neither holds the other"
        );
        let walk = rn.tiers(&all, &q(&["walk"]));
        assert_eq!(walk[2], (2, Tier::Specific));
        assert_eq!(walk[3], (3, Tier::Holds), "the turn holds the plain walk");
        // `bow` is a substring of `elbow`, not a word of the name.
        let bow = rn.tiers(&all, &q(&["bow"]));
        assert!(bow.iter().all(|t| t.1 == Tier::Other));
        assert!(rn.tiers(&all, &[]).iter().all(|t| t.1 == Tier::Other));
        assert!(!rn.is_named(5) && !rn.is_named(6) && rn.is_named(4));
    }

    #[test]
    fn candidates_inside_a_labelled_motion_fold_into_it() {
        use MotionSource::*;
        let vocab = Vocabulary::learn(["walk", "run"]);
        let rows = vec![
            row(Manual, 1, 0, 99),
            row(Manual, 1, 100, 199),
            row(Manual, 2, 0, 99),
            row(Auto, 1, 10, 50),
            row(Auto, 1, 60, 120),
            row(Auto, 1, 90, 130),
            row(Auto, 1, 150, 400),
            row(Auto, 2, 10, 20),
            row(Auto, 3, 10, 20),
        ];
        let mut names = [None; 9];
        names[0] = Some("walk");
        names[1] = Some("run");
        let rn = RowNames::new(&rows, names, &vocab);
        // 60..120: 40 of 61 frames in the walk; 90..130: 31 of 41 in the run;
        // 150..400 only 50 of 251 in the run; take 2's motion has no name.
        assert_eq!(rn.folded(), &[(3..5, 0), (5..6, 1)]);
    }
}
