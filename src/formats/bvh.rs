//! Biovision hierarchy (BVH) reader.
//!
//! Grammar accepted: `HIERARCHY`, one `ROOT`, nested `JOINT`/`End Site` blocks
//! with `OFFSET x y z` and `CHANNELS n <names>` (any of `Xposition Yposition
//! Zposition Xrotation Yrotation Zrotation`, in any order, on any joint), then
//! `MOTION`, `Frames: N`, `Frame Time: t` and one line of values per frame.
//! LF or CRLF, tabs, repeated spaces and scientific notation are fine; keywords
//! are case-insensitive.
//!
//! Conventions of the resulting [`Take`]:
//! - Rotation channels compose in the order listed, degrees: `Zrotation
//!   Xrotation Yrotation` with values (a, b, c) gives R = Rz(a)·Rx(b)·Ry(c)
//!   (parent frame <- joint frame).
//! - Position channels set the matching component of the joint's local
//!   translation (parent frame, file units), replacing the OFFSET component; the
//!   others stay at the OFFSET. This holds for the root and for other joints.
//! - End Sites become joints named `<parent>_end` with identity rotation and
//!   their OFFSET as translation.
//! - One or two frame rows more than `Frames:` declares: the declared count is
//!   used and [`Take::warnings`] says how many rows were ignored; more rows, or
//!   fewer, are an error (both read the rows present with `lenient`).
//! - `fps = 1 / frame_time`, snapped to the nearest integer when within 1e-4
//!   relative (0.0333333 s gives 30). `metres_per_unit` is `None`.

use std::collections::HashSet;
use std::path::Path;

use glam::{DQuat, DVec3};

use super::limits::{SAMPLE_BYTES, reserve_capped};
use super::text::{Lexer, Token};
use super::{FormatError, Pos, ReadOptions, axis_quat, check_size, read_file_checked};
use crate::skeleton::{Joint, Motion, Skeleton, SourceFormat, Take};

/// Rows past the declared `Frames:` count that are ignored with a warning
/// (an exporter's rest-pose row); more are refused.
const EXTRA_ROWS_TOLERATED: usize = 2;

/// One BVH channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Channel {
    /// Position along axis 0/1/2.
    Pos(usize),
    /// Rotation about axis 0/1/2, degrees.
    Rot(usize),
}

struct JointDef {
    channels: Vec<Channel>,
    has_offset: bool,
}

/// Reads a BVH file. See the module docs for conventions.
pub fn read_bvh(path: &Path, opts: &ReadOptions) -> Result<Take, FormatError> {
    let file = path.display().to_string();
    // The first token must be `HIERARCHY`: checked on the file's head, before
    // the rest of a large file is read.
    let head = |head: &[u8]| {
        let mut lx = Lexer::new(head, &file, opts.limits.max_token_len);
        match lx.next_token()? {
            // A token that ends inside the head is whole.
            Some(t) if !t.is("HIERARCHY") && lx.remaining() > 0 => {
                Err(lx.syntax(t.pos, "`HIERARCHY`", t.quoted()))
            }
            _ => Ok(()),
        }
    };
    let bytes = read_file_checked(path, &opts.limits, &head)?;
    parse_bvh(&bytes, &file, opts)
}

/// Parses BVH bytes; `file` names the source in errors.
pub fn parse_bvh(bytes: &[u8], file: &str, opts: &ReadOptions) -> Result<Take, FormatError> {
    check_size(bytes, file, &opts.limits)?;
    let mut lx = Lexer::new(bytes, file, opts.limits.max_token_len);
    let (skeleton, defs) = parse_hierarchy(&mut lx, opts)?;
    let input = bytes.len() as u64;
    let (motion, fps, warnings) = parse_motion(&mut lx, &skeleton, &defs, opts, input)?;
    Ok(Take {
        skeleton,
        motion,
        fps,
        metres_per_unit: None,
        format: SourceFormat::Bvh,
        warnings,
    })
}

