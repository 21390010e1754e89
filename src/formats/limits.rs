//! Resource limits for the readers.
//!
//! Header claims (`Frames: 999999999`, huge joint counts) are checked against
//! these before anything is allocated, and buffers are never reserved from a
//! claim beyond what the remaining bytes of the file could possibly hold.
//!
//! Besides the counts, every reader keeps to a memory budget proportional to
//! its input: the frames it builds may take at most
//! [`Limits::memory_per_input_byte`] bytes per byte of the file plus
//! [`Limits::memory_base_bytes`] (64 x the file + 64 MiB by default). A few
//! bytes of text can claim many bytes of frames (a joint without channels
//! costs no text but [`SAMPLE_BYTES`] a frame; an AMC frame may be a bare
//! frame number; a sensor gap is interpolated), so the budget is checked
//! before the frames are allocated, from what the frames would cost.

use super::{FormatError, Pos};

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
    /// Bytes of frame memory a reader may use per byte of its input. Default 64.
    pub memory_per_input_byte: u64,
    /// Bytes of frame memory a reader may use whatever its input's size. Default 64 MiB.
    pub memory_base_bytes: u64,
}

/// Memory of one joint in one frame of a [`crate::skeleton::Motion`]: a
/// rotation (`DQuat`, 32 bytes) and a translation (`DVec3`, 24 bytes).
pub const SAMPLE_BYTES: u64 =
    (std::mem::size_of::<glam::DQuat>() + std::mem::size_of::<glam::DVec3>()) as u64;

impl Limits {
    /// Bytes of frame memory a reader may use for an input of `input_bytes`
    /// bytes: `memory_per_input_byte x input_bytes + memory_base_bytes`.
    pub fn memory_budget(&self, input_bytes: u64) -> u64 {
        input_bytes
            .saturating_mul(self.memory_per_input_byte)
            .saturating_add(self.memory_base_bytes)
    }

    /// Refuses `need_bytes` of frame memory beyond the budget of an input of
    /// `input_bytes` bytes: a [`FormatError::Budget`] naming the file, `pos`
    /// and `what` the memory is for.
    pub(crate) fn check_memory(
        &self,
        file: &str,
        pos: Pos,
        input_bytes: u64,
        need_bytes: u64,
        what: &str,
    ) -> Result<(), FormatError> {
        let budget = self.memory_budget(input_bytes);
        if need_bytes <= budget {
            return Ok(());
        }
        Err(FormatError::Budget {
            file: file.to_string(),
            pos,
            what: what.to_string(),
            need_bytes,
            budget_bytes: budget,
            input_bytes,
            per_input_byte: self.memory_per_input_byte,
            base_bytes: self.memory_base_bytes,
        })
    }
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
            memory_per_input_byte: 64,
            memory_base_bytes: 64 << 20,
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

/// Makes room for `more` elements in `v` without letting its capacity pass
/// `max_len` (the budget in elements): growth doubles as `Vec` does, but is
/// capped, so a reader that grows its frames never holds more than its budget.
pub(crate) fn reserve_capped<T>(v: &mut Vec<T>, more: usize, max_len: usize) {
    let need = v.len().saturating_add(more);
    if need <= v.capacity() {
        return;
    }
    let target = v
        .capacity()
        .saturating_mul(2)
        .max(need)
        .min(max_len.max(need));
    v.reserve_exact(target - v.len());
}
