//! glTF 2.0 reader (`.gltf` with external or `data:` buffers, `.glb`): every
//! animation becomes one [`Take`], named by the animation.
//!
//! Conventions of the resulting takes (the BVH reader's, so that the body
//! mappers, unit and up-axis detection and export treat them alike):
//! - The joints are the skin's (or, without a skin, the animated nodes) and
//!   their ancestors (see `nodes`); several top-level nodes get a common root
//!   `gltf_root`. Leaves that no animation drives are End Sites.
//! - The rest pose is the nodes' own transforms in the file (their `matrix` or
//!   TRS), turned into a BVH-like rest: each joint's offset is its rest
//!   position minus its parent's in the world frame, so the zero-rotation pose
//!   of the take is the file's rest pose whatever the bones' local axes.
//! - Each frame, the world transforms of the glTF node chain (scale included)
//!   give every joint's world position `p` and rotation `G`; the take's local
//!   rotation of joint j is `G'_parent⁻¹ G'_j` and its local translation
//!   `G'_parent⁻¹ (p_j - p_parent)`, with `G' = G · G_rest⁻¹`. Forward
//!   kinematics of the take gives the file's joint positions exactly, also
//!   under non-uniform or animated scale.
//! - Lengths are metres and +y is up, as glTF defines (`metres_per_unit` is 1);
//!   the up axis is still checked against the body like any take's.
//! - Keys are resampled at the keys' own rate (see `sampler`); morph-target
//!   weights, meshes, materials, images and Draco data are never decoded.
//!
//! Limits: the file and its buffers are read through `max_file_bytes`; node
//! cycles and chains deeper than `MAX_NODE_DEPTH` are refused; a take may hold
//! at most `RESAMPLE_BYTES_PER_FILE_BYTE` bytes of frames per byte of input (or
//! `RESAMPLE_MIN_BYTES`), besides `max_frames` and `max_samples`, since a
//! key at 10⁶ s in a tiny file would otherwise claim gigabytes of frames.

mod accessor;
mod container;
mod nodes;
mod sampler;

pub use sampler::Interp;

use std::path::Path;

use glam::{DMat4, DQuat, DVec3};

use super::limits::{RESAMPLE_BYTES_PER_FILE_BYTE, RESAMPLE_MIN_BYTES};
use super::{FormatError, Pos, ReadOptions, check_size, read_file_limited};
use crate::skeleton::{Joint, Motion, Skeleton, SourceFormat, Take};
use container::invalid;
use sampler::Curve;

/// One animation of a glTF file as a take.
#[derive(Debug, Clone, PartialEq)]
pub struct GltfTake {
    /// The animation's name (`animation<N>` when it has none; a repeated
    /// name gets ` (N)` appended, N the animation's index).
    pub name: String,
    /// The take.
    pub take: Take,
}

/// Reads a `.gltf` or `.glb` file; external buffers are read beside it.
pub fn read_gltf(path: &Path, opts: &ReadOptions) -> Result<Vec<GltfTake>, FormatError> {
    let bytes = read_file_limited(path, &opts.limits)?;
    parse_gltf(&bytes, &path.display().to_string(), path.parent(), opts)
}

/// Parses glTF or GLB bytes; `file` names the source in errors, `dir` is where
/// external buffers are (`None`: only `data:` URIs and the GLB chunk).
pub fn parse_gltf(
    bytes: &[u8],
    file: &str,
    dir: Option<&Path>,
    opts: &ReadOptions,
) -> Result<Vec<GltfTake>, FormatError> {
    check_size(bytes, file, &opts.limits)?;
    let c = container::split(bytes, file)?;
    let root = gltf::json::Root::from_slice(c.json).map_err(|e| FormatError::Syntax {
        file: file.to_string(),
        pos: Pos {
            line: e.line(),
            column: e.column(),
        },
        expected: "a glTF 2.0 JSON document".into(),
        found: e.to_string(),
    })?;
    let doc = gltf::Document::from_json(root).map_err(|e| match e {
        gltf::Error::Validation(errs) => {
            let list: Vec<String> = errs
                .iter()
                .take(5)
                .map(|(p, e)| format!("`{p}`: {e}"))
                .collect();
            invalid(file, "a valid glTF 2.0 document", list.join("; "))
        }
        other => invalid(file, "a valid glTF 2.0 document", other.to_string()),
    })?;
    let buffers = container::load_buffers(&doc, c.bin, file, dir, &opts.limits)?;
    let input_bytes = bytes.len() as u64 + buffers.iter().map(|b| b.len() as u64).sum::<u64>();
    let parent = nodes::parents(&doc, file)?;
    let tree = nodes::joint_tree(&doc, &parent, file)?;
    let rig = Rig::new(&doc, &tree, file, opts)?;
    if doc.animations().len() == 0 {
        return Err(FormatError::Missing {
            file: file.to_string(),
            pos: Pos { line: 1, column: 1 },
            expected: "an animation (a glTF file without one holds no take)".into(),
        });
    }
    let mut names = std::collections::HashSet::new();
    let mut out = Vec::new();
    for anim in doc.animations() {
        let mut name = anim
            .name()
            .filter(|n| !n.trim().is_empty())
            .map(str::to_string)
            .unwrap_or_else(|| format!("animation{}", anim.index()));
        if !names.insert(name.clone()) {
            name = format!("{name} ({})", anim.index());
            names.insert(name.clone());
        }
        let take = rig.take(&anim, &buffers, file, input_bytes, opts)?;
        out.push(GltfTake { name, take });
    }
    Ok(out)
}