fn channel_from(t: &Token<'_>) -> Option<Channel> {
    const NAMES: [(&str, Channel); 6] = [
        ("Xposition", Channel::Pos(0)),
        ("Yposition", Channel::Pos(1)),
        ("Zposition", Channel::Pos(2)),
        ("Xrotation", Channel::Rot(0)),
        ("Yrotation", Channel::Rot(1)),
        ("Zrotation", Channel::Rot(2)),
    ];
    NAMES.iter().find(|(n, _)| t.is(n)).map(|(_, c)| *c)
}

/// Reads a joint name: the rest of the line (tokens joined by one space),
/// without a trailing `{`. Returns the name and whether `{` was consumed.
fn joint_name(lx: &mut Lexer<'_>, kw: &Token<'_>) -> Result<(String, bool), FormatError> {
    let mut parts: Vec<String> = Vec::new();
    let mut brace = false;
    while let Some(t) = lx.next_in_line()? {
        if t.text == b"{" {
            brace = true;
            break;
        }
        parts.push(t.lossy());
    }
    if parts.is_empty() {
        let found = if brace { "`{`" } else { "end of line" };
        return Err(lx.syntax(
            lx.pos(),
            &format!("a joint name after {}", kw.quoted()),
            found.into(),
        ));
    }
    Ok((parts.join(" "), brace))
}

fn expect_open(lx: &mut Lexer<'_>, brace_seen: bool) -> Result<(), FormatError> {
    if brace_seen {
        return Ok(());
    }
    let t = lx.expect_any("`{`")?;
    if t.text == b"{" {
        Ok(())
    } else {
        Err(lx.syntax(t.pos, "`{`", t.quoted()))
    }
}

fn parse_hierarchy(
    lx: &mut Lexer<'_>,
    opts: &ReadOptions,
) -> Result<(Skeleton, Vec<JointDef>), FormatError> {
    let lim = &opts.limits;
    lx.expect_word("HIERARCHY")?;
    let kw = lx.expect_word("ROOT")?;
    let (name, brace) = joint_name(lx, &kw)?;
    expect_open(lx, brace)?;

    let mut joints = vec![Joint {
        name,
        parent: None,
        offset: DVec3::ZERO,
        is_end_site: false,
    }];
    let mut defs = vec![JointDef {
        channels: Vec::new(),
        has_offset: false,
    }];
    let mut names: HashSet<String> = HashSet::new();
    names.insert(joints[0].name.clone());
    // Stack of open blocks (joint indices).
    let mut stack: Vec<usize> = vec![0];

    while let Some(&cur) = stack.last() {
        let t = lx.expect_any("`OFFSET`, `CHANNELS`, `JOINT`, `End Site` or `}`")?;
        let end_site = joints[cur].is_end_site;
        if t.is("OFFSET") {
            if defs[cur].has_offset {
                return Err(lx.syntax(t.pos, "one `OFFSET` per joint", "a second `OFFSET`".into()));
            }
            let mut v = [0.0; 3];
            for (k, c) in v.iter_mut().enumerate() {
                *c = lx.expect_number(["OFFSET x", "OFFSET y", "OFFSET z"][k])?;
            }
            joints[cur].offset = DVec3::from_array(v);
            defs[cur].has_offset = true;
        } else if t.is("CHANNELS") && !end_site {
            if !defs[cur].channels.is_empty() {
                return Err(lx.syntax(
                    t.pos,
                    "one `CHANNELS` per joint",
                    "a second `CHANNELS`".into(),
                ));
            }
            let nt = lx.expect_any("a channel count")?;
            let n = lx.integer(&nt, "channel count")?;
            if n > lim.max_channels_per_joint as u64 {
                return Err(lx.limit(
                    nt.pos,
                    "max_channels_per_joint",
                    lim.max_channels_per_joint,
                    n,
                ));
            }
            let mut chans = Vec::with_capacity(n as usize);
            for _ in 0..n {
                let ct = lx.expect_any("a channel name (Xposition .. Zrotation)")?;
                match channel_from(&ct) {
                    Some(c) => chans.push(c),
                    None => {
                        return Err(lx.syntax(
                            ct.pos,
                            "a channel name (Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation)",
                            ct.quoted(),
                        ));
                    }
                }
            }
            defs[cur].channels = chans;
        } else if (t.is("JOINT") || t.is("End")) && !end_site {
            if !defs[cur].has_offset {
                return Err(lx.syntax(t.pos, "`OFFSET` before child joints", t.quoted()));
            }
            if joints.len() >= lim.max_joints {
                return Err(lx.limit(t.pos, "max_joints", lim.max_joints, joints.len() as u64 + 1));
            }
            let is_end = t.is("End");
            let name = if is_end {
                let mut brace = false;
                if let Some(s) = lx.next_in_line()? {
                    if s.text == b"{" {
                        brace = true;
                    } else if !s.is("Site") {
                        return Err(lx.syntax(s.pos, "`Site` after `End`", s.quoted()));
                    }
                }
                expect_open(lx, brace)?;
                format!("{}_end", joints[cur].name)
            } else {
                let (name, brace) = joint_name(lx, &t)?;
                expect_open(lx, brace)?;
                if !names.insert(name.clone()) && !opts.lenient {
                    return Err(FormatError::Duplicate {
                        file: lx.file().to_string(),
                        pos: t.pos,
                        kind: "joint",
                        name,
                    });
                }
                name
            };
            joints.push(Joint {
                name,
                parent: Some(cur),
                offset: DVec3::ZERO,
                is_end_site: is_end,
            });
            defs.push(JointDef {
                channels: Vec::new(),
                has_offset: false,
            });
            stack.push(joints.len() - 1);
        } else if t.text == b"}" {
            if !defs[cur].has_offset {
                return Err(lx.syntax(
                    t.pos,
                    &format!("`OFFSET` in joint `{}`", joints[cur].name),
                    "`}`".into(),
                ));
            }
            stack.pop();
        } else {
            let expected = if end_site {
                "`OFFSET` or `}` in an End Site"
            } else {
                "`OFFSET`, `CHANNELS`, `JOINT`, `End Site` or `}`"
            };
            return Err(lx.syntax(t.pos, expected, t.quoted()));
        }
    }
    Ok((Skeleton { joints }, defs))
}

