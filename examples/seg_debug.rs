use buyofu::eval::{Protocol, protocols};
use buyofu::features::Part;
use buyofu::segment::{SegmentParams, boundaries, segment_take};
fn main() {
    let set = protocols::load(Protocol::Mocap6, std::path::Path::new("../shared/data")).unwrap();
    for t in &set.takes {
        for mf in [false, true] {
            let p = SegmentParams {
                multi_focus: mf,
                ..Default::default()
            };
            let b = boundaries(&t.frames, Part::Whole, &p);
            let c = segment_take(&t.frames, Part::Whole, &p);
            println!(
                "{} mf={mf} frames {} boundaries {} first {:?} candidates {}",
                t.stem,
                t.frames.n_frames,
                b.len(),
                &b[..b.len().min(12)],
                c.len()
            );
        }
    }
}
