//! Train, search, segment and export end to end on synthetic performers.

mod common;

use buyofu::engine::{self, SearchOptions, SegmentOptions, TrainOptions};
use buyofu::features::Part;
use buyofu::ingest::{ImportOptions, datasets::Dataset};
use buyofu::segment::{SegmentParams, agreement, segment_take};
use buyofu::store::{MotionSource, Store};
use buyofu::synth::{SynthParams, generate, write_set};
use common::Cli;

fn synth_db(dir: &std::path::Path) -> (std::path::PathBuf, buyofu::synth::SynthSet) {
    common::synth_db(dir, 3)
}

#[test]
fn search_json_contract_and_ranking() {
    let dir = tempfile::tempdir().unwrap();
    let (db, _) = synth_db(dir.path());
    let t = Cli::new().db(&db).args(["train", "--json"]).json();
    assert!(t["pairs"].as_u64().unwrap() > 10 && t["words"].as_u64().unwrap() >= 10);
    assert_eq!(t["training_motions"], 120);
    assert!(t["took_ms"].as_f64().unwrap() > 0.0);
    let v = Cli::new()
        .db(&db)
        .args([
            "search",
            "mae geri kamae xyzzy",
            "--json",
            "--explain",
            "--top",
            "5",
        ])
        .json();
    assert_eq!(v["query"], "mae geri kamae xyzzy");
    assert_eq!(v["unknown_words"][0], "xyzzy");
    assert!(
        v["pairs"]
            .as_array()
            .unwrap()
            .iter()
            .any(|p| p == &serde_json::json!(["geri", "mae"]))
    );
    let hits = v["hits"].as_array().unwrap();
    assert_eq!(hits.len(), 5);
    for (i, h) in hits.iter().enumerate() {
        assert_eq!(h["rank"], i + 1);
        for k in [
            "motion",
            "take",
            "take_path",
            "collection",
            "performer",
            "start_frame",
            "end_frame",
            "part",
            "name",
            "source",
            "score",
            "explain",
        ] {
            assert!(h.get(k).is_some(), "hit lacks {k}");
        }
        assert_eq!(h["source"], "manual");
        assert!(h["explain"][0]["weight"].as_f64().unwrap() > 0.0);
    }
    // The best hit is a kick, and scores descend.
    assert!(
        hits[0]["name"].as_str().unwrap().contains("mae geri"),
        "{}",
        hits[0]["name"]
    );
    let scores: Vec<f64> = hits.iter().map(|h| h["score"].as_f64().unwrap()).collect();
    assert!(scores.windows(2).all(|w| w[0] >= w[1]));
    // Baseline method and a part.
    Cli::new()
        .db(&db)
        .args([
            "search",
            "jodan uke",
            "--method",
            "baseline",
            "--part",
            "right-arm",
            "--json",
        ])
        .ok();
    // Usage errors exit 2, work errors 1.
    Cli::new()
        .db(&db)
        .args(["search", "x", "--part", "tail"])
        .fails(2);
    let empty = dir.path().join("empty.db");
    let err = Cli::new().db(&empty).args(["search", "x"]).fails(1);
    // A missing database is not created by a search.
    assert!(err.contains("no database"), "{err}");
    assert!(!empty.exists());
}

#[test]
fn segmentation_finds_true_boundaries_on_synthetic_takes() {
    let set = generate(&SynthParams {
        seed: 5,
        ..Default::default()
    });
    let dir = tempfile::tempdir().unwrap();
    write_set(&set, dir.path()).unwrap();
    let prepared = buyofu::ingest::prepare(
        &[dir.path().to_path_buf()],
        &ImportOptions {
            dataset: Some(Dataset::Synth),
            ..Default::default()
        },
        &|| {},
    )
    .unwrap();
    let mut best = Vec::new();
    for t in &prepared {
        let truth = &set
            .takes
            .iter()
            .find(|s| s.name == t.stem)
            .unwrap()
            .segments;
        let cands = segment_take(&t.frames, Part::Whole, &SegmentParams::default());
        for s in truth {
            let b = cands
                .iter()
                .map(|c| agreement((c.start, c.end), (s.start_frame, s.end_frame)))
                .fold(f64::MIN, f64::max);
            best.push(b);
        }
    }
    let mean = best.iter().sum::<f64>() / best.len() as f64;
    eprintln!(
        "best-candidate agreement over {} true motions: mean {mean:.3}",
        best.len()
    );
    assert!(mean >= 0.8, "mean best agreement {mean}");
}