/// Reads `Frames: N` (also `Frames : N`).
fn labelled<'a>(lx: &mut Lexer<'a>, words: &[&str]) -> Result<Token<'a>, FormatError> {
    let label = format!("`{}:`", words.join(" "));
    for (k, w) in words.iter().enumerate() {
        let t = lx.expect_any(&label)?;
        let last = k + 1 == words.len();
        let with_colon = format!("{w}:");
        if last && t.is(&with_colon) {
            return lx.expect_any(&format!("a value after {label}"));
        }
        if !t.is(w) {
            return Err(lx.syntax(t.pos, &label, t.quoted()));
        }
        if last {
            let c = lx.expect_any("`:`")?;
            if c.text == b":" {
                return lx.expect_any(&format!("a value after {label}"));
            }
            // `Frames:12` without a space is accepted too.
            if let Some(rest) = c.text.strip_prefix(b":") {
                return Ok(Token {
                    text: rest,
                    pos: c.pos,
                });
            }
            return Err(lx.syntax(c.pos, "`:`", c.quoted()));
        }
    }
    unreachable!("words is never empty")
}

fn snap_fps(frame_time: f64) -> f64 {
    let f = 1.0 / frame_time;
    let r = f.round();
    if r >= 1.0 && ((f - r) / r).abs() < 1e-4 {
        r
    } else {
        f
    }
}

