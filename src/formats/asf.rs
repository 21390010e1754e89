//! Acclaim skeleton file (ASF) reader.
//!
//! Sections read: `:version`, `:name`, `:units` (`mass`, `length`, `angle deg|rad`),
//! `:documentation` (skipped, any bytes), `:root` (`order`, `axis`, `position`,
//! `orientation`), `:bonedata` (`begin` / `id name direction length axis dof
//! limits bodymass cofmass` / `end`, limits may span lines) and `:hierarchy`.
//! Unknown sections are skipped. Lines starting with `#` are comments.
//!
//! # Conventions (CMU / Acclaim)
//! - Bone `direction`s and `axis` angles are given in the global rest frame
//!   (y-up), lengths in file units; metres per unit = 0.0254 / `length` (one unit
//!   is 1/L inch).
//! - `axis ax ay az ORDER`: the three values are the angles about X, Y and Z
//!   (file angle unit); ORDER is the order in which the rotations are applied to
//!   a point, first letter first. `XYZ` gives C = Rz(az)·Ry(ay)·Rx(ax). This is
//!   the CMU viewer's convention (`glRotatef(z) glRotatef(y) glRotatef(x)`, and
//!   `euler2mat(..., 'sxyz')` in the common Python `amc_parser`), checked on the
//!   HDM05 and Bandai data by foot-skate tests (`tests/formats_real_data.rs`).
//! - A bone's motion rotation M (from AMC values in `dof` order) is composed the
//!   same way: dofs applied in listed order, `rx ry rz` gives M = Rz·Ry·Rx.
//! - The bone's local rotation is R = C·M·C⁻¹ (parent frame <- bone frame, where
//!   all frames share the global rest axes at rest), so G_b = G_parent·R_b and a
//!   bone's end is at start + G_b·(direction·length).
//! - The root's rotation is C_root·M_root·C_root⁻¹ with C_root from
//!   `orientation` in `axis` order, M_root from the AMC rotation values in
//!   `order`; its translation is `position` + the AMC translation values.

use std::collections::HashMap;
use std::path::Path;

use glam::{DQuat, DVec3};

use super::text::{Lexer, Token};
use super::{FormatError, Pos, ReadOptions, axis_quat, check_size, read_file_limited};
use crate::skeleton::{Joint, Skeleton};

/// A degree of freedom of a bone or of the root.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dof {
    /// Translation along X (root only), file length units.
    Tx,
    /// Translation along Y (root only).
    Ty,
    /// Translation along Z (root only).
    Tz,
    /// Rotation about X, AMC angle unit.
    Rx,
    /// Rotation about Y.
    Ry,
    /// Rotation about Z.
    Rz,
}

impl Dof {
    fn from_token(t: &Token<'_>) -> Option<Dof> {
        const ALL: [(&str, Dof); 6] = [
            ("tx", Dof::Tx),
            ("ty", Dof::Ty),
            ("tz", Dof::Tz),
            ("rx", Dof::Rx),
            ("ry", Dof::Ry),
            ("rz", Dof::Rz),
        ];
        ALL.iter().find(|(n, _)| t.is(n)).map(|(_, d)| *d)
    }

    /// The axis (0 = X, 1 = Y, 2 = Z).
    pub fn axis(self) -> usize {
        match self {
            Dof::Tx | Dof::Rx => 0,
            Dof::Ty | Dof::Ry => 1,
            Dof::Tz | Dof::Rz => 2,
        }
    }

    /// True for a rotation dof.
    pub fn is_rotation(self) -> bool {
        matches!(self, Dof::Rx | Dof::Ry | Dof::Rz)
    }
}

/// The `:root` section.
#[derive(Debug, Clone, PartialEq)]
pub struct AsfRoot {
    /// Order of the root's values in each AMC line (e.g. TX TY TZ RX RY RZ); the
    /// rotations are applied in this order.
    pub order: Vec<Dof>,
    /// Order in which the `orientation` rotations are applied (axes 0/1/2).
    pub axis_order: [usize; 3],
    /// Rest position, global frame, file units.
    pub position: DVec3,
    /// Rest orientation angles about X, Y, Z (file angle unit).
    pub orientation: DVec3,
}

