//! Reader and writer of the buyofu 6-DOF sensor text format (magnetic/inertial
//! sensors, one per body segment: the paper's own capture path).
//!
//! ```text
//! # buyofu sensors 1
//! # fps: 30
//! # units: m
//! # euler: ZYX deg
//! frame  sensor  x  y  z  azimuth  elevation  roll
//! 0  waist  0.012  0.951  0.020  12.5  -3.0  0.4
//! ```
//!
//! (columns separated by tabs)
//!
//! - The first line must be `# buyofu sensors 1`. Further `# key: value` lines
//!   before the column line set `fps` (required, > 0), `units` (`m`, `cm` or `mm`;
//!   default `m`) and `euler` (three axis letters and `deg` or `rad`; default
//!   `ZYX deg`). Other `#` lines are comments and are ignored anywhere.
//! - The column line names the eight columns `frame sensor x y z azimuth
//!   elevation roll` in that order (case-insensitive).
//! - One row per frame and sensor. Values are separated by tabs (any run of
//!   spaces or tabs is accepted). `frame` is a non-negative integer; rows of one
//!   frame are contiguous and frame numbers increase. Every frame has exactly one
//!   row for each of the 15 [`Segment`]s (any order within the frame).
//! - World frame: y up. `x y z` is the sensor's position in `units`; the three
//!   angles give the sensor's orientation R (sensor frame -> world) as
//!   `R = R_a(azimuth) * R_b(elevation) * R_c(roll)` for the axis letters `abc`
//!   of the `euler` header (default `Rz(azimuth) * Ry(elevation) * Rx(roll)`),
//!   right-handed rotations.
//! - Missing frame numbers (a sensor system dropping whole frames) are filled
//!   by interpolation (positions linearly, orientations by slerp) and marked in
//!   [`SensorTake::interpolated`]; a gap longer than [`MAX_GAP_FRAMES`] frames is
//!   an error.
//!
//! Sensor names are the 15 segment names (ASCII case-insensitive), or names that
//! a [`SensorMap`] renames onto them.

use super::limits::{SAMPLE_BYTES, reserve_capped};
use super::text::{Lexer, Token};
use super::{FormatError, Pos, ReadOptions};
use glam::{DQuat, DVec3};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Longest run of missing frame numbers that is filled by interpolation.
pub const MAX_GAP_FRAMES: u64 = 100;

/// Number of sensors (segments).
pub const N_SEGMENTS: usize = 15;

/// Memory of one frame of a [`SensorTake`]: a position and an orientation per
/// sensor and the `interpolated` flag, bytes.
const FRAME_BYTES: u64 = N_SEGMENTS as u64 * SAMPLE_BYTES + 1;

/// The body segments that carry one sensor each (the paper's 15).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Segment {
    /// The head.
    Head = 0,
    /// The upper trunk (thorax).
    Chest,
    /// The pelvis.
    Waist,
    /// Right upper arm.
    RUpperArm,
    /// Right forearm.
    RForearm,
    /// Right hand.
    RHand,
    /// Left upper arm.
    LUpperArm,
    /// Left forearm.
    LForearm,
    /// Left hand.
    LHand,
    /// Right thigh.
    RThigh,
    /// Right shank.
    RShank,
    /// Right foot.
    RFoot,
    /// Left thigh.
    LThigh,
    /// Left shank.
    LShank,
    /// Left foot.
    LFoot,
}

impl Segment {
    /// Every segment, in index order.
    pub const ALL: [Segment; N_SEGMENTS] = [
        Segment::Head,
        Segment::Chest,
        Segment::Waist,
        Segment::RUpperArm,
        Segment::RForearm,
        Segment::RHand,
        Segment::LUpperArm,
        Segment::LForearm,
        Segment::LHand,
        Segment::RThigh,
        Segment::RShank,
        Segment::RFoot,
        Segment::LThigh,
        Segment::LShank,
        Segment::LFoot,
    ];

    /// Index into arrays of segments.
    #[inline]
    pub fn index(self) -> usize {
        self as usize
    }