fn parse_motion(
    lx: &mut Lexer<'_>,
    skel: &Skeleton,
    defs: &[JointDef],
    opts: &ReadOptions,
    input_bytes: u64,
) -> Result<(Motion, f64, Vec<String>), FormatError> {
    let lim = &opts.limits;
    let file = lx.file();
    let t = lx.expect_any("`MOTION`")?;
    if !t.is("MOTION") {
        let expected = if t.is("ROOT") {
            "`MOTION` (only one ROOT is supported)"
        } else {
            "`MOTION` after the hierarchy"
        };
        return Err(lx.syntax(t.pos, expected, t.quoted()));
    }
    let ft = labelled(lx, &["Frames"])?;
    let declared = lx.integer(&ft, "frame count")?;
    if declared > lim.max_frames as u64 {
        return Err(lx.limit(ft.pos, "max_frames", lim.max_frames, declared));
    }
    let n_joints = skel.joints.len();
    let samples = declared.saturating_mul(n_joints as u64);
    if samples > lim.max_samples as u64 {
        return Err(lx.limit(ft.pos, "max_samples", lim.max_samples, samples));
    }
    let frames_memory = |frames: u64| frames.saturating_mul(n_joints as u64) * SAMPLE_BYTES;
    let what = |frames: u64| format!("{frames} frames of {n_joints} joints");
    let budget_samples = (lim.memory_budget(input_bytes) / SAMPLE_BYTES) as usize;
    let declared = declared as usize;
    let tt = labelled(lx, &["Frame", "Time"])?;
    let frame_time = lx.number(&tt, "frame time in seconds")?;
    if !(super::options::FRAME_TIME_S.contains(&frame_time)) {
        return Err(lx.invalid(
            tt.pos,
            "a positive frame time in seconds, at least 0.0001 and at most 10",
            tt.quoted(),
        ));
    }
    let fps = snap_fps(frame_time);
    if !fps.is_finite() {
        return Err(lx.invalid(
            tt.pos,
            "a frame time giving a finite frame rate",
            tt.quoted(),
        ));
    }
    lx.expect_line_end("the frame time")?;

    let n_values: usize = defs.iter().map(|d| d.channels.len()).sum();
    // The frames the rows present would make (the declared count at most,
    // unless lenient) are checked against the memory budget before any is
    // stored, and reserved once: never from the claim alone (a claim beyond
    // the rows present is a cut-short file, said so), never past the budget.
    let rows = lx.count_filled_lines(usize::MAX);
    let present = if opts.lenient {
        rows
    } else {
        rows.min(declared)
    };
    lim.check_memory(
        file,
        ft.pos,
        input_bytes,
        frames_memory(present as u64),
        &what(present as u64),
    )?;
    let cap = present.min(budget_samples / n_joints.max(1));
    let mut rotations: Vec<DQuat> = Vec::with_capacity(cap * n_joints);
    let mut translations: Vec<DVec3> = Vec::with_capacity(cap * n_joints);
    let mut row = vec![0.0f64; n_values];
    let mut n_frames = 0usize;

    let mut warnings = Vec::new();
    loop {
        lx.skip_space();
        if lx.at_eof() {
            break;
        }
        if n_frames == declared && !opts.lenient {
            // More rows than declared: the declared count wins (exporters that
            // write one extra row, e.g. the rest pose, are common), but more
            // than a few is not a frame count off by one: the file is
            // something else past its frames.
            if lx.count_filled_lines(EXTRA_ROWS_TOLERATED + 1) > EXTRA_ROWS_TOLERATED {
                let found = match lx.peek()? {
                    Some(t) => format!("{} and more rows", t.quoted()),
                    None => "more rows".into(),
                };
                return Err(lx.invalid(
                    lx.pos(),
                    &format!(
                        "the end of the file after the {declared} frames declared by `Frames:` (at most {EXTRA_ROWS_TOLERATED} rows more are ignored; --lenient reads every row as a frame)"
                    ),
                    found,
                ));
            }
            let extra = count_rows(lx);
            warnings.push(format!(
                "{file}: {}: {extra} frame row(s) after the {declared} declared by `Frames:` were ignored (--lenient reads them)",
                ft.pos
            ));
            break;
        }
        let line_pos = lx.pos();
        let mut k = 0;
        while k < n_values {
            match lx.next_in_line()? {
                Some(t) => {
                    row[k] = lx.number(&t, "frame value")?;
                    k += 1;
                }
                None => break,
            }
        }
        if k < n_values {
            lx.skip_space();
            if opts.lenient && lx.at_eof() && n_frames >= 1 {
                break; // truncated last line
            }
            return Err(FormatError::ValueCount {
                file: file.to_string(),
                pos: line_pos,
                what: format!("one frame, frame {}", n_frames + 1),
                expected: n_values,
                found: k,
            });
        }
        if let Some(extra) = lx.next_in_line()? {
            let mut found = n_values + 1;
            while lx.next_in_line()?.is_some() {
                found += 1;
            }
            return Err(FormatError::ValueCount {
                file: file.to_string(),
                pos: Pos {
                    line: line_pos.line,
                    column: extra.pos.column,
                },
                what: format!("one frame, frame {}", n_frames + 1),
                expected: n_values,
                found,
            });
        }
        if n_frames >= lim.max_frames {
            return Err(lx.limit(line_pos, "max_frames", lim.max_frames, n_frames as u64 + 1));
        }
        if (n_frames + 1).saturating_mul(n_joints) > lim.max_samples {
            return Err(lx.limit(
                line_pos,
                "max_samples",
                lim.max_samples,
                ((n_frames + 1) * n_joints) as u64,
            ));
        }
        let frames = n_frames as u64 + 1;
        lim.check_memory(
            file,
            line_pos,
            input_bytes,
            frames_memory(frames),
            &what(frames),
        )?;
        reserve_capped(&mut rotations, n_joints, budget_samples);
        reserve_capped(&mut translations, n_joints, budget_samples);
        let mut v = row.iter();
        for (j, d) in skel.joints.iter().zip(defs) {
            let mut q = DQuat::IDENTITY;
            let mut p = j.offset;
            for c in &d.channels {
                let x = *v.next().unwrap_or(&0.0);
                match *c {
                    Channel::Pos(a) => p[a] = x,
                    Channel::Rot(a) => q *= axis_quat(a, x.to_radians()),
                }
            }
            rotations.push(q);
            translations.push(p);
        }
        n_frames += 1;
    }

    if n_frames != declared && !opts.lenient {
        return Err(FormatError::FrameCount {
            file: file.to_string(),
            pos: ft.pos,
            expected: declared,
            found: n_frames,
        });
    }
    Ok((
        Motion {
            n_frames,
            n_joints,
            rotations,
            translations,
        },
        fps,
        warnings,
    ))
}

