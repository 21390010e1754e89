//! The authors' earlier method (MVA 2005, method.md section 9), kept as the baseline.
//!
//! Per word (or per pair, the "+pairs" variant): mean and population variance of every
//! feature element over the training motions whose name contains it. Elements whose
//! variance is below a threshold are the word's feature (their means): stable elements
//! are what the word fixes. A query averages its words' features per element (over the
//! words that selected that element) and ranks motions by the Euclidean distance over
//! those elements, ascending.

use super::query::Hit;
use super::topk::TopK;
use super::{IndexError, check_rows};
use crate::words::{ClassKey, ClassMode, Vocabulary, classes_of, query_classes, tokenize_with};
use std::collections::{BTreeMap, HashMap};
use std::str::FromStr;

/// Which elements form a word's feature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VarThreshold {
    /// Variance strictly below this value (squared feature units).
    Absolute(f64),
    /// Variance at or below this percentile (0-100, nearest rank) of the word's own
    /// element variances; `Percentile(50.0)` keeps the steadier half.
    Percentile(f64),
}

impl FromStr for VarThreshold {
    type Err = IndexError;
    /// `"p50"` -> `Percentile(50)`, `"0.01"` -> `Absolute(0.01)`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = IndexError::Config("threshold: a number or pNN");
        let t = s.trim();
        if let Some(p) = t.strip_prefix(['p', 'P']) {
            let v: f64 = p.parse().map_err(|_| bad.clone())?;
            if (0.0..=100.0).contains(&v) {
                return Ok(VarThreshold::Percentile(v));
            }
            return Err(bad);
        }
        let v: f64 = t.parse().map_err(|_| bad.clone())?;
        if v.is_finite() && v >= 0.0 {
            Ok(VarThreshold::Absolute(v))
        } else {
            Err(bad)
        }
    }
}

/// Baseline parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaselineParams {
    /// Use word pairs instead of single words ("+pairs").
    pub pairs: bool,
    /// Element selection.
    pub threshold: VarThreshold,
}

impl Default for BaselineParams {
    fn default() -> Self {
        Self {
            pairs: false,
            threshold: VarThreshold::Percentile(50.0),
        }
    }
}

/// A word's (or pair's) feature: selected elements and their training means.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassFeature {
    /// Selected element indices, ascending.
    pub elements: Vec<u32>,
    /// Mean of each selected element.
    pub means: Vec<f32>,
}

/// The query's combined feature.
#[derive(Debug, Clone, PartialEq)]
pub struct QueryFeature {
    /// Elements, ascending.
    pub elements: Vec<u32>,
    /// Target value per element (average over the words that selected it).
    pub means: Vec<f32>,
    /// Query classes the baseline does not know.
    pub unknown: Vec<ClassKey>,
}

/// Trained baseline.
#[derive(Debug, Clone, PartialEq)]
pub struct Baseline {
    params: BaselineParams,
    dim: usize,
    vocabulary: Vocabulary,
    classes: HashMap<ClassKey, ClassFeature>,
}

impl Baseline {
    /// Train on names and row-major features.
    pub fn train(
        params: &BaselineParams,
        names: &[&str],
        features: &[f32],
        dim: usize,
    ) -> Result<Self, IndexError> {
        let rows = check_rows(features, dim)?;
        if rows != names.len() {
            return Err(IndexError::NameCount {
                names: names.len(),
                rows,
            });
        }
        if let VarThreshold::Absolute(v) = params.threshold
            && !(v.is_finite() && v >= 0.0)
        {
            return Err(IndexError::Config("threshold must be finite and >= 0"));
        }
        if let VarThreshold::Percentile(p) = params.threshold
            && !(0.0..=100.0).contains(&p)
        {
            return Err(IndexError::Config("percentile must be in [0, 100]"));
        }
        let vocabulary = Vocabulary::learn(names.iter().copied());
        let mode = if params.pairs {
            ClassMode::Pairs
        } else {
            ClassMode::Words
        };
        let mut members: BTreeMap<ClassKey, Vec<usize>> = BTreeMap::new();
        for (i, name) in names.iter().enumerate() {
            let words = tokenize_with(name, Some(&vocabulary));
            let mut keys = classes_of(&words, mode);
            if params.pairs {
                // Single words too, so one-word queries work.
                keys.extend(classes_of(&words, ClassMode::Words));
            }
            for k in keys {
                members.entry(k).or_default().push(i);
            }
        }
        let mut classes = HashMap::new();
        for (key, m) in members {
            let n = m.len() as f64;
            let mut mean = vec![0f64; dim];
            for &r in &m {
                for (a, &v) in mean.iter_mut().zip(&features[r * dim..(r + 1) * dim]) {
                    *a += v as f64;
                }
            }
            mean.iter_mut().for_each(|a| *a /= n);
            let mut var = vec![0f64; dim];
            for &r in &m {
                for ((a, &v), &mu) in var
                    .iter_mut()
                    .zip(&features[r * dim..(r + 1) * dim])
                    .zip(&mean)
                {
                    *a += (v as f64 - mu).powi(2);
                }
            }
            var.iter_mut().for_each(|a| *a /= n);
            let keep: Box<dyn Fn(f64) -> bool> = match params.threshold {
                VarThreshold::Absolute(t) => Box::new(move |v| v < t),
                VarThreshold::Percentile(p) => {
                    let mut s = var.clone();
                    s.sort_by(f64::total_cmp);
                    let idx = ((p / 100.0 * dim as f64).ceil() as usize).clamp(1, dim) - 1;
                    let t = s[idx];
                    Box::new(move |v| v <= t)
                }
            };
            let mut f = ClassFeature {
                elements: Vec::new(),
                means: Vec::new(),
            };
            for (e, (&v, &mu)) in var.iter().zip(&mean).enumerate() {
                if keep(v) {
                    f.elements.push(e as u32);
                    f.means.push(mu as f32);
                }
            }
            classes.insert(key, f);
        }
        Ok(Baseline {
            params: *params,
            dim,
            vocabulary,
            classes,
        })
    }

