//! Forward kinematics: local transforms -> global joint positions and orientations.
//!
//! Convention (BVH-style, also used for converted ASF skeletons):
//! `p_j = p_parent + G_parent * t_j` and `G_j = G_parent * R_j`, where `t_j` is the
//! joint's local translation (file units) and `R_j` its local rotation. Output
//! positions are in metres (file units times `metres_per_unit`), in the file's
//! world frame, which is y-up for every supported format.

use super::{Motion, Skeleton, Take};
use glam::{DQuat, DVec3};

/// Global joint positions (metres) and orientations, frame-major.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GlobalPoses {
    /// Number of frames.
    pub n_frames: usize,
    /// Number of joints.
    pub n_joints: usize,
    /// `positions[f * n_joints + j]`, metres, world frame (y up).
    pub positions: Vec<DVec3>,
    /// `orientations[f * n_joints + j]`: world <- joint frame.
    pub orientations: Vec<DQuat>,
}

impl GlobalPoses {
    /// Position of joint `j` at frame `f` (metres).
    #[inline]
    pub fn position(&self, f: usize, j: usize) -> DVec3 {
        self.positions[f * self.n_joints + j]
    }

    /// Orientation of joint `j` at frame `f` (world <- joint).
    #[inline]
    pub fn orientation(&self, f: usize, j: usize) -> DQuat {
        self.orientations[f * self.n_joints + j]
    }
}

/// Runs forward kinematics over every frame of `motion`, scaling lengths by
/// `metres_per_unit`. The skeleton must be topologically ordered (parents first),
/// which every reader guarantees; a joint whose parent index is not smaller than
/// its own is treated as a root.
pub fn forward_kinematics(
    skeleton: &Skeleton,
    motion: &Motion,
    metres_per_unit: f64,
) -> GlobalPoses {
    let nj = skeleton.joints.len().min(motion.n_joints);
    let nf = motion.n_frames;
    let mut positions = Vec::with_capacity(nf * nj);
    let mut orientations = Vec::with_capacity(nf * nj);
    for f in 0..nf {
        let base = f * motion.n_joints;
        let out0 = positions.len();
        for (j, joint) in skeleton.joints.iter().enumerate().take(nj) {
            let r = motion.rotations[base + j];
            let t = motion.translations[base + j] * metres_per_unit;
            let (p, g) = match joint.parent {
                Some(pi) if pi < j => {
                    let pp: DVec3 = positions[out0 + pi];
                    let pg: DQuat = orientations[out0 + pi];
                    (pp + pg * t, pg * r)
                }
                _ => (t, r),
            };
            positions.push(p);
            orientations.push(g.normalize());
        }
    }
    GlobalPoses {
        n_frames: nf,
        n_joints: nj,
        positions,
        orientations,
    }
}

/// Forward kinematics of a whole take with a known length unit.
pub fn take_global_poses(take: &Take, metres_per_unit: f64) -> GlobalPoses {
    forward_kinematics(&take.skeleton, &take.motion, metres_per_unit)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::Joint;

    fn chain() -> Skeleton {
        Skeleton {
            joints: vec![
                Joint {
                    name: "root".into(),
                    parent: None,
                    offset: DVec3::ZERO,
                    is_end_site: false,
                },
                Joint {
                    name: "a".into(),
                    parent: Some(0),
                    offset: DVec3::new(1.0, 0.0, 0.0),
                    is_end_site: false,
                },
                Joint {
                    name: "a_end".into(),
                    parent: Some(1),
                    offset: DVec3::new(0.0, 2.0, 0.0),
                    is_end_site: true,
                },
            ],
        }
    }

    #[test]
    fn hand_computed_chain() {
        let sk = chain();
        // Root rotated 90 degrees about z: local +x goes to world +y.
        let rz = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2);
        let rx = DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2);
        let motion = Motion {
            n_frames: 1,
            n_joints: 3,
            rotations: vec![rz, rx, DQuat::IDENTITY],
            translations: vec![
                DVec3::new(0.0, 10.0, 0.0),
                sk.joints[1].offset,
                sk.joints[2].offset,
            ],
        };
        let g = forward_kinematics(&sk, &motion, 0.01);
        assert!((g.position(0, 0) - DVec3::new(0.0, 0.1, 0.0)).length() < 1e-12);
        assert!((g.position(0, 1) - DVec3::new(0.0, 0.11, 0.0)).length() < 1e-12);
        // a_end: offset (0,2,0) turned by Rz*Rx: Rx takes +y to +z, Rz keeps z.
        assert!((g.position(0, 2) - DVec3::new(0.0, 0.11, 0.02)).length() < 1e-12);
    }
}