    /// The sensor name used in files (a contract).
    pub fn name(self) -> &'static str {
        match self {
            Segment::Head => "head",
            Segment::Chest => "chest",
            Segment::Waist => "waist",
            Segment::RUpperArm => "r_upper_arm",
            Segment::RForearm => "r_forearm",
            Segment::RHand => "r_hand",
            Segment::LUpperArm => "l_upper_arm",
            Segment::LForearm => "l_forearm",
            Segment::LHand => "l_hand",
            Segment::RThigh => "r_thigh",
            Segment::RShank => "r_shank",
            Segment::RFoot => "r_foot",
            Segment::LThigh => "l_thigh",
            Segment::LShank => "l_shank",
            Segment::LFoot => "l_foot",
        }
    }

    /// The segment with this name (ASCII case-insensitive).
    pub fn from_name(name: &str) -> Option<Segment> {
        Segment::ALL
            .iter()
            .copied()
            .find(|s| s.name().eq_ignore_ascii_case(name))
    }

    fn all_names() -> String {
        Segment::ALL
            .iter()
            .map(|s| s.name())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Renames a file's own sensor names onto the [`Segment`]s (TOML
/// `[sensors] their_name = "r_forearm"`). Names not in the map must be segment
/// names themselves.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SensorMap {
    /// Their name (ASCII-lower-cased) -> segment.
    pub names: BTreeMap<String, Segment>,
}

impl SensorMap {
    /// Parses a sensor-map TOML text; `file` names it in errors. Errors say what
    /// was expected (a `[sensors]` table of strings that are segment names).
    pub fn from_toml(text: &str, file: &str) -> Result<SensorMap, String> {
        let value: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| format!("{file}: {e}"))?;
        let table = value
            .get("sensors")
            .and_then(|v| v.as_table())
            .ok_or_else(|| {
                format!("{file}: expected a [sensors] table (their_name = \"segment\")")
            })?;
        let mut names = BTreeMap::new();
        for (k, v) in table {
            let s = v
                .as_str()
                .ok_or_else(|| format!("{file}: sensor `{k}`: expected a segment name string"))?;
            let seg = Segment::from_name(s).ok_or_else(|| {
                format!(
                    "{file}: sensor `{k}`: expected one of {}, found `{s}`",
                    Segment::all_names()
                )
            })?;
            names.insert(k.to_ascii_lowercase(), seg);
        }
        Ok(SensorMap { names })
    }

    /// The segment a file's sensor name stands for.
    pub fn resolve(&self, name: &str) -> Option<Segment> {
        self.names
            .get(&name.to_ascii_lowercase())
            .copied()
            .or_else(|| Segment::from_name(name))
    }
}

/// Order and unit of the three Euler angle columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EulerSpec {
    /// Axis (0 = X, 1 = Y, 2 = Z) of the azimuth, elevation and roll columns:
    /// `R = R_axes[0](azimuth) * R_axes[1](elevation) * R_axes[2](roll)`.
    pub axes: [usize; 3],
    /// Angles in degrees (else radians).
    pub degrees: bool,
}

impl Default for EulerSpec {
    fn default() -> Self {
        EulerSpec {
            axes: [2, 1, 0],
            degrees: true,
        }
    }
}

impl EulerSpec {
    /// The rotation (sensor -> world) of three angles in this spec.
    pub fn rotation(&self, a: [f64; 3]) -> DQuat {
        let k = if self.degrees {
            std::f64::consts::PI / 180.0
        } else {
            1.0
        };
        (super::axis_quat(self.axes[0], a[0] * k)
            * super::axis_quat(self.axes[1], a[1] * k)
            * super::axis_quat(self.axes[2], a[2] * k))
        .normalize()
    }
}

