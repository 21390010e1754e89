//! Physical plausibility of a take's body points, checked before anything is
//! stored: finite but absurd values (a position of 10^300 units, a unit scale
//! that makes a leg 10^-300 m long) pass the readers' finiteness checks and
//! would otherwise surface later as non-finite features, far from their cause.

use crate::skeleton::standard_body::{N_POINTS, Point};
use glam::DVec3;

/// Largest distance of any body point from the world origin, metres. A capture
/// volume is tens of metres; 10 km leaves room for any GPS-anchored world frame.
pub const MAX_POSITION_M: f64 = 1e4;

/// Shortest and longest plausible leg (hip to knee to ankle), metres: a doll at
/// 1 cm, a giant at 100 m. Outside this the unit scale is wrong.
pub const LEG_M: std::ops::RangeInclusive<f64> = 0.01..=100.0;

/// Why a take's points are implausible.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Implausible {
    /// A point lies farther from the origin than [`MAX_POSITION_M`].
    #[error(
        "frame {frame}: {point} is {metres:.3e} m from the origin (at most 1e4 m is plausible; check the file's units and values)"
    )]
    Position {
        /// Frame, 0-based.
        frame: usize,
        /// Body point.
        point: &'static str,
        /// Distance, metres.
        metres: f64,
    },
    /// The leg length is outside [`LEG_M`].
    #[error(
        "the leg (hip-knee-ankle) measures {metres:.3e} m; between 0.01 and 100 m is plausible: the length unit is wrong (force one with --units)"
    )]
    Leg {
        /// Median leg length, metres.
        metres: f64,
    },
}

/// Checks one frame's points (metres).
pub fn check_frame(frame: usize, points: &[DVec3; N_POINTS]) -> Result<(), Implausible> {
    for (i, p) in points.iter().enumerate() {
        let d = p.length();
        if d > MAX_POSITION_M {
            return Err(Implausible::Position {
                frame,
                point: Point::ALL[i].name(),
                metres: d,
            });
        }
    }
    Ok(())
}

/// Checks the median leg length (metres).
pub fn check_leg(metres: f64) -> Result<(), Implausible> {
    if LEG_M.contains(&metres) {
        Ok(())
    } else {
        Err(Implausible::Leg { metres })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn far_points_and_odd_legs_are_refused() {
        let mut pts = [DVec3::ZERO; N_POINTS];
        assert!(check_frame(0, &pts).is_ok());
        pts[3] = DVec3::new(0.0, 2e4, 0.0);
        assert!(matches!(
            check_frame(7, &pts),
            Err(Implausible::Position { frame: 7, .. })
        ));
        assert!(check_leg(0.85).is_ok());
        assert!(check_leg(0.001).is_err());
        assert!(check_leg(1e3).is_err());
        assert!(check_leg(f64::NAN).is_err());
    }
}