/// A node's local transform.
#[derive(Debug, Clone, Copy)]
struct Trs {
    t: DVec3,
    r: DQuat,
    s: DVec3,
}

impl Trs {
    fn of(node: &gltf::Node<'_>) -> Trs {
        match node.transform() {
            gltf::scene::Transform::Decomposed {
                translation,
                rotation,
                scale,
            } => Trs {
                t: DVec3::from_array(translation.map(f64::from)),
                r: sampler::quat(&rotation.map(f64::from)),
                s: DVec3::from_array(scale.map(f64::from)),
            },
            gltf::scene::Transform::Matrix { matrix } => {
                let m = DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from)));
                let (s, r, t) = m.to_scale_rotation_translation();
                Trs {
                    t,
                    r: r.normalize(),
                    s,
                }
            }
        }
    }

    fn matrix(&self) -> DMat4 {
        DMat4::from_scale_rotation_translation(self.s, self.r, self.t)
    }
}

/// The joints of the takes: the skeleton and each joint's node, rest
/// transform and rest world rotation.
struct Rig {
    skeleton: Skeleton,
    /// Node of each joint; `None` for the added common root.
    nodes: Vec<Option<usize>>,
    rest: Vec<Trs>,
    /// World rotation of each joint at rest, inverted.
    rest_world_inv: Vec<DQuat>,
}

impl Rig {
    fn new(
        doc: &gltf::Document,
        tree: &nodes::JointTree,
        file: &str,
        opts: &ReadOptions,
    ) -> Result<Rig, FormatError> {
        let roots = tree.parents.iter().filter(|p| p.is_none()).count();
        let shift = usize::from(roots > 1);
        let n = tree.nodes.len() + shift;
        if n > opts.limits.max_joints {
            return Err(FormatError::Limit {
                file: file.to_string(),
                pos: Pos { line: 1, column: 1 },
                limit: "max_joints",
                max: opts.limits.max_joints as u64,
                found: n as u64,
            });
        }
        let all: Vec<gltf::Node<'_>> = doc.nodes().collect();
        let mut animated = vec![false; all.len()];
        for a in doc.animations() {
            for c in a.channels() {
                animated[c.target().node().index()] = true;
            }
        }
        let mut nodes = Vec::with_capacity(n);
        let mut parents = Vec::with_capacity(n);
        let mut names: Vec<String> = Vec::with_capacity(n);
        if shift == 1 {
            nodes.push(None);
            parents.push(None);
            names.push("gltf_root".into());
        }
        for (k, &node) in tree.nodes.iter().enumerate() {
            nodes.push(Some(node));
            parents.push(match tree.parents[k] {
                Some(p) => Some(p + shift),
                None if shift == 1 => Some(0),
                None => None,
            });
            names.push(
                all[node]
                    .name()
                    .map(str::to_string)
                    .unwrap_or_else(|| format!("node{node}")),
            );
        }
        // Unique names: body maps and labels name joints.
        let mut seen = std::collections::HashSet::new();
        for (k, name) in names.iter_mut().enumerate() {
            if !seen.insert(name.clone()) {
                *name = format!("{name}_{}", nodes[k].map_or(0, |x| x));
                seen.insert(name.clone());
            }
        }
        let rest: Vec<Trs> = nodes
            .iter()
            .map(|nd| match nd {
                Some(i) => Trs::of(&all[*i]),
                None => Trs {
                    t: DVec3::ZERO,
                    r: DQuat::IDENTITY,
                    s: DVec3::ONE,
                },
            })
            .collect();
        let (pos, rot) = world(&parents, &rest);
        let mut has_child = vec![false; n];
        for p in parents.iter().flatten() {
            has_child[*p] = true;
        }
        let joints = (0..n)
            .map(|j| Joint {
                name: names[j].clone(),
                parent: parents[j],
                offset: match parents[j] {
                    Some(p) => pos[j] - pos[p],
                    None => pos[j],
                },
                is_end_site: !has_child[j] && nodes[j].is_some_and(|i| !animated[i]),
            })
            .collect();
        Ok(Rig {
            skeleton: Skeleton { joints },
            nodes,
            rest,
            rest_world_inv: rot.iter().map(|q| q.inverse()).collect(),
        })
    }