/// A sensor take: one pose per frame and segment, uniformly sampled.
///
/// Positions are metres (the file's `units` converted), world frame of the file
/// (y up); orientations are sensor frame -> world.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SensorTake {
    /// Frames per second.
    pub fps: f64,
    /// Metres per file unit (1, 0.01 or 0.001) as the file stated.
    pub metres_per_unit: f64,
    /// Number of frames (first to last frame number, gaps filled).
    pub n_frames: usize,
    /// Frame number of the first frame in the file.
    pub first_frame: u64,
    /// `positions[f * N_SEGMENTS + s]`, metres, world frame.
    pub positions: Vec<DVec3>,
    /// `orientations[f * N_SEGMENTS + s]`: world <- sensor.
    pub orientations: Vec<DQuat>,
    /// Per frame: true when the frame was absent from the file and interpolated
    /// (for the writer: frames to leave out).
    pub interpolated: Vec<bool>,
}

impl SensorTake {
    /// Position of segment `s`'s sensor at frame `f`, metres.
    #[inline]
    pub fn position(&self, f: usize, s: Segment) -> DVec3 {
        self.positions[f * N_SEGMENTS + s.index()]
    }

    /// Orientation of segment `s`'s sensor at frame `f` (world <- sensor).
    #[inline]
    pub fn orientation(&self, f: usize, s: Segment) -> DQuat {
        self.orientations[f * N_SEGMENTS + s.index()]
    }
}

/// Reads a sensor file after checking its size.
pub fn read_sensors(
    path: &Path,
    map: &SensorMap,
    opts: &ReadOptions,
) -> Result<SensorTake, FormatError> {
    let bytes = super::read_file_limited(path, &opts.limits)?;
    parse_sensors(&bytes, &path.display().to_string(), map, opts)
}

struct Header {
    fps: f64,
    mpu: f64,
    euler: EulerSpec,
}

