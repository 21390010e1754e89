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

/// Parses AMC bytes; `file` names the source in errors.
pub fn parse_amc(
    bytes: &[u8],
    file: &str,
    asf: &AsfSkeleton,
    opts: &ReadOptions,
) -> Result<Take, FormatError> {
    check_size(bytes, file, &opts.limits)?;
    let lim = &opts.limits;
    if !(opts.amc_fps.is_finite() && opts.amc_fps > 0.0) {
        return Err(FormatError::Invalid {
            file: file.to_string(),
            pos: super::Pos { line: 1, column: 1 },
            expected: "a positive `ReadOptions::amc_fps`".into(),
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

    let mut rotations: Vec<DQuat> = Vec::new();
    let mut translations: Vec<DVec3> = Vec::new();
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
        let Some(t) = lx.next()? else { break };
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
        skeleton: skeleton.clone(),
        motion: Motion {
            n_frames,
            n_joints,
            rotations,
            translations,
        },
        fps: opts.amc_fps,
        metres_per_unit: Some(asf.metres_per_unit),
        format: SourceFormat::Amc,
    })
}
