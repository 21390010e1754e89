//! Options shared by the readers.

use super::Limits;

/// How to read a file.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadOptions {
    /// Accept recoverable defects: a BVH `Frames:` count that differs from the
    /// frame lines present (the frames present are used), a truncated last BVH
    /// frame line (dropped), and duplicate BVH joint names. Default `false`.
    pub lenient: bool,
    /// Resource limits.
    pub limits: Limits,
    /// Frame rate given to AMC takes, which do not state one (frames per second). Default 120.
    pub amc_fps: f64,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            lenient: false,
            limits: Limits::default(),
            amc_fps: 120.0,
        }
    }
}

/// Frame times a reader accepts, seconds: 10 kHz capture to one frame per 10 s.
/// Outside this a frame rate is a typo or a poisoned value (`1e-308`), and the
/// velocity features (m/s) would overflow.
pub const FRAME_TIME_S: std::ops::RangeInclusive<f64> = 1e-4..=10.0;

/// Frame rates a reader accepts (the reciprocal of [`FRAME_TIME_S`]), Hz.
pub const FRAME_RATE_HZ: std::ops::RangeInclusive<f64> = 0.1..=1e4;