    /// One animation resampled into a take.
    fn take(
        &self,
        anim: &gltf::Animation<'_>,
        buffers: &[Vec<u8>],
        file: &str,
        input_bytes: u64,
        opts: &ReadOptions,
    ) -> Result<Take, FormatError> {
        let n = self.skeleton.joints.len();
        let mut joint_of = std::collections::HashMap::new();
        for (j, nd) in self.nodes.iter().enumerate() {
            if let Some(i) = nd {
                joint_of.insert(*i, j);
            }
        }
        // [translation, rotation, scale] curves per joint.
        let mut curves: Vec<[Option<Curve>; 3]> = (0..n).map(|_| [None, None, None]).collect();
        for ch in anim.channels() {
            use gltf::animation::Property;
            let slot = match ch.target().property() {
                Property::Translation => 0,
                Property::Rotation => 1,
                Property::Scale => 2,
                Property::MorphTargetWeights => continue,
            };
            let Some(&j) = joint_of.get(&ch.target().node().index()) else {
                continue;
            };
            curves[j][slot] = Some(curve(&ch, slot, buffers, file)?);
        }
        let all: Vec<&Curve> = curves.iter().flatten().flatten().collect();
        let fps = sampler::rate_of(&all);
        let (start, end) = all
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| {
                (a.min(c.times[0]), b.max(c.times[c.times.len() - 1]))
            });
        let span = if all.is_empty() { 0.0 } else { end - start };
        // A last key a rounding short of a whole frame still makes that frame.
        let frames_f = (span * fps + 1e-3).floor() + 1.0;
        self.check_budget(frames_f, n, input_bytes, file, opts)?;
        let n_frames = frames_f as usize;
        let start = if all.is_empty() { 0.0 } else { start };
        let mut rotations = Vec::with_capacity(n_frames * n);
        let mut translations = Vec::with_capacity(n_frames * n);
        let mut local = self.rest.clone();
        for f in 0..n_frames {
            let t = start + f as f64 / fps;
            for j in 0..n {
                let [ct, cr, cs] = &curves[j];
                local[j].t = ct
                    .as_ref()
                    .map_or(self.rest[j].t, |c| sampler::vec3(&c.sample(t)));
                local[j].r = cr
                    .as_ref()
                    .map_or(self.rest[j].r, |c| sampler::quat(&c.sample(t)));
                local[j].s = cs
                    .as_ref()
                    .map_or(self.rest[j].s, |c| sampler::vec3(&c.sample(t)));
            }
            let (pos, rot) = world(&self.skeleton_parents(), &local);
            let rel: Vec<DQuat> = rot
                .iter()
                .zip(&self.rest_world_inv)
                .map(|(g, r)| (*g * *r).normalize())
                .collect();
            for j in 0..n {
                match self.skeleton.joints[j].parent {
                    Some(p) => {
                        let inv = rel[p].inverse();
                        rotations.push((inv * rel[j]).normalize());
                        translations.push(inv * (pos[j] - pos[p]));
                    }
                    None => {
                        rotations.push(rel[j]);
                        translations.push(pos[j]);
                    }
                }
            }
        }
        if let Some(bad) = translations.iter().position(|v| !v.is_finite()) {
            return Err(FormatError::NonFinite {
                file: file.to_string(),
                pos: Pos { line: 1, column: 1 },
                found: format!(
                    "a non-finite position of joint `{}` at frame {} of animation `{}`",
                    self.skeleton.joints[bad % n].name,
                    bad / n,
                    anim.name().unwrap_or("")
                ),
            });
        }
        Ok(Take {
            skeleton: self.skeleton.clone(),
            motion: Motion {
                n_frames,
                n_joints: n,
                rotations,
                translations,
            },
            fps,
            metres_per_unit: Some(1.0),
            format: SourceFormat::Gltf,
            warnings: Vec::new(),
        })
    }

    fn skeleton_parents(&self) -> Vec<Option<usize>> {
        self.skeleton.joints.iter().map(|j| j.parent).collect()
    }

    /// Refuses a resampled take larger than the limits allow (module docs).
    fn check_budget(
        &self,
        frames: f64,
        n: usize,
        input_bytes: u64,
        file: &str,
        opts: &ReadOptions,
    ) -> Result<(), FormatError> {
        let lim = &opts.limits;
        let samples = frames * n as f64;
        let budget =
            (input_bytes.saturating_mul(RESAMPLE_BYTES_PER_FILE_BYTE)).max(RESAMPLE_MIN_BYTES);
        let bytes = samples * std::mem::size_of::<(DQuat, DVec3)>() as f64;
        let over = |limit: &'static str, max: u64, found: f64| FormatError::Limit {
            file: file.to_string(),
            pos: Pos { line: 1, column: 1 },
            limit,
            max,
            found: found.min(u64::MAX as f64) as u64,
        };
        if frames > lim.max_frames as f64 {
            return Err(over("max_frames", lim.max_frames as u64, frames));
        }
        if samples > lim.max_samples as f64 {
            return Err(over("max_samples", lim.max_samples as u64, samples));
        }
        if bytes > budget as f64 {
            return Err(over("resample_bytes_per_file_byte", budget, bytes));
        }
        Ok(())
    }
}