#[test]
fn segment_search_export_reimport() {
    let dir = tempfile::tempdir().unwrap();
    let (db, _) = synth_db(dir.path());
    let mut store = Store::open(&db).unwrap();
    engine::train(
        &mut store,
        &TrainOptions {
            parts: vec![Part::Whole, Part::RightArm],
            ..Default::default()
        },
    )
    .unwrap();
    let s = engine::segment(&mut store, &SegmentOptions::default()).unwrap();
    assert_eq!(s.takes, 28);
    assert!(s.candidates > 1000);
    // Running it again replaces the candidates.
    let again = engine::segment(&mut store, &SegmentOptions::default()).unwrap();
    assert_eq!(again.candidates, s.candidates);
    let n_auto = store
        .motions(&buyofu::store::MotionFilter {
            source: Some(MotionSource::Auto),
            ..Default::default()
        })
        .unwrap()
        .len();
    assert_eq!(n_auto, s.candidates);
    let opts = SearchOptions {
        source: Some(MotionSource::Auto),
        top: 5,
        ..Default::default()
    };
    let out = engine::search(&store, "mae geri", &opts).unwrap();
    assert_eq!(out.hits.len(), 5);
    assert!(
        out.hits
            .iter()
            .all(|h| h.source == MotionSource::Auto && h.name.is_none())
    );
    // Suppression: no two hits of one take overlap by more than the threshold.
    for (i, a) in out.hits.iter().enumerate() {
        for b in &out.hits[i + 1..] {
            if a.take == b.take {
                let g = agreement(
                    (a.start_frame as usize, a.end_frame as usize),
                    (b.start_frame as usize, b.end_frame as usize),
                );
                assert!(g <= 0.5, "near copies {a:?} {b:?}");
            }
        }
    }
    // A strong duration prior ranks first the candidates whose length suits the
    // query's training motions best.
    let manual = store
        .motions(&buyofu::store::MotionFilter {
            source: Some(MotionSource::Manual),
            ..Default::default()
        })
        .unwrap();
    let secs_of = |m: &buyofu::store::MotionRecord| {
        let fps = store.take(m.take).unwrap().unwrap().fps;
        (m.end_frame + 1 - m.start_frame) as f64 / fps
    };
    let named: Vec<&buyofu::store::MotionRecord> =
        manual.iter().filter(|m| m.name.is_some()).collect();
    let names: Vec<&str> = named.iter().map(|m| m.name.as_deref().unwrap()).collect();
    let secs: Vec<f64> = named.iter().map(|m| secs_of(m)).collect();
    let prior = buyofu::index::DurationPrior::fit("mae geri", &names, &secs).unwrap();
    let autos = store
        .motions(&buyofu::store::MotionFilter {
            source: Some(MotionSource::Auto),
            ..Default::default()
        })
        .unwrap();
    let best_pen = autos
        .iter()
        .map(|m| prior.penalty(secs_of(m)))
        .fold(f64::INFINITY, f64::min);
    let strong = engine::search(
        &store,
        "mae geri",
        &SearchOptions {
            rank: buyofu::rank::RankParams {
                fusion: buyofu::rank::Fusion {
                    duration_prior: 1e4,
                    ..Default::default()
                },
                suppress: None,
                ..Default::default()
            },
            ..opts.clone()
        },
    )
    .unwrap();
    let top = autos
        .iter()
        .find(|m| m.id == strong.hits[0].motion)
        .unwrap();
    let top_pen = prior.penalty(secs_of(top));
    assert!(top_pen <= best_pen + 1e-2, "top {top_pen} best {best_pen}");
    let without_prior = SearchOptions {
        rank: buyofu::rank::RankParams {
            fusion: buyofu::rank::Fusion {
                duration_prior: 0.0,
                ..Default::default()
            },
            ..Default::default()
        },
        ..opts.clone()
    };
    let plain = engine::search(&store, "mae geri", &without_prior).unwrap();
    let plain_pen = autos
        .iter()
        .find(|m| m.id == plain.hits[0].motion)
        .map(|m| prior.penalty(secs_of(m)))
        .unwrap();
    eprintln!(
        "duration penalty of the top hit: {plain_pen:.3} without the prior, {top_pen:.3} with"
    );
    // Export the best hit from its BVH source and as a standard skeleton; both re-import.
    let h = &out.hits[0];
    let src = dir.path().join("hit.bvh");
    let e = engine::export::export(&store, h.motion, &src, false).unwrap();
    assert_eq!(e.skeleton, "source");
    assert_eq!(e.frames as i64, h.end_frame - h.start_frame + 1);
    let back = buyofu::formats::read_bvh(&src, &Default::default()).unwrap();
    assert_eq!(back.motion.n_frames as i64, h.end_frame - h.start_frame + 1);
    let frames = store.take_frames(h.take).unwrap();
    let std_take =
        engine::export::standard_take(&frames, h.start_frame as usize, h.end_frame as usize);
    let path = dir.path().join("std.bvh");
    let mut f = std::fs::File::create(&path).unwrap();
    buyofu::formats::bvh_write::write_bvh(&std_take, &mut f).unwrap();
    drop(f);
    let back = buyofu::formats::read_bvh(&path, &Default::default()).unwrap();
    let st = buyofu::standardise::standardise(&back, &Default::default(), None).unwrap();
    assert_eq!(st.body_map, "buyofu");
    let mut worst = 0.0f64;
    for fr in 0..st.n_frames {
        for p in buyofu::skeleton::standard_body::Point::ALL {
            worst = worst
                .max((st.point(fr, p) - frames.point(h.start_frame as usize + fr, p)).length());
        }
    }
    assert!(
        worst < 2e-3,
        "standard-skeleton export moved a point by {worst} m"
    );
    Cli::new()
        .db(&db)
        .args([
            "import",
            "--collection",
            "clips",
            src.to_str().unwrap(),
            path.to_str().unwrap(),
        ])
        .ok();
}

