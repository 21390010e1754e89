//! BVH (Biovision hierarchy) writer.
//!
//! Writes a [`Take`] in its own units and axes (no conversion): offsets and
//! position channels in file units, rotations as Euler angles in degrees.
//!
//! Channels:
//! - root: `CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation`;
//! - other joints: `CHANNELS 3 Zrotation Xrotation Yrotation`, or 6 channels (as
//!   the root) when the take animates the joint's translation, i.e. its local
//!   translation differs from its rest offset in some frame of the take;
//! - End Sites (`is_end_site` leaves): `End Site` blocks with an `OFFSET` only.
//!
//! Position channels hold the joint's local translation itself (not a delta from
//! `OFFSET`); `OFFSET` holds the rest offset.
//!
//! Rotations: the local rotation R (parent frame <- joint frame) is written as
//! angles (a, b, c) with R = Rz(a)·Rx(b)·Ry(c), the composition a BVH reader
//! applies for `Zrotation Xrotation Yrotation` (see [`quat_to_zxy_degrees`]).
//!
//! Unusual skeletons: several End Sites under one joint are written as several
//! `End Site` blocks (lenient readers accept this; names of End Sites are not
//! stored by BVH). An End Site with children is written as an ordinary `JOINT`.
//! A root that is a childless End Site, an empty skeleton, mismatched motion
//! sizes, a bad frame range, a non-positive frame rate or non-finite values give
//! an [`std::io::ErrorKind::InvalidInput`] / `InvalidData` error; nothing panics.

use std::io::{self, Write};
use std::ops::Range;

use glam::{DMat3, DQuat, DVec3};

use crate::skeleton::Take;

/// Translations closer than this (file units) to the rest offset count as "not animated".
const TRANSLATION_EPS: f64 = 1e-9;

/// Writes the whole take as BVH.
pub fn write_bvh<W: Write>(take: &Take, out: W) -> io::Result<()> {
    write_bvh_frames(take, 0..take.motion.n_frames, out)
}

/// Writes frames `range` (0-based, end exclusive) of the take as BVH, e.g. a search
/// hit exported as a clip. The hierarchy (and which joints get 6 channels) is
/// decided from the whole take so that clips of one take share a hierarchy.
pub fn write_bvh_frames<W: Write>(take: &Take, range: Range<usize>, out: W) -> io::Result<()> {
    let mut out = io::BufWriter::new(out);
    let plan = Plan::new(take, &range)?;
    write_hierarchy(take, &plan, &mut out)?;
    write_motion(take, &plan, &range, &mut out)?;
    out.flush()
}

fn invalid_input(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

fn invalid_data(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, msg)
}

/// Decomposes a rotation into Euler angles (degrees) `[a, b, c]` with
/// `q = Rz(a)·Rx(b)·Ry(c)` (up to quaternion sign), i.e. the values to write for
/// channels `Zrotation Xrotation Yrotation`. `b` is in [-90, 90]; at gimbal lock
/// (|b| = 90) `c` is set to 0.
pub fn quat_to_zxy_degrees(q: DQuat) -> [f64; 3] {
    let q = if q.length_squared() > 0.0 {
        q.normalize()
    } else {
        DQuat::IDENTITY
    };
    let m = DMat3::from_quat(q);
    // Row-major entries r_ij (glam stores columns).
    let (r00, r10, r20) = (m.x_axis.x, m.x_axis.y, m.x_axis.z);
    let (r01, r11, r21) = (m.y_axis.x, m.y_axis.y, m.y_axis.z);
    let r22 = m.z_axis.z;
    // R = Rz Rx Ry: r21 = sin b, r01 = -sa cb, r11 = ca cb, r20 = -cb sc, r22 = cb cc.
    let cb = (r01 * r01 + r11 * r11).sqrt();
    let b = r21.atan2(cb);
    let (a, c) = if cb > 1e-12 {
        ((-r01).atan2(r11), (-r20).atan2(r22))
    } else {
        // cb = 0: with c = 0, r00 = ca and r10 = sa.
        (r10.atan2(r00), 0.0)
    };
    [a.to_degrees(), b.to_degrees(), c.to_degrees()]
}

