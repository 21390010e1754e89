//! The candidates' ranking: several parts' scores of one candidate, weighted.
//!
//! A candidate cut for the whole body is scored by every listed part's model
//! (all trained on the same units; scores ZT-normed), summed with weights, minus
//! `duration_prior` x the query's duration-prior penalty (the arithmetic is
//! `linalg::simd::fuse_block`, which the candidates' pass runs). The default (whole
//! weighted 1, legs 0.5, prior 0.4) is the configuration the candidates
//! protocols measured best (docs/evaluation.md).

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

    /// The fused score weights the parts and subtracts the prior: the
    /// arithmetic of `linalg::simd::fuse_block`, which the candidates' pass
    /// runs (a penalty of 0.5 is `z = 1`: ln seconds one sd above the mean).
    #[test]
    fn fused_scores_weight_parts_and_subtract_the_prior() {
        use crate::linalg::simd::{PenaltyPrior, fuse_block};
        let f = Fusion {
            weights: vec![(Part::Whole, 1.0), (Part::Legs, 0.5)],
            duration_prior: 2.0,
        };
        let fuse = |scores: &[&[f32]], ln: Option<&[f32]>| {
            let parts: Vec<(f32, &[f32])> = f
                .weights
                .iter()
                .zip(scores)
                .map(|(w, s)| (w.1, *s))
                .collect();
            let prior = ln.map(|_| PenaltyPrior {
                strength: f.duration_prior,
                mean: 0.0,
                sd: 1.0,
            });
            let mut out = vec![0.0; scores[0].len()];
            fuse_block(&parts, prior, ln.unwrap_or(&[]), &mut out);
            out
        };
        let s = fuse(&[&[1.0, 2.0], &[4.0, 0.0]], Some(&[1.0, 0.0]));
        assert_eq!(s, vec![2.0, 2.0]);
        assert_eq!(fuse(&[&[1.0], &[2.0]], None), vec![2.0]);
    }
}
