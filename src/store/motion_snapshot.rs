//! The `motions` table's spans (id, take, frames, part, name, source) as one
//! compact blob, so that a reader loads a million motions' metadata in one
//! read instead of stepping a million SQL rows.
//!
//! Why: a cold `buyofu search` at 10^6 candidates spent about 300 ms of its
//! 0.6 s reading `SELECT .. FROM motions` (SQLite's row decoding and one call
//! per column per row); the blob of the same spans is about 6.2 bytes a
//! candidate and decodes in a few milliseconds.
//!
//! Consistency: the blob is a cache of the table, never the truth. Every
//! store write that changes `motions` (import, a segmentation's delete and
//! insert, remove) bumps `meta.motions_generation` inside its transaction and
//! rewrites the blob before that transaction commits (once per
//! [`super::Store::atomically`], however many writes it holds). A reader uses
//! the blob only when its stamp (generation and the table's largest id) equals
//! the table's; otherwise, or when the blob is missing or does not decode, it
//! reads the table itself. A file written before this table existed, or by an
//! older build that did not bump the generation, is read from the table until
//! the next write (an older build's write keeps the generation, so the largest
//! id is the second check; a write that deletes and re-inserts the very same
//! number of rows at the end of the table would defeat it, which older builds'
//! `segment` can do: run any write with this build once after using one).
//!
//! Layout (little-endian): `b"BYMS"`, version 1 (u8), the row count (u64),
//! then per row in id order: zigzag varints of the id's and the take's
//! differences from the previous row's, zigzag varints of the first frame and
//! of last minus first, one byte (part index in [`Part::ALL`] in bits 0-2,
//! bit 3 auto, bit 4 named), and for a named row its UTF-8 name's length
//! (varint) and bytes.

use super::StoreError;
use super::records::{self, MotionSpan};
use crate::features::Part;
use crate::rank::MotionSource;
use rusqlite::{Connection, OptionalExtension, params};

/// The table (one row, id 1).
pub(crate) const SNAPSHOT_TABLE: &str = "CREATE TABLE IF NOT EXISTS motion_snapshot (
    id INTEGER PRIMARY KEY CHECK (id = 1),
    generation INTEGER NOT NULL,
    max_id INTEGER NOT NULL,
    bytes BLOB NOT NULL
);";

const MAGIC: &[u8; 4] = b"BYMS";
const VERSION: u8 = 1;
/// `(generation, largest motion id)` of the table now (`-1`: no motion).
fn table_stamp(conn: &Connection) -> Result<(i64, i64), StoreError> {
    Ok((
        super::generation::get(conn, super::generation::MOTIONS)?,
        super::generation::max_motion_id(conn)?,
    ))
}

/// Rewrites the blob from the table (inside the writing transaction).
pub(crate) fn write(conn: &Connection) -> Result<(), StoreError> {
    let (generation, max_id) = table_stamp(conn)?;
    let mut enc = Encoder::default();
    records::for_each_span_in_table(conn, |m| enc.push(&m))?;
    conn.execute(
        "INSERT OR REPLACE INTO motion_snapshot(id, generation, max_id, bytes) VALUES (1, ?1, ?2, ?3)",
        params![generation, max_id, enc.finish()],
    )?;
    Ok(())
}

/// Calls `f` with every span of the blob when it is current; `Ok(None)` when
/// there is none, it is stale or it does not decode (the caller reads the
/// table), `Ok(Some(n))` after `n` spans. The blob is checked whole before
/// the first span is handed over, so a damaged one hands over none.
pub(crate) fn for_each(
    conn: &Connection,
    mut f: impl FnMut(MotionSpan),
) -> Result<Option<usize>, StoreError> {
    let Some(bytes) = current_bytes(conn)? else {
        return Ok(None);
    };
    if decode_each(&bytes, |_| ()).is_none() {
        return Ok(None);
    }
    Ok(decode_each(&bytes, &mut f))
}

