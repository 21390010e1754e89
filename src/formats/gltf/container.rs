//! The bytes around a glTF document: the GLB container (a 12-byte header, a
//! JSON chunk, an optional BIN chunk) and the buffers the document names (the
//! GLB's BIN chunk, `data:` URIs in base64, or files beside the `.gltf`).
//!
//! The GLB header and chunk lengths are checked against the bytes present
//! before anything is sliced, so a truncated or lying container is an error
//! naming the chunk, never a read past the end.

use std::path::Path;

use super::super::{FormatError, Limits, Pos, read_file_limited};

/// The JSON text and the BIN chunk (GLB) of a glTF file.
pub(super) struct Container<'a> {
    /// The JSON document.
    pub json: &'a [u8],
    /// The GLB's binary chunk, when the file is a GLB with one.
    pub bin: Option<&'a [u8]>,
}

/// The error every container and buffer problem becomes: what was expected
/// and what the file had. Binary files have no lines, so the position is the
/// start of the file and the byte offset is in the message.
pub(super) fn invalid(
    file: &str,
    expected: impl Into<String>,
    found: impl Into<String>,
) -> FormatError {
    FormatError::Invalid {
        file: file.to_string(),
        pos: Pos { line: 1, column: 1 },
        expected: expected.into(),
        found: found.into(),
    }
}

fn u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Splits a file into its JSON and BIN parts: a GLB (magic `glTF`) into its
/// chunks, anything else is the JSON itself.
pub(super) fn split<'a>(bytes: &'a [u8], file: &str) -> Result<Container<'a>, FormatError> {
    if !bytes.starts_with(b"glTF") {
        return Ok(Container {
            json: bytes,
            bin: None,
        });
    }
    let header = |what: &str| {
        invalid(
            file,
            "a 12-byte GLB header (magic, version 2, length)",
            what.to_string(),
        )
    };
    let version = u32_at(bytes, 4).ok_or_else(|| header("a file cut short inside the header"))?;
    let length =
        u32_at(bytes, 8).ok_or_else(|| header("a file cut short inside the header"))? as usize;
    if version != 2 {
        return Err(invalid(file, "GLB version 2", format!("version {version}")));
    }
    if length > bytes.len() || length < 12 {
        return Err(invalid(
            file,
            format!("the {length} bytes the GLB header declares"),
            format!(
                "{} bytes (the file is cut short or the header is wrong)",
                bytes.len()
            ),
        ));
    }
    let body = &bytes[..length];
    let mut at = 12usize;
    let mut json = None;
    let mut bin = None;
    while at < body.len() {
        let (Some(len), Some(kind)) = (u32_at(body, at), u32_at(body, at + 4)) else {
            return Err(invalid(
                file,
                format!("an 8-byte chunk header at byte {at}"),
                format!("{} bytes before the end of the file", body.len() - at),
            ));
        };
        let start = at + 8;
        let end = start.checked_add(len as usize).filter(|&e| e <= body.len());
        let name = match &kind.to_le_bytes() {
            b"JSON" => "JSON",
            b"BIN\0" => "BIN",
            _ => "unknown",
        };
        let Some(end) = end else {
            return Err(invalid(
                file,
                format!("a {name} chunk of the {len} bytes its header at byte {at} declares"),
                format!(
                    "{} bytes before the end of the file (a truncated chunk)",
                    body.len().saturating_sub(start)
                ),
            ));
        };
        let data = &body[start..end];
        match name {
            "JSON" if json.is_none() && at == 12 => json = Some(data),
            "JSON" => {
                return Err(invalid(
                    file,
                    "one JSON chunk, first",
                    format!("a JSON chunk at byte {at}"),
                ));
            }
            "BIN" if bin.is_none() && json.is_some() => bin = Some(data),
            "BIN" => {
                return Err(invalid(
                    file,
                    "at most one BIN chunk, after the JSON chunk",
                    format!("a BIN chunk at byte {at}"),
                ));
            }
            // Chunks of unknown types are skipped, as the specification requires.
            _ => {}
        }
        at = end;
    }
    let json = json.ok_or_else(|| invalid(file, "a JSON chunk after the GLB header", "none"))?;
    Ok(Container { json, bin })
}

