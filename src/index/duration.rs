//! A log-duration prior for ranking segmentation candidates.
//!
//! Automatic segmentation (method.md section 8) cuts thousands of candidates per
//! take, most far shorter or longer than any labelled motion; a 20-frame snippet
//! of walking can sit close to a "raise hand" subspace after unit-length scaling.
//! The prior fits a Gaussian to the log duration (seconds) of the training
//! motions whose names hold every query word, and a candidate's score loses
//! `strength x z^2 / 2` (z of its own log duration).

use crate::words::tokenize;
use std::collections::BTreeSet;

/// The smallest standard deviation of a fitted log duration.
pub const LOG_SD_FLOOR: f64 = 0.1;

/// Gaussian on ln(seconds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DurationPrior {
    /// Mean of ln(seconds).
    pub mean: f64,
    /// Standard deviation of ln(seconds), at least [`LOG_SD_FLOOR`].
    pub sd: f64,
}

fn word_set(text: &str) -> BTreeSet<String> {
    tokenize(text).into_iter().map(|w| w.text).collect()
}

/// A training set's distinct names, each with its words and its units'
/// positions (ascending): a prior fitted for many queries against one set
/// tests each name once per query instead of hashing every unit's name (at
/// 9,900 units that hashing was about 0.3 ms of a 3 ms search).
#[derive(Debug, Clone, Default)]
pub struct NameGroups {
    groups: Vec<(BTreeSet<String>, Vec<u32>)>,
}

impl NameGroups {
    /// The groups of `names` (in first-seen order).
    pub fn new(names: &[&str]) -> NameGroups {
        let mut at: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
        let mut groups: Vec<(BTreeSet<String>, Vec<u32>)> = Vec::new();
        for (i, n) in names.iter().enumerate() {
            let g = *at.entry(n).or_insert_with(|| {
                groups.push((word_set(n), Vec::new()));
                groups.len() - 1
            });
            groups[g].1.push(i as u32);
        }
        NameGroups { groups }
    }
}

impl DurationPrior {
    /// Fits the durations (seconds) of the training motions whose names hold every
    /// word of `query`; `None` when there is none (or a duration is not positive).
    pub fn fit(query: &str, names: &[&str], seconds: &[f64]) -> Option<DurationPrior> {
        Self::fit_grouped(query, &NameGroups::new(names), seconds)
    }

    /// [`DurationPrior::fit`] against a training set's [`NameGroups`] (the
    /// units' log durations summed in unit order, so the prior is the same
    /// bits).
    pub fn fit_grouped(query: &str, groups: &NameGroups, seconds: &[f64]) -> Option<DurationPrior> {
        let q = word_set(query);
        if q.is_empty() {
            return None;
        }
        let mut units: Vec<u32> = groups
            .groups
            .iter()
            .filter(|(words, _)| q.is_subset(words))
            .flat_map(|(_, u)| u.iter().copied())
            .collect();
        units.sort_unstable();
        let logs: Vec<f64> = units
            .iter()
            .filter_map(|&i| seconds.get(i as usize))
            .map(|s| s.ln())
            .collect();
        Self::from_logs(&logs)
    }

    /// The Gaussian of these log durations, in their order (`None` when there
    /// is none or one is not finite).
    fn from_logs(logs: &[f64]) -> Option<DurationPrior> {
        if logs.is_empty() || logs.iter().any(|l| !l.is_finite()) {
            return None;
        }
        let n = logs.len() as f64;
        let mean = logs.iter().sum::<f64>() / n;
        let var = logs.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / n;
        Some(DurationPrior {
            mean,
            sd: var.sqrt().max(LOG_SD_FLOOR),
        })
    }

    /// z^2 / 2 of a duration in seconds (0 at the mean).
    pub fn penalty(&self, seconds: f64) -> f64 {
        self.penalty_ln(ln_seconds(seconds))
    }

