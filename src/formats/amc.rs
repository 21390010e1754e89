//! Acclaim motion capture (AMC) reader.
//!
//! Header lines start with `:` (`:FULLY-SPECIFIED`, `:DEGREES`, `:RADIANS`;
//! others are ignored); `#` lines are comments and may hold any bytes (HDM05
//! has Latin-1). Then per frame: a line holding the frame number (consecutive,
//! any start) followed by `bone v1 v2 ...` lines, values in the bone's ASF `dof`
//! order (the root's in `:root order`). A bone absent from a frame keeps its
//! previous frame's values (zeros before its first appearance).
//!
//! The [`Take`] uses the skeleton of [`AsfSkeleton::to_skeleton`] and the
//! conventions documented in [`super::asf`]: bone rotation C·M·C⁻¹, root
//! translation = ASF root position + AMC translation (global frame, file
//! units), other joints' translations = their offsets. `metres_per_unit` comes
//! from the ASF, fps from [`ReadOptions::amc_fps`].

use std::collections::HashMap;
use std::path::Path;

use glam::{DQuat, DVec3};

use super::asf::{AsfSkeleton, Dof, JointSource};
use super::limits::{SAMPLE_BYTES, reserve_capped};
use super::{FormatError, ReadOptions, axis_quat, check_size, read_file_limited};
use crate::formats::text::Lexer;
use crate::skeleton::{Motion, SourceFormat, Take};

/// Reads an AMC file driven by `asf`.
pub fn read_amc(path: &Path, asf: &AsfSkeleton, opts: &ReadOptions) -> Result<Take, FormatError> {
    let bytes = read_file_limited(path, &opts.limits)?;
    parse_amc(&bytes, &path.display().to_string(), asf, opts)
}

/// Rotation from dof values applied in listed order (first listed first), radians.
fn dof_rotation(dofs: &[Dof], values: &[f64], scale: f64) -> DQuat {
    let mut q = DQuat::IDENTITY;
    for (d, v) in dofs.iter().zip(values) {
        if d.is_rotation() {
            q = axis_quat(d.axis(), v * scale) * q;
        }
    }
    q
}

/// The lines holding one unsigned integer and nothing else: the frame
/// numbers, so the most frames the bytes can make.
fn count_frame_lines(bytes: &[u8]) -> usize {
    bytes
        .split(|&b| b == b'\n')
        .filter(|l| {
            let t = l.trim_ascii();
            let t = t.strip_prefix(b"+").unwrap_or(t);
            !t.is_empty() && t.iter().all(u8::is_ascii_digit)
        })
        .count()
}

