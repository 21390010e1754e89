//! Small synthetic sets and their training rows, shared by the tests and the benches
//! (`benches/common` includes this file by path).

use buyofu::features::PartFrames;
use buyofu::skeleton::Take;
use buyofu::synth::postures::TRANSITIONS;
use buyofu::synth::rng::Rng;
use buyofu::synth::skeleton::RestPose;
use buyofu::synth::{Performer, Segment, SynthParams, SynthSet, generate, takes};

/// A random performer (seed `seed`) with the arms-down rest pose and its T-pose
/// twin each performing the same plan of `motions` motions at 30 fps (plan seed
/// `plan_seed`, performance seed `perform_seed`): the arms-down take first.
pub fn rest_pose_twins(
    seed: u64,
    plan_seed: u64,
    motions: usize,
    perform_seed: u64,
) -> [(Take, Vec<Segment>); 2] {
    let a = Performer::random("pa", &mut Rng::new(seed), RestPose::ArmsDown);
    let mut t = a.clone();
    t.rest = RestPose::TPose;
    let plan = takes::plan_sequence(
        &mut Rng::new(plan_seed),
        motions,
        &mut vec![0; TRANSITIONS.len()],
    );
    [a, t].map(|p| takes::perform(&p, &plan, 30.0, &mut Rng::new(perform_seed)))
}

/// One performer's `takes` labelled takes (default synthesis otherwise).
pub fn one_performer(takes: usize) -> SynthSet {
    generate(&SynthParams {
        performers: 1,
        takes_per_performer: takes,
        unlabelled_takes_per_performer: 0,
        ..Default::default()
    })
}

/// The names and row-major feature vectors (`frames[i]` of take i) of every
/// labelled segment of the set's labelled takes, in take order.
pub fn labelled_rows<'a>(set: &'a SynthSet, frames: &[PartFrames]) -> (Vec<&'a str>, Vec<f32>) {
    let dim = frames[0].dim();
    let (mut names, mut x) = (Vec::new(), Vec::new());
    for (t, f) in set.takes.iter().zip(frames).filter(|(t, _)| t.labelled) {
        for s in &t.segments {
            let mut v = vec![0.0; dim];
            f.vector_into(s.start_frame, s.end_frame, &mut v).unwrap();
            x.extend(v);
            names.push(s.name.as_str());
        }
    }
    (names, x)
}

/// One sensor session over the first `takes` takes of `set`: one placement for
/// all (attachment seed `seed`, offsets 3-8 cm from the joint, as on the skin),
/// each take its own noise (seed = its index; `noise_mm` per axis, `noise_deg`
/// per rotation axis).
pub fn sensor_session(
    set: &SynthSet,
    takes: usize,
    seed: u64,
    noise_mm: f64,
    noise_deg: f64,
) -> Vec<buyofu::synth::sensors::Simulated> {
    use buyofu::synth::sensors::{SimParams, simulate};
    set.takes
        .iter()
        .take(takes)
        .enumerate()
        .map(|(i, t)| {
            let p = SimParams {
                seed,
                offset_m: 0.08,
                offset_min_m: 0.03,
                noise_seed: Some(i as u64),
                noise_mm,
                noise_deg,
                ..Default::default()
            };
            simulate(&t.take, None, &p).expect("simulate a synthetic take")
        })
        .collect()
}
