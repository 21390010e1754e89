//! The candidates' ranking: several parts' scores of one candidate, weighted.
//!
//! A candidate cut for the whole body is scored by every listed part's model
//! (all trained on the same units; scores ZT-normed), summed with weights, minus
//! `duration_prior` x the query's duration-prior penalty. The default (whole
//! weighted 1, legs 0.5, prior 0.4) is the configuration the candidates
//! protocols measured best (README, Evaluation).

use crate::features::Part;

/// Weighted parts and the duration prior of the candidates' ranking.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Fusion {
    /// (part, weight), in order; the first part is the part candidates are cut for.
    pub weights: Vec<(Part, f32)>,
    /// Strength of the log-duration prior (0 turns it off).
    pub duration_prior: f32,
}

impl Default for Fusion {
    /// whole x 1 + legs x 0.5, duration prior 0.4.
    fn default() -> Self {
        Fusion {
            weights: vec![(Part::Whole, 1.0), (Part::Legs, 0.5)],
            duration_prior: 0.4,
        }
    }
}

/// Why a fusion text did not parse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("fusion `{item}`: {expected}")]
pub struct FusionParseError {
    /// The item that failed.
    pub item: String,
    /// What was expected.
    pub expected: &'static str,
}

impl std::str::FromStr for Fusion {
    type Err = FusionParseError;

    /// `PART:W[,PART:W]...[,duration=S]`, e.g. `whole:1,legs:0.5,duration=0.4`.
    fn from_str(s: &str) -> Result<Fusion, FusionParseError> {
        let err = |item: &str, expected| FusionParseError {
            item: item.to_string(),
            expected,
        };
        let mut weights: Vec<(Part, f32)> = Vec::new();
        let mut duration_prior: f32 = 0.0;
        for item in s.split(',').map(str::trim).filter(|i| !i.is_empty()) {
            if let Some(v) = item.strip_prefix("duration=") {
                duration_prior = v
                    .parse()
                    .map_err(|_| err(item, "the duration prior is not a number"))?;
                continue;
            }
            let (p, w) = item
                .split_once(':')
                .ok_or_else(|| err(item, "expected PART:WEIGHT or duration=S"))?;
            let part = Part::from_name(p).ok_or_else(|| err(p, "unknown part"))?;
            let w: f32 = w
                .parse()
                .map_err(|_| err(item, "the weight is not a number"))?;
            if weights.iter().any(|x| x.0 == part) {
                return Err(err(p, "a part may be listed once"));
            }
            weights.push((part, w));
        }
        if weights.is_empty() {
            return Err(err(s, "at least one PART:WEIGHT"));
        }
        if weights.iter().any(|w| !w.1.is_finite()) || !duration_prior.is_finite() {
            return Err(err(s, "finite weights and duration prior"));
        }
        Ok(Fusion {
            weights,
            duration_prior,
        })
    }
}

impl Fusion {
    /// One part alone, no prior (the per-part rows of the candidates protocols).
    pub fn single(part: Part) -> Fusion {
        Fusion {
            weights: vec![(part, 1.0)],
            duration_prior: 0.0,
        }
    }

    /// The part candidates are cut for (the first listed).
    pub fn primary(&self) -> Part {
        self.weights[0].0
    }

    /// The parts whose dictionaries must index the primary part's candidates.
    pub fn parts(&self) -> Vec<Part> {
        self.weights.iter().map(|w| w.0).collect()
    }

    /// The JSON `options` entry of an evaluation row.
    pub fn options(&self) -> serde_json::Value {
        let w: serde_json::Map<String, serde_json::Value> = self
            .weights
            .iter()
            .map(|(p, w)| (p.name().to_string(), serde_json::json!(w)))
            .collect();
        serde_json::json!({"fusion": w, "duration_prior": self.duration_prior, "candidates": self.primary().name()})
    }

    /// Fused scores: `scores[i][row]` is part i's score; `penalty[row]` the
    /// duration prior's. Sums in listed order, then subtracts the prior (the
    /// arithmetic every caller shares, so rankings agree bit for bit).
    pub fn combine(&self, scores: &[Vec<f32>], penalty: Option<&[f32]>) -> Vec<f32> {
        let n = scores.first().map_or(0, |s| s.len());
        let mut total = vec![0.0f32; n];
        for ((_, w), s) in self.weights.iter().zip(scores) {
            for (t, &x) in total.iter_mut().zip(s) {
                *t += w * x;
            }
        }
        if let Some(p) = penalty {
            for (t, &x) in total.iter_mut().zip(p) {
                *t -= self.duration_prior * x;
            }
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fusion_parses_and_the_text_default_is_the_library_default() {
        let f: Fusion = "whole:1,legs:0.5,duration=0.4".parse().unwrap();
        assert_eq!(f, Fusion::default());
        let g: Fusion = " left_arm:2 , whole:1 ".parse().unwrap();
        assert_eq!(g.weights, vec![(Part::LeftArm, 2.0), (Part::Whole, 1.0)]);
        assert_eq!(g.duration_prior, 0.0);
        for bad in [
            "",
            "whole",
            "whole:x",
            "hand:1",
            "whole:1,whole:2",
            "duration=0.4",
            "whole:1,duration=x",
            "whole:inf",
        ] {
            assert!(bad.parse::<Fusion>().is_err(), "`{bad}` parsed");
        }
        let o = Fusion::default().options();
        assert_eq!(o["candidates"], "whole");
    }

    #[test]
    fn combine_weights_parts_and_subtracts_the_prior() {
        let f = Fusion {
            weights: vec![(Part::Whole, 1.0), (Part::Legs, 0.5)],
            duration_prior: 2.0,
        };
        let s = f.combine(&[vec![1.0, 2.0], vec![4.0, 0.0]], Some(&[0.5, 0.0]));
        assert_eq!(s, vec![2.0, 2.0]);
        assert_eq!(f.combine(&[vec![1.0], vec![2.0]], None), vec![2.0]);
    }
}
