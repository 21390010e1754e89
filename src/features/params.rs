//! Checked feature parameters.

/// Which rest direction a joint's swing rotation starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RestDirections {
    /// The standard body's (default): skeletons with different rest poses give
    /// the same features for the same pose.
    Standard,
    /// The skeleton's own rest pose (for ablation).
    Own,
}

/// In which frame the swing rotation of a block normalised every frame (head,
/// arms) is taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SwingFrame {
    /// The swing from the rest direction to the bone's direction *in the facing
    /// frame* (default): method.md 2-3 read literally, the body is turned to face
    /// +z and then each joint's rotation is the one that turns q into v. The same
    /// pose gives the same rotation whatever way the performer faces.
    Facing,
    /// The swing in the world frame, then turned by the facing rotation (what a
    /// stored model whose parameters lack the field was trained with, so it keeps
    /// scoring as trained): a hanging arm reads as the facing's yaw, so the
    /// rotation channels carry the facing.
    World,
}

impl SwingFrame {
    /// What feature parameters stored without the field meant.
    fn legacy() -> Self {
        SwingFrame::World
    }
}

/// Feature options. `Default` is buyofu's measured best ("V", method.md
/// section 12); [`FeatureParams::paper`] is the paper's.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FeatureParams {
    /// Resampled points n (default 9; at least 2).
    pub points: usize,
    /// Facing normalisation (default true).
    pub normalise: bool,
    /// Add 3 velocity channels per joint, m/s (default true; paper false).
    pub velocity: bool,
    /// Weight of the velocity channels (default 1.0).
    pub velocity_weight: f64,
    /// Box-filter width before differentiating positions, seconds (default 0.1).
    pub velocity_window_s: f64,
    /// Share of pose arc length in the resampling clock, 0..=1: 0 steps evenly in
    /// time (the paper), 0.5 (default) half time, half arc length.
    pub arc_length_mix: f64,
    /// Rest directions of the swing rotations (default standard).
    pub rest: RestDirections,
    /// Frame of the per-frame blocks' swing rotations (default facing; parameters
    /// stored without it, by older builds, read as world).
    #[serde(default = "SwingFrame::legacy")]
    pub swing: SwingFrame,
}

impl Default for FeatureParams {
    fn default() -> Self {
        FeatureParams {
            points: 9,
            normalise: true,
            velocity: true,
            velocity_weight: 1.0,
            velocity_window_s: 0.1,
            arc_length_mix: 0.5,
            rest: RestDirections::Standard,
            swing: SwingFrame::Facing,
        }
    }
}

/// A parameter out of range.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum FeatureParamsError {
    /// `points` below 2 or above 1000.
    #[error("points must be between 2 and 1000, got {0}")]
    Points(usize),
    /// A weight, window or mix out of range.
    #[error("{name} must be {expected}, got {value}")]
    Range {
        /// The parameter.
        name: &'static str,
        /// The allowed range.
        expected: &'static str,
        /// The value.
        value: f64,
    },
}

impl FeatureParams {
    /// The paper's features: n = 9, time resampling, no velocity.
    pub fn paper() -> Self {
        FeatureParams {
            velocity: false,
            arc_length_mix: 0.0,
            ..FeatureParams::default()
        }
    }

    /// Checks every field.
    pub fn check(&self) -> Result<(), FeatureParamsError> {
        if !(2..=1000).contains(&self.points) {
            return Err(FeatureParamsError::Points(self.points));
        }
        let range = |name, ok: bool, expected, value| {
            if ok {
                Ok(())
            } else {
                Err(FeatureParamsError::Range {
                    name,
                    expected,
                    value,
                })
            }
        };
        range(
            "velocity_weight",
            self.velocity_weight.is_finite() && self.velocity_weight >= 0.0,
            ">= 0",
            self.velocity_weight,
        )?;
        range(
            "velocity_window_s",
            self.velocity_window_s.is_finite() && (0.0..=2.0).contains(&self.velocity_window_s),
            "in 0..=2 s",
            self.velocity_window_s,
        )?;
        range(
            "arc_length_mix",
            (0.0..=1.0).contains(&self.arc_length_mix),
            "in 0..=1",
            self.arc_length_mix,
        )?;
        Ok(())
    }

    /// Channels per joint block: 12, or 15 with velocity.
    pub fn channels(&self) -> usize {
        if self.velocity { 15 } else { 12 }
    }
}

#[cfg(test)]
mod swing_frame_tests {
    use super::*;

    /// Parameters stored without `swing` read as the world frame, so a model
    /// trained with them keeps computing the features its dictionary holds.
    #[test]
    fn stored_parameters_without_the_swing_frame_read_as_world() {
        let mut v = serde_json::to_value(FeatureParams::default()).expect("to json");
        assert_eq!(v["swing"], "facing");
        v.as_object_mut().expect("object").remove("swing");
        let old: FeatureParams = serde_json::from_value(v).expect("old parameters decode");
        assert_eq!(old.swing, SwingFrame::World);
        assert_eq!(
            FeatureParams {
                swing: SwingFrame::Facing,
                ..old
            },
            FeatureParams::default()
        );
    }
}
