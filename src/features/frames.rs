//! Per-frame channels of one part of one take, computed once and shared by every
//! basic motion (or segmentation candidate) cut from that take.
//!
//! Per-frame-normalised blocks store their final channels; first-frame blocks
//! (legs) store world-frame channels plus each frame's facing, and the transform
//! of the motion's first frame is applied when a vector is cut. Both are linear
//! in the frame data, so cutting is interpolation plus, for the legs, one 3x3
//! rotation per sample.

use super::FeatureError;
use super::params::{FeatureParams, RestDirections, SwingFrame};
use super::part::{NormMode, Part};
use super::resample::sample_times;
use super::rotation::{facing_yaw, swing, waist_frame};
use crate::skeleton::standard_body::{N_POINTS, Point};
use crate::standardise::StandardisedTake;
use glam::{DMat3, DVec3};

/// The child point that gives a joint's bone direction (the waist uses its full frame).
fn direction_child(p: Point) -> Option<Point> {
    use Point::*;
    Some(match p {
        Head => HeadTop,
        RShoulder => RElbow,
        RElbow => RWrist,
        RWrist => RHand,
        LShoulder => LElbow,
        LElbow => LWrist,
        LWrist => LHand,
        RHip => RKnee,
        RKnee => RAnkle,
        RAnkle => RToe,
        LHip => LKnee,
        LKnee => LAnkle,
        LAnkle => LToe,
        _ => return None,
    })
}

/// Channels of one part of one take; see the module doc.
#[derive(Debug, Clone)]
pub struct PartFrames {
    pub(crate) part: Part,
    pub(crate) n_frames: usize,
    pub(crate) points: usize,
    pub(crate) channels: usize,
    pub(crate) mix: f64,
    pub(crate) normalise: bool,
    /// `data[(f * blocks + b) * channels + c]`.
    pub(crate) data: Vec<f32>,
    /// Per frame: yaw, waist x, waist z (for first-frame blocks).
    pub(crate) facing: Vec<[f64; 3]>,
    /// Cumulative pose arc length per frame, metres.
    pub(crate) arc: Vec<f32>,
}

impl PartFrames {
    /// Computes the per-frame channels of `part` for `take`.
    pub fn new(take: &StandardisedTake, part: Part, params: &FeatureParams) -> PartFrames {
        let blocks = part.blocks();
        let nf = take.n_frames;
        let ch = params.channels();
        let rest_dir = |p: Point, c: Point| match params.rest {
            RestDirections::Standard => c.standard_position() - p.standard_position(),
            RestDirections::Own => {
                let a = take.rest[p.index()];
                let b = take.rest[c.index()];
                DVec3::new(
                    (b[0] - a[0]) as f64,
                    (b[1] - a[1]) as f64,
                    (b[2] - a[2]) as f64,
                )
            }
        };
        let mut facing = Vec::with_capacity(nf);
        for f in 0..nf {
            let w = take.point(f, Point::Waist);
            let yaw = if params.normalise {
                facing_yaw(take.point(f, Point::LHip), take.point(f, Point::RHip))
            } else {
                0.0
            };
            facing.push(if params.normalise {
                [yaw, w.x, w.z]
            } else {
                [0.0, 0.0, 0.0]
            });
        }
        // Positions and rotations per block and frame, in the block's frame.
        let mut pos = vec![DVec3::ZERO; nf * blocks.len()];
        let mut data = vec![0.0f32; nf * blocks.len() * ch];
        for f in 0..nf {
            let pts: [DVec3; N_POINTS] = std::array::from_fn(|i| take.point(f, Point::ALL[i]));
            let [yaw, wx, wz] = facing[f];
            let to_facing = DMat3::from_rotation_y(-yaw);
            let shift = DVec3::new(wx, 0.0, wz);
            for (b, block) in blocks.iter().enumerate() {
                let p = block.point;
                let rot_world = match direction_child(p) {
                    Some(c) => swing(rest_dir(p, c), pts[c.index()] - pts[p.index()]),
                    None => waist_frame(
                        pts[Point::NeckBase.index()] - pts[Point::Waist.index()],
                        pts[Point::LHip.index()] - pts[Point::RHip.index()],
                    ),
                };
                let (x, r) = match block.norm {
                    NormMode::PerFrame => (
                        to_facing * (pts[p.index()] - shift),
                        match (direction_child(p), params.swing) {
                            (Some(c), SwingFrame::Facing) => swing(
                                rest_dir(p, c),
                                to_facing * (pts[c.index()] - pts[p.index()]),
                            ),
                            _ => to_facing * rot_world,
                        },
                    ),
                    NormMode::FirstFrame => (pts[p.index()], rot_world),
                };
                pos[f * blocks.len() + b] = x;
                let o = (f * blocks.len() + b) * ch;
                data[o] = x.x as f32;
                data[o + 1] = x.y as f32;
                data[o + 2] = x.z as f32;
                // Row-major 3x3.
                let rows = r.transpose();
                for (i, col) in [rows.x_axis, rows.y_axis, rows.z_axis].iter().enumerate() {
                    data[o + 3 + 3 * i] = col.x as f32;
                    data[o + 4 + 3 * i] = col.y as f32;
                    data[o + 5 + 3 * i] = col.z as f32;
                }
            }
        }
        if params.velocity {
            let half = ((params.velocity_window_s * take.fps) / 2.0)
                .round()
                .max(0.0) as usize;
            let nb = blocks.len();
            // Box-filtered positions, then central differences, m/s.
            let mut smooth = vec![DVec3::ZERO; nf * nb];
            for b in 0..nb {
                for f in 0..nf {
                    let lo = f.saturating_sub(half);
                    let hi = (f + half).min(nf - 1);
                    let s: DVec3 = (lo..=hi).map(|g| pos[g * nb + b]).sum();
                    smooth[f * nb + b] = s / (hi - lo + 1) as f64;
                }
                for f in 0..nf {
                    let a = f.saturating_sub(1);
                    let c = (f + 1).min(nf - 1);
                    let v = if c > a {
                        (smooth[c * nb + b] - smooth[a * nb + b]) * (take.fps / (c - a) as f64)
                    } else {
                        DVec3::ZERO
                    };
                    let v = v * params.velocity_weight;
                    let o = (f * nb + b) * ch + 12;
                    data[o] = v.x as f32;
                    data[o + 1] = v.y as f32;
                    data[o + 2] = v.z as f32;
                }
            }
        }
        // Arc length of the part's (normalised) positions.
        let nb = blocks.len();
        let mut arc = Vec::with_capacity(nf);
        let mut acc = 0.0f64;
        for f in 0..nf {
            if f > 0 {
                let d2: f64 = (0..nb)
                    .map(|b| (pos[f * nb + b] - pos[(f - 1) * nb + b]).length_squared())
                    .sum();
                acc += d2.sqrt();
            }
            arc.push(acc as f32);
        }
        PartFrames {
            part,
            n_frames: nf,
            points: params.points,
            channels: ch,
            mix: params.arc_length_mix,
            normalise: params.normalise,
            data,
            facing,
            arc,
        }
    }

