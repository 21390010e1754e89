//! The linear structure of [`PartFrames::vector_into`], for sharing per-frame work
//! between the many candidates cut from one take (`index::candidate_rows`).
//!
//! A feature vector is, per sample k, a lerp of two frames' channels; for
//! first-frame blocks (legs) the lerp is then turned by the start frame's yaw
//! `R_y(-yaw)` and shifted by `-R w` (w = the start frame's waist x, z). `R` only
//! mixes the x and z components of each 3-vector (position, the three columns of
//! the rotation matrix, velocity), so a first-frame block splits into *fixed*
//! channels (the y components, unchanged by R) and *pairs* `(p, q)` (x and z
//! components) with `x' = c p - s q`, `z' = s p + c q`, `c, s = cos, sin(yaw)`.
//! Everything a linear map of x needs can therefore be precomputed per frame
//! from two matrices: the fixed channels `A` and the pair channels `Q`.
//!
//! First-frame positions are world coordinates; they are stored relative to a
//! per-take `origin` (mean waist x, z), because the shift is subtracted after
//! the projection and large world coordinates would cancel badly in f32.

use super::frames::PartFrames;
use super::part::NormMode;
use super::resample::sample_times;

/// Where each channel of a part's per-frame data goes in the linear split.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearLayout {
    /// Resampled points n.
    pub points: usize,
    /// Channels per block (12 or 15).
    pub channels: usize,
    /// True when first-frame blocks are turned and shifted (normalisation on and
    /// the part has first-frame blocks); otherwise every channel is fixed.
    pub turned: bool,
    /// For every fixed channel, in column order of `A`: (block, channel).
    pub fixed: Vec<(usize, usize)>,
    /// For every pair, in column order of `Q` (p and q of pair i are columns
    /// `2 i` and `2 i + 1`): (block, channel of p, channel of q).
    pub pairs: Vec<(usize, usize, usize)>,
    /// First-frame blocks (their position x, z carry the shift).
    pub first_frame_blocks: Vec<usize>,
}

/// Per-frame inputs of the linear route; see the module doc.
#[derive(Debug, Clone, Default)]
pub struct LinearFrames {
    /// Frames.
    pub n_frames: usize,
    /// `n_frames x fixed.len()`, row-major.
    pub a: Vec<f32>,
    /// `n_frames x 2 pairs.len()`, row-major (first-frame positions relative to `origin`).
    pub q: Vec<f32>,
    /// `|F[f]|^2` over all channels (first-frame positions relative to `origin`).
    pub norm2: Vec<f64>,
    /// `F[f] . F[f + 1]` (0 for the last frame).
    pub dot_next: Vec<f64>,
    /// Sum over first-frame blocks of position x, z (relative to `origin`).
    pub sum_xz: Vec<[f64; 2]>,
    /// World x, z subtracted from first-frame positions.
    pub origin: [f64; 2],
}

/// The first-frame transform of a motion starting at some frame: `c, s` of the
/// yaw and the waist shift relative to the take's origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstFrame {
    /// cos(yaw).
    pub c: f64,
    /// sin(yaw).
    pub s: f64,
    /// Waist x, z of the start frame minus the origin.
    pub w: [f64; 2],
}

/// Pairs of x/z channels of a 3-vector-structured block: position, the three
/// rotation-matrix columns (rows 0 and 2 of the row-major matrix), velocity.
fn pair_channels(channels: usize) -> Vec<(usize, usize)> {
    let mut v = vec![(0, 2), (3, 9), (4, 10), (5, 11)];
    if channels >= 15 {
        v.push((12, 14));
    }
    v
}

impl PartFrames {
    /// Resampled points n.
    pub fn points(&self) -> usize {
        self.points
    }