/// One bone of `:bonedata`.
#[derive(Debug, Clone, PartialEq)]
pub struct AsfBone {
    /// The `id` (if given).
    pub id: Option<u64>,
    /// The bone name.
    pub name: String,
    /// Direction from the bone's start to its end, global rest frame (unit length as written).
    pub direction: DVec3,
    /// Length, file units.
    pub length: f64,
    /// `axis` angles about X, Y, Z (file angle unit).
    pub axis: DVec3,
    /// Order in which the `axis` rotations are applied (axes 0/1/2, first applied first).
    pub axis_order: [usize; 3],
    /// Degrees of freedom, in AMC value order (rotations only).
    pub dofs: Vec<Dof>,
    /// Joint limits, one (min, max) pair per dof (may be infinite); empty if not given.
    pub limits: Vec<(f64, f64)>,
    /// Parent bone index; `None` when the parent is the root.
    pub parent: Option<usize>,
}

impl AsfBone {
    /// The bone vector `direction * length`, global rest frame, file units.
    pub fn vector(&self) -> DVec3 {
        self.direction * self.length
    }
}

/// A parsed ASF skeleton.
#[derive(Debug, Clone, PartialEq)]
pub struct AsfSkeleton {
    /// The `:name` (empty if absent).
    pub name: String,
    /// The bones, in file order.
    pub bones: Vec<AsfBone>,
    /// The root section.
    pub root: AsfRoot,
    /// The `:units length` value L (1 unit = 1/L inch). Default 1.
    pub length_unit: f64,
    /// Metres per file length unit: 0.0254 / L.
    pub metres_per_unit: f64,
    /// The `:units mass` value (default 1).
    pub mass: f64,
    /// True if `:units angle deg` (the default), false for `rad`.
    pub angle_in_degrees: bool,
}

/// Rotation from angles about X, Y, Z (radians) applied in `order`, first first:
/// order [0, 1, 2] gives Rz·Ry·Rx.
pub fn euler_applied_in_order(angles: DVec3, order: [usize; 3]) -> DQuat {
    let mut q = DQuat::IDENTITY;
    for a in order {
        q = axis_quat(a, angles[a]) * q;
    }
    q
}

/// Where an ASF-derived skeleton's joint comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum JointSource {
    Root,
    Bone(usize),
    End,
}

impl AsfSkeleton {
    /// Radians per file angle unit.
    pub fn angle_scale(&self) -> f64 {
        if self.angle_in_degrees {
            1f64.to_radians()
        } else {
            1.0
        }
    }

    /// Index of the bone called `name`.
    pub fn bone(&self, name: &str) -> Option<usize> {
        self.bones.iter().position(|b| b.name == name)
    }

    /// The bone's C: rotation from its `axis` angles in its axis order.
    pub fn axis_rotation(&self, bone: usize) -> DQuat {
        let b = &self.bones[bone];
        euler_applied_in_order(b.axis * self.angle_scale(), b.axis_order)
    }

    /// The root's C: rotation from `orientation` in the root `axis` order.
    pub fn root_rotation(&self) -> DQuat {
        euler_applied_in_order(
            self.root.orientation * self.angle_scale(),
            self.root.axis_order,
        )
    }

    /// The BVH-style hierarchy: joint 0 `root` at the root position; one joint
    /// per bone at the bone's start (offset = the parent bone's vector, zero
    /// for children of the root); each leaf bone gets an End Site `<bone>_end`
    /// at its tip (offset = its own vector). Offsets are in file units, in the
    /// global rest frame (which is every joint's frame at rest).
    pub fn to_skeleton(&self) -> Skeleton {
        self.layout().0
    }