    /// The part.
    pub fn part(&self) -> Part {
        self.part
    }

    /// Frames in the take.
    pub fn n_frames(&self) -> usize {
        self.n_frames
    }

    /// Length of a feature vector.
    pub fn dim(&self) -> usize {
        self.part.blocks().len() * self.points * self.channels
    }

    /// Writes the feature vector of frames `start..=end` into `out` (the low-level
    /// call for hot loops: no allocation).
    pub fn vector_into(
        &self,
        start: usize,
        end: usize,
        out: &mut [f32],
    ) -> Result<(), FeatureError> {
        if start > end || end >= self.n_frames {
            return Err(FeatureError::Range {
                start,
                end,
                n_frames: self.n_frames,
            });
        }
        if out.len() != self.dim() {
            return Err(FeatureError::Buffer {
                expected: self.dim(),
                found: out.len(),
            });
        }
        let n = self.points;
        let mut times = [0.0f64; 64];
        let mut heap;
        let times: &mut [f64] = if n <= 64 {
            &mut times[..n]
        } else {
            heap = vec![0.0; n];
            &mut heap
        };
        sample_times(start, end, &self.arc, self.mix, times);
        let blocks = self.part.blocks();
        let nb = blocks.len();
        let ch = self.channels;
        let [yaw, wx, wz] = self.facing[start];
        let first = if self.normalise {
            Some((DMat3::from_rotation_y(-yaw), DVec3::new(wx, 0.0, wz)))
        } else {
            None
        };
        for (k, &t) in times.iter().enumerate() {
            let f0 = (t.floor() as usize).min(self.n_frames - 1);
            let f1 = (f0 + 1).min(end);
            let a = (t - f0 as f64) as f32;
            for (b, block) in blocks.iter().enumerate() {
                let src0 = &self.data[(f0 * nb + b) * ch..(f0 * nb + b + 1) * ch];
                let src1 = &self.data[(f1 * nb + b) * ch..(f1 * nb + b + 1) * ch];
                let dst = &mut out[(b * n + k) * ch..(b * n + k + 1) * ch];
                for c in 0..ch {
                    dst[c] = src0[c] + a * (src1[c] - src0[c]);
                }
                if let (NormMode::FirstFrame, Some((r, shift))) = (block.norm, first) {
                    apply_first_frame(dst, &r, shift);
                }
            }
        }
        Ok(())
    }
}

/// Turns world channels into the first frame's facing frame, in place.
fn apply_first_frame(dst: &mut [f32], r: &DMat3, shift: DVec3) {
    let v3 = |i: usize, d: &[f32]| DVec3::new(d[i] as f64, d[i + 1] as f64, d[i + 2] as f64);
    let p = *r * (v3(0, dst) - shift);
    dst[0] = p.x as f32;
    dst[1] = p.y as f32;
    dst[2] = p.z as f32;
    // Row-major rotation M -> R M: each column of M is turned by R.
    let m = DMat3::from_cols(
        DVec3::new(dst[3] as f64, dst[6] as f64, dst[9] as f64),
        DVec3::new(dst[4] as f64, dst[7] as f64, dst[10] as f64),
        DVec3::new(dst[5] as f64, dst[8] as f64, dst[11] as f64),
    );
    let rm = (*r * m).transpose();
    for (i, col) in [rm.x_axis, rm.y_axis, rm.z_axis].iter().enumerate() {
        dst[3 + 3 * i] = col.x as f32;
        dst[4 + 3 * i] = col.y as f32;
        dst[5 + 3 * i] = col.z as f32;
    }
    if dst.len() >= 15 {
        let v = *r * v3(12, dst);
        dst[12] = v.x as f32;
        dst[13] = v.y as f32;
        dst[14] = v.z as f32;
    }
}