    /// Channels per block.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// The split of channels into fixed ones and x/z pairs (see the module doc).
    pub fn linear_layout(&self) -> LinearLayout {
        let blocks = self.part.blocks();
        let ch = self.channels;
        let turned = self.normalise && blocks.iter().any(|b| b.norm == NormMode::FirstFrame);
        let pairs_ch = pair_channels(ch);
        let mut fixed = Vec::new();
        let mut pairs = Vec::new();
        let mut first_frame_blocks = Vec::new();
        for (b, block) in blocks.iter().enumerate() {
            if turned && block.norm == NormMode::FirstFrame {
                first_frame_blocks.push(b);
                for c in 0..ch {
                    if !pairs_ch.iter().any(|&(p, q)| p == c || q == c) {
                        fixed.push((b, c));
                    }
                }
                for &(p, q) in &pairs_ch {
                    pairs.push((b, p, q));
                }
            } else {
                fixed.extend((0..ch).map(|c| (b, c)));
            }
        }
        LinearLayout {
            points: self.points,
            channels: ch,
            turned,
            fixed,
            pairs,
            first_frame_blocks,
        }
    }

    /// Per-frame matrices and norm terms of the linear route.
    pub fn linear_frames(&self, layout: &LinearLayout) -> LinearFrames {
        let nf = self.n_frames;
        let nb = self.part.blocks().len();
        let ch = self.channels;
        let origin = if layout.turned && nf > 0 {
            let (sx, sz) = self
                .facing
                .iter()
                .fold((0.0, 0.0), |(x, z), f| (x + f[1], z + f[2]));
            [sx / nf as f64, sz / nf as f64]
        } else {
            [0.0, 0.0]
        };
        // Frame data with first-frame positions moved to the origin, f64 for the norms.
        let mut row = vec![0.0f64; nb * ch];
        let mut prev = vec![0.0f64; nb * ch];
        let mut out = LinearFrames {
            n_frames: nf,
            a: Vec::with_capacity(nf * layout.fixed.len()),
            q: Vec::with_capacity(nf * 2 * layout.pairs.len()),
            norm2: Vec::with_capacity(nf),
            dot_next: vec![0.0; nf],
            sum_xz: Vec::with_capacity(nf),
            origin,
        };
        for f in 0..nf {
            let src = &self.data[f * nb * ch..(f + 1) * nb * ch];
            for (r, &v) in row.iter_mut().zip(src) {
                *r = v as f64;
            }
            let mut sxz = [0.0f64; 2];
            for &b in &layout.first_frame_blocks {
                row[b * ch] -= origin[0];
                row[b * ch + 2] -= origin[1];
                sxz[0] += row[b * ch];
                sxz[1] += row[b * ch + 2];
            }
            out.a
                .extend(layout.fixed.iter().map(|&(b, c)| row[b * ch + c] as f32));
            for &(b, p, q) in &layout.pairs {
                out.q.push(row[b * ch + p] as f32);
                out.q.push(row[b * ch + q] as f32);
            }
            out.norm2.push(row.iter().map(|v| v * v).sum());
            if f > 0 {
                out.dot_next[f - 1] = row.iter().zip(&prev).map(|(a, b)| a * b).sum();
            }
            out.sum_xz.push(sxz);
            std::mem::swap(&mut row, &mut prev);
        }
        out
    }

    /// Sample k of `start..=end` as `(f0, f1, a)`: the value is `(1 - a) F[f0] + a F[f1]`,
    /// exactly the frames and fraction [`PartFrames::vector_into`] uses (`f1 == f0`
    /// gives `a = 0`). `out.len()` must be the number of points.
    pub fn sample_weights(
        &self,
        start: usize,
        end: usize,
        times: &mut [f64],
        out: &mut [(usize, usize, f32)],
    ) {
        sample_times(start, end, &self.arc, self.mix, times);
        for (o, &t) in out.iter_mut().zip(times.iter()) {
            let f0 = (t.floor() as usize).min(self.n_frames - 1);
            let f1 = (f0 + 1).min(end);
            let a = if f1 == f0 {
                0.0
            } else {
                (t - f0 as f64) as f32
            };
            *o = (f0, f1, a);
        }
    }

    /// The first-frame transform of a motion starting at `start`.
    pub fn first_frame(&self, start: usize, origin: [f64; 2]) -> FirstFrame {
        if !self.normalise {
            return FirstFrame {
                c: 1.0,
                s: 0.0,
                w: [-origin[0], -origin[1]],
            };
        }
        let [yaw, wx, wz] = self.facing[start];
        FirstFrame {
            c: yaw.cos(),
            s: yaw.sin(),
            w: [wx - origin[0], wz - origin[1]],
        }
    }
}