/// Composes `Rz(a)·Rx(b)·Ry(c)` from degrees (the inverse of [`quat_to_zxy_degrees`]).
pub fn zxy_degrees_to_quat(angles: [f64; 3]) -> DQuat {
    DQuat::from_rotation_z(angles[0].to_radians())
        * DQuat::from_rotation_x(angles[1].to_radians())
        * DQuat::from_rotation_y(angles[2].to_radians())
}

/// How each joint is written, in file (depth-first) order.
struct Plan {
    /// Joint indices in the order their blocks appear (End Sites included).
    order: Vec<usize>,
    /// Children of each joint.
    children: Vec<Vec<usize>>,
    /// Written as an `End Site` block.
    end_block: Vec<bool>,
    /// Has position channels.
    positions: Vec<bool>,
}

impl Plan {
    fn new(take: &Take, range: &Range<usize>) -> io::Result<Plan> {
        let joints = &take.skeleton.joints;
        let n = joints.len();
        let m = &take.motion;
        if n == 0 {
            return Err(invalid_input("BVH: empty skeleton".into()));
        }
        if m.n_joints != n {
            return Err(invalid_data(format!(
                "BVH: motion has {} joints, skeleton {}",
                m.n_joints, n
            )));
        }
        let need = m
            .n_frames
            .checked_mul(n)
            .ok_or_else(|| invalid_data("BVH: motion too large".into()))?;
        if m.rotations.len() != need || m.translations.len() != need {
            return Err(invalid_data(format!(
                "BVH: motion arrays have {} rotations / {} translations, expected {}",
                m.rotations.len(),
                m.translations.len(),
                need
            )));
        }
        if range.start > range.end || range.end > m.n_frames {
            return Err(invalid_input(format!(
                "BVH: frame range {}..{} outside 0..{}",
                range.start, range.end, m.n_frames
            )));
        }
        if !(take.fps.is_finite() && take.fps > 0.0) {
            return Err(invalid_input(format!("BVH: bad frame rate {}", take.fps)));
        }
        let mut children = vec![Vec::new(); n];
        let mut roots = Vec::new();
        for (i, j) in joints.iter().enumerate() {
            match j.parent {
                None => roots.push(i),
                Some(p) if p < i => children[p].push(i),
                Some(p) => {
                    return Err(invalid_data(format!(
                        "BVH: joint {i} ({}) has parent {p}, not an earlier joint",
                        j.name
                    )));
                }
            }
        }
        if roots.len() != 1 || roots[0] != 0 {
            return Err(invalid_data(format!(
                "BVH: expected exactly one root at index 0, found {roots:?}"
            )));
        }
        let end_block: Vec<bool> = (0..n)
            .map(|i| i != 0 && joints[i].is_end_site && children[i].is_empty())
            .collect();
        if joints[0].is_end_site && children[0].is_empty() {
            return Err(invalid_input(
                "BVH: the root is an End Site with no joints under it".into(),
            ));
        }
        let mut positions = vec![false; n];
        positions[0] = true;
        for f in 0..m.n_frames {
            for i in 1..n {
                if !positions[i] && !end_block[i] {
                    let t = m.translations[f * n + i];
                    if (t - joints[i].offset).abs().max_element() > TRANSLATION_EPS {
                        positions[i] = true;
                    }
                }
            }
        }
        // Depth-first order with an explicit stack (no recursion limit).
        let mut order = Vec::with_capacity(n);
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            order.push(i);
            for &c in children[i].iter().rev() {
                stack.push(c);
            }
        }
        Ok(Plan {
            order,
            children,
            end_block,
            positions,
        })
    }
}