    /// Feature of a class, if known.
    pub fn class_feature(&self, key: &ClassKey) -> Option<&ClassFeature> {
        self.classes.get(key)
    }

    /// Combine the query's words (or pairs) into one feature.
    pub fn query_feature(&self, text: &str) -> QueryFeature {
        let words = tokenize_with(text, Some(&self.vocabulary));
        let mode = if self.params.pairs {
            ClassMode::Pairs
        } else {
            ClassMode::Words
        };
        let mut sum: BTreeMap<u32, (f64, u32)> = BTreeMap::new();
        let mut unknown = Vec::new();
        for key in query_classes(&words, mode) {
            match self.classes.get(&key) {
                Some(f) => {
                    for (&e, &m) in f.elements.iter().zip(&f.means) {
                        let s = sum.entry(e).or_insert((0.0, 0));
                        s.0 += m as f64;
                        s.1 += 1;
                    }
                }
                None => unknown.push(key),
            }
        }
        QueryFeature {
            elements: sum.keys().copied().collect(),
            means: sum.values().map(|&(s, c)| (s / c as f64) as f32).collect(),
            unknown,
        }
    }

    /// Euclidean distance of one motion to the query feature over its elements.
    pub fn distance(q: &QueryFeature, x: &[f32]) -> f64 {
        q.elements
            .iter()
            .zip(&q.means)
            .map(|(&e, &m)| (x.get(e as usize).copied().unwrap_or(0.0) as f64 - m as f64).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// The k nearest motions (`Hit::score` = distance, ascending; ties by row).
    /// Empty when no query word is known.
    pub fn rank(
        &self,
        text: &str,
        features: &[f32],
        dim: usize,
        k: usize,
    ) -> Result<Vec<Hit>, IndexError> {
        if dim != self.dim {
            return Err(IndexError::Dimension {
                expected: self.dim,
                got: dim,
            });
        }
        check_rows(features, dim)?;
        let q = self.query_feature(text);
        if q.elements.is_empty() {
            return Ok(Vec::new());
        }
        let mut top = TopK::new(k);
        for (i, x) in features.chunks_exact(dim).enumerate() {
            top.push(i as u32, -(Self::distance(&q, x) as f32));
        }
        Ok(top
            .into_sorted()
            .into_iter()
            .map(|(s, row)| Hit { row, score: -s })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_steady_elements_and_ranks_by_distance() {
        // Element 0 is steady for "a", element 1 steady for "b".
        let names = ["a", "a", "b", "b"];
        let x = [1.0f32, 0.0, 1.0, 5.0, 0.0, 2.0, 9.0, 2.0];
        let b = Baseline::train(
            &BaselineParams {
                pairs: false,
                threshold: VarThreshold::Absolute(0.5),
            },
            &names,
            &x,
            2,
        )
        .unwrap();
        assert_eq!(
            b.class_feature(&ClassKey::Word("a".into()))
                .unwrap()
                .elements,
            vec![0]
        );
        assert_eq!(
            b.class_feature(&ClassKey::Word("b".into())).unwrap().means,
            vec![2.0]
        );
        let q = b.query_feature("a b");
        assert_eq!(q.elements, vec![0, 1]);
        let hits = b.rank("b", &x, 2, 4).unwrap();
        assert_eq!(hits[0].score, 0.0);
        assert_eq!((hits[0].row, hits[1].row), (2, 3));
        assert_eq!(hits[2].score, 2.0); // row 0: |0 - 2|
        assert_eq!(
            "p50".parse::<VarThreshold>().unwrap(),
            VarThreshold::Percentile(50.0)
        );
        assert!("px".parse::<VarThreshold>().is_err());
    }
}