    /// The skeleton plus where each joint comes from. Bones not reachable from
    /// the root (impossible for parsed files) are left out.
    pub(crate) fn layout(&self) -> (Skeleton, Vec<JointSource>) {
        let n = self.bones.len();
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n + 1]; // node 0 = root
        for (k, b) in self.bones.iter().enumerate() {
            match b.parent {
                None => children[0].push(k + 1),
                Some(p) if p < n && p != k => children[p + 1].push(k + 1),
                Some(_) => {}
            }
        }
        let mut joints = vec![Joint {
            name: "root".to_string(),
            parent: None,
            offset: self.root.position,
            is_end_site: false,
        }];
        let mut sources = vec![JointSource::Root];
        let mut visited = vec![false; n + 1];
        visited[0] = true;
        // Depth-first preorder, children in file order: (bone node, parent joint, parent node).
        let mut stack: Vec<(usize, usize, usize)> =
            children[0].iter().rev().map(|&c| (c, 0, 0)).collect();
        while let Some((c, parent_joint, parent_node)) = stack.pop() {
            if visited[c] {
                continue;
            }
            visited[c] = true;
            let bone = &self.bones[c - 1];
            let offset = if parent_node == 0 {
                DVec3::ZERO
            } else {
                self.bones[parent_node - 1].vector()
            };
            joints.push(Joint {
                name: bone.name.clone(),
                parent: Some(parent_joint),
                offset,
                is_end_site: false,
            });
            sources.push(JointSource::Bone(c - 1));
            let j = joints.len() - 1;
            if children[c].is_empty() {
                joints.push(Joint {
                    name: format!("{}_end", bone.name),
                    parent: Some(j),
                    offset: bone.vector(),
                    is_end_site: true,
                });
                sources.push(JointSource::End);
            }
            stack.extend(children[c].iter().rev().map(|&k| (k, j, c)));
        }
        (Skeleton { joints }, sources)
    }
}

/// Reads an ASF file.
pub fn read_asf(path: &Path, opts: &ReadOptions) -> Result<AsfSkeleton, FormatError> {
    let bytes = read_file_limited(path, &opts.limits)?;
    parse_asf(&bytes, &path.display().to_string(), opts)
}

fn axis_order(lx: &Lexer<'_>, t: &Token<'_>) -> Result<[usize; 3], FormatError> {
    let s = t.text.to_ascii_uppercase();
    let mut out = [0usize; 3];
    let ok = s.len() == 3
        && s.iter().enumerate().all(|(k, &c)| {
            let a = match c {
                b'X' => 0,
                b'Y' => 1,
                b'Z' => 2,
                _ => return false,
            };
            out[k] = a;
            true
        })
        && out[0] != out[1]
        && out[1] != out[2]
        && out[0] != out[2];
    if ok {
        Ok(out)
    } else {
        Err(lx.syntax(
            t.pos,
            "an axis order (XYZ, XZY, YXZ, YZX, ZXY or ZYX)",
            t.quoted(),
        ))
    }
}

fn vec3(lx: &mut Lexer<'_>, what: &str) -> Result<DVec3, FormatError> {
    let x = lx.expect_number_in_line(&format!("{what} x"))?;
    let y = lx.expect_number_in_line(&format!("{what} y"))?;
    let z = lx.expect_number_in_line(&format!("{what} z"))?;
    Ok(DVec3::new(x, y, z))
}

/// True if the next line (after blanks and comments) starts a section.
fn at_section(lx: &mut Lexer<'_>) -> bool {
    lx.skip_blank_and_comment_lines(Some(b'#'));
    lx.at_eof() || lx.peek_byte() == Some(b':')
}

