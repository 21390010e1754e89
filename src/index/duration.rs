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

impl DurationPrior {
    /// Fits the durations (seconds) of the training motions whose names hold every
    /// word of `query`; `None` when there is none (or a duration is not positive).
    pub fn fit(query: &str, names: &[&str], seconds: &[f64]) -> Option<DurationPrior> {
        let q = word_set(query);
        if q.is_empty() {
            return None;
        }
        // Training units repeat a few names many times: test each name once.
        let mut holds: std::collections::HashMap<&str, bool> = std::collections::HashMap::new();
        let logs: Vec<f64> = names
            .iter()
            .zip(seconds)
            .filter(|(n, _)| *holds.entry(n).or_insert_with(|| q.is_subset(&word_set(n))))
            .map(|(_, &s)| s.ln())
            .collect();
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
    #[inline]
    pub fn penalty_ln(&self, ln_s: f64) -> f64 {
        let z = (ln_s - self.mean) / self.sd;
        0.5 * z * z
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
