//! Importing all of `../shared/data` (skipped with a reason when it is absent).

mod common;

use buyofu::ingest::{ImportOptions, datasets::Dataset, import};
use buyofu::store::Store;

#[test]
fn import_all_shared_data_with_expected_counts() {
    let Some(d) = common::shared_data() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("all.db");
    let mut store = Store::open(&db).unwrap();
    let t0 = std::time::Instant::now();
    let cases = [
        (
            "bandai",
            Dataset::Bandai,
            d.join("bandai-namco"),
            594u64,
            594u64,
        ),
        ("hdm05", Dataset::Hdm05, d.join("hdm05/amc"), 287, 287),
        ("mocap6", Dataset::Mocap6, d.join("cmu-mocap6/amc"), 5, 30),
    ];
    for (name, ds, path, takes, motions) in cases {
        let opts = ImportOptions {
            collection: name.into(),
            dataset: Some(ds),
            ..Default::default()
        };
        let s = import(&mut store, &[path], &opts, &|| {}).unwrap();
        assert_eq!(s.takes_added, takes, "{name}");
        assert_eq!(s.basic_motions_added, motions, "{name}");
    }
    let secs = t0.elapsed().as_secs_f64();
    let cols = store.collections(None).unwrap();
    let perf: Vec<(String, Vec<String>)> = cols
        .iter()
        .map(|c| (c.name.clone(), c.performers.clone()))
        .collect();
    eprintln!(
        "imported all shared data in {secs:.1} s; database {} bytes; performers {perf:?}",
        store.file_bytes()
    );
    let hdm = cols.iter().find(|c| c.name == "hdm05").unwrap();
    assert_eq!(hdm.performers, vec!["bd", "bk", "dg", "mm", "tr"]);
    let bandai = cols.iter().find(|c| c.name == "bandai").unwrap();
    assert!(bandai.performers.len() >= 3, "{:?}", bandai.performers);
    // Every named motion has words, and mocap6 segment names split into words.
    let motions = store.motions(&Default::default()).unwrap();
    assert!(
        motions
            .iter()
            .all(|m| m.name.is_some() && !m.words.is_empty())
    );
    assert!(
        motions
            .iter()
            .any(|m| m.words == vec!["toe", "touch", "one", "hand"]),
        "mocap6 ToeTouchOneHand"
    );
}