/// A joint name usable as one BVH token.
fn token_name(name: &str, i: usize) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_whitespace() || c == '{' || c == '}' {
                '_'
            } else {
                c
            }
        })
        .collect();
    if s.is_empty() { format!("joint{i}") } else { s }
}

/// Formats a number with 6 decimals, avoiding `-0.000000`.
fn num(v: f64) -> String {
    let s = format!("{v:.6}");
    if s.starts_with('-') && s[1..].bytes().all(|b| b == b'0' || b == b'.') {
        s[1..].to_string()
    } else {
        s
    }
}

fn vec3(v: DVec3) -> io::Result<String> {
    if !v.is_finite() {
        return Err(invalid_data(format!("BVH: non-finite value {v}")));
    }
    Ok(format!("{} {} {}", num(v.x), num(v.y), num(v.z)))
}

fn write_hierarchy<W: Write>(take: &Take, plan: &Plan, out: &mut W) -> io::Result<()> {
    let joints = &take.skeleton.joints;
    writeln!(out, "HIERARCHY")?;
    // Walk depth-first, emitting opening lines and closing braces.
    enum Step {
        Open(usize, usize),
        Close(usize),
    }
    let mut stack = vec![Step::Open(0, 0)];
    while let Some(step) = stack.pop() {
        match step {
            Step::Open(i, depth) => {
                let ind = "\t".repeat(depth);
                if plan.end_block[i] {
                    writeln!(out, "{ind}End Site")?;
                } else if i == 0 {
                    writeln!(out, "ROOT {}", token_name(&joints[i].name, i))?;
                } else {
                    writeln!(out, "{ind}JOINT {}", token_name(&joints[i].name, i))?;
                }
                writeln!(out, "{ind}{{")?;
                writeln!(out, "{ind}\tOFFSET {}", vec3(joints[i].offset)?)?;
                if !plan.end_block[i] {
                    if plan.positions[i] {
                        writeln!(
                            out,
                            "{ind}\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
                        )?;
                    } else {
                        writeln!(out, "{ind}\tCHANNELS 3 Zrotation Xrotation Yrotation")?;
                    }
                }
                stack.push(Step::Close(depth));
                for &c in plan.children[i].iter().rev() {
                    stack.push(Step::Open(c, depth + 1));
                }
            }
            Step::Close(depth) => writeln!(out, "{}}}", "\t".repeat(depth))?,
        }
    }
    Ok(())
}

