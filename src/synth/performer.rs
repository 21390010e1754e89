//! Synthetic performers: body size, timing, amplitude, noise.

use super::rng::Rng;
use super::skeleton::{self, N_JOINTS, RestPose, j, mirror_joint};
use crate::skeleton::Skeleton;

/// An easing curve for a transition: maps normalised time t in [0, 1] to
/// progress in [0, 1], `g(t^skew)` with `g(x) = x^p / (x^p + (1-x)^p)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Easing {
    /// Sharpness p (1 = linear, 2 ≈ smoothstep, 3 = snappy middle).
    pub power: f64,
    /// Time skew (< 1: fast start, > 1: slow start).
    pub skew: f64,
}

impl Easing {
    /// Progress at normalised time `t` (clamped to [0, 1]); monotone, 0 -> 0, 1 -> 1.
    pub fn apply(&self, t: f64) -> f64 {
        let x = t.clamp(0.0, 1.0).powf(self.skew);
        let a = x.powf(self.power);
        let b = (1.0 - x).powf(self.power);
        if a + b == 0.0 { x } else { a / (a + b) }
    }
}

/// Joint groups whose motion may start a little later than the others.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// Hips, spine, chest, neck, head.
    Trunk,
    /// Shoulders to hands.
    Arms,
    /// Thighs to toes.
    Legs,
}

/// The group a joint belongs to.
pub fn group_of(joint: usize) -> Group {
    match joint {
        j::SHOULDER_L..=j::HAND_R_END => Group::Arms,
        j::UPPER_LEG_L..=j::TOES_R_END => Group::Legs,
        _ => Group::Trunk,
    }
}

/// One synthetic performer's body and style.
#[derive(Debug, Clone, PartialEq)]
pub struct Performer {
    /// Name, e.g. `p1`; used as the directory name of its takes.
    pub name: String,
    /// Body height, metres (1.5..1.9).
    pub height_m: f64,
    /// Per-joint scale of the rest offset (bone length jitter, ≈ ±3 %,
    /// symmetric between left and right).
    pub bone_scale: [f64; N_JOINTS],
    /// Rest pose of the skeleton written for this performer.
    pub rest: RestPose,
    /// Multiplies each transition's base duration (before clamping to 0.6..2.0 s).
    pub tempo: f64,
    /// Easing of transitions.
    pub easing: Easing,
    /// Mean hold between basic motions, seconds (0.05..0.25).
    pub hold_s: f64,
    /// Posture angle scale (0.85..1.15).
    pub amplitude: f64,
    /// Per-occurrence posture angle jitter, standard deviation, degrees.
    pub angle_jitter_deg: f64,
    /// Per-frame rotation noise, degrees (0.5..1.0; smoothed over ≈ 0.08 s).
    pub noise_deg: f64,
    /// Start delay of each group as a fraction of a transition's duration
    /// (`[trunk, arms, legs]`, each 0..0.15).
    pub delay: [f64; 3],
}

impl Performer {
    /// A random performer. The rest pose does not affect any random draw, so two
    /// performers from equal generators differing only in `rest` move identically.
    pub fn random(name: &str, rng: &mut Rng, rest: RestPose) -> Performer {
        let height_m = rng.uniform(1.5, 1.9);
        let mut bone_scale = [1.0; N_JOINTS];
        for i in 0..N_JOINTS {
            let m = mirror_joint(i);
            if m < i {
                bone_scale[i] = bone_scale[m];
            } else if i != j::HIPS {
                bone_scale[i] = 1.0 + 0.03 * rng.uniform(-1.0, 1.0);
            }
        }
        let tempo = rng.uniform(0.75, 1.35);
        let easing = Easing {
            power: rng.uniform(1.6, 3.0),
            skew: rng.uniform(0.8, 1.25),
        };
        let hold_s = rng.uniform(0.05, 0.25);
        let amplitude = rng.uniform(0.85, 1.15);
        let angle_jitter_deg = rng.uniform(1.5, 3.5);
        let noise_deg = rng.uniform(0.5, 1.0);
        let delay = [
            rng.uniform(0.0, 0.08),
            rng.uniform(0.03, 0.15),
            rng.uniform(0.0, 0.1),
        ];
        Performer {
            name: name.to_string(),
            height_m,
            bone_scale,
            rest,
            tempo,
            easing,
            hold_s,
            amplitude,
            angle_jitter_deg,
            noise_deg,
            delay,
        }
    }

    /// The performer's skeleton in its own rest pose (centimetres).
    pub fn skeleton(&self) -> Skeleton {
        skeleton::build_skeleton(self.height_m, &self.bone_scale, self.rest)
    }

    /// The performer's skeleton in the arms-down reference pose.
    pub fn reference_skeleton(&self) -> Skeleton {
        skeleton::build_skeleton(self.height_m, &self.bone_scale, RestPose::ArmsDown)
    }

    /// Delay fraction of a group.
    pub fn delay_of(&self, g: Group) -> f64 {
        match g {
            Group::Trunk => self.delay[0],
            Group::Arms => self.delay[1],
            Group::Legs => self.delay[2],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn easing_is_monotone() {
        for e in [
            Easing {
                power: 1.6,
                skew: 0.8,
            },
            Easing {
                power: 3.0,
                skew: 1.25,
            },
        ] {
            assert_eq!(e.apply(0.0), 0.0);
            assert!((e.apply(1.0) - 1.0).abs() < 1e-12);
            let mut last = 0.0;
            for k in 1..=100 {
                let v = e.apply(k as f64 / 100.0);
                assert!(v >= last);
                last = v;
            }
        }
    }

    #[test]
    fn ranges() {
        let mut r = Rng::new(5);
        for k in 0..50 {
            let p = Performer::random(&format!("p{k}"), &mut r, RestPose::TPose);
            assert!((1.5..1.9).contains(&p.height_m));
            assert!((0.85..1.15).contains(&p.amplitude));
            assert_eq!(p.bone_scale[j::UPPER_ARM_L], p.bone_scale[j::UPPER_ARM_R]);
            assert!(p.bone_scale.iter().all(|s| (0.97..=1.03).contains(s)));
        }
    }
}
