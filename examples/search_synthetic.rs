//! A runnable tour of the library: `cargo run --release --example search_synthetic [QUERY]`.
//!
//! Synthesises performers into a temporary folder, imports and trains, then
//! answers QUERY (default "hikite chudan tsuki") over the labelled motions and,
//! after segmenting the long takes, over the automatic candidates.

use buyofu::{Dataset, ImportOptions, MotionSource, OpenMode, SearchOptions, Store};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let query = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "hikite chudan tsuki".to_string());
    let dir = std::env::temp_dir().join(format!("buyofu-example-{}", std::process::id()));
    let takes = dir.join("takes");
    let set = buyofu::synth::generate(&buyofu::synth::SynthParams::default());
    buyofu::synth::write_set(&set, &takes)?;
    let mut store = Store::open_with(&dir.join("library.db"), OpenMode::Create)?;
    let opts = ImportOptions {
        dataset: Some(Dataset::Synth),
        ..Default::default()
    };
    let imported = buyofu::import(&mut store, &[takes], &opts)?;
    let trained = buyofu::train(&mut store, &Default::default())?;
    println!(
        "imported {} takes; trained {} word pairs on {} labelled motions",
        imported.takes_added, trained.pairs, trained.training_motions
    );
    let segmented = buyofu::segment(&mut store, &Default::default())?;
    println!(
        "segmented the long takes into {} candidates",
        segmented.candidates
    );
    for source in [MotionSource::Manual, MotionSource::Auto] {
        let opts = SearchOptions {
            source: Some(source),
            top: 3,
            ..Default::default()
        };
        let out = buyofu::search(&store, &query, &opts)?;
        println!("`{query}` over {source} motions:");
        for h in &out.hits {
            println!(
                "  {}. {} ({} frames {}..{}) score {:.2}",
                h.rank, h.label, h.take_stem, h.start_frame, h.end_frame, h.score
            );
        }
    }
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}
