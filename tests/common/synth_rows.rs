//! Small synthetic sets and their training rows, shared by the tests and the benches
//! (`benches/common` includes this file by path).

use buyofu::features::PartFrames;
use buyofu::synth::{SynthParams, SynthSet, generate};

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