/// Parses ASF bytes; `file` names the source in errors.
pub fn parse_asf(bytes: &[u8], file: &str, opts: &ReadOptions) -> Result<AsfSkeleton, FormatError> {
    check_size(bytes, file, &opts.limits)?;
    let mut lx = Lexer::new(bytes, file, opts.limits.max_token_len);
    let mut skel = AsfSkeleton {
        name: String::new(),
        bones: Vec::new(),
        root: AsfRoot {
            order: vec![Dof::Tx, Dof::Ty, Dof::Tz, Dof::Rx, Dof::Ry, Dof::Rz],
            axis_order: [0, 1, 2],
            position: DVec3::ZERO,
            orientation: DVec3::ZERO,
        },
        length_unit: 1.0,
        metres_per_unit: 0.0254,
        mass: 1.0,
        angle_in_degrees: true,
    };
    let mut seen_root = false;
    let mut seen_bonedata = false;
    let mut seen_hierarchy = false;
    let mut names: HashMap<Vec<u8>, usize> = HashMap::new();

    loop {
        lx.skip_blank_and_comment_lines(Some(b'#'));
        let Some(t) = lx.next_token()? else { break };
        if t.text.first() != Some(&b':') {
            return Err(lx.syntax(
                t.pos,
                "a section keyword such as `:units` or `:bonedata`",
                t.quoted(),
            ));
        }
        if t.is(":name") {
            let mut parts = Vec::new();
            while let Some(p) = lx.next_in_line()? {
                parts.push(p.lossy());
            }
            skel.name = parts.join(" ");
        } else if t.is(":units") {
            lx.expect_line_end("`:units`")?;
            while !at_section(&mut lx) {
                let k = lx.expect_in_line("a unit name")?;
                if k.is("length") {
                    let vt = lx.expect_in_line("a number (length unit)")?;
                    let v = lx.number(&vt, "length unit")?;
                    if v <= 0.0 {
                        return Err(lx.invalid(vt.pos, "a positive `length` unit", vt.quoted()));
                    }
                    skel.length_unit = v;
                    skel.metres_per_unit = 0.0254 / v;
                } else if k.is("mass") {
                    skel.mass = lx.expect_number_in_line("mass unit")?;
                } else if k.is("angle") {
                    let a = lx.expect_in_line("`deg` or `rad`")?;
                    skel.angle_in_degrees = if a.is("deg") || a.is("degrees") {
                        true
                    } else if a.is("rad") || a.is("radians") {
                        false
                    } else {
                        return Err(lx.syntax(a.pos, "`deg` or `rad` after `angle`", a.quoted()));
                    };
                }
                lx.skip_line(); // unknown unit kinds are ignored
            }
        } else if t.is(":root") {
            seen_root = true;
            lx.expect_line_end("`:root`")?;
            while !at_section(&mut lx) {
                let k = lx.expect_in_line("a root field")?;
                if k.is("order") {
                    let mut order = Vec::new();
                    while let Some(d) = lx.next_in_line()? {
                        match Dof::from_token(&d) {
                            Some(dof) if !order.contains(&dof) => order.push(dof),
                            _ => {
                                return Err(lx.syntax(
                                    d.pos,
                                    "a distinct root dof (TX, TY, TZ, RX, RY, RZ)",
                                    d.quoted(),
                                ));
                            }
                        }
                    }
                    skel.root.order = order;
                } else if k.is("axis") {
                    let a = lx.expect_in_line("an axis order such as `XYZ`")?;
                    skel.root.axis_order = axis_order(&lx, &a)?;
                } else if k.is("position") {
                    skel.root.position = vec3(&mut lx, "root position")?;
                } else if k.is("orientation") {
                    skel.root.orientation = vec3(&mut lx, "root orientation")?;
                } else {
                    return Err(lx.syntax(
                        k.pos,
                        "a root field (`order`, `axis`, `position`, `orientation`)",
                        k.quoted(),
                    ));
                }
                lx.expect_line_end(&format!("root `{}`", k.lossy()))?;
            }
        } else if t.is(":bonedata") {
            seen_bonedata = true;
            lx.expect_line_end("`:bonedata`")?;
            while !at_section(&mut lx) {
                let b = lx.expect_word("begin")?;
                lx.expect_line_end("`begin`")?;
                if skel.bones.len() + 1 >= opts.limits.max_joints {
                    return Err(lx.limit(
                        b.pos,
                        "max_joints",
                        opts.limits.max_joints,
                        skel.bones.len() as u64 + 2,
                    ));
                }
                let bone = parse_bone(&mut lx, b.pos)?;
                let key = bone.name.as_bytes().to_vec();
                if bone.name == "root" || names.contains_key(&key) {
                    return Err(FormatError::Duplicate {
                        file: file.to_string(),
                        pos: b.pos,
                        kind: "bone",
                        name: bone.name,
                    });
                }
                names.insert(key, skel.bones.len());
                skel.bones.push(bone);
            }
        } else if t.is(":hierarchy") {
            seen_hierarchy = true;
            lx.expect_line_end("`:hierarchy`")?;
            parse_hierarchy(&mut lx, &mut skel, &names)?;
        } else {
            // :version, :documentation and unknown sections: skip to the next section.
            lx.skip_line();
            while !at_section(&mut lx) {
                lx.skip_line();
            }
        }
    }
    let end = lx.pos();
    let missing = |what: &str| FormatError::Missing {
        file: file.to_string(),
        pos: end,
        expected: what.to_string(),
    };
    if !seen_root {
        return Err(missing("a `:root` section"));
    }
    if !seen_bonedata {
        return Err(missing("a `:bonedata` section"));
    }
    if !seen_hierarchy && !skel.bones.is_empty() {
        return Err(missing("a `:hierarchy` section"));
    }
    Ok(skel)
}

