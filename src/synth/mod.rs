//! Synthetic labelled performers for tests and the demo (no licensed data).
//!
//! A *basic motion* is a transition "start posture -> end posture" between named
//! karate-like postures (`postures`), e.g. `hikite -> chudan tsuki`. Performers
//! (`performer`) differ in body size, timing, amplitude, noise, facing and floor
//! position; takes (`takes`) chain basic motions along the transition graph and
//! keep the true frame boundaries; `labels` writes a set to disk as BVH files
//! plus TSV label files.
//!
//! Units and frames: centimetres, y up, +x is the body's LEFT, the rest pose
//! faces +z. Postures are local rotations relative to an arms-down reference
//! skeleton; T-pose performers get them through a fixed per-joint rest
//! correction (`skeleton::to_rest`), so the same motion gives the same global
//! joint positions on both rest poses.
//!
//! Everything is deterministic for a seed: the same [`SynthParams`] give
//! byte-identical files.

pub mod families;
pub mod gltf_write;
pub mod labels;
pub mod performer;
pub mod pose;
pub mod postures;
pub mod rng;
pub mod sensors;
pub mod skeleton;
pub mod takes;

pub use labels::{WrittenSet, write_set};
pub use performer::Performer;
pub use skeleton::RestPose;
pub use takes::{Segment, SynthTake};

use rng::Rng;

/// Which rest pose each performer's skeleton uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RestChoice {
    /// Alternate: performers 1, 3, ... arms-down; 2, 4, ... T-pose.
    Alternate,
    /// Everyone arms-down.
    AllArmsDown,
    /// Everyone in T-pose.
    AllTPose,
}

/// Parameters of a synthetic set.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthParams {
    /// Seed of everything.
    pub seed: u64,
    /// Number of performers (`p1`, `p2`, ...).
    pub performers: usize,
    /// Labelled takes per performer.
    pub takes_per_performer: usize,
    /// Basic motions per labelled take.
    pub motions_per_take: usize,
    /// Long unlabelled takes per performer (segments kept in `truth.tsv`).
    pub unlabelled_takes_per_performer: usize,
    /// Basic motions per unlabelled take.
    pub motions_per_unlabelled_take: usize,
    /// Frames per second (30 by default; 120 also works).
    pub fps: f64,
    /// Rest poses of the performers.
    pub rest: RestChoice,
}

impl Default for SynthParams {
    fn default() -> Self {
        SynthParams {
            seed: 1,
            performers: 4,
            takes_per_performer: 6,
            motions_per_take: 5,
            unlabelled_takes_per_performer: 1,
            motions_per_unlabelled_take: 20,
            fps: 30.0,
            rest: RestChoice::Alternate,
        }
    }
}

/// A generated set of takes.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthSet {
    /// Labelled takes first (per performer), then unlabelled ones.
    pub takes: Vec<SynthTake>,
    /// The performers, in order.
    pub performers: Vec<Performer>,
}

/// Random stream tags.
const TAG_PERFORMER: u64 = 0;
const TAG_LABELLED: u64 = 1;
const TAG_UNLABELLED: u64 = 2;

/// The rest pose of performer `i` (0-based) under `choice`.
pub fn rest_of(choice: RestChoice, i: usize) -> RestPose {
    match choice {
        RestChoice::AllArmsDown => RestPose::ArmsDown,
        RestChoice::AllTPose => RestPose::TPose,
        RestChoice::Alternate if i.is_multiple_of(2) => RestPose::ArmsDown,
        RestChoice::Alternate => RestPose::TPose,
    }
}

/// Generates the set. Each performer and each take draws from its own stream
/// derived from `seed`, so changing the number of takes does not change the
/// performers.
pub fn generate(params: &SynthParams) -> SynthSet {
    let mut performers = Vec::with_capacity(params.performers);
    let mut labelled = Vec::new();
    let mut unlabelled = Vec::new();
    for i in 0..params.performers {
        let name = format!("p{}", i + 1);
        let mut prng = Rng::derive(params.seed, &[TAG_PERFORMER, i as u64]);
        let performer = Performer::random(&name, &mut prng, rest_of(params.rest, i));
        let mut usage = vec![0usize; postures::TRANSITIONS.len()];
        for (tag, count, motions, out, kind) in [
            (
                TAG_LABELLED,
                params.takes_per_performer,
                params.motions_per_take,
                &mut labelled,
                "take",
            ),
            (
                TAG_UNLABELLED,
                params.unlabelled_takes_per_performer,
                params.motions_per_unlabelled_take,
                &mut unlabelled,
                "long",
            ),
        ] {
            for k in 0..count {
                let mut rng = Rng::derive(params.seed, &[tag, i as u64, k as u64]);
                let plan = takes::plan_sequence(&mut rng, motions, &mut usage);
                let (take, segments) = takes::perform(&performer, &plan, params.fps, &mut rng);
                out.push(SynthTake {
                    name: format!("{name}_{kind}{:02}", k + 1),
                    performer: name.clone(),
                    take,
                    segments,
                    labelled: tag == TAG_LABELLED,
                });
            }
        }
        performers.push(performer);
    }
    labelled.extend(unlabelled);
    SynthSet {
        takes: labelled,
        performers,
    }
}