/// Parses AMC bytes; `file` names the source in errors.
pub fn parse_amc(
    bytes: &[u8],
    file: &str,
    asf: &AsfSkeleton,
    opts: &ReadOptions,
) -> Result<Take, FormatError> {
    check_size(bytes, file, &opts.limits)?;
    let lim = &opts.limits;
    if !super::options::FRAME_RATE_HZ.contains(&opts.amc_fps) {
        return Err(FormatError::Invalid {
            file: file.to_string(),
            pos: super::Pos { line: 1, column: 1 },
            expected: "a frame rate `ReadOptions::amc_fps` between 0.1 and 10000 Hz".into(),
            found: opts.amc_fps.to_string(),
        });
    }
    let (skeleton, sources) = asf.layout();
    let n_joints = skeleton.joints.len();
    let mut lx = Lexer::new(bytes, file, lim.max_token_len);

    // Node 0 = root, node k+1 = bone k. Current values per node, flattened.
    let mut dofs_of: Vec<&[Dof]> = Vec::with_capacity(asf.bones.len() + 1);
    dofs_of.push(&asf.root.order);
    dofs_of.extend(asf.bones.iter().map(|b| b.dofs.as_slice()));
    let mut start = Vec::with_capacity(dofs_of.len() + 1);
    let mut acc = 0;
    for d in &dofs_of {
        start.push(acc);
        acc += d.len();
    }
    start.push(acc);
    let mut values = vec![0.0f64; acc];
    let mut names: HashMap<&[u8], usize> = HashMap::with_capacity(dofs_of.len());
    names.insert(b"root", 0);
    for (k, b) in asf.bones.iter().enumerate() {
        names.insert(b.name.as_bytes(), k + 1);
    }
    let c: Vec<(DQuat, DQuat)> = (0..asf.bones.len())
        .map(|k| {
            let q = asf.axis_rotation(k);
            (q, q.inverse())
        })
        .collect();
    let c_root = asf.root_rotation();
    let c_root_inv = c_root.inverse();

    // Header.
    let mut scale = asf.angle_scale();
    loop {
        lx.skip_blank_and_comment_lines(Some(b'#'));
        if lx.peek_byte() != Some(b':') {
            break;
        }
        let t = lx.expect_any("a header keyword")?;
        if t.is(":DEGREES") {
            scale = 1f64.to_radians();
        } else if t.is(":RADIANS") {
            scale = 1.0;
        }
        lx.skip_line();
    }

    let input_bytes = bytes.len() as u64;
    let budget_samples = (lim.memory_budget(input_bytes) / SAMPLE_BYTES) as usize;
    // A frame may be a bare frame number (its bones keep their values), so
    // few bytes can make many frames: the frames the file's frame-number
    // lines would make are checked against the budget before any is stored,
    // and reserved once.
    let frames = count_frame_lines(lx.rest());
    lim.check_memory(
        file,
        lx.pos(),
        input_bytes,
        (frames as u64).saturating_mul(n_joints as u64) * SAMPLE_BYTES,
        &format!("{frames} frames of {n_joints} joints"),
    )?;
    let cap = frames
        .min(lim.max_frames)
        .saturating_mul(n_joints)
        .min(budget_samples);
    let mut rotations: Vec<DQuat> = Vec::with_capacity(cap);
    let mut translations: Vec<DVec3> = Vec::with_capacity(cap);
    let mut n_frames = 0usize;
    let mut last_frame: Option<u64> = None;
    let mut seen = vec![false; dofs_of.len()];

    let emit = |values: &[f64], rotations: &mut Vec<DQuat>, translations: &mut Vec<DVec3>| {
        for (j, src) in skeleton.joints.iter().zip(&sources) {
            match *src {
                JointSource::Root => {
                    let v = &values[start[0]..start[1]];
                    let m = dof_rotation(&asf.root.order, v, scale);
                    let mut p = asf.root.position;
                    for (d, x) in asf.root.order.iter().zip(v) {
                        if !d.is_rotation() {
                            p[d.axis()] += x;
                        }
                    }
                    rotations.push(c_root * m * c_root_inv);
                    translations.push(p);
                }
                JointSource::Bone(k) => {
                    let v = &values[start[k + 1]..start[k + 2]];
                    let m = dof_rotation(&asf.bones[k].dofs, v, scale);
                    rotations.push(c[k].0 * m * c[k].1);
                    translations.push(j.offset);
                }
                JointSource::End => {
                    rotations.push(DQuat::IDENTITY);
                    translations.push(j.offset);
                }
            }
        }
    };

    loop {
        lx.skip_blank_and_comment_lines(Some(b'#'));
        let Some(t) = lx.next_token()? else { break };
        if let Some(num) = super::text::parse_u64(t.text) {
            // A frame number line.
            lx.expect_line_end("a frame number")?;
            if let Some(prev) = last_frame {
                if num != prev + 1 {
                    return Err(lx.invalid(
                        t.pos,
                        &format!("frame number {} (frame numbers increase by one)", prev + 1),
                        t.quoted(),
                    ));
                }
                emit(&values, &mut rotations, &mut translations);
                n_frames += 1;
            }
            if n_frames + 1 > lim.max_frames {
                return Err(lx.limit(t.pos, "max_frames", lim.max_frames, n_frames as u64 + 1));
            }
            if (n_frames + 1).saturating_mul(n_joints) > lim.max_samples {
                return Err(lx.limit(
                    t.pos,
                    "max_samples",
                    lim.max_samples,
                    ((n_frames + 1) * n_joints) as u64,
                ));
            }
            let frames = n_frames as u64 + 1;
            lim.check_memory(
                file,
                t.pos,
                input_bytes,
                frames.saturating_mul(n_joints as u64) * SAMPLE_BYTES,
                &format!("{frames} frames of {n_joints} joints"),
            )?;
            reserve_capped(&mut rotations, n_joints, budget_samples);
            reserve_capped(&mut translations, n_joints, budget_samples);
            last_frame = Some(num);
            seen.iter_mut().for_each(|s| *s = false);
            continue;
        }
        if last_frame.is_none() {
            return Err(lx.syntax(t.pos, "a frame number (or a `:` header line)", t.quoted()));
        }
        let Some(&node) = names.get(t.text) else {
            return Err(FormatError::Unknown {
                file: file.to_string(),
                pos: t.pos,
                kind: "bone",
                name: t.lossy(),
                expected: "a bone of the ASF skeleton or a frame number".into(),
            });
        };
        if seen[node] && !opts.lenient {
            return Err(FormatError::Duplicate {
                file: file.to_string(),
                pos: t.pos,
                kind: "bone in one frame",
                name: t.lossy(),
            });
        }
        seen[node] = true;
        let want = start[node + 1] - start[node];
        let mut k = 0;
        while let Some(v) = lx.next_in_line()? {
            if k >= want {
                let mut found = k + 1;
                while lx.next_in_line()?.is_some() {
                    found += 1;
                }
                return Err(FormatError::ValueCount {
                    file: file.to_string(),
                    pos: v.pos,
                    what: format!("bone `{}`", t.lossy()),
                    expected: want,
                    found,
                });
            }
            values[start[node] + k] = lx.number(&v, "dof value")?;
            k += 1;
        }
        if k < want {
            return Err(FormatError::ValueCount {
                file: file.to_string(),
                pos: t.pos,
                what: format!("bone `{}`", t.lossy()),
                expected: want,
                found: k,
            });
        }
        lx.skip_line();
    }
    if last_frame.is_some() {
        emit(&values, &mut rotations, &mut translations);
        n_frames += 1;
    }
    Ok(Take {
        skeleton,
        motion: Motion {
            n_frames,
            n_joints,
            rotations,
            translations,
        },
        fps: opts.amc_fps,
        metres_per_unit: Some(asf.metres_per_unit),
        format: SourceFormat::Amc,
        warnings: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::parse_asf;

    fn asf_with(axis: &str, dof: &str) -> String {
        format!(
            "# test\n:version 1.10\n:name T\n:units\n  mass 1.0\n  length 0.5\n  angle deg\n:documentation\n  any text: here\n:root\n   order TX TY TZ RX RY RZ\n   axis XYZ\n   position 1 2 3\n   orientation 0 0 0\n:bonedata\n  begin\n     id 1\n     name b\n     direction 1 0 0\n     length 2\n     axis {axis}\n     dof {dof}\n     limits (-180.0 180.0)\n            (-inf inf)\n  end\n  begin\n     id 2\n     name c\n     direction 0 1 0\n     length 3\n     axis 0 0 0 XYZ\n  end\n:hierarchy\n  begin\n    root b\n    b c\n  end\n"
        )
    }

    fn close(a: DVec3, b: [f64; 3]) -> bool {
        (a - DVec3::from_array(b)).length() < 1e-9
    }

    fn opts() -> ReadOptions {
        ReadOptions::default()
    }

    #[test]
    fn asf_fields_and_skeleton() {
        let asf = parse_asf(asf_with("0 0 90 XYZ", "rx rz").as_bytes(), "t.asf", &opts()).unwrap();
        assert_eq!(asf.bones.len(), 2);
        assert!((asf.metres_per_unit - 0.0508).abs() < 1e-15);
        assert_eq!(asf.bones[0].limits[1], (f64::NEG_INFINITY, f64::INFINITY));
        assert_eq!(asf.bones[1].parent, Some(0));
        let s = asf.to_skeleton();
        let names: Vec<&str> = s.joints.iter().map(|j| j.name.as_str()).collect();
        assert_eq!(names, ["root", "b", "c", "c_end"]);
        assert_eq!(s.joints[0].offset, DVec3::new(1.0, 2.0, 3.0));
        assert_eq!(s.joints[1].offset, DVec3::ZERO);
        assert_eq!(s.joints[2].offset, DVec3::new(2.0, 0.0, 0.0));
        assert_eq!(s.joints[3].offset, DVec3::new(0.0, 3.0, 0.0));
        assert!(s.joints[3].is_end_site);
    }

    /// axis angles (90, 90, 90) about X, Y, Z applied in the given order, to
    /// (1, 2, 3). XYZ: C = Rz·Ry·Rx: Rx (1,2,3) -> (1,-3,2), Ry -> (2,-3,-1), Rz -> (3,2,-1).
    #[test]
    fn asf_axis_all_six_orders() {
        let cases = [
            ("XYZ", [3.0, 2.0, -1.0]),
            ("XZY", [2.0, 1.0, -3.0]),
            ("YXZ", [-1.0, 3.0, 2.0]),
            ("YZX", [-2.0, 1.0, 3.0]),
            ("ZXY", [1.0, -3.0, 2.0]),
            ("ZYX", [3.0, -2.0, 1.0]),
        ];
        for (order, want) in cases {
            let src = asf_with(&format!("90 90 90 {order}"), "rx rz");
            let asf = parse_asf(src.as_bytes(), "t.asf", &opts()).unwrap();
            let got = asf.axis_rotation(0) * DVec3::new(1.0, 2.0, 3.0);
            assert!(close(got, want), "{order}: {got}");
        }
    }

    /// Bone b: axis Rz(90), dof rx = 90. Local rotation C·Rx(90)·C⁻¹ is a 90°
    /// turn about C·X = +Y, so the bone vector (2,0,0) goes to (0,0,-2): the
    /// joint `c` (at b's end) lands at root + (0,0,-2).
    #[test]
    fn amc_bone_rotation_c_m_cinv() {
        let asf = parse_asf(asf_with("0 0 90 XYZ", "rx rz").as_bytes(), "t.asf", &opts()).unwrap();
        let amc = b"#!OML:ASF \xfcber\r\n:FULLY-SPECIFIED\r\n:DEGREES\r\n1\r\nroot 10 20 30 0 0 0\r\nb 90 0\r\n";
        let t = parse_amc(amc, "t.amc", &asf, &opts()).unwrap();
        assert_eq!(t.motion.n_frames, 1);
        assert_eq!(t.fps, 120.0);
        assert_eq!(t.metres_per_unit, Some(0.0254 / 0.5));
        assert_eq!(t.motion.translations[0], DVec3::new(11.0, 22.0, 33.0));
        let r_b = t.motion.rotations[1];
        assert!(close(r_b * DVec3::new(2.0, 0.0, 0.0), [0.0, 0.0, -2.0]));
        assert!(close(r_b * DVec3::Y, [0.0, 1.0, 0.0]));
    }

    /// dof order `rz rx` applies rz first: M = Rx(b)·Rz(a). With rz = 90, rx = 90:
    /// Rz (1,2,3) -> (-2,1,3), Rx -> (-2,-3,1). The root RX RY RZ = (90, 90, 0):
    /// Rz·Ry·Rx: Rx (1,2,3) -> (1,-3,2), Ry -> (2,-3,-1).
    #[test]
    fn amc_dof_order_and_root() {
        let asf = parse_asf(asf_with("0 0 0 XYZ", "rz rx").as_bytes(), "t.asf", &opts()).unwrap();
        let amc = ":DEGREES\n1\nroot 0 0 0 90 90 0\nb 90 90\n";
        let t = parse_amc(amc.as_bytes(), "t.amc", &asf, &opts()).unwrap();
        let v = DVec3::new(1.0, 2.0, 3.0);
        assert!(close(t.motion.rotations[1] * v, [-2.0, -3.0, 1.0]));
        assert!(close(t.motion.rotations[0] * v, [2.0, -3.0, -1.0]));
    }

    /// Absent bones keep their previous values (zeros at first); `:RADIANS`
    /// overrides the ASF degrees.
    #[test]
    fn amc_absent_bones_and_radians() {
        let asf = parse_asf(asf_with("0 0 0 XYZ", "rx rz").as_bytes(), "t.asf", &opts()).unwrap();
        let half_pi = std::f64::consts::FRAC_PI_2;
        let amc = format!(":RADIANS\n7\nroot 0 0 0 0 0 0\n8\nb {half_pi} 0\nroot 1 0 0 0 0 0\n9\n");
        let t = parse_amc(amc.as_bytes(), "t.amc", &asf, &opts()).unwrap();
        assert_eq!(t.motion.n_frames, 3);
        let n = t.motion.n_joints;
        assert_eq!(t.motion.rotations[1], DQuat::IDENTITY);
        assert!(close(t.motion.rotations[n + 1] * DVec3::Y, [0.0, 0.0, 1.0]));
        assert!(close(
            t.motion.rotations[2 * n + 1] * DVec3::Y,
            [0.0, 0.0, 1.0]
        ));
        assert_eq!(t.motion.translations[2 * n], DVec3::new(2.0, 2.0, 3.0));
    }
}
