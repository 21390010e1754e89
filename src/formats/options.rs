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
