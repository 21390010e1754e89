//! A small glTF 2.0 writer for test fixtures: skeletal takes written as a
//! node tree with a skin and one animation per take, with any sampler type,
//! as `.gltf` with a `data:` buffer or a buffer file beside it, or as `.glb`.
//!
//! It exercises what real exporters do to a skeleton without changing the
//! motion: with [`GltfWriteOptions::exporter_rig`] every joint gets a random
//! rest rotation (bones' local axes of their own, as Blender and Maya write
//! them: node frame = BVH frame · Q_j, so the node's rotation is
//! `Q_parent⁻¹ · R_j · Q_j` and its translation `Q_parent⁻¹ · t_j`), the
//! joints hang under an `Armature` node scaled 0.01 with lengths written in
//! centimetres, and a camera-like empty and a mesh-less node sit beside the
//! skeleton. Imported, the take has the same joint positions as the source.

use crate::formats::gltf::Interp;
use crate::skeleton::Take;
use crate::synth::rng::Rng;
use glam::{DQuat, DVec3};
use serde_json::{Value, json};

/// How the buffer is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Container {
    /// `.gltf` with the buffer as a base64 `data:` URI.
    DataUri,
    /// `.gltf` with the buffer in a file beside it ([`WrittenGltf::bin`]).
    External,
    /// Binary `.glb`.
    Glb,
}

/// What to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GltfWriteOptions {
    /// The samplers' interpolation. CUBICSPLINE tangents are the central
    /// differences of the keys (one-sided at the ends).
    pub interp: Interp,
    /// The container.
    pub container: Container,
    /// Random rest rotations, a scaled `Armature` and extra nodes (module docs).
    pub exporter_rig: bool,
    /// Seed of the rest rotations.
    pub seed: u64,
}

/// A written file: its bytes and, for [`Container::External`], the buffer
/// file's bytes (named [`WrittenGltf::BIN_NAME`]).
#[derive(Debug, Clone, PartialEq)]
pub struct WrittenGltf {
    /// The `.gltf` or `.glb` bytes.
    pub file: Vec<u8>,
    /// The buffer file, when external.
    pub bin: Option<Vec<u8>>,
}

impl WrittenGltf {
    /// The external buffer's file name, as the document names it.
    pub const BIN_NAME: &'static str = "take data.bin";
}

