//! Resource limits for the readers.
//!
//! Header claims (`Frames: 999999999`, huge joint counts) are checked against
//! these before anything is allocated, and buffers are never reserved from a
//! claim beyond what the remaining bytes of the file could possibly hold.

/// Upper bounds a reader enforces; exceeding one is a [`super::FormatError::Limit`]
/// naming the field.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Limits {
    /// Most joints in a BVH hierarchy (End Sites included) or bones in an ASF. Default 4096.
    pub max_joints: usize,
    /// Most frames in a take (declared or present). Default 5,000,000.
    pub max_frames: usize,
    /// Most channels on one BVH joint. Default 6.
    pub max_channels_per_joint: usize,
    /// Largest file `read_*` will open. Default 2 GiB.
    pub max_file_bytes: u64,
    /// Longest token (name or number) in bytes. Default 4096.
    pub max_token_len: usize,
    /// Most frame x joint samples in one take (each costs 56 bytes of memory).
    /// Guards against tiny files with many channel-less joints. Default 200,000,000.
    pub max_samples: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_joints: 4096,
            max_frames: 5_000_000,
            max_channels_per_joint: 6,
            max_file_bytes: 2 * 1024 * 1024 * 1024,
            max_token_len: 4096,
            max_samples: 200_000_000,
        }
    }
}

/// Deepest node chain a glTF file may have (a human skeleton with fingers is
/// under 40 deep); a deeper one is refused as `max_node_depth`.
pub const MAX_NODE_DEPTH: usize = 256;

/// Bytes of resampled frames (56 per joint and frame) a glTF take may hold per
/// byte of its file and buffers: keys are seconds, not frames, so a tiny file
/// could otherwise claim an hour of frames at 240 Hz.
pub const RESAMPLE_BYTES_PER_FILE_BYTE: u64 = 64;

/// Bytes of resampled frames any glTF take may hold whatever its size (a short
/// take of sparse keys in a small file: 64 MiB is 83 s of 60 joints at 240 Hz).
pub const RESAMPLE_MIN_BYTES: u64 = 64 << 20;
