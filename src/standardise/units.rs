//! Length-unit detection for formats that do not state one (BVH).
//!
//! The rest-pose leg (hip to knee to ankle) is measured in file units and the unit
//! among metres, centimetres, millimetres and inches that makes it closest (in
//! ratio) to an adult leg of 0.85 m is chosen. A centimetre leg (85) and an inch
//! leg (33) are 2.5x apart, so the choice is robust for adult bodies; children or
//! odd scales can be forced with an explicit unit.

/// The candidate units: name and metres per unit.
pub const UNITS: [(&str, f64); 4] = [("m", 1.0), ("cm", 0.01), ("mm", 0.001), ("inch", 0.0254)];

/// Metres per unit for a unit name (`m`, `cm`, `mm`, `inch`).
pub fn unit_by_name(name: &str) -> Option<f64> {
    UNITS.iter().find(|(n, _)| *n == name).map(|(_, m)| *m)
}

/// Picks metres per unit from a leg length measured in file units.
pub fn detect_from_leg_length(leg_in_units: f64) -> f64 {
    if !(leg_in_units.is_finite() && leg_in_units > 0.0) {
        return 1.0;
    }
    UNITS
        .iter()
        .map(|(_, m)| (*m, ((leg_in_units * m) / 0.85).ln().abs()))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(m, _)| m)
        .unwrap_or(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_cm_inch_m_mm() {
        assert_eq!(detect_from_leg_length(85.0), 0.01);
        assert_eq!(detect_from_leg_length(33.0), 0.0254);
        assert_eq!(detect_from_leg_length(0.8), 1.0);
        assert_eq!(detect_from_leg_length(820.0), 0.001);
        assert_eq!(detect_from_leg_length(f64::NAN), 1.0);
    }
}
