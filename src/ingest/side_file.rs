//! Reading the small files beside an import or a command: labels, body maps,
//! sensor maps, synonyms, dataset indexes.
//!
//! They are read whole, so they are bounded: at most [`MAX_SIDE_FILE_BYTES`],
//! counted while reading (a size from `metadata` alone would let `/dev/zero`
//! or a growing file be read without end), and only regular files: a FIFO,
//! a device or a socket is refused from its metadata, before it is opened,
//! since opening a FIFO blocks until a writer appears.

use std::io::{Error, ErrorKind, Read};
use std::path::Path;

/// Largest side file read, bytes (64 MiB: a million labels is about 40 MB).
pub const MAX_SIDE_FILE_BYTES: u64 = 64 << 20;

/// The bytes of the side file `path`; an error of kind `InvalidInput` for a
/// special file or one larger than [`MAX_SIDE_FILE_BYTES`], saying which.
pub fn read_side_bytes(path: &Path) -> std::io::Result<Vec<u8>> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(Error::new(
            ErrorKind::InvalidInput,
            "not a regular file (a FIFO, device, socket or folder); give a file",
        ));
    }
    let too_big = || {
        Error::new(
            ErrorKind::InvalidInput,
            format!("larger than the {MAX_SIDE_FILE_BYTES} bytes a side file may have"),
        )
    };
    if meta.len() > MAX_SIDE_FILE_BYTES {
        return Err(too_big());
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)?
        .take(MAX_SIDE_FILE_BYTES + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_SIDE_FILE_BYTES {
        return Err(too_big());
    }
    Ok(bytes)
}

/// [`read_side_bytes`] as UTF-8 text (an error of kind `InvalidData` when it
/// is not).
pub fn read_side_text(path: &Path) -> std::io::Result<String> {
    String::from_utf8(read_side_bytes(path)?)
        .map_err(|_| Error::new(ErrorKind::InvalidData, "not UTF-8 text"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dev_zero_and_a_folder_are_refused_without_reading() {
        let e = read_side_bytes(Path::new("/dev/zero")).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::InvalidInput);
        assert!(e.to_string().contains("not a regular file"), "{e}");
        let e = read_side_text(Path::new("/")).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
    }
}