fn parse_header(lx: &mut Lexer<'_>) -> Result<Header, FormatError> {
    let file = lx.file();
    let magic = lx.expect_any("`# buyofu sensors 1`")?;
    let mut words = vec![magic];
    while let Some(t) = lx.next_in_line()? {
        if words.len() < 5 {
            words.push(t);
        }
    }
    let texts: Vec<&[u8]> = words.iter().map(|t| t.text).collect();
    let ok = texts == [&b"#"[..], b"buyofu", b"sensors", b"1"]
        || texts == [&b"#buyofu"[..], b"sensors", b"1"];
    if !ok || magic.pos.line != 1 {
        let found = words
            .iter()
            .map(|t| t.lossy())
            .collect::<Vec<_>>()
            .join(" ");
        return Err(lx.syntax(
            magic.pos,
            "the first line `# buyofu sensors 1`",
            format!("`{found}`"),
        ));
    }
    lx.skip_line();
    let mut fps: Option<f64> = None;
    let mut mpu = 1.0;
    let mut euler = EulerSpec::default();
    loop {
        lx.skip_space();
        if lx.peek_byte() != Some(b'#') {
            break;
        }
        // A `#` line: `# key: value ...`.
        let mut toks: Vec<Token<'_>> = Vec::new();
        while let Some(t) = lx.next_in_line()? {
            if toks.len() < 8 {
                toks.push(t);
            }
        }
        lx.skip_line();
        // Split `#`, `key:` and values whether or not spaces separate them.
        let mut first = toks[0];
        first.text = &first.text[1..];
        first.pos.column += 1;
        let rest: Vec<Token<'_>> = if first.text.is_empty() {
            toks[1..].to_vec()
        } else {
            std::iter::once(first)
                .chain(toks[1..].iter().copied())
                .collect()
        };
        let Some(key) = rest.first() else { continue };
        let Some(name) = key.text.strip_suffix(b":") else {
            continue;
        };
        let values = &rest[1..];
        let end_pos = Pos {
            line: key.pos.line,
            column: key.pos.column + key.text.len(),
        };
        match name.to_ascii_lowercase().as_slice() {
            b"fps" => {
                let t = values.first().ok_or_else(|| {
                    lx.syntax(end_pos, "a frame rate after `fps:`", "end of line".into())
                })?;
                let v = lx.number(t, "fps")?;
                if v <= 0.0 || v > 1e6 {
                    return Err(lx.invalid(
                        t.pos,
                        "a frame rate above 0 and at most 1e6 frames per second",
                        t.quoted(),
                    ));
                }
                fps = Some(v);
                if let Some(x) = values.get(1) {
                    return Err(lx.syntax(x.pos, "end of line after the frame rate", x.quoted()));
                }
            }
            b"units" => {
                let t = values.first().ok_or_else(|| {
                    lx.syntax(
                        end_pos,
                        "`m`, `cm` or `mm` after `units:`",
                        "end of line".into(),
                    )
                })?;
                mpu = match t.text.to_ascii_lowercase().as_slice() {
                    b"m" => 1.0,
                    b"cm" => 0.01,
                    b"mm" => 0.001,
                    _ => return Err(lx.syntax(t.pos, "`m`, `cm` or `mm`", t.quoted())),
                };
                if let Some(x) = values.get(1) {
                    return Err(lx.syntax(x.pos, "end of line after the unit", x.quoted()));
                }
            }
            b"euler" => {
                let expected =
                    "an axis order of three letters X, Y, Z (no letter twice in a row), e.g. `ZYX`";
                let t = values
                    .first()
                    .ok_or_else(|| lx.syntax(end_pos, expected, "end of line".into()))?;
                let mut axes = [0usize; 3];
                let letters = t.text.to_ascii_uppercase();
                if letters.len() != 3 {
                    return Err(lx.syntax(t.pos, expected, t.quoted()));
                }
                for (a, &c) in axes.iter_mut().zip(letters.iter()) {
                    *a = match c {
                        b'X' => 0,
                        b'Y' => 1,
                        b'Z' => 2,
                        _ => return Err(lx.syntax(t.pos, expected, t.quoted())),
                    };
                }
                if axes[0] == axes[1] || axes[1] == axes[2] {
                    return Err(lx.syntax(t.pos, expected, t.quoted()));
                }
                let degrees = match values.get(1) {
                    None => true,
                    Some(u) if u.is("deg") => true,
                    Some(u) if u.is("rad") => false,
                    Some(u) => {
                        return Err(lx.syntax(
                            u.pos,
                            "`deg` or `rad` after the axis order",
                            u.quoted(),
                        ));
                    }
                };
                if let Some(x) = values.get(2) {
                    return Err(lx.syntax(x.pos, "end of line after the angle unit", x.quoted()));
                }
                euler = EulerSpec { axes, degrees };
            }
            _ => {}
        }
    }
    let Some(fps) = fps else {
        return Err(FormatError::Missing {
            file: file.to_string(),
            pos: lx.pos(),
            expected: "a `# fps: N` header line".into(),
        });
    };
    // The column line.
    const COLUMNS: [&str; 8] = [
        "frame",
        "sensor",
        "x",
        "y",
        "z",
        "azimuth",
        "elevation",
        "roll",
    ];
    let line_pos = lx.pos();
    for (i, c) in COLUMNS.iter().enumerate() {
        let what = format!("the column line `{}` (column `{c}`)", COLUMNS.join(" "));
        let t = if i == 0 {
            lx.expect_any(&what)?
        } else {
            lx.expect_in_line(&what)?
        };
        if !t.is(c) {
            return Err(lx.syntax(t.pos, &what, t.quoted()));
        }
    }
    if let Some(t) = lx.next_in_line()? {
        return Err(FormatError::ValueCount {
            file: file.to_string(),
            pos: t.pos,
            what: "the column line".into(),
            expected: 8,
            found: 9,
        });
    }
    let _ = line_pos;
    lx.skip_line();
    Ok(Header { fps, mpu, euler })
}