/// Counts the non-empty lines left (stops quietly at a lexer error).
fn count_rows(lx: &mut Lexer<'_>) -> usize {
    let mut n = 0;
    loop {
        lx.skip_space();
        if lx.at_eof() {
            return n;
        }
        n += 1;
        loop {
            match lx.next_in_line() {
                Ok(Some(_)) => {}
                Ok(None) => break,
                Err(_) => return n,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ONE: &str = "HIERARCHY\nROOT r\n{\n OFFSET 1 2 3\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.0333333\n";

    #[test]
    fn root_and_end_site() {
        let src = format!("{ONE}10 20 30 90 0 0\n");
        let t = parse_bvh(src.as_bytes(), "t.bvh", &ReadOptions::default()).unwrap();
        assert_eq!(t.skeleton.joints.len(), 2);
        assert_eq!(t.skeleton.joints[1].name, "r_end");
        assert!(t.skeleton.joints[1].is_end_site);
        assert_eq!(t.fps, 30.0);
        assert_eq!(t.motion.translations[0], DVec3::new(10.0, 20.0, 30.0));
        assert_eq!(t.motion.translations[1], DVec3::new(0.0, 1.0, 0.0));
        // Rz(90) takes +Y to -X.
        let v = t.motion.rotations[0] * DVec3::Y;
        assert!((v - DVec3::new(-1.0, 0.0, 0.0)).length() < 1e-12);
    }

    fn one_joint(channels: &str, values: &str) -> Take {
        let n = channels.split_whitespace().count();
        let src = format!(
            "HIERARCHY\r\nROOT r\r\n{{\r\n\tOFFSET 0 0 0\r\n\tCHANNELS {n} {channels}\r\n}}\r\nMOTION\r\nFrames:\t1\r\nFrame Time:  0.008333333\r\n{values}\r\n"
        );
        parse_bvh(src.as_bytes(), "t.bvh", &ReadOptions::default()).unwrap()
    }

    fn close(a: DVec3, b: [f64; 3]) -> bool {
        (a - DVec3::from_array(b)).length() < 1e-9
    }

    /// R = R1(a1)·R2(a2)·R3(a3) for channels listed 1, 2, 3; every order with
    /// 90° each, applied to (1, 2, 3). Hand values: e.g. ZXY: Ry takes (1,2,3)
    /// to (3,2,-1), Rx to (3,1,2), Rz to (-1,3,2).
    #[test]
    fn all_six_rotation_orders() {
        let cases = [
            ("XYZ", [3.0, -2.0, 1.0]),
            ("XZY", [-2.0, 1.0, 3.0]),
            ("YXZ", [1.0, -3.0, 2.0]),
            ("YZX", [2.0, 1.0, -3.0]),
            ("ZXY", [-1.0, 3.0, 2.0]),
            ("ZYX", [3.0, 2.0, -1.0]),
        ];
        for (order, want) in cases {
            let ch: Vec<String> = order.chars().map(|c| format!("{c}rotation")).collect();
            let t = one_joint(&ch.join(" "), "90 90 90");
            let got = t.motion.rotations[0] * DVec3::new(1.0, 2.0, 3.0);
            assert!(close(got, want), "{order}: {got} != {want:?}");
            assert_eq!(t.fps, 120.0);
        }
    }

    /// Distinct angles catch a value landing on the wrong axis: Bandai order
    /// Zrotation Xrotation Yrotation with (90, -90, 180): Ry(180) (1,2,3) ->
    /// (-1,2,-3); Rx(-90) (x,y,z) -> (x,z,-y) = (-1,-3,-2); Rz(90) -> (3,-1,-2).
    #[test]
    fn distinct_angles_and_positions() {
        let t = one_joint(
            "Xposition Yposition Zposition Zrotation Xrotation Yrotation",
            "1.5e1  -2 3E0\t90 -90 180",
        );
        let got = t.motion.rotations[0] * DVec3::new(1.0, 2.0, 3.0);
        assert!(close(got, [3.0, -1.0, -2.0]), "{got}");
        assert_eq!(t.motion.translations[0], DVec3::new(15.0, -2.0, 3.0));
    }

    /// Position channels on a non-root joint replace the matching OFFSET
    /// components; missing ones keep the OFFSET.
    #[test]
    fn child_position_channels_override_offset() {
        let src = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Yrotation\nJOINT b\n{\nOFFSET 5 6 7\nCHANNELS 2 Yposition Xrotation\nEnd Site\n{\nOFFSET 0 0 1\n}\n}\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n90 100 0\n0 6 90\n";
        let t = parse_bvh(src.as_bytes(), "c.bvh", &ReadOptions::default()).unwrap();
        assert_eq!(t.motion.n_frames, 2);
        assert_eq!(t.fps, 10.0);
        assert_eq!(t.motion.translations[1], DVec3::new(5.0, 100.0, 7.0));
        assert_eq!(t.motion.translations[3 + 1], DVec3::new(5.0, 6.0, 7.0));
        assert_eq!(t.skeleton.joints[2].name, "b_end");
        // Frame 1: b rotated Rx(90): its End Site offset (0,0,1) -> (0,-1,0).
        let got = t.motion.rotations[3 + 1] * DVec3::Z;
        assert!(close(got, [0.0, -1.0, 0.0]));
    }

    #[test]
    fn fps_snapping() {
        assert_eq!(snap_fps(0.0333333), 30.0);
        assert_eq!(snap_fps(0.008333), 120.0);
        assert!((snap_fps(0.3) - 1.0 / 0.3).abs() < 1e-12);
    }
}
