//! Little-endian f32 blobs (the codec of the index's stored dictionaries).

pub use crate::index::stored::{f32_from_bytes, f32_to_bytes};

/// Encodes points (x, y, z) as f32 triples.
pub fn points_to_bytes(v: &[[f32; 3]]) -> Vec<u8> {
    let flat: Vec<f32> = v.iter().flatten().copied().collect();
    f32_to_bytes(&flat)
}

/// Decodes f32 triples.
pub fn points_from_bytes(b: &[u8]) -> Option<Vec<[f32; 3]>> {
    let flat = f32_from_bytes(b)?;
    if !flat.len().is_multiple_of(3) {
        return None;
    }
    Some(flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_reject_ragged() {
        let v = vec![1.5f32, -2.0, 3.25e-7];
        assert_eq!(f32_from_bytes(&f32_to_bytes(&v)).unwrap(), v);
        assert!(f32_from_bytes(&[0, 1, 2]).is_none());
        assert!(points_from_bytes(&f32_to_bytes(&[1.0, 2.0])).is_none());
    }
}