/// The data of every buffer of `doc`, index for index, each at least as long
/// as its declared `byteLength` (longer data is cut to it).
pub(super) fn load_buffers(
    doc: &gltf::Document,
    bin: Option<&[u8]>,
    file: &str,
    dir: Option<&Path>,
    limits: &Limits,
) -> Result<Vec<Vec<u8>>, FormatError> {
    let mut out = Vec::new();
    for buffer in doc.buffers() {
        let i = buffer.index();
        let what = match buffer.name() {
            Some(n) => format!("buffer {i} `{n}`"),
            None => format!("buffer {i}"),
        };
        let mut data = match buffer.source() {
            gltf::buffer::Source::Bin => bin
                .ok_or_else(|| {
                    invalid(
                        file,
                        format!("the GLB BIN chunk that {what} refers to"),
                        "no BIN chunk (a missing buffer)",
                    )
                })?
                .to_vec(),
            gltf::buffer::Source::Uri(uri) => uri_data(uri, &what, file, dir, limits)?,
        };
        if data.len() < buffer.length() {
            return Err(invalid(
                file,
                format!(
                    "{what} of the {} bytes it declares (`byteLength`)",
                    buffer.length()
                ),
                format!("{} bytes", data.len()),
            ));
        }
        data.truncate(buffer.length());
        out.push(data);
    }
    Ok(out)
}

/// A buffer URI's bytes: a base64 `data:` URI decoded, or a relative file
/// beside the glTF. Absolute paths and other schemes (`http:`, `file:`) are
/// refused: a take file must not make the reader fetch or read elsewhere.
fn uri_data(
    uri: &str,
    what: &str,
    file: &str,
    dir: Option<&Path>,
    limits: &Limits,
) -> Result<Vec<u8>, FormatError> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (_, payload) = rest.split_once(";base64,").ok_or_else(|| {
            invalid(
                file,
                format!("{what}: a base64 `data:` URI"),
                format!("`data:{}`", shorten(rest)),
            )
        })?;
        return base64_decode(payload.as_bytes()).ok_or_else(|| {
            invalid(
                file,
                format!("{what}: valid base64 in its `data:` URI"),
                "bytes that are not base64",
            )
        });
    }
    let name = percent_decode(uri);
    let rel = Path::new(&name);
    if uri.contains(':') || rel.is_absolute() {
        return Err(invalid(
            file,
            format!("{what}: a `data:` URI or a file name relative to the glTF"),
            format!("`{}`", shorten(uri)),
        ));
    }
    let dir = dir.ok_or_else(|| {
        invalid(
            file,
            format!("{what} in the file itself (bytes read without a folder)"),
            format!("an external file `{}`", shorten(uri)),
        )
    })?;
    let path = dir.join(rel);
    read_file_limited(&path, limits).map_err(|e| match e {
        FormatError::Io { source, .. } => invalid(
            file,
            format!("{what}'s file `{}` beside it", path.display()),
            format!("{source} (a missing buffer)"),
        ),
        other => other,
    })
}

/// At most 60 characters of `s`, for messages.
fn shorten(s: &str) -> String {
    if s.chars().count() <= 60 {
        s.to_string()
    } else {
        format!("{}...", s.chars().take(60).collect::<String>())
    }
}

/// `%20` and the like in a relative URI, decoded; invalid escapes are kept.
fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        if b[i] == b'%'
            && let (Some(h), Some(l)) = (
                b.get(i + 1).and_then(|&c| hex(c)),
                b.get(i + 2).and_then(|&c| hex(c)),
            )
        {
            out.push((h * 16 + l) as u8);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Standard base64 (RFC 4648, `+/`, padding optional, ASCII whitespace
/// ignored); `None` on any other byte.
pub(super) fn base64_decode(input: &[u8]) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(input.len() / 4 * 3 + 3);
    let mut acc = 0u32;
    let mut bits = 0u32;
    let mut padding = false;
    for &c in input {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' => {
                padding = true;
                continue;
            }
            b' ' | b'\n' | b'\r' | b'\t' => continue,
            _ => return None,
        };
        if padding {
            return None;
        }
        acc = (acc << 6) | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_values() {
        assert_eq!(base64_decode(b"TWFu").unwrap(), b"Man");
        assert_eq!(base64_decode(b"TWE=").unwrap(), b"Ma");
        assert_eq!(base64_decode(b"TQ==").unwrap(), b"M");
        assert_eq!(base64_decode(b"").unwrap(), b"");
        assert!(base64_decode(b"T!==").is_none());
        assert!(base64_decode(b"TQ==TQ").is_none());
    }

    #[test]
    fn percent_escapes() {
        assert_eq!(percent_decode("a%20b.bin"), "a b.bin");
        assert_eq!(percent_decode("a%2"), "a%2");
    }

    #[test]
    fn truncated_glb_chunk_is_named() {
        let mut glb = b"glTF".to_vec();
        glb.extend(2u32.to_le_bytes());
        glb.extend(40u32.to_le_bytes());
        glb.extend(100u32.to_le_bytes());
        glb.extend(b"JSON");
        glb.extend([b' '; 20]);
        let e = split(&glb, "x.glb").err().unwrap().to_string();
        assert!(e.starts_with("x.glb: "), "{e}");
        assert!(e.contains("JSON chunk of the 100 bytes"), "{e}");
        let e = split(&glb[..8], "x.glb").err().unwrap().to_string();
        assert!(e.contains("header"), "{e}");
    }
}