    /// [`DurationPrior::penalty`] of a duration given as [`ln_seconds`] (a
    /// ranking over many rows takes each row's logarithm once, not per query).
    /// The candidates' pass's own arithmetic (f32,
    /// [`crate::linalg::simd::PenaltyPrior::penalty`]), so every path that shows
    /// or checks a penalty gets the bits the ranking used.
    #[inline]
    pub fn penalty_ln(&self, ln_s: f64) -> f64 {
        let p = crate::linalg::simd::PenaltyPrior {
            strength: 1.0,
            mean: self.mean,
            sd: self.sd,
        };
        p.penalty(ln_s as f32) as f64
    }
}

/// The prior's argument: `ln(max(seconds, 1e-9))` (a zero duration stays
/// finite), rounded to f32: the candidates' pass keeps one per row in f32
/// (half the bytes it reads of them), and every other path rounds the same
/// way, so all give the same penalty bits.
#[inline]
pub fn ln_seconds(seconds: f64) -> f64 {
    (seconds.max(1e-9).ln() as f32) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The fit as it was before the name groups: every unit's name tested
    /// through a map, logs in unit order (the moments are the shared part).
    fn fit_by_units(query: &str, names: &[&str], seconds: &[f64]) -> Option<DurationPrior> {
        let q = word_set(query);
        if q.is_empty() {
            return None;
        }
        let mut holds: std::collections::HashMap<&str, bool> = std::collections::HashMap::new();
        let logs: Vec<f64> = names
            .iter()
            .zip(seconds)
            .filter(|(n, _)| *holds.entry(n).or_insert_with(|| q.is_subset(&word_set(n))))
            .map(|(_, &s)| s.ln())
            .collect();
        DurationPrior::from_logs(&logs)
    }

    proptest! {
        /// Grouped by name, the prior is the same bits as unit by unit, for
        /// repeated and interleaved names, more names than durations and
        /// non-positive durations.
        #[test]
        fn grouped_prior_equals_the_unit_by_unit_fit(
            units in proptest::collection::vec((0usize..6, -1.0f64..20.0), 0..60),
            extra in 0usize..3,
            query in 0usize..6,
        ) {
            let pool = ["mae geri", "geri", "jodan uke", "mae geri kamae", "kamae", "uke jodan mae"];
            let names: Vec<&str> = units.iter().map(|&(n, _)| pool[n]).chain(pool.iter().copied().take(extra)).collect();
            let seconds: Vec<f64> = units.iter().map(|&(_, s)| s).collect();
            let queries = ["mae geri", "geri", "uke", "kamae mae", "", "nothing"];
            let q = queries[query];
            let a = DurationPrior::fit_grouped(q, &NameGroups::new(&names), &seconds);
            let b = fit_by_units(q, &names, &seconds);
            prop_assert_eq!(a.map(|p| (p.mean.to_bits(), p.sd.to_bits())), b.map(|p| (p.mean.to_bits(), p.sd.to_bits())));
        }
    }

    #[test]
    fn fits_only_names_holding_every_query_word() {
        let names = [
            "raise left hand",
            "raise right hand",
            "raise left hand fast",
        ];
        let secs = [2.0, 100.0, 2.0];
        let p = DurationPrior::fit("raise left", &names, &secs).unwrap();
        // ln seconds are rounded to f32 (about 1e-7 relative).
        assert!((p.mean - 2f64.ln()).abs() < 1e-7);
        assert_eq!(p.sd, LOG_SD_FLOOR);
        assert!(p.penalty(2.0).abs() < 1e-9);
        // One sd (0.1 in ln) away either side costs 0.5.
        assert!((p.penalty(2.0 * 0.1f64.exp()) - 0.5).abs() < 1e-5);
        assert!((p.penalty(2.0 / 0.1f64.exp()) - 0.5).abs() < 1e-5);
        assert!(DurationPrior::fit("sit", &names, &secs).is_none());
        assert!(DurationPrior::fit("", &names, &secs).is_none());
    }

    #[test]
    fn spread_is_the_population_sd_of_the_logs() {
        let p = DurationPrior::fit("walk", &["walk a", "walk b"], &[1.0, 4.0]).unwrap();
        assert!((p.mean - 2f64.ln()).abs() < 1e-7);
        assert!((p.sd - 2f64.ln()).abs() < 1e-7);
        assert!(p.penalty(0.5) > p.penalty(1.0) && p.penalty(1.0) > p.penalty(2.0));
    }
}
