//! Candidate intervals from boundaries.

use super::params::SegmentParams;

/// A candidate basic motion: frames `start..=end` of a take.
pub use crate::features::Span as Candidate;

/// Every pair of boundaries `b_i < b_j` with `f_min <= b_j - b_i <= f_max` (scaled
/// to `fps`), in order of start then end.
pub fn candidates(b: &[usize], fps: f64, params: &SegmentParams) -> Vec<Candidate> {
    let lo = SegmentParams::scaled(params.f_min, fps);
    let hi = SegmentParams::scaled(params.f_max, fps);
    let mut out = Vec::new();
    for (i, &s) in b.iter().enumerate() {
        for &e in &b[i + 1..] {
            let len = (e - s) as f64;
            if len > hi {
                break;
            }
            if len >= lo {
                out.push(Candidate { start: s, end: e });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_within_length_limits() {
        let p = SegmentParams {
            f_min: 10.0,
            f_max: 30.0,
            ..Default::default()
        };
        let c = candidates(&[0, 5, 20, 40, 100], 30.0, &p);
        assert_eq!(
            c,
            vec![
                Candidate { start: 0, end: 20 },
                Candidate { start: 5, end: 20 },
                Candidate { start: 20, end: 40 }
            ]
        );
        // At 120 fps the limits are four times as many frames.
        let c = candidates(&[0, 50, 100], 120.0, &p);
        assert_eq!(
            c,
            vec![
                Candidate { start: 0, end: 50 },
                Candidate { start: 0, end: 100 },
                Candidate {
                    start: 50,
                    end: 100
                }
            ]
        );
    }
}
