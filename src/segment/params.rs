//! Checked segmentation parameters.

/// Segmentation options. Frame counts are at 30 fps and scaled to the take's rate.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SegmentParams {
    /// Gaussian smoothing of the rotation elements, sigma in frames at 30 fps (default 2).
    pub sigma: f64,
    /// Boundaries closer than this merge into their mean, frames at 30 fps (default 5).
    pub t_min: f64,
    /// Shortest candidate, frames at 30 fps (default 18 = 0.6 s).
    pub f_min: f64,
    /// Longest candidate, frames at 30 fps (default 180 = 6 s).
    pub f_max: f64,
    /// Also use the take's first and last frames as boundaries (default true).
    pub take_ends: bool,
    /// For the whole body, also follow both wrists and ankles (default true).
    pub multi_focus: bool,
}

impl Default for SegmentParams {
    fn default() -> Self {
        SegmentParams {
            sigma: 2.0,
            t_min: 5.0,
            f_min: 18.0,
            f_max: 180.0,
            take_ends: true,
            multi_focus: true,
        }
    }
}

/// A parameter out of range.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum SegmentParamsError {
    /// A value out of range.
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

impl SegmentParams {
    /// Checks every field.
    pub fn check(&self) -> Result<(), SegmentParamsError> {
        let r = |name, ok: bool, expected, value| {
            if ok {
                Ok(())
            } else {
                Err(SegmentParamsError::Range {
                    name,
                    expected,
                    value,
                })
            }
        };
        r(
            "sigma",
            self.sigma.is_finite() && (0.0..=100.0).contains(&self.sigma),
            "in 0..=100",
            self.sigma,
        )?;
        r(
            "t_min",
            self.t_min.is_finite() && self.t_min >= 0.0,
            ">= 0",
            self.t_min,
        )?;
        r(
            "f_min",
            self.f_min.is_finite() && self.f_min >= 1.0,
            ">= 1",
            self.f_min,
        )?;
        r(
            "f_max",
            self.f_max.is_finite() && self.f_max >= self.f_min,
            ">= f_min",
            self.f_max,
        )?;
        Ok(())
    }

    /// A 30-fps frame count at `fps`.
    pub fn scaled(frames_at_30: f64, fps: f64) -> f64 {
        frames_at_30 * fps / 30.0
    }
}