/// Splits one row (`rest`: the file from the row's first token on, starting
/// at `pos`) into its eight tokens, exactly as the lexer would, in one scan
/// that stops at the row's LF; returns them with the row's length (up to the
/// LF). `None` when the row does not have eight tokens or one is longer than
/// `max_token_len` (the lexer then reports it).
#[inline]
fn split_row(rest: &[u8], pos: Pos, max_token_len: usize) -> Option<([Token<'_>; 8], usize)> {
    const EMPTY: Token<'static> = Token {
        text: b"",
        pos: Pos { line: 0, column: 0 },
    };
    let mut toks = [EMPTY; 8];
    let mut n = 0usize;
    let mut i = 0usize;
    let len = rest.len();
    loop {
        while i < len && matches!(rest[i], b' ' | b'\t' | b'\r' | 0x0b | 0x0c) {
            i += 1;
        }
        if i >= len || rest[i] == b'\n' {
            break;
        }
        let start = i;
        while i < len && !matches!(rest[i], b' ' | b'\t' | b'\r' | b'\n' | 0x0b | 0x0c) {
            i += 1;
        }
        if n == 8 || i - start > max_token_len {
            return None;
        }
        toks[n] = Token {
            text: &rest[start..i],
            pos: Pos {
                line: pos.line,
                column: pos.column + start,
            },
        };
        n += 1;
    }
    (n == 8).then_some((toks, i))
}

/// Frames from the first row's frame number to the last row's, both
/// included (0 when either is not a number or they are out of order): the
/// frames the rows make once gaps are filled.
fn frame_span(rest: &[u8]) -> usize {
    let number = |l: &&[u8]| {
        let t = l.trim_ascii_start();
        let end = t
            .iter()
            .position(u8::is_ascii_whitespace)
            .unwrap_or(t.len());
        (!t.is_empty() && t[0] != b'#').then(|| super::text::parse_u64(&t[..end]))
    };
    let lines = rest.split(|&b| b == b'\n');
    let first = lines.clone().find_map(|l| number(&l)).flatten();
    let last = lines.rev().find_map(|l| number(&l)).flatten();
    match (first, last) {
        (Some(a), Some(b)) if b >= a => usize::try_from(b - a + 1).unwrap_or(usize::MAX),
        _ => 0,
    }
}

/// One frame being collected.
struct FrameRows {
    number: u64,
    pos: Pos,
    poses: [Option<(DVec3, DQuat)>; N_SEGMENTS],
}