fn write_motion<W: Write>(
    take: &Take,
    plan: &Plan,
    range: &Range<usize>,
    out: &mut W,
) -> io::Result<()> {
    let n = take.skeleton.joints.len();
    let m = &take.motion;
    writeln!(out, "MOTION")?;
    writeln!(out, "Frames: {}", range.len())?;
    writeln!(out, "Frame Time: {:.7}", 1.0 / take.fps)?;
    let mut line = String::new();
    for f in range.clone() {
        line.clear();
        for &i in &plan.order {
            if plan.end_block[i] {
                continue;
            }
            if !line.is_empty() {
                line.push(' ');
            }
            if plan.positions[i] {
                line.push_str(&vec3(m.translations[f * n + i])?);
                line.push(' ');
            }
            let q = m.rotations[f * n + i];
            if !q.is_finite() {
                return Err(invalid_data(format!(
                    "BVH: non-finite rotation at frame {f}, joint {i}"
                )));
            }
            let [a, b, c] = quat_to_zxy_degrees(q);
            line.push_str(&format!("{} {} {}", num(a), num(b), num(c)));
        }
        writeln!(out, "{line}")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::{Joint, Motion, Skeleton, SourceFormat};
    use proptest::prelude::*;

    fn same_rotation(p: DQuat, q: DQuat) -> f64 {
        // 1 - |<p,q>| is ~0 for equal rotations (either sign).
        1.0 - p.dot(q).abs()
    }

    #[test]
    fn euler_matches_listed_order_composition() {
        let (a, b, c) = (0.3_f64, -0.7_f64, 1.9_f64);
        let q = DQuat::from_rotation_z(a) * DQuat::from_rotation_x(b) * DQuat::from_rotation_y(c);
        let e = quat_to_zxy_degrees(q);
        assert!((e[0] - a.to_degrees()).abs() < 1e-9, "{e:?}");
        assert!((e[1] - b.to_degrees()).abs() < 1e-9, "{e:?}");
        assert!((e[2] - c.to_degrees()).abs() < 1e-9, "{e:?}");
    }

    #[test]
    fn euler_round_trip_at_and_near_gimbal_lock() {
        for &b in &[90.0, -90.0, 89.9999999, -89.99999, 89.9, 0.0] {
            for &(a, c) in &[(10.0, 20.0), (-170.0, 45.0), (0.0, 0.0), (179.0, -179.0)] {
                let q = zxy_degrees_to_quat([a, b, c]);
                let back = zxy_degrees_to_quat(quat_to_zxy_degrees(q));
                assert!(same_rotation(q, back) < 1e-12, "a={a} b={b} c={c}");
            }
        }
    }

    proptest! {
        #[test]
        fn euler_round_trip_random(x in -1.0f64..1.0, y in -1.0f64..1.0, z in -1.0f64..1.0, w in -1.0f64..1.0) {
            let q = DQuat::from_xyzw(x, y, z, w);
            prop_assume!(q.length() > 1e-3);
            let q = q.normalize();
            let e = quat_to_zxy_degrees(q);
            let back = DQuat::from_rotation_z(e[0].to_radians())
                * DQuat::from_rotation_x(e[1].to_radians())
                * DQuat::from_rotation_y(e[2].to_radians());
            prop_assert!(same_rotation(q, back) < 1e-12);
        }

        #[test]
        fn euler_round_trip_near_gimbal(a in -180.0f64..180.0, c in -180.0f64..180.0, d in -1e-3f64..1e-3, up in proptest::bool::ANY) {
            let b = if up { 90.0 - d.abs() } else { -90.0 + d.abs() };
            let q = zxy_degrees_to_quat([a, b, c]);
            let back = zxy_degrees_to_quat(quat_to_zxy_degrees(q));
            prop_assert!(same_rotation(q, back) < 1e-12);
        }
    }

    fn joint(name: &str, parent: Option<usize>, offset: DVec3, end: bool) -> Joint {
        Joint {
            name: name.into(),
            parent,
            offset,
            is_end_site: end,
        }
    }

    fn take_of(joints: Vec<Joint>, n_frames: usize) -> Take {
        let n = joints.len();
        let mut translations = Vec::new();
        for _ in 0..n_frames {
            translations.extend(joints.iter().map(|j| j.offset));
        }
        Take {
            skeleton: Skeleton { joints },
            motion: Motion {
                n_frames,
                n_joints: n,
                rotations: vec![DQuat::IDENTITY; n * n_frames],
                translations,
            },
            fps: 30.0,
            metres_per_unit: None,
            format: SourceFormat::Bvh,
            warnings: Vec::new(),
        }
    }

    fn write_str(take: &Take, range: Range<usize>) -> io::Result<String> {
        let mut buf = Vec::new();
        write_bvh_frames(take, range, &mut buf)?;
        Ok(String::from_utf8(buf).unwrap())
    }

    #[test]
    fn small_hierarchy_layout() {
        let mut t = take_of(
            vec![
                joint("Hips", None, DVec3::ZERO, false),
                joint("Spine", Some(0), DVec3::new(0.0, 10.0, 0.0), false),
                joint("Spine_end", Some(1), DVec3::new(0.0, 5.0, 0.0), true),
                joint("Leg", Some(0), DVec3::new(3.0, -1.0, 0.0), false),
                joint("Leg_end", Some(3), DVec3::new(0.0, -40.0, 0.0), true),
            ],
            3,
        );
        // Animate Leg's translation in frame 1 -> 6 channels.
        t.motion.translations[5 + 3] = DVec3::new(3.0, -2.0, 0.0);
        t.motion.rotations[5 + 1] = DQuat::from_rotation_z(0.5);
        let s = write_str(&t, 0..3).unwrap();
        assert!(s.starts_with("HIERARCHY\nROOT Hips\n{\n\tOFFSET 0.000000 0.000000 0.000000\n"));
        assert!(s.contains("\tJOINT Spine\n\t{\n\t\tOFFSET 0.000000 10.000000 0.000000\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0.000000 5.000000 0.000000\n\t\t}\n\t}\n"), "{s}");
        assert!(s.contains(
            "\tJOINT Leg\n\t{\n\t\tOFFSET 3.000000 -1.000000 0.000000\n\t\tCHANNELS 6 Xposition"
        ));
        assert!(s.contains("MOTION\nFrames: 3\nFrame Time: 0.0333333\n"));
        let lines: Vec<&str> = s.lines().collect();
        let frames = &lines[lines.len() - 3..];
        for l in frames {
            assert_eq!(l.split(' ').count(), 6 + 3 + 6);
        }
        assert!(frames[1].starts_with("0.000000 0.000000 0.000000 0.000000 0.000000 0.000000 28.647890 0.000000 0.000000 3.000000 -2.000000 0.000000"), "{}", frames[1]);
        // A clip.
        let clip = write_str(&t, 1..2).unwrap();
        assert!(clip.contains("Frames: 1\n"));
        assert_eq!(clip.lines().last().unwrap(), frames[1]);
        // Empty range is fine.
        assert!(
            write_str(&t, 2..2)
                .unwrap()
                .ends_with("Frames: 0\nFrame Time: 0.0333333\n")
        );
    }

    #[test]
    fn odd_skeletons_do_not_panic() {
        // Several End Sites under one joint: written as several blocks.
        let t = take_of(
            vec![
                joint("Hips", None, DVec3::ZERO, false),
                joint("a_end", Some(0), DVec3::X, true),
                joint("b_end", Some(0), DVec3::Y, true),
            ],
            2,
        );
        let s = write_str(&t, 0..2).unwrap();
        assert_eq!(s.matches("End Site").count(), 2);
        // Root that is an End Site without children: error.
        let t = take_of(vec![joint("Hips_end", None, DVec3::ZERO, true)], 1);
        assert_eq!(
            write_str(&t, 0..1).unwrap_err().kind(),
            io::ErrorKind::InvalidInput
        );
        // End site with children: written as a JOINT.
        let t = take_of(
            vec![
                joint("Hips", None, DVec3::ZERO, false),
                joint("x_end", Some(0), DVec3::X, true),
                joint("y_end", Some(1), DVec3::Y, true),
            ],
            1,
        );
        let s = write_str(&t, 0..1).unwrap();
        assert!(s.contains("JOINT x_end"));
        assert_eq!(s.matches("End Site").count(), 1);
        // Bad range, empty skeleton, bad fps, mismatched arrays, NaN.
        assert!(write_str(&t, 0..2).is_err());
        assert!(write_str(&take_of(vec![], 0), 0..0).is_err());
        let mut bad = t.clone();
        bad.fps = 0.0;
        assert!(write_str(&bad, 0..1).is_err());
        let mut bad = t.clone();
        bad.motion.rotations.pop();
        assert!(write_str(&bad, 0..1).is_err());
        let mut bad = t.clone();
        bad.motion.rotations[0] = DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 1.0);
        assert!(write_str(&bad, 0..1).is_err());
        // Names with spaces become one token.
        let t = take_of(vec![joint("my root", None, DVec3::ZERO, false)], 1);
        assert!(write_str(&t, 0..1).unwrap().contains("ROOT my_root\n"));
    }

    #[test]
    fn no_negative_zero() {
        assert_eq!(num(-0.0000001), "0.000000");
        assert_eq!(num(-0.5), "-0.500000");
        assert_eq!(num(0.0), "0.000000");
    }
}