/// World positions and rotations of joints given their local transforms
/// (parents first).
fn world(parents: &[Option<usize>], local: &[Trs]) -> (Vec<DVec3>, Vec<DQuat>) {
    let mut mats: Vec<DMat4> = Vec::with_capacity(local.len());
    for (j, l) in local.iter().enumerate() {
        let m = match parents[j] {
            Some(p) => mats[p] * l.matrix(),
            None => l.matrix(),
        };
        mats.push(m);
    }
    let pos = mats.iter().map(|m| m.w_axis.truncate()).collect();
    let rot = mats
        .iter()
        .map(|m| {
            let (_, r, _) = m.to_scale_rotation_translation();
            if r.is_finite() {
                r.normalize()
            } else {
                DQuat::IDENTITY
            }
        })
        .collect();
    (pos, rot)
}

/// A channel's keys, checked: as many outputs as inputs (three per input for
/// CUBICSPLINE), times finite and increasing.
fn curve(
    ch: &gltf::animation::Channel<'_>,
    slot: usize,
    buffers: &[Vec<u8>],
    file: &str,
) -> Result<Curve, FormatError> {
    let sampler = ch.sampler();
    let what = format!(
        "animation {} channel {} (sampler {})",
        ch.animation().index(),
        ch.index(),
        sampler.index()
    );
    let width = if slot == 1 { 4 } else { 3 };
    let times = accessor::read_floats(&sampler.input(), buffers, file, 1)?;
    let values = accessor::read_floats(&sampler.output(), buffers, file, width)?;
    let interp = match sampler.interpolation() {
        gltf::animation::Interpolation::Linear => sampler::Interp::Linear,
        gltf::animation::Interpolation::Step => sampler::Interp::Step,
        gltf::animation::Interpolation::CubicSpline => sampler::Interp::CubicSpline,
    };
    let per = if interp == sampler::Interp::CubicSpline {
        3
    } else {
        1
    };
    if times.is_empty() {
        return Err(invalid(file, format!("{what}: at least one key"), "none"));
    }
    if values.len() != times.len() * per * width {
        return Err(invalid(
            file,
            format!(
                "{what}: {} output values for its {} keys",
                times.len() * per,
                times.len()
            ),
            format!("{}", values.len() / width),
        ));
    }
    if let Some(k) = times.windows(2).position(|w| w[1] < w[0]) {
        return Err(invalid(
            file,
            format!("{what}: key times in increasing order"),
            format!("{} s after {} s at key {}", times[k + 1], times[k], k + 1),
        ));
    }
    Ok(Curve {
        times,
        values,
        width,
        interp,
    })
}