/// Parses a sensor file's bytes; `file` names it in errors. Never panics.
pub fn parse_sensors(
    bytes: &[u8],
    file: &str,
    map: &SensorMap,
    opts: &ReadOptions,
) -> Result<SensorTake, FormatError> {
    super::check_size(bytes, file, &opts.limits)?;
    let limits = &opts.limits;
    let mut lx = Lexer::new(bytes, file, limits.max_token_len);
    let h = parse_header(&mut lx)?;
    let mut take = SensorTake {
        fps: h.fps,
        metres_per_unit: h.mpu,
        ..Default::default()
    };
    let mut seen = [false; N_SEGMENTS];
    let mut current: Option<FrameRows> = None;
    let mut first_incomplete: Option<FormatError> = None;
    let mut last_number: Option<u64> = None;
    let max_frames = limits.max_frames.min(limits.max_samples / N_SEGMENTS) as u64;
    // Room for the frames the file's size allows at about 64 bytes a row (the
    // writer's rows are 60-75), so the pose arrays are not regrown; from the
    // bytes actually read, never from a header's claim.
    // Interpolated gaps cost frames but no text: room for the frames the
    // first and last frame numbers span, within the memory budget, so that
    // the pose arrays are not regrown.
    let input_bytes = bytes.len() as u64;
    let budget_frames = (limits.memory_budget(input_bytes) / FRAME_BYTES) as usize;
    // (No more than the gaps between the frames the rows can make allow.)
    let most_by_rows = (lx.count_filled_lines(usize::MAX) / N_SEGMENTS + 1)
        .saturating_mul(MAX_GAP_FRAMES as usize + 1);
    let span = frame_span(lx.rest()).min(most_by_rows);
    limits.check_memory(
        file,
        lx.pos(),
        input_bytes,
        (span as u64).saturating_mul(FRAME_BYTES),
        &format!("{span} frames of {N_SEGMENTS} sensors (the first to the last frame number)"),
    )?;
    let room = (bytes.len() / (64 * N_SEGMENTS))
        .max(span)
        .min(max_frames as usize)
        .min(budget_frames);
    take.positions.reserve_exact(room * N_SEGMENTS);
    take.orientations.reserve_exact(room * N_SEGMENTS);
    take.interpolated.reserve_exact(room);

    // The frames' memory is checked against the input's budget before
    // `more` frames are stored.
    let check_frames =
        |take: &mut SensorTake, more: usize, pos: Pos, lx: &Lexer<'_>| -> Result<(), FormatError> {
            let frames = take.n_frames.saturating_add(more) as u64;
            limits.check_memory(
                lx.file(),
                pos,
                input_bytes,
                frames.saturating_mul(FRAME_BYTES),
                &format!("{frames} frames of {N_SEGMENTS} sensors"),
            )?;
            reserve_capped(
                &mut take.positions,
                more * N_SEGMENTS,
                budget_frames * N_SEGMENTS,
            );
            reserve_capped(
                &mut take.orientations,
                more * N_SEGMENTS,
                budget_frames * N_SEGMENTS,
            );
            reserve_capped(&mut take.interpolated, more, budget_frames);
            Ok(())
        };

    // Appends a complete frame (filling any gap before it).
    let push_frame = |take: &mut SensorTake,
                      fr: &FrameRows,
                      lx: &Lexer<'_>,
                      first_incomplete: &mut Option<FormatError>|
     -> Result<(), FormatError> {
        let missing: Vec<&str> = Segment::ALL
            .iter()
            .filter(|s| fr.poses[s.index()].is_none())
            .map(|s| s.name())
            .collect();
        if !missing.is_empty() {
            if first_incomplete.is_none() {
                *first_incomplete = Some(lx.invalid(
                    fr.pos,
                    &format!(
                        "a row for every sensor in frame {} (rows of a frame are contiguous)",
                        fr.number
                    ),
                    format!("no row for {}", missing.join(", ")),
                ));
            }
            return Ok(());
        }
        if first_incomplete.is_some() {
            return Ok(());
        }
        let poses: [(DVec3, DQuat); N_SEGMENTS] =
            std::array::from_fn(|s| fr.poses[s].unwrap_or((DVec3::ZERO, DQuat::IDENTITY)));
        if take.n_frames == 0 {
            check_frames(take, 1, fr.pos, lx)?;
            take.first_frame = fr.number;
        } else {
            let prev = take.first_frame + take.n_frames as u64 - 1;
            let gap = fr.number - prev - 1;
            if gap > MAX_GAP_FRAMES {
                return Err(lx.invalid(
                    fr.pos,
                    &format!(
                        "at most {MAX_GAP_FRAMES} missing frames between frame {prev} and the next"
                    ),
                    format!("frame {} ({gap} frames missing)", fr.number),
                ));
            }
            let span = fr.number - take.first_frame + 1;
            if span > max_frames {
                return Err(lx.limit(fr.pos, "max_frames", max_frames as usize, span));
            }
            check_frames(take, gap as usize + 1, fr.pos, lx)?;
            let base = (take.n_frames - 1) * N_SEGMENTS;
            for g in 1..=gap {
                let t = g as f64 / (gap + 1) as f64;
                for (s, &(p1, q1)) in poses.iter().enumerate() {
                    let p0 = take.positions[base + s];
                    let q0 = take.orientations[base + s];
                    take.positions.push(p0.lerp(p1, t));
                    take.orientations.push(q0.slerp(q1, t).normalize());
                }
                take.interpolated.push(true);
                take.n_frames += 1;
            }
        }
        for (p, q) in poses {
            take.positions.push(p);
            take.orientations.push(q);
        }
        take.interpolated.push(false);
        take.n_frames += 1;
        Ok(())
    };

    let mut resolved: Vec<(Vec<u8>, Segment)> = Vec::with_capacity(N_SEGMENTS);
    let mut hint = 0usize;
    loop {
        lx.skip_blank_and_comment_lines(Some(b'#'));
        if lx.at_eof() {
            break;
        }
        let line_pos = lx.pos();
        // Fast path: split the line in one scan (the same tokens the lexer
        // gives); anything unusual goes through the lexer for its error.
        let toks: [Token<'_>; 8] = match split_row(lx.rest(), line_pos, limits.max_token_len) {
            Some((t, len)) => {
                lx.skip_line_of(len);
                t
            }
            None => {
                let mut toks: [Option<Token<'_>>; 8] = [None; 8];
                let mut n = 0usize;
                let mut surplus: Option<Token<'_>> = None;
                while let Some(t) = lx.next_in_line()? {
                    if n < 8 {
                        toks[n] = Some(t);
                    } else if surplus.is_none() {
                        surplus = Some(t);
                    }
                    n += 1;
                }
                lx.skip_line();
                match toks {
                    [
                        Some(a),
                        Some(b),
                        Some(c),
                        Some(d),
                        Some(e),
                        Some(f),
                        Some(g),
                        Some(h),
                    ] if n == 8 => [a, b, c, d, e, f, g, h],
                    _ => {
                        return Err(FormatError::ValueCount {
                            file: file.to_string(),
                            pos: surplus.map(|t| t.pos).unwrap_or(line_pos),
                            what: "one sensor row: frame sensor x y z azimuth elevation roll"
                                .into(),
                            expected: 8,
                            found: n,
                        });
                    }
                }
            }
        };
        let number = lx.integer(&toks[0], "frame number")?;
        // Names repeat every frame, mostly in the same order: try the entry
        // after the last one found, then the others; resolve each distinct
        // spelling once.
        let hit = match resolved.get(hint) {
            Some((t, s)) if t.as_slice() == toks[1].text => Some((hint, *s)),
            _ => resolved
                .iter()
                .enumerate()
                .find(|(_, (t, _))| t.as_slice() == toks[1].text)
                .map(|(i, (_, s))| (i, *s)),
        };
        let seg = match hit {
            Some((i, s)) => {
                hint = i + 1;
                s
            }
            None => {
                let name = toks[1].lossy();
                let seg = map.resolve(&name).ok_or_else(|| FormatError::Unknown {
                    file: file.to_string(),
                    pos: toks[1].pos,
                    kind: "sensor",
                    name: name.clone(),
                    expected: format!(
                        "a sensor name ({}) or one renamed by --sensor-map",
                        Segment::all_names()
                    ),
                })?;
                if resolved.len() < 64 {
                    resolved.push((toks[1].text.to_vec(), seg));
                }
                seg
            }
        };
        let mut v = [0.0f64; 6];
        const WHAT: [&str; 6] = ["x", "y", "z", "azimuth", "elevation", "roll"];
        for k in 0..6 {
            v[k] = lx.number(&toks[k + 2], WHAT[k])?;
        }
        if let Some(last) = last_number
            && number < last
        {
            return Err(lx.invalid(
                toks[0].pos,
                &format!("frame numbers in increasing order, rows of a frame together (after frame {last})"),
                format!("frame {number}"),
            ));
        }
        last_number = Some(number);
        let position = DVec3::new(v[0], v[1], v[2]) * h.mpu;
        let rotation = h.euler.rotation([v[3], v[4], v[5]]);
        if !position.is_finite() || !rotation.is_finite() {
            return Err(FormatError::NonFinite {
                file: file.to_string(),
                pos: toks[2].pos,
                found: "a pose too large to represent".into(),
            });
        }
        if current.as_ref().is_some_and(|c| c.number != number)
            && let Some(fr) = current.take()
        {
            push_frame(&mut take, &fr, &lx, &mut first_incomplete)?;
        }
        let fr = current.get_or_insert(FrameRows {
            number,
            pos: line_pos,
            poses: [None; N_SEGMENTS],
        });
        if fr.poses[seg.index()].is_some() {
            return Err(FormatError::Duplicate {
                file: file.to_string(),
                pos: toks[1].pos,
                kind: "(frame, sensor) row",
                name: format!("frame {number}, sensor {}", seg.name()),
            });
        }
        fr.poses[seg.index()] = Some((position, rotation));
        seen[seg.index()] = true;
    }
    if let Some(fr) = current.take() {
        push_frame(&mut take, &fr, &lx, &mut first_incomplete)?;
    }
    let never: Vec<&str> = Segment::ALL
        .iter()
        .filter(|s| !seen[s.index()])
        .map(|s| s.name())
        .collect();
    if !never.is_empty() {
        let expected = if never.len() == N_SEGMENTS {
            "sensor rows (one per frame and sensor)".to_string()
        } else {
            format!(
                "rows for every sensor; missing from the whole file: {}",
                never.join(", ")
            )
        };
        return Err(FormatError::Missing {
            file: file.to_string(),
            pos: lx.pos(),
            expected,
        });
    }
    if let Some(e) = first_incomplete {
        return Err(e);
    }
    Ok(take)
}

