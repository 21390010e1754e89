//! Feature vectors of basic motions (method.md sections 3-4 and 12).
//!
//! For each joint block of a body part, 12 channels per frame (3 position + 9
//! rotation-matrix elements, row-major), optionally 3 velocity channels, are
//! resampled at n points between the motion's first and last frame. Positions are
//! metres in the *facing frame*: rotated about the vertical so that the waist
//! faces +z and shifted so that the waist is above the origin (every frame for
//! head, arms and chest; the first frame of the motion for the legs). Rotations are
//! the swing that turns the standard body's rest direction of the bone into its
//! current direction, expressed in the same facing frame; the waist's rotation is
//! its full frame (columns: left, up, forward). Velocities are m/s.
//!
//! Layout of a vector: block-major, then sample, then channel:
//! `index = (block * n + sample) * channels + channel`.

pub mod dtw;
pub mod frames;
pub mod frames_linear;
pub mod params;
pub mod part;
pub mod pose_stats;
pub mod resample;
pub mod rotation;
pub mod span;

pub use frames::PartFrames;
pub use params::{FeatureParams, FeatureParamsError, RestDirections, SwingFrame};
pub use part::{Block, NormMode, Part};
pub use span::Span;

use crate::standardise::StandardisedTake;

/// Errors of feature extraction.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum FeatureError {
    /// The frame range is empty or outside the take.
    #[error("frames {start}..={end} are not inside the take's {n_frames} frames")]
    Range {
        /// First frame (0-based).
        start: usize,
        /// Last frame (inclusive).
        end: usize,
        /// Frames in the take.
        n_frames: usize,
    },
    /// The output buffer has the wrong length.
    #[error("output buffer has {found} values, the feature has {expected}")]
    Buffer {
        /// Expected length.
        expected: usize,
        /// Given length.
        found: usize,
    },
}

/// Feature vector of frames `start..=end` of a take for one part (the simple call).
pub fn feature_vector(
    take: &StandardisedTake,
    start: usize,
    end: usize,
    part: Part,
    params: &FeatureParams,
) -> Result<Vec<f32>, FeatureError> {
    let frames = PartFrames::new(take, part, params);
    let mut out = vec![0.0; frames.dim()];
    frames.vector_into(start, end, &mut out)?;
    Ok(out)
}
