//! The stored row map of a dictionary (`dict_rows.ids`): the motion id of
//! each dictionary row, in row order.
//!
//! Why two widths: the disk target (at most 64 bytes a candidate beyond
//! its 4-byte dictionary cells). Every candidate is a row of two parts' dictionaries
//! (whole body and legs), so an i64 map costs 16 bytes a candidate; motion ids
//! are SQLite rowids, far below 2^32 in any library one machine holds, so
//! schema 2 stores the map as little-endian u32 (8 bytes a candidate) whenever
//! every id fits, and as little-endian i64 otherwise. Schema 1 always wrote
//! i64. The width is not stored: it is the blob's length over `dict_rows.rows`
//! (4 or 8 bytes a row; anything else is a damaged map).

use super::StoreError;

/// Bytes a row of a map whose every id fits in u32.
pub(crate) const NARROW: usize = 4;
/// Bytes a row of a map with an id outside u32 (and of every schema-1 map).
pub(crate) const WIDE: usize = 8;

/// Whether `id` is stored in a narrow map.
pub(crate) fn fits_narrow(id: i64) -> bool {
    u32::try_from(id).is_ok()
}

/// The stored bytes of `ids`: narrow when every id fits, wide otherwise.
pub(crate) fn encode(ids: &[i64]) -> Vec<u8> {
    if ids.iter().all(|&id| fits_narrow(id)) {
        ids.iter()
            .flat_map(|&id| (id as u32).to_le_bytes())
            .collect()
    } else {
        ids.iter().flat_map(|id| id.to_le_bytes()).collect()
    }
}

/// The width of a stored map of `bytes` bytes and `rows` rows, 4 or 8 (an
/// empty map is narrow); a length that is neither is [`StoreError::Corrupt`],
/// named by `what`.
pub(crate) fn width(bytes: usize, rows: usize, what: &str) -> Result<usize, StoreError> {
    match (bytes, rows) {
        (0, 0) => Ok(NARROW),
        (b, r) if r > 0 && b == r * NARROW => Ok(NARROW),
        (b, r) if r > 0 && b == r * WIDE => Ok(WIDE),
        (b, r) => Err(StoreError::Corrupt(format!(
            "{what}: {b} bytes for {r} rows (expected {NARROW} or {WIDE} bytes a row)"
        ))),
    }
}

/// The ids of the stored bytes of a map of `width` bytes a row (whole rows only).
pub(crate) fn decode(bytes: &[u8], width: usize) -> Vec<i64> {
    if width == NARROW {
        bytes
            .chunks_exact(NARROW)
            .map(|c| i64::from(u32::from_le_bytes([c[0], c[1], c[2], c[3]])))
            .collect()
    } else {
        bytes
            .chunks_exact(WIDE)
            .map(|c| i64::from_le_bytes(c.try_into().unwrap_or([0; WIDE])))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_that_fit_are_stored_in_four_bytes_and_one_outside_u32_makes_the_map_wide() {
        let cases = [
            (vec![1, 2, 3, 70_000, i64::from(u32::MAX)], NARROW),
            (vec![5, i64::from(u32::MAX) + 1], WIDE),
            (vec![5, -1], WIDE),
        ];
        for (ids, want) in cases {
            let b = encode(&ids);
            assert_eq!(b.len(), ids.len() * want, "{ids:?}");
            let w = width(b.len(), ids.len(), "t").unwrap();
            assert_eq!(w, want);
            assert_eq!(decode(&b, w), ids);
        }
    }

    #[test]
    fn a_length_of_neither_width_is_an_error_naming_the_map() {
        let e = width(12, 2, "dictionary ids of part legs").unwrap_err();
        let m = e.to_string();
        assert!(
            m.contains("legs") && m.contains("12 bytes for 2 rows"),
            "{m}"
        );
        assert!(width(4, 0, "x").is_err());
        assert_eq!(width(0, 0, "x").unwrap(), NARROW);
        assert!(width(0, 3, "x").is_err());
    }
}