/// Writes a take in the format (metres, `ZYX deg`), leaving out the frames
/// marked [`SensorTake::interpolated`]. Frame numbers start at
/// [`SensorTake::first_frame`].
pub fn write_sensors(take: &SensorTake) -> String {
    let mut out = String::with_capacity(take.n_frames * N_SEGMENTS * 64 + 128);
    out.push_str("# buyofu sensors 1\n");
    let _ = writeln!(out, "# fps: {}", take.fps);
    out.push_str(
        "# units: m\n# euler: ZYX deg\nframe\tsensor\tx\ty\tz\tazimuth\televation\troll\n",
    );
    for f in 0..take.n_frames {
        if take.interpolated.get(f).copied().unwrap_or(false) {
            continue;
        }
        let number = take.first_frame + f as u64;
        for s in Segment::ALL {
            let p = take.position(f, s);
            let (z, y, x) = take.orientation(f, s).to_euler(glam::EulerRot::ZYX);
            let _ = writeln!(
                out,
                "{number}\t{}\t{:.6}\t{:.6}\t{:.6}\t{:.6}\t{:.6}\t{:.6}",
                s.name(),
                p.x,
                p.y,
                p.z,
                z.to_degrees(),
                y.to_degrees(),
                x.to_degrees()
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `text` parsed with the default map and options.
    fn read(text: &str) -> SensorTake {
        parse_sensors(
            text.as_bytes(),
            "t.tsv",
            &SensorMap::default(),
            &ReadOptions::default(),
        )
        .unwrap()
    }

    fn tiny(frames: &[u64]) -> String {
        let mut t = SensorTake {
            fps: 30.0,
            metres_per_unit: 1.0,
            ..Default::default()
        };
        for (k, _) in frames.iter().enumerate() {
            for s in Segment::ALL {
                t.positions.push(DVec3::new(
                    s.index() as f64 * 0.1,
                    1.0 + k as f64 * 0.01,
                    0.0,
                ));
                t.orientations.push(
                    DQuat::from_rotation_y(0.1 * s.index() as f64 + 0.01 * k as f64)
                        * DQuat::from_rotation_x(0.2),
                );
            }
            t.interpolated.push(false);
        }
        t.n_frames = frames.len();
        write_sensors(&t)
    }

    #[test]
    fn round_trip_and_euler_convention() {
        let t = read(&tiny(&[0, 1, 2]));
        assert_eq!(t.n_frames, 3);
        let q = t.orientation(2, Segment::LFoot);
        let want = DQuat::from_rotation_y(0.1 * 14.0 + 0.02) * DQuat::from_rotation_x(0.2);
        assert!(q.angle_between(want) < 1e-6, "{q:?} {want:?}");
        // Explicit ZYX: Rz(a) Ry(b) Rx(c).
        let e = EulerSpec::default().rotation([30.0, 20.0, 10.0]);
        let m = DQuat::from_rotation_z(30f64.to_radians())
            * DQuat::from_rotation_y(20f64.to_radians())
            * DQuat::from_rotation_x(10f64.to_radians());
        assert!(e.angle_between(m) < 1e-12);
    }

    #[test]
    fn gaps_are_interpolated() {
        let t = read(&tiny(&[0, 1]).replace("\n1\t", "\n3\t"));
        assert_eq!(t.n_frames, 4);
        assert_eq!(t.interpolated, vec![false, true, true, false]);
        let y = t.position(1, Segment::Head).y;
        assert!((y - (1.0 + 0.01 / 3.0)).abs() < 1e-6, "{y}");
    }
}