struct Buf {
    data: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Buf {
    /// Appends f32 elements of `width` components; returns the accessor index.
    fn push(&mut self, values: &[f64], width: usize, minmax: bool) -> usize {
        let offset = self.data.len();
        for v in values {
            self.data.extend((*v as f32).to_le_bytes());
        }
        self.views
            .push(json!({"buffer": 0, "byteOffset": offset, "byteLength": values.len() * 4}));
        let ty = ["SCALAR", "VEC2", "VEC3", "VEC4"][width - 1];
        let mut a = json!({
            "bufferView": self.views.len() - 1,
            "componentType": 5126,
            "count": values.len() / width,
            "type": ty,
        });
        if minmax {
            let lo = values
                .iter()
                .map(|v| *v as f32)
                .fold(f32::INFINITY, f32::min);
            let hi = values
                .iter()
                .map(|v| *v as f32)
                .fold(f32::NEG_INFINITY, f32::max);
            a["min"] = json!([lo]);
            a["max"] = json!([hi]);
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }
}

/// Keys (`width` components each) with CUBICSPLINE tangents when asked.
fn keyed(keys: &[Vec<f64>], interp: Interp, fps: f64) -> Vec<f64> {
    if interp != Interp::CubicSpline {
        return keys.concat();
    }
    let n = keys.len();
    let mut out = Vec::with_capacity(n * 3 * keys[0].len());
    for k in 0..n {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
        let dt = (b - a).max(1) as f64 / fps;
        let tangent: Vec<f64> = keys[b]
            .iter()
            .zip(&keys[a])
            .map(|(x, y)| (x - y) / dt)
            .collect();
        out.extend(&tangent);
        out.extend(&keys[k]);
        out.extend(&tangent);
    }
    out
}

/// Writes `takes` (name, take; all on the first take's skeleton) with lengths
/// times `metres_per_unit` (metres in the file, or centimetres under the
/// exporter rig's `Armature`).
pub fn write_gltf(
    takes: &[(&str, &Take)],
    metres_per_unit: f64,
    opts: &GltfWriteOptions,
) -> WrittenGltf {
    let sk = &takes[0].1.skeleton;
    let n = sk.joints.len();
    let mut rng = Rng::new(opts.seed);
    let turn: Vec<DQuat> = (0..n)
        .map(|_| {
            if opts.exporter_rig {
                let axis =
                    DVec3::new(rng.normal(), rng.normal(), rng.normal()).normalize_or(DVec3::Y);
                DQuat::from_axis_angle(axis, rng.uniform(-3.0, 3.0))
            } else {
                DQuat::IDENTITY
            }
        })
        .collect();
    let scale = if opts.exporter_rig {
        metres_per_unit * 100.0
    } else {
        metres_per_unit
    };
    let parent_turn = |j: usize| sk.joints[j].parent.map_or(DQuat::IDENTITY, |p| turn[p]);
    let local = |j: usize, r: DQuat, t: DVec3| {
        let qp = parent_turn(j).inverse();
        ((qp * r * turn[j]).normalize(), qp * t * scale)
    };
    let shift = if opts.exporter_rig { 1 } else { 0 };
    let mut nodes: Vec<Value> = Vec::new();
    if opts.exporter_rig {
        nodes.push(json!({"name": "Armature", "scale": [0.01, 0.01, 0.01], "children": [shift]}));
    }
    for (j, joint) in sk.joints.iter().enumerate() {
        let (r, t) = local(j, DQuat::IDENTITY, joint.offset);
        let mut node = json!({
            "name": joint.name,
            "translation": [t.x, t.y, t.z],
            "rotation": [r.x, r.y, r.z, r.w],
        });
        let kids: Vec<usize> = sk.children(j).map(|c| c + shift).collect();
        if !kids.is_empty() {
            node["children"] = json!(kids);
        }
        nodes.push(node);
    }
    let mut scene_nodes = vec![0];
    if opts.exporter_rig {
        nodes[0]["children"] = json!([shift, n + shift]);
        nodes.push(json!({"name": "Body", "translation": [0.0, 1.0, 0.0]}));
        nodes.push(json!({"name": "Camera", "translation": [0.0, 1.5, 5.0]}));
        scene_nodes.push(n + shift + 1);
    }
    let mut buf = Buf {
        data: Vec::new(),
        views: Vec::new(),
        accessors: Vec::new(),
    };
    let interp = match opts.interp {
        Interp::Linear => "LINEAR",
        Interp::Step => "STEP",
        Interp::CubicSpline => "CUBICSPLINE",
    };
    let mut animations = Vec::new();
    for (name, take) in takes {
        let m = &take.motion;
        let times: Vec<f64> = (0..m.n_frames).map(|f| f as f64 / take.fps).collect();
        let input = buf.push(&times, 1, true);
        let mut samplers = Vec::new();
        let mut channels = Vec::new();
        for j in 0..n {
            let frames: Vec<(DQuat, DVec3)> = (0..m.n_frames)
                .map(|f| local(j, m.rotations[f * n + j], m.translations[f * n + j]))
                .collect();
            let moves = frames
                .iter()
                .any(|(_, t)| (*t - frames[0].1).length() > 1e-12);
            let turns = frames
                .iter()
                .any(|(r, _)| r.angle_between(frames[0].0) > 1e-12);
            if sk.joints[j].is_end_site && !moves && !turns {
                continue;
            }
            let rot: Vec<Vec<f64>> = frames.iter().map(|(r, _)| r.to_array().to_vec()).collect();
            let out = buf.push(&keyed(&rot, opts.interp, take.fps), 4, false);
            samplers.push(json!({"input": input, "output": out, "interpolation": interp}));
            channels.push(json!({"sampler": samplers.len() - 1, "target": {"node": j + shift, "path": "rotation"}}));
            if moves || sk.joints[j].parent.is_none() {
                let tr: Vec<Vec<f64>> = frames.iter().map(|(_, t)| t.to_array().to_vec()).collect();
                let out = buf.push(&keyed(&tr, opts.interp, take.fps), 3, false);
                samplers.push(json!({"input": input, "output": out, "interpolation": interp}));
                channels.push(json!({"sampler": samplers.len() - 1, "target": {"node": j + shift, "path": "translation"}}));
            }
        }
        animations.push(json!({"name": name, "samplers": samplers, "channels": channels}));
    }
    let byte_length = buf.data.len();
    let buffer = match opts.container {
        Container::DataUri => json!({
            "byteLength": byte_length,
            "uri": format!("data:application/octet-stream;base64,{}", base64(&buf.data)),
        }),
        Container::External => json!({"byteLength": byte_length, "uri": "take%20data.bin"}),
        Container::Glb => json!({"byteLength": byte_length}),
    };
    let doc = json!({
        "asset": {"version": "2.0", "generator": "buyofu synth"},
        "scene": 0,
        "scenes": [{"nodes": scene_nodes}],
        "nodes": nodes,
        "skins": [{"joints": (0..n).map(|j| j + shift).collect::<Vec<_>>()}],
        "animations": animations,
        "buffers": [buffer],
        "bufferViews": buf.views,
        "accessors": buf.accessors,
    });
    let text = serde_json::to_vec(&doc).unwrap_or_default();
    match opts.container {
        Container::DataUri => WrittenGltf {
            file: text,
            bin: None,
        },
        Container::External => WrittenGltf {
            file: text,
            bin: Some(buf.data),
        },
        Container::Glb => WrittenGltf {
            file: glb(text, buf.data),
            bin: None,
        },
    }
}

/// The GLB container: header, JSON chunk (space-padded), BIN chunk (zero-padded).
fn glb(mut json: Vec<u8>, mut bin: Vec<u8>) -> Vec<u8> {
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((json.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(json);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(b"BIN\0");
    out.extend(bin);
    out
}

/// Standard base64 with padding.
fn base64(data: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(data.len().div_ceil(3) * 4);
    for c in data.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let v = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            if k <= c.len() {
                out.push(A[(v >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}
