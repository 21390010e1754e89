//! The evaluation protocols: which clips, which folds, what a query is, what is relevant.

use super::clips::{Clip, EvalSet};
use crate::ingest::{IngestError, datasets::Dataset};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// A protocol (`buyofu eval --dataset NAME`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Protocol {
    /// HDM05: 5 folds by actor; query = class words; relevant = same class.
    Hdm05,
    /// Bandai dataset-2: 3 folds by performer group; query = content words.
    BandaiPerformer,
    /// Bandai dataset-2: 3 folds by take number; query = content and style words.
    BandaiTake,
    /// Bandai dataset-2: the folds of bandai-take; query = the content words only,
    /// relevant = clips of exactly that content in any style (`walk` must not rank
    /// `walk turn left` first).
    BandaiContent,
    /// CMU mocap6: train on one subject's segments, search the other's candidates.
    Mocap6,
    /// Held-out HDM05 clips joined into long takes, then the candidates protocol.
    ConcatHdm05,
    /// Held-out Bandai clips joined into long takes, then the candidates protocol.
    ConcatBandai,
    /// buyofu's synthetic performers: folds by performer.
    Synthetic,
    /// Query by example on HDM05: held-out performer's clips against the others'.
    Hdm05Qbe,
    /// Query by example on Bandai dataset-2: one performer group against the others.
    BandaiQbe,
    /// Query by example on mocap6: one subject's segments against the other's candidates.
    Mocap6Qbe,
    /// HDM05, Bandai and mocap6 in one library: 5 folds by performer across them;
    /// queries = the training names' shared words and word pairs (`eval::mixed`).
    Mixed,
}

impl Protocol {
    /// The CLI name.
    pub fn name(self) -> &'static str {
        self.entry().1
    }

    /// One line on what the protocol does (the CLI's help for its name).
    pub fn summary(self) -> &'static str {
        self.entry().2
    }

    /// This protocol's row of [`Protocol::TABLE`].
    fn entry(self) -> &'static (Protocol, &'static str, &'static str) {
        // Every protocol has a row (`every_protocol_has_one_table_row`).
        Protocol::TABLE
            .iter()
            .find(|e| e.0 == self)
            .unwrap_or(&Protocol::TABLE[0])
    }

    /// Every protocol with its CLI name and a one-line summary, in CLI order.
    pub const TABLE: [(Protocol, &'static str, &'static str); 12] = [
        (
            Protocol::Hdm05,
            "hdm05",
            "HDM05: 5 folds by actor; query = class words; relevant = same class",
        ),
        (
            Protocol::BandaiPerformer,
            "bandai-performer",
            "Bandai dataset-2: 3 folds by performer group; query = content words",
        ),
        (
            Protocol::BandaiTake,
            "bandai-take",
            "Bandai dataset-2: 3 folds by take number; query = content and style words",
        ),
        (
            Protocol::BandaiContent,
            "bandai-content",
            "Bandai dataset-2: query = the content words only; relevant = that content",
        ),
        (
            Protocol::Mocap6,
            "mocap6",
            "CMU mocap6: train on one subject's segments, search the other's candidates",
        ),
        (
            Protocol::ConcatHdm05,
            "concat-hdm05",
            "Held-out HDM05 clips joined into long takes, then the candidates protocol",
        ),
        (
            Protocol::ConcatBandai,
            "concat-bandai",
            "Held-out Bandai clips joined into long takes, then the candidates protocol",
        ),
        (
            Protocol::Synthetic,
            "synthetic",
            "buyofu's synthetic performers: folds by performer",
        ),
        (
            Protocol::Hdm05Qbe,
            "hdm05-qbe",
            "Query by example on HDM05: a held-out performer's clips against the others'",
        ),
        (
            Protocol::BandaiQbe,
            "bandai-qbe",
            "Query by example on Bandai: one performer group's clips against the others'",
        ),
        (
            Protocol::Mocap6Qbe,
            "mocap6-qbe",
            "Query by example on mocap6: a labelled segment against the other subject's candidates",
        ),
        (
            Protocol::Mixed,
            "mixed",
            "HDM05, Bandai and mocap6 together: 5 folds by performer; queries = words and pairs of \
             2+ training names; held-out motions without and with labels (--quick: 2 folds)",
        ),
    ];

    /// The paper's query rule: each pair of a query must occur this often in
    /// the training names. mocap6 has one labelled segment per class and
    /// subject, so there it is 1; 5 elsewhere. For `mixed` it is the number of
    /// distinct training names a query's words must occur in: 2.
    pub fn min_pair_count(self) -> usize {
        match self {
            Protocol::Mocap6 => 1,
            Protocol::Mixed => 2,
            _ => 5,
        }
    }

    /// Parses the CLI name.
    pub fn from_name(s: &str) -> Option<Protocol> {
        Protocol::ALL.into_iter().find(|p| p.name() == s)
    }

    /// Every protocol, in CLI order.
    pub const ALL: [Protocol; 12] = {
        let mut all = [Protocol::Hdm05; 12];
        let mut i = 0;
        while i < all.len() {
            all[i] = Protocol::TABLE[i].0;
            i += 1;
        }
        all
    };

    /// True for the protocols that search automatic candidates.
    pub fn is_candidates(self) -> bool {
        matches!(
            self,
            Protocol::Mocap6 | Protocol::ConcatHdm05 | Protocol::ConcatBandai
        )
    }

    /// True for the query-by-example protocols (`eval::like`).
    pub fn is_qbe(self) -> bool {
        matches!(
            self,
            Protocol::Hdm05Qbe | Protocol::BandaiQbe | Protocol::Mocap6Qbe
        )
    }

    /// The clip protocol whose data and folds a candidates or query-by-example
    /// protocol reuses.
    pub fn clip_base(self) -> Protocol {
        match self {
            Protocol::ConcatHdm05 | Protocol::Hdm05Qbe => Protocol::Hdm05,
            Protocol::ConcatBandai | Protocol::BandaiQbe => Protocol::BandaiPerformer,
            Protocol::Mocap6Qbe => Protocol::Mocap6,
            p => p,
        }
    }

    /// The query text of a clip name, which is also its relevance key.
    pub fn query_key(self, name: &str) -> String {
        match self.clip_base() {
            // Names are `content style`: the query is the content.
            Protocol::BandaiPerformer | Protocol::BandaiContent => name
                .rsplit_once(' ')
                .map(|(c, _)| c.to_string())
                .unwrap_or_else(|| name.to_string()),
            _ => name.to_string(),
        }
    }
}

