//! Length units: detected from the body for formats that do not state one (BVH).
//!
//! The rest-pose leg (hip to knee to ankle, mean of both sides) is measured in file
//! units; the H-Anim standard leg ([`standard_leg_length`], 0.835 m) over it is the
//! measured metres per unit. It snaps to a named unit when within 10 % of one
//! (adult legs vary by about that much), else the measured scale is used as it is
//! (`measured`: a child, a giant, an odd export scale). Named units are 2.5x or
//! more apart except inch and CMU's 1/0.45 inch (2.2x), so at most one is within
//! 10 %. An explicit unit (`--units`) or a unit the file declares (ASF `:units`)
//! always wins.

use crate::skeleton::standard_body::standard_leg_length;

/// The named units: name and metres per unit. `cmu` is the CMU/VICON ASF unit,
/// 1/0.45 inch, also used by BVH conversions of the CMU database.
pub const UNITS: [(&str, f64); 7] = [
    ("m", 1.0),
    ("dm", 0.1),
    ("cm", 0.01),
    ("mm", 0.001),
    ("inch", 0.0254),
    ("cmu", 0.0254 / 0.45),
    ("foot", 0.3048),
];

/// Snapping tolerance: a measured scale within this ratio of a named unit takes it.
pub const SNAP: f64 = 1.10;

/// Metres per unit for a unit name (`m`, `dm`, `cm`, `mm`, `inch`, `cmu`, `foot`).
pub fn unit_by_name(name: &str) -> Option<f64> {
    UNITS.iter().find(|(n, _)| *n == name).map(|(_, m)| *m)
}

/// The named units as a list for messages: `m, dm, cm, ...`.
pub fn unit_names() -> String {
    UNITS.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
}

/// The name of a scale: a named unit when equal to one (1e-9 relative), else
/// `other`.
pub fn name_of(metres_per_unit: f64, other: &'static str) -> &'static str {
    UNITS
        .iter()
        .find(|(_, m)| ((metres_per_unit - m) / m).abs() < 1e-9)
        .map(|(n, _)| *n)
        .unwrap_or(other)
}

/// A detected unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detected {
    /// A named unit, or `measured`.
    pub name: &'static str,
    /// Metres per file unit.
    pub metres_per_unit: f64,
}

/// Detects the unit from a rest-pose leg length in file units (see the module
/// docs). A non-positive or non-finite length gives metres.
pub fn detect_unit(leg_in_units: f64) -> Detected {
    if !(leg_in_units.is_finite() && leg_in_units > 0.0) {
        return Detected {
            name: "m",
            metres_per_unit: 1.0,
        };
    }
    let measured = standard_leg_length() / leg_in_units;
    let best = UNITS
        .iter()
        .map(|(n, m)| (*n, *m, (measured / m).ln().abs()))
        .min_by(|a, b| a.2.total_cmp(&b.2));
    match best {
        Some((name, m, d)) if d <= SNAP.ln() => Detected {
            name,
            metres_per_unit: m,
        },
        _ => Detected {
            name: "measured",
            metres_per_unit: measured,
        },
    }
}

/// Metres per unit from a leg length in file units ([`detect_unit`]).
pub fn detect_from_leg_length(leg_in_units: f64) -> f64 {
    detect_unit(leg_in_units).metres_per_unit
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_named_units_within_ten_percent() {
        assert_eq!(detect_from_leg_length(85.0), 0.01);
        assert_eq!(detect_from_leg_length(33.0), 0.0254);
        assert_eq!(detect_from_leg_length(0.8), 1.0);
        assert_eq!(detect_from_leg_length(820.0), 0.001);
        assert_eq!(detect_from_leg_length(f64::NAN), 1.0);
        // CMU conversions: a 0.815 m leg is 14.4 units of 1/0.45 inch.
        assert_eq!(detect_unit(0.815 / (0.0254 / 0.45)).name, "cmu");
        // MakeHuman decimetres.
        assert_eq!(detect_unit(8.4).name, "dm");
    }

    #[test]
    fn odd_scales_are_measured() {
        // Regression: a Mixamo file with a 164.5-unit leg must be measured, not read as cm.
        let d = detect_unit(164.5);
        assert_eq!(d.name, "measured");
        assert!((d.metres_per_unit * 164.5 - standard_leg_length()).abs() < 1e-9);
        assert_eq!(name_of(0.01, "x"), "cm");
        assert_eq!(name_of(0.0123, "declared"), "declared");
    }
}