/// A dictionary round-trips through the store bit for bit, T-norm statistics
/// included; a partial load holds exactly the asked columns; a lost column is a
/// typed error.
#[test]
fn a_dictionary_round_trips_through_the_store_bit_for_bit() {
    use buyofu::features::{FeatureParams, PartFrames};
    use buyofu::index::stored::{BlobKey, Needed};
    use buyofu::index::{Config, Dictionary, Model};
    use buyofu::rank::training::TrainingInfo;
    use buyofu::standardise::{StandardiseParams, standardise};
    use buyofu::store::{OpenMode, StoreError, StoredIndex};
    use buyofu::words::ClassMode;
    let set = generate(&SynthParams {
        seed: 5,
        performers: 2,
        takes_per_performer: 3,
        unlabelled_takes_per_performer: 0,
        ..Default::default()
    });
    let params = FeatureParams::default();
    let frames: Vec<PartFrames> = set
        .takes
        .iter()
        .map(|t| standardise(&t.take, &StandardiseParams::default(), None).unwrap())
        .map(|st| PartFrames::new(&st, Part::Whole, &params))
        .collect();
    let (names, x) = common::synth_rows::labelled_rows(&set, &frames);
    let dim = frames[0].dim();
    let config = Config::default_v();
    let model = Model::train(&config, &names, &x, dim).unwrap();
    let dict = Dictionary::compute(&model, &x, dim).unwrap();
    assert!(dict.rows() > 10 && dict.cols() > 2);
    let cohorts: Vec<usize> = dict
        .to_blobs()
        .iter()
        .filter(|(k, _)| matches!(k, BlobKey::Cohort(_)))
        .map(|(_, b)| u64::from_le_bytes(b[..].try_into().unwrap()) as usize)
        .collect();
    assert!(cohorts.iter().any(|&c| c > 0), "stats must be exercised");
    let ids: Vec<i64> = (1..=dict.rows() as i64).collect();
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("d.db");
    let mut store = Store::open_with(&db, OpenMode::Create).unwrap();
    let info = TrainingInfo {
        version: TrainingInfo::VERSION,
        features: params.clone(),
        config,
        from: Vec::new(),
        training_motions: names.len(),
        units: Default::default(),
        pairs: 0,
        classes: model.classes().len(),
        words: model.vocabulary().len(),
        dim,
        total_d: model.total_d(),
    };
    store
        .replace_indexes(&[StoredIndex {
            part: Part::Whole,
            info,
            model: model.clone(),
            ids: ids.clone(),
            dictionary: dict.clone(),
        }])
        .unwrap();
    drop(store);
    let store = Store::open(&db).unwrap();
    let (back, back_ids) = store.dictionary(Part::Whole, &model, None).unwrap();
    assert_eq!(back_ids, ids);
    assert_eq!(back, dict);
    // Bit for bit: every blob, columns and statistics, byte-identical.
    assert_eq!(back.to_blobs(), dict.to_blobs());
    // Only the asked columns (and every mode's statistics).
    let all_modes = [ClassMode::Words, ClassMode::Pairs, ClassMode::DirectedPairs];
    let some = Needed::whole(&[0, 2], &all_modes);
    let (part, _) = store.dictionary(Part::Whole, &model, Some(some)).unwrap();
    assert!(part.has_columns(&[0, 2]) && !part.has_columns(&[1]));
    for j in [0, 2] {
        let bits = |d: &Dictionary| d.column(j).iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&part), bits(&dict), "column {j}");
    }
    // One mode's statistics only: that mode's come back whole, the others empty.
    // A prefix column: its first rows only, exactly the stored values.
    let prefix = Needed {
        prefix_columns: &[1],
        prefix_rows: 3,
        ..Needed::whole(&[0], &all_modes)
    };
    let (pre, _) = store.dictionary(Part::Whole, &model, Some(prefix)).unwrap();
    assert_eq!(pre.column(1), &dict.column(1)[..3]);
    assert_eq!(pre.column(0), dict.column(0));
    assert!(!pre.has_columns(&[0, 1]) && pre.has_columns_at(&[0, 1], 2));
    assert!(!pre.has_columns_at(&[0, 1], 3) && pre.has_columns_at(&[0], 3));
    let pairs_only = Needed::whole(&[0], &[ClassMode::Pairs]);
    let (one, _) = store
        .dictionary(Part::Whole, &model, Some(pairs_only))
        .unwrap();
    assert_eq!(one.stats(ClassMode::Pairs), dict.stats(ClassMode::Pairs));
    for m in [ClassMode::Words, ClassMode::DirectedPairs] {
        assert!(
            one.stats(m).mean.is_empty() && one.stats(m).cohort == 0,
            "{m:?}"
        );
    }
    // A lost column the load needs: a typed error, no panic.
    drop(store);
    {
        let c = rusqlite::Connection::open(&db).unwrap();
        c.execute("DELETE FROM dict_columns WHERE col = 1", [])
            .unwrap();
    }
    let store = Store::open(&db).unwrap();
    let e = store.dictionary(Part::Whole, &model, None).unwrap_err();
    assert!(matches!(e, StoreError::Corrupt(_)), "{e}");
    assert!(store.dictionary(Part::Whole, &model, Some(some)).is_ok());
}