fn parse_bone(lx: &mut Lexer<'_>, begin: Pos) -> Result<AsfBone, FormatError> {
    let mut id = None;
    let mut name: Option<String> = None;
    let mut direction: Option<DVec3> = None;
    let mut length: Option<f64> = None;
    let mut axis = DVec3::ZERO;
    let mut axis_ord = [0, 1, 2];
    let mut dofs: Vec<Dof> = Vec::new();
    let mut limits: Vec<(f64, f64)> = Vec::new();
    let mut limits_pos = begin;
    loop {
        lx.skip_blank_and_comment_lines(Some(b'#'));
        let k = lx.expect_any("a bone field or `end`")?;
        if k.is("end") {
            lx.expect_line_end("`end`")?;
            break;
        }
        if k.is("id") {
            let t = lx.expect_in_line("a bone id")?;
            id = Some(lx.integer(&t, "bone id")?);
        } else if k.is("name") {
            let t = lx.expect_in_line("a bone name")?;
            name = Some(t.lossy());
        } else if k.is("direction") {
            direction = Some(vec3(lx, "direction")?);
        } else if k.is("length") {
            let t = lx.expect_in_line("a number (bone length)")?;
            let v = lx.number(&t, "bone length")?;
            if v < 0.0 {
                return Err(lx.invalid(t.pos, "a non-negative bone length", t.quoted()));
            }
            length = Some(v);
        } else if k.is("axis") {
            axis = vec3(lx, "axis")?;
            let t = lx.expect_in_line("an axis order such as `XYZ`")?;
            axis_ord = axis_order(lx, &t)?;
        } else if k.is("dof") {
            while let Some(d) = lx.next_in_line()? {
                match Dof::from_token(&d) {
                    Some(dof) if dof.is_rotation() && !dofs.contains(&dof) => dofs.push(dof),
                    _ => {
                        return Err(lx.syntax(
                            d.pos,
                            "a distinct bone rotation dof (rx, ry, rz; translation and length dofs are unsupported)",
                            d.quoted(),
                        ));
                    }
                }
            }
        } else if k.is("limits") {
            limits_pos = k.pos;
            let mut nums: Vec<f64> = Vec::new();
            loop {
                while let Some(t) = lx.next_in_line()? {
                    let mut s = t.text;
                    while let Some(r) = s.strip_prefix(b"(") {
                        s = r;
                    }
                    while let Some(r) = s.strip_suffix(b")") {
                        s = r;
                    }
                    if s.is_empty() {
                        continue;
                    }
                    match super::text::parse_f64(s) {
                        Some(v) if !v.is_nan() => nums.push(v),
                        _ => return Err(lx.syntax(t.pos, "a limit `(min max)`", t.quoted())),
                    }
                    if nums.len() > 2 * 6 {
                        return Err(lx.syntax(t.pos, "at most 6 limit pairs", t.quoted()));
                    }
                }
                lx.skip_line();
                lx.skip_blank_and_comment_lines(Some(b'#'));
                if lx.peek_byte() != Some(b'(') {
                    break;
                }
            }
            if !nums.len().is_multiple_of(2) {
                return Err(lx.syntax(
                    limits_pos,
                    "limits as `(min max)` pairs",
                    format!("{} numbers", nums.len()),
                ));
            }
            limits = nums.chunks(2).map(|c| (c[0], c[1])).collect();
            continue; // the line end was consumed
        } else if k.is("bodymass") || k.is("cofmass") {
            lx.skip_line();
            continue;
        } else {
            return Err(lx.syntax(
                k.pos,
                "a bone field (`id`, `name`, `direction`, `length`, `axis`, `dof`, `limits`) or `end`",
                k.quoted(),
            ));
        }
        lx.expect_line_end(&format!("bone `{}`", k.lossy()))?;
    }
    let file = lx.file().to_string();
    let missing = |what: &str| FormatError::Missing {
        file: file.clone(),
        pos: begin,
        expected: format!("`{what}` in the bone starting here"),
    };
    let name = name.ok_or_else(|| missing("name"))?;
    let direction = direction.ok_or_else(|| missing("direction"))?;
    let length = length.ok_or_else(|| missing("length"))?;
    if !limits.is_empty() && limits.len() != dofs.len() {
        return Err(FormatError::ValueCount {
            file,
            pos: limits_pos,
            what: format!("limit pairs of bone `{name}`, one per dof"),
            expected: dofs.len(),
            found: limits.len(),
        });
    }
    Ok(AsfBone {
        id,
        name,
        direction,
        length,
        axis,
        axis_order: axis_ord,
        dofs,
        limits,
        parent: None,
    })
}

