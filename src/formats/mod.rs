//! File readers: BVH, ASF/AMC, glTF/GLB, and the 6-DOF sensor text format (`sensors`).
//!
//! Every reader returns a [`Take`](crate::skeleton::Take) in the file's own units
//! and axes (see `skeleton`): local joint rotations (parent frame <- joint frame)
//! and local translations (in the parent's frame, file units) per frame.
//! Readers work on bytes and never require UTF-8 (names are decoded lossily).
//! They never panic on any input; every error names file, line and column.

pub mod amc;
pub mod asf;
pub mod bvh;
mod error;
pub mod gltf;
mod limits;
mod options;
pub mod sensors;
pub mod text;

pub use amc::{parse_amc, read_amc};
pub use asf::{AsfBone, AsfRoot, AsfSkeleton, Dof, parse_asf, read_asf};
pub use bvh::{parse_bvh, read_bvh};
pub use error::{FormatError, Pos};
pub use gltf::{GltfTake, parse_gltf, read_gltf};
pub use limits::Limits;
pub use options::ReadOptions;

use std::path::Path;

/// Reads a whole file, at most `limits.max_file_bytes` of it: the bound is
/// applied while reading (a `metadata` check alone would let `/dev/zero` or a
/// file that grows be read without end). A file that is not a regular file (a
/// FIFO, a device, a socket) is refused before it is opened, since opening a
/// FIFO blocks until a writer appears.
pub(crate) fn read_file_limited(path: &Path, limits: &Limits) -> Result<Vec<u8>, FormatError> {
    read_file_checked(path, limits, &|_| Ok(()))
}

/// Bytes read before [`read_file_checked`]'s `head` check.
const HEAD_BYTES: usize = 64 << 10;

/// [`read_file_limited`], calling `head` on the file's first
/// [`HEAD_BYTES`] bytes before the rest is read, so that a large file that
/// is not of the format fails on its first token, not after being read whole.
pub(crate) fn read_file_checked(
    path: &Path,
    limits: &Limits,
    head: &dyn Fn(&[u8]) -> Result<(), FormatError>,
) -> Result<Vec<u8>, FormatError> {
    use std::io::Read;
    let file = path.display().to_string();
    let io = |source| FormatError::Io {
        file: file.clone(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(FormatError::Invalid {
            file,
            pos: Pos { line: 1, column: 1 },
            expected: "a regular file".into(),
            found: "a FIFO, device or other special file".into(),
        });
    }
    let too_big = |found: u64| FormatError::Limit {
        file: file.clone(),
        pos: Pos { line: 1, column: 1 },
        limit: "max_file_bytes",
        max: limits.max_file_bytes,
        found,
    };
    if meta.len() > limits.max_file_bytes {
        return Err(too_big(meta.len()));
    }
    let mut reader = std::fs::File::open(path)
        .map_err(io)?
        .take(limits.max_file_bytes.saturating_add(1));
    let mut bytes = Vec::with_capacity((meta.len() as usize).min(HEAD_BYTES));
    (&mut reader)
        .take(HEAD_BYTES as u64)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    head(&bytes)?;
    bytes.reserve(meta.len() as usize - bytes.len().min(meta.len() as usize));
    reader.read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > limits.max_file_bytes {
        return Err(too_big(bytes.len() as u64));
    }
    Ok(bytes)
}

/// Checks a byte buffer's size against `limits.max_file_bytes`.
pub(crate) fn check_size(bytes: &[u8], file: &str, limits: &Limits) -> Result<(), FormatError> {
    if bytes.len() as u64 > limits.max_file_bytes {
        return Err(FormatError::Limit {
            file: file.to_string(),
            pos: Pos { line: 1, column: 1 },
            limit: "max_file_bytes",
            max: limits.max_file_bytes,
            found: bytes.len() as u64,
        });
    }
    Ok(())
}

/// Rotation about coordinate axis `axis` (0 = X, 1 = Y, 2 = Z) by `radians`
/// (right-handed, counter-clockwise looking down the axis).
pub(crate) fn axis_quat(axis: usize, radians: f64) -> glam::DQuat {
    match axis {
        0 => glam::DQuat::from_rotation_x(radians),
        1 => glam::DQuat::from_rotation_y(radians),
        _ => glam::DQuat::from_rotation_z(radians),
    }
}

pub mod bvh_write;