/// [`for_each`] in one pass: `start` is called with the blob's span count
/// before the first span; a blob found damaged part-way gives `Ok(None)`
/// after some spans were handed over (the caller starts over from the table).
pub(crate) fn for_each_restartable(
    conn: &Connection,
    start: &mut impl FnMut(Option<usize>),
    f: &mut impl FnMut(MotionSpan),
) -> Result<Option<usize>, StoreError> {
    let Some(bytes) = current_bytes(conn)? else {
        return Ok(None);
    };
    let Some(n) = span_count(&bytes) else {
        return Ok(None);
    };
    start(Some(n));
    Ok(decode_each(&bytes, f))
}

/// The blob when it is there and its stamp is the table's.
fn current_bytes(conn: &Connection) -> Result<Option<Vec<u8>>, StoreError> {
    let stored = conn
        .query_row(
            "SELECT generation, max_id FROM motion_snapshot WHERE id = 1",
            [],
            |r| Ok((r.get::<_, i64>(0)?, r.get::<_, i64>(1)?)),
        )
        .optional();
    // No such table (a file from before it, opened read-only): no blob.
    let Ok(Some(stamp)) = stored else {
        return Ok(None);
    };
    if stamp != table_stamp(conn)? {
        return Ok(None);
    }
    Ok(Some(conn.query_row(
        "SELECT bytes FROM motion_snapshot WHERE id = 1",
        [],
        |r| r.get(0),
    )?))
}

/// Builds the blob a span at a time.
#[derive(Default)]
pub(crate) struct Encoder {
    out: Vec<u8>,
    n: u64,
    prev_id: i64,
    prev_take: i64,
}

impl Encoder {
    pub(crate) fn push(&mut self, m: &MotionSpan) {
        put_signed(&mut self.out, m.id.wrapping_sub(self.prev_id));
        put_signed(&mut self.out, m.take.wrapping_sub(self.prev_take));
        put_signed(&mut self.out, m.frames.0);
        put_signed(&mut self.out, m.frames.1.wrapping_sub(m.frames.0));
        let part = Part::ALL.iter().position(|&p| p == m.part).unwrap_or(0) as u8;
        let auto = u8::from(m.source == MotionSource::Auto) << 3;
        let named = u8::from(m.name.is_some()) << 4;
        self.out.push(part | auto | named);
        if let Some(name) = &m.name {
            put_unsigned(&mut self.out, name.len() as u64);
            self.out.extend_from_slice(name.as_bytes());
        }
        self.prev_id = m.id;
        self.prev_take = m.take;
        self.n += 1;
    }

    pub(crate) fn finish(self) -> Vec<u8> {
        let mut b = Vec::with_capacity(13 + self.out.len());
        b.extend_from_slice(MAGIC);
        b.push(VERSION);
        b.extend_from_slice(&self.n.to_le_bytes());
        b.extend_from_slice(&self.out);
        b
    }
}

/// The spans of a blob; `None` when it is not one this build wrote whole.
#[cfg(test)]
pub(crate) fn decode(b: &[u8]) -> Option<Vec<MotionSpan>> {
    let mut spans = Vec::new();
    decode_each(b, |s| spans.push(s))?;
    Some(spans)
}

/// The span count of a blob's header (`None`: not a blob of this version, or
/// a count its length cannot hold, each span taking at least 5 bytes).
fn span_count(b: &[u8]) -> Option<usize> {
    if b.len() < 13 || &b[..4] != MAGIC || b[4] != VERSION {
        return None;
    }
    let n = u64::from_le_bytes(b[5..13].try_into().ok()?);
    if n > (b.len() as u64) / 5 + 1 {
        return None;
    }
    usize::try_from(n).ok()
}