/// A train/test split of clip indices.
#[derive(Debug, Clone, PartialEq)]
pub struct Fold {
    /// Name of the held-out group.
    pub name: String,
    /// Training clips.
    pub train: Vec<usize>,
    /// Held-out clips.
    pub test: Vec<usize>,
}

/// `data/sub` when it exists, else `data` (a dataset's own folder was given).
impl Fold {
    /// The fold named `name` over clips `0..n` holding out those `held`
    /// selects; `None` when it would train on or test nothing.
    pub fn held_out(name: String, n: usize, held: impl Fn(usize) -> bool) -> Option<Fold> {
        let (test, train): (Vec<usize>, Vec<usize>) = (0..n).partition(|&i| held(i));
        (!test.is_empty() && !train.is_empty()).then_some(Fold { name, train, test })
    }
}

pub(super) fn pick(data: &Path, sub: &str) -> PathBuf {
    let d = data.join(sub);
    if d.exists() { d } else { data.to_path_buf() }
}

/// Loads a protocol's clips from a data folder (the dataset's own folder, or a
/// folder holding it like `shared/data`).
pub fn load(protocol: Protocol, data: &Path) -> Result<EvalSet, IngestError> {
    match protocol.clip_base() {
        Protocol::Hdm05 => {
            EvalSet::load(&[pick(&pick(data, "hdm05"), "amc")], Some(Dataset::Hdm05))
        }
        Protocol::BandaiPerformer | Protocol::BandaiTake | Protocol::BandaiContent => {
            let root = pick(data, "bandai-namco");
            EvalSet::load(&[pick(&root, "dataset-2")], Some(Dataset::Bandai))
        }
        Protocol::Mocap6 => EvalSet::load(
            &[pick(&pick(data, "cmu-mocap6"), "amc")],
            Some(Dataset::Mocap6),
        ),
        Protocol::Synthetic => EvalSet::load(&[data.to_path_buf()], Some(Dataset::Synth)),
        Protocol::Mixed => super::mixed::load(data),
        _ => unreachable!("clip_base returns a clip protocol"),
    }
}

fn take_number(stem: &str) -> String {
    stem.rsplit('_').next().unwrap_or("").to_string()
}

/// The folds of a protocol over `set` (`mixed`: its folds at seed 1,
/// [`super::mixed::folds`] for another seed).
pub fn folds(protocol: Protocol, set: &EvalSet) -> Vec<Fold> {
    if protocol == Protocol::Mixed {
        return super::mixed::folds(set, super::mixed::FOLDS, 1);
    }
    let group_of = |c: &Clip| -> String {
        match protocol {
            Protocol::BandaiTake | Protocol::BandaiContent => take_number(&set.takes[c.take].stem),
            _ => set.performer(c).to_string(),
        }
    };
    let groups: BTreeSet<String> = set.clips.iter().map(group_of).collect();
    let groups: Vec<String> = groups.into_iter().collect();
    // bandai-take: three folds of consecutive take numbers ({001,002},{003,004},{005,006}).
    let fold_sets: Vec<Vec<String>> =
        if matches!(protocol, Protocol::BandaiTake | Protocol::BandaiContent) {
            let k = 3.min(groups.len()).max(1);
            let per = groups.len().div_ceil(k);
            groups.chunks(per.max(1)).map(|c| c.to_vec()).collect()
        } else {
            groups.iter().map(|g| vec![g.clone()]).collect()
        };
    fold_sets
        .into_iter()
        .filter_map(|held| {
            Fold::held_out(held.join("+"), set.clips.len(), |i| {
                held.contains(&group_of(&set.clips[i]))
            })
        })
        .collect()
}

#[cfg(test)]
mod table_tests {
    use super::Protocol;

    #[test]
    fn every_protocol_has_one_table_row() {
        for (i, p) in Protocol::ALL.into_iter().enumerate() {
            let rows = Protocol::TABLE.iter().filter(|e| e.0 == p).count();
            assert_eq!(rows, 1, "{p:?}");
            assert_eq!(Protocol::TABLE[i].0, p);
            assert_eq!(Protocol::from_name(p.name()), Some(p));
            assert!(!p.summary().is_empty());
        }
        let mut names: Vec<&str> = Protocol::ALL.iter().map(|p| p.name()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), Protocol::ALL.len());
    }
}
