//! What the ranking knows of each row besides its dictionary scores.

/// Where a basic motion came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MotionSource {
    /// Cut by hand (a labels file, a dataset's labels, or a whole labelled take).
    Manual,
    /// A candidate found by automatic segmentation.
    Auto,
}

impl MotionSource {
    /// `manual` or `auto` (the stored and JSON spelling).
    pub fn as_str(self) -> &'static str {
        match self {
            MotionSource::Manual => "manual",
            MotionSource::Auto => "auto",
        }
    }

    /// Parses `manual` / `auto`.
    pub fn from_name(s: &str) -> Option<MotionSource> {
        [MotionSource::Manual, MotionSource::Auto]
            .into_iter()
            .find(|m| m.as_str() == s)
    }
}

impl std::fmt::Display for MotionSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One ranked row: its source, where it lies (suppression compares candidates of
/// one take) and how long it lasts (the duration prior).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowInfo {
    /// Labelled motion or automatic candidate.
    pub source: MotionSource,
    /// The take it lies in: any number (not near `i64::MIN`) equal for the rows
    /// of one take.
    pub take: i64,
    /// First frame.
    pub start: usize,
    /// Last frame, inclusive.
    pub end: usize,
    /// Duration, seconds.
    pub seconds: f64,
}