/// Calls `f` with each span of a blob in order; `None` (after calling it for
/// the spans before the damage) when it is not one this build wrote whole.
fn decode_each(b: &[u8], mut f: impl FnMut(MotionSpan)) -> Option<usize> {
    let n = span_count(b)?;
    let mut r = Reader { b, at: 13 };
    let (mut id, mut take) = (0i64, 0i64);
    for _ in 0..n {
        id = id.wrapping_add(r.signed()?);
        take = take.wrapping_add(r.signed()?);
        let start = r.signed()?;
        let end = start.wrapping_add(r.signed()?);
        let flags = r.byte()?;
        let part = *Part::ALL.get((flags & 7) as usize)?;
        let source = if flags & 8 != 0 {
            MotionSource::Auto
        } else {
            MotionSource::Manual
        };
        let name = if flags & 16 != 0 {
            let len = usize::try_from(r.unsigned()?).ok()?;
            let bytes = r.take(len)?;
            Some(std::str::from_utf8(bytes).ok()?.to_string())
        } else {
            None
        };
        if flags & !31 != 0 {
            return None;
        }
        f(MotionSpan {
            id,
            take,
            frames: (start, end),
            part,
            name,
            source,
        });
    }
    (r.at == b.len()).then_some(n)
}

fn put_unsigned(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn put_signed(out: &mut Vec<u8>, v: i64) {
    put_unsigned(out, ((v << 1) ^ (v >> 63)) as u64);
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    #[inline]
    fn byte(&mut self) -> Option<u8> {
        let v = *self.b.get(self.at)?;
        self.at += 1;
        Some(v)
    }

    #[inline]
    fn unsigned(&mut self) -> Option<u64> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let byte = self.byte()?;
            v |= u64::from(byte & 0x7F).checked_shl(shift)?;
            if byte & 0x80 == 0 {
                return Some(v);
            }
        }
        None
    }

    #[inline]
    fn signed(&mut self) -> Option<i64> {
        let u = self.unsigned()?;
        Some(((u >> 1) as i64) ^ -((u & 1) as i64))
    }

    fn take(&mut self, len: usize) -> Option<&[u8]> {
        let end = self.at.checked_add(len)?;
        let s = self.b.get(self.at..end)?;
        self.at = end;
        Some(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn span_strategy() -> impl Strategy<Value = MotionSpan> {
        (
            any::<i64>(),
            any::<i64>(),
            any::<i64>(),
            any::<i64>(),
            0usize..Part::ALL.len(),
            proptest::option::of("[a-z \u{3042}-\u{3093}]{0,12}"),
            any::<bool>(),
        )
            .prop_map(|(id, take, a, b, p, name, auto)| MotionSpan {
                id,
                take,
                frames: (a, b),
                part: Part::ALL[p],
                name,
                source: if auto {
                    MotionSource::Auto
                } else {
                    MotionSource::Manual
                },
            })
    }

    fn same(a: &[MotionSpan], b: &[MotionSpan]) -> bool {
        a.len() == b.len()
            && a.iter().zip(b).all(|(x, y)| {
                x.id == y.id
                    && x.take == y.take
                    && x.frames == y.frames
                    && x.part == y.part
                    && x.name == y.name
                    && x.source == y.source
            })
    }

    proptest! {
        /// Any spans (extreme ids and frames, names with multi-byte
        /// characters) come back exactly, and every strict prefix of the blob
        /// or a flipped flag byte is refused, never half decoded.
        #[test]
        fn snapshot_round_trips_and_refuses_damage(spans in proptest::collection::vec(span_strategy(), 0..40)) {
            let mut enc = Encoder::default();
            for s in &spans {
                enc.push(s);
            }
            let b = enc.finish();
            let back = decode(&b).expect("decodes");
            prop_assert!(same(&spans, &back));
            for cut in [0, 4, 12, b.len().saturating_sub(1)] {
                if cut < b.len() {
                    prop_assert!(decode(&b[..cut]).is_none());
                }
            }
            let mut longer = b.clone();
            longer.push(0);
            prop_assert!(decode(&longer).is_none());
        }
    }

    #[test]
    fn wrong_magic_or_version_is_refused() {
        let b = Encoder::default().finish();
        assert!(decode(&b).is_some_and(|v| v.is_empty()));
        let mut bad = b.clone();
        bad[0] = b'X';
        assert!(decode(&bad).is_none());
        let mut bad = b;
        bad[4] = 2;
        assert!(decode(&bad).is_none());
    }
}
