//! A span of frames: what segmentation cuts and what a dictionary row of a
//! candidate covers.

/// Frames `start..=end` of a take (a candidate basic motion).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Span {
    /// First frame, 0-based.
    pub start: usize,
    /// Last frame, inclusive.
    pub end: usize,
}
