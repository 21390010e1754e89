//! Takes: chains of basic motions along the transition graph, with their true
//! frame boundaries.
//!
//! Timeline of a take with motions m_1..m_n between posture occurrences
//! P_0..P_n: an initial hold at P_0, then for each motion its moving frames
//! followed by a hold (≥ 1 frame) at its end posture. Segments partition the
//! take: segment i runs from the middle of the hold before m_i to the middle of
//! the hold after it (the first starts at frame 0, the last ends at the last
//! frame), so each segment contains its start and end posture frames.
//!
//! Global frame: y up; at facing 0 the body faces +z with its left at +x. Each
//! take has a random facing (yaw about +y) and floor position; the hips height
//! is solved per frame so the lowest foot point touches the floor y = 0.

use glam::{DQuat, DVec3};

use super::performer::{Performer, group_of};
use super::postures::{Posture, TRANSITIONS, posture};
use super::rng::Rng;
use super::skeleton::{self, ANKLE_HEIGHT, N_JOINTS, is_end_site, j};
use crate::skeleton::{Motion, SourceFormat, Take};

/// One basic motion inside a take: frames `start_frame..=end_frame` (0-based,
/// inclusive), labelled `name` (`"<start posture> -> <end posture>"`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Segment {
    /// First frame, 0-based.
    pub start_frame: usize,
    /// Last frame, 0-based, inclusive.
    pub end_frame: usize,
    /// Transition name.
    pub name: String,
}

/// A generated take with its ground truth.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthTake {
    /// File stem, unique within a set (e.g. `p1_take03`, `p2_long01`).
    pub name: String,
    /// Performer name (directory).
    pub performer: String,
    /// The take: centimetres (`metres_per_unit = Some(0.01)`), format BVH.
    pub take: Take,
    /// True boundaries, partitioning the take's frames in order.
    pub segments: Vec<Segment>,
    /// True for the labelled (training) takes; false for long takes whose
    /// segments are kept only for evaluation.
    pub labelled: bool,
}

/// Standing postures a take may start in, with their weights (`yoi`
/// transitions only occur at the start of a take).
pub const START_POSTURES: [(&str, f64); 3] = [("yoi", 2.0), ("kamae", 1.0), ("hikite", 1.0)];

/// Chooses `n_motions` transitions (indices into [`TRANSITIONS`]) forming a walk
/// on the graph. The start posture is drawn from [`START_POSTURES`]; each step
/// prefers transitions used less often so far (`usage`, updated), which
/// balances the labels.
pub fn plan_sequence(rng: &mut Rng, n_motions: usize, usage: &mut [usize]) -> Vec<usize> {
    assert_eq!(usage.len(), TRANSITIONS.len());
    let mut out = Vec::with_capacity(n_motions);
    let w: Vec<f64> = START_POSTURES.iter().map(|s| s.1).collect();
    let mut current = START_POSTURES[rng.weighted(&w)].0;
    for _ in 0..n_motions {
        let options: Vec<usize> = (0..TRANSITIONS.len())
            .filter(|&k| TRANSITIONS[k].from == current)
            .collect();
        let weights: Vec<f64> = options
            .iter()
            .map(|&k| 1.0 / (1.0 + usage[k] as f64).powi(2))
            .collect();
        let k = options[rng.weighted(&weights)];
        usage[k] += 1;
        out.push(k);
        current = TRANSITIONS[k].to;
    }
    out
}

/// One occurrence of a posture: the performer's amplitude and fresh jitter.
fn occurrence(p: &Posture, performer: &Performer, rng: &mut Rng) -> [DQuat; N_JOINTS] {
    let k = performer.amplitude * (1.0 + 0.03 * rng.normal());
    let jit = performer.angle_jitter_deg;
    p.map(|a| a * k + jit * rng.normal()).local_rotations()
}

/// Frames for a duration in seconds (at least `min`).
fn frames(seconds: f64, fps: f64, min: usize) -> usize {
    ((seconds * fps).round() as usize).max(min)
}

