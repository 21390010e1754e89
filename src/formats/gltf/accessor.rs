//! Reading an accessor's elements as `f64` components, every byte range
//! checked: an accessor's offset, stride and count must fit its buffer view,
//! and the view its buffer, so what is allocated is bounded by the bytes
//! present (a `count` of 10⁹ in a small file is an error, not a reservation).

use gltf::accessor::{DataType, Dimensions};

use super::container::invalid;
use crate::formats::FormatError;

/// The accessor's elements, `width` components each, flattened; normalized
/// integers are mapped to [-1, 1] or [0, 1] as the glTF specification says
/// (quantized rotations).
pub(super) fn read_floats(
    accessor: &gltf::Accessor<'_>,
    buffers: &[Vec<u8>],
    file: &str,
    width: usize,
) -> Result<Vec<f64>, FormatError> {
    let what = format!("accessor {}", accessor.index());
    let dims = match accessor.dimensions() {
        Dimensions::Scalar => 1,
        Dimensions::Vec2 => 2,
        Dimensions::Vec3 => 3,
        Dimensions::Vec4 => 4,
        other => {
            return Err(invalid(
                file,
                format!("{what}: {width} components per element"),
                format!("{other:?}"),
            ));
        }
    };
    if dims != width {
        return Err(invalid(
            file,
            format!("{what}: {width} components per element"),
            format!("{dims}"),
        ));
    }
    if accessor.sparse().is_some() {
        return Err(invalid(
            file,
            format!("{what}: a dense accessor"),
            "a sparse accessor (not read in animations)",
        ));
    }
    let (size, normalized) = (accessor.data_type().size(), accessor.normalized());
    if accessor.data_type() != DataType::F32 && !normalized {
        return Err(invalid(
            file,
            format!("{what}: float or normalized integer components"),
            format!("{:?} without `normalized`", accessor.data_type()),
        ));
    }
    let count = accessor.count();
    let elem = size * width;
    let Some(view) = accessor.view() else {
        // No view: every element is zero (the specification's default).
        return zeros(count, width, file, &what, buffers);
    };
    let data = buffers
        .get(view.buffer().index())
        .map(|b| b.as_slice())
        .unwrap_or(&[]);
    let view_data = view
        .offset()
        .checked_add(view.length())
        .and_then(|end| data.get(view.offset()..end))
        .ok_or_else(|| {
            invalid(
                file,
                format!(
                    "buffer view {} inside its buffer's {} bytes",
                    view.index(),
                    data.len()
                ),
                format!(
                    "bytes {}..{}",
                    view.offset(),
                    view.offset().saturating_add(view.length())
                ),
            )
        })?;
    let stride = view.stride().unwrap_or(elem).max(elem);
    let needed = match count {
        0 => Some(0),
        n => (n - 1)
            .checked_mul(stride)
            .and_then(|x| x.checked_add(elem))
            .and_then(|x| x.checked_add(accessor.offset())),
    };
    if needed.is_none_or(|n| n > view_data.len()) {
        return Err(invalid(
            file,
            format!(
                "{what}: {count} elements inside buffer view {} ({} bytes)",
                view.index(),
                view_data.len()
            ),
            "more bytes than the view holds".to_string(),
        ));
    }
    let mut out = Vec::with_capacity(count * width);
    for k in 0..count {
        let at = accessor.offset() + k * stride;
        for c in 0..width {
            let b = &view_data[at + c * size..at + (c + 1) * size];
            out.push(component(accessor.data_type(), b));
        }
    }
    if let Some(bad) = out.iter().position(|v| !v.is_finite()) {
        return Err(FormatError::NonFinite {
            file: file.to_string(),
            pos: crate::formats::Pos { line: 1, column: 1 },
            found: format!("{} (element {} of {what})", out[bad], bad / width),
        });
    }
    Ok(out)
}

/// An accessor without a buffer view: zeros, bounded like a real one by the
/// bytes of the file (a view-less accessor of 10⁹ elements is refused).
fn zeros(
    count: usize,
    width: usize,
    file: &str,
    what: &str,
    buffers: &[Vec<u8>],
) -> Result<Vec<f64>, FormatError> {
    let present: usize = buffers.iter().map(|b| b.len()).sum::<usize>().max(1 << 16);
    if count.saturating_mul(width) > present {
        return Err(invalid(
            file,
            format!("{what}: at most {present} zero components"),
            format!("{count} elements"),
        ));
    }
    Ok(vec![0.0; count * width])
}

/// One little-endian component.
fn component(t: DataType, b: &[u8]) -> f64 {
    match t {
        DataType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
        DataType::I8 => (b[0] as i8 as f64 / 127.0).max(-1.0),
        DataType::U8 => b[0] as f64 / 255.0,
        DataType::I16 => (i16::from_le_bytes([b[0], b[1]]) as f64 / 32767.0).max(-1.0),
        DataType::U16 => u16::from_le_bytes([b[0], b[1]]) as f64 / 65535.0,
        DataType::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64 / 4294967295.0,
    }
}