fn parse_hierarchy(
    lx: &mut Lexer<'_>,
    skel: &mut AsfSkeleton,
    names: &HashMap<Vec<u8>, usize>,
) -> Result<(), FormatError> {
    lx.skip_blank_and_comment_lines(Some(b'#'));
    lx.expect_word("begin")?;
    lx.expect_line_end("`begin`")?;
    let n = skel.bones.len();
    let mut assigned = vec![false; n];
    let expected = "a bone name or `root`";
    let file = lx.file();
    let lookup = |t: &Token<'_>| -> Result<Option<usize>, FormatError> {
        if t.text == b"root" {
            return Ok(None);
        }
        names
            .get(t.text)
            .copied()
            .map(Some)
            .ok_or_else(|| FormatError::Unknown {
                file: file.to_string(),
                pos: t.pos,
                kind: "bone",
                name: t.lossy(),
                expected: expected.to_string(),
            })
    };
    loop {
        lx.skip_blank_and_comment_lines(Some(b'#'));
        let p = lx.expect_any("a hierarchy line or `end`")?;
        if p.is("end") {
            lx.expect_line_end("`end`")?;
            break;
        }
        let parent = lookup(&p)?;
        while let Some(c) = lx.next_in_line()? {
            let Some(ci) = lookup(&c)? else {
                return Err(lx.syntax(
                    c.pos,
                    "a bone name (the root cannot be a child)",
                    c.quoted(),
                ));
            };
            if assigned[ci] || Some(ci) == parent {
                return Err(FormatError::Duplicate {
                    file: lx.file().to_string(),
                    pos: c.pos,
                    kind: "child in the hierarchy",
                    name: c.lossy(),
                });
            }
            assigned[ci] = true;
            skel.bones[ci].parent = parent;
        }
        lx.skip_line();
    }
    let pos = lx.pos();
    if let Some(k) = assigned.iter().position(|a| !a) {
        return Err(FormatError::Missing {
            file: lx.file().to_string(),
            pos,
            expected: format!("a parent for bone `{}` in `:hierarchy`", skel.bones[k].name),
        });
    }
    // Every bone must reach the root (no cycles).
    for start in 0..n {
        let mut cur = start;
        let mut steps = 0;
        while let Some(p) = skel.bones[cur].parent {
            cur = p;
            steps += 1;
            if steps > n {
                return Err(FormatError::Invalid {
                    file: lx.file().to_string(),
                    pos,
                    expected: "a hierarchy without cycles".into(),
                    found: format!("a cycle through bone `{}`", skel.bones[start].name),
                });
            }
        }
    }
    Ok(())
}