/// Performs the planned transitions: returns the take (in the performer's rest
/// pose) and its segments. Deterministic for a given generator state.
pub fn perform(
    performer: &Performer,
    plan: &[usize],
    fps: f64,
    rng: &mut Rng,
) -> (Take, Vec<Segment>) {
    assert!(fps > 0.0 && fps.is_finite());
    let h_cm = performer.height_m * 100.0;
    let facing = rng.uniform(0.0, std::f64::consts::TAU);
    let floor_x = rng.uniform(-150.0, 150.0);
    let floor_z = rng.uniform(-150.0, 150.0);

    // Posture occurrences (arms-down reference local rotations) and timing.
    let first = plan.first().map_or("yoi", |&k| TRANSITIONS[k].from);
    let mut keys = vec![occurrence(
        &posture(first).expect("posture"),
        performer,
        rng,
    )];
    let mut vias = Vec::with_capacity(plan.len());
    let mut moves = Vec::with_capacity(plan.len());
    let mut holds = Vec::with_capacity(plan.len());
    let hold = |rng: &mut Rng| frames(performer.hold_s * rng.uniform(0.5, 1.5), fps, 1);
    let initial_hold = frames(rng.uniform(0.2, 0.5), fps, 1);
    for &k in plan {
        let t = &TRANSITIONS[k];
        vias.push(
            t.via
                .map(|v| occurrence(&posture(v).expect("via"), performer, rng)),
        );
        keys.push(occurrence(&posture(t.to).expect("posture"), performer, rng));
        let d = (t.base_duration_s * performer.tempo * (0.08 * rng.normal()).exp()).clamp(0.6, 2.0);
        moves.push(frames(d, fps, 2));
        holds.push(hold(rng));
    }
    if let Some(last) = holds.last_mut() {
        *last = frames(rng.uniform(0.2, 0.5), fps, 1);
    }

    // Segment boundaries on the timeline.
    let mut segments = Vec::with_capacity(plan.len());
    let mut cursor = initial_hold; // first moving frame of the next motion
    let mut start = 0;
    for (i, &k) in plan.iter().enumerate() {
        let reached = cursor + moves[i] - 1; // frame where the end posture is reached
        let end = if i + 1 == plan.len() {
            reached + holds[i]
        } else {
            reached + holds[i] / 2
        };
        segments.push(Segment {
            start_frame: start,
            end_frame: end,
            name: TRANSITIONS[k].name(),
        });
        start = end + 1;
        cursor = reached + holds[i] + 1;
    }
    let n_frames = if plan.is_empty() { initial_hold } else { start };

    // Per-frame noise state (AR(1) per joint, smoothed over tau).
    let tau = 0.08;
    let alpha = (-1.0 / (fps * tau)).exp();
    let sigma = performer.noise_deg.to_radians() / 3f64.sqrt();
    let mut noise = [DVec3::ZERO; N_JOINTS];
    for n in noise.iter_mut() {
        *n = DVec3::new(rng.normal(), rng.normal(), rng.normal()) * sigma;
    }

    let reference = performer.reference_skeleton();
    let rest_skeleton = performer.skeleton();
    let ref_offsets: Vec<DVec3> = reference.joints.iter().map(|jt| jt.offset).collect();
    let rest_offsets: Vec<DVec3> = rest_skeleton.joints.iter().map(|jt| jt.offset).collect();
    let ankle_h = ANKLE_HEIGHT * h_cm;
    let yaw = DQuat::from_rotation_y(facing);
    let max_delay = performer.delay.iter().cloned().fold(0.0, f64::max);

    let mut rotations = Vec::with_capacity(n_frames * N_JOINTS);
    let mut translations = Vec::with_capacity(n_frames * N_JOINTS);
    let mut motion_idx = 0usize;
    let mut motion_start = initial_hold; // first moving frame of motion_idx
    for f in 0..n_frames {
        // Which motion/hold this frame is in, and normalised time t in [0, 1].
        while motion_idx < plan.len() && f >= motion_start + moves[motion_idx] + holds[motion_idx] {
            motion_start += moves[motion_idx] + holds[motion_idx];
            motion_idx += 1;
        }
        let mut local = [DQuat::IDENTITY; N_JOINTS];
        if plan.is_empty() || motion_idx >= plan.len() {
            local = keys[keys.len() - 1];
        } else if f < motion_start {
            local = keys[motion_idx];
        } else {
            let t = ((f - motion_start + 1) as f64 / moves[motion_idx] as f64).min(1.0);
            let (a, b, v) = (&keys[motion_idx], &keys[motion_idx + 1], &vias[motion_idx]);
            for i in 0..N_JOINTS {
                if is_end_site(i) {
                    continue;
                }
                let d = performer.delay_of(group_of(i));
                let tl = ((t - d) / (1.0 - max_delay)).clamp(0.0, 1.0);
                let s = performer.easing.apply(tl);
                local[i] = match v {
                    None => a[i].slerp(b[i], s),
                    Some(v) => a[i].slerp(v[i], s).slerp(v[i].slerp(b[i], s), s),
                };
            }
        }
        // Noise, facing.
        for i in 0..N_JOINTS {
            if is_end_site(i) {
                continue;
            }
            let e = DVec3::new(rng.normal(), rng.normal(), rng.normal());
            noise[i] = noise[i] * alpha + e * (sigma * (1.0 - alpha * alpha).sqrt());
            local[i] = (local[i] * DQuat::from_scaled_axis(noise[i])).normalize();
        }
        local[j::HIPS] = (yaw * local[j::HIPS]).normalize();

        // Ground contact on the reference skeleton (same global positions as the rest one).
        let mut tr = ref_offsets.clone();
        tr[j::HIPS] = DVec3::ZERO;
        let p = skeleton::global_positions(&reference, &local, &tr);
        let lowest = [
            p[j::FOOT_L].y - ankle_h,
            p[j::TOES_L].y,
            p[j::TOES_L_END].y,
            p[j::FOOT_R].y - ankle_h,
            p[j::TOES_R].y,
            p[j::TOES_R_END].y,
        ]
        .into_iter()
        .fold(f64::INFINITY, f64::min);
        let root = DVec3::new(floor_x, -lowest, floor_z);

        rotations.extend_from_slice(&skeleton::to_rest(&local, performer.rest));
        translations.push(root);
        translations.extend_from_slice(&rest_offsets[1..]);
    }

    let take = Take {
        skeleton: rest_skeleton,
        motion: Motion {
            n_frames,
            n_joints: N_JOINTS,
            rotations,
            translations,
        },
        fps,
        metres_per_unit: Some(0.01),
        format: SourceFormat::Bvh,
        warnings: Vec::new(),
    };
    (take, segments)
}
