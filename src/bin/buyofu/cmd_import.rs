//! `import`, `synth` and `demo`.

use crate::UsageError;
use crate::args::{DemoArgs, ImportArgs, SynthArgs};
use crate::output;
use anyhow::Context;
use buyofu::ingest::{self, ImportOptions, datasets::Dataset};
use buyofu::standardise::units::unit_by_name;
use buyofu::store::Store;
use std::path::{Path, PathBuf};

pub fn run(db: &Path, a: ImportArgs) -> anyhow::Result<()> {
    let mut opts = ImportOptions {
        collection: a.collection.clone(),
        dataset: a.dataset.map(Into::into),
        labels: a.labels.clone(),
        skeleton: a.skeleton.clone(),
        performer: a.performer.clone(),
        body_map: a.body_map.clone(),
        ..Default::default()
    };
    opts.read.lenient = a.lenient;
    opts.read.amc_fps = a.amc_fps;
    opts.allow_unmatched_labels = a.allow_unmatched_labels;
    if let Some(u) = &a.units {
        opts.standardise.metres_per_unit = Some(unit_by_name(u).ok_or_else(|| {
            UsageError(format!(
                "--units: expected one of {}, got `{u}`",
                buyofu::standardise::units::unit_names()
            ))
        })?);
    }
    if let Some(u) = &a.up {
        opts.standardise.up = Some(
            buyofu::skeleton::up_axis::SignedAxis::from_name(u).ok_or_else(|| {
                UsageError(format!(
                    "--up: expected +y, -y, +z, -z, +x or -x, got `{u}`"
                ))
            })?,
        );
    }
    opts.skip_bad = a.skip_bad;
    opts.skip_existing = a.skip_existing;
    opts.names_from_files = a.names_from_files.clone();
    opts.format = a.format.into();
    opts.sensor_map = a.sensor_map.clone();
    if opts.format == ingest::InputFormat::Sensors {
        return crate::cmd_sensors::import(db, &a, &opts);
    }
    let found = ingest::discover::discover_motion_files(&a.paths)?;
    for (p, why) in &found.skipped {
        eprintln!("buyofu: note: {}: {why}", p.display());
    }
    let n = found.files.len();
    let pb = output::progress(n as u64, "importing");
    let mut store = Store::open(db)?;
    let t0 = std::time::Instant::now();
    let summary = match buyofu::engine::register::import_and_index(
        &mut store,
        &a.paths,
        &opts,
        &|| pb.inc(1),
    ) {
        Ok(s) => s,
        Err(e) => {
            pb.finish_and_clear();
            if a.json {
                // Under --json the failure is JSON on stdout too (exit code 1).
                let failures = match &e {
                    ingest::IngestError::BadFiles { failures, .. } => failures.clone(),
                    _ => Vec::new(),
                };
                output::json(&serde_json::json!({
                    "error": e.to_string(),
                    "failures": failures,
                }))?;
            }
            return Err(e.into());
        }
    };
    pb.finish_and_clear();
    for w in &summary.warnings {
        eprintln!("buyofu: warning: {w}");
    }
    for s in &summary.skipped {
        eprintln!("buyofu: skipped: {}", s.reason);
    }
    if a.json {
        output::json(&summary)?;
    } else {
        crate::outln!(
            "imported {} takes, {} basic motions, {} frames into collection `{}` of {} in {:.1} s",
            summary.takes_added,
            summary.basic_motions_added,
            summary.frames_added,
            summary.collection,
            db.display(),
            t0.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

pub fn synth(a: SynthArgs) -> anyhow::Result<()> {
    let params = buyofu::synth::SynthParams {
        seed: a.seed,
        performers: a.performers,
        takes_per_performer: a.takes,
        ..Default::default()
    };
    let set = buyofu::synth::generate(&params);
    buyofu::synth::write_set(&set, &a.out)
        .with_context(|| format!("writing {}", a.out.display()))?;
    crate::outln!("wrote {} takes to {}", set.takes.len(), a.out.display());
    Ok(())
}

pub fn demo(a: DemoArgs) -> anyhow::Result<()> {
    use buyofu::engine::{self, SearchOptions, SegmentOptions, TrainOptions};
    use buyofu::store::MotionSource;
    let data = a.dir.join("data");
    let db = a.dir.join("buyofu-demo.db");
    for suffix in ["", "-wal", "-shm"] {
        let mut p = db.clone().into_os_string();
        p.push(suffix);
        let _ = std::fs::remove_file(PathBuf::from(p));
    }
    let params = buyofu::synth::SynthParams {
        seed: a.seed,
        ..Default::default()
    };
    let set = buyofu::synth::generate(&params);
    if data.exists() {
        std::fs::remove_dir_all(&data).with_context(|| format!("clearing {}", data.display()))?;
    }
    buyofu::synth::write_set(&set, &data).with_context(|| format!("writing {}", data.display()))?;
    let labelled = set.takes.iter().filter(|t| t.labelled).count();
    crate::outln!(
        "1. synthesised {} takes of {} performers in {} ({} labelled, {} long unlabelled)",
        set.takes.len(),
        params.performers,
        data.display(),
        labelled,
        set.takes.len() - labelled
    );
    let mut store = Store::open(&db)?;
    let opts = ImportOptions {
        collection: "demo".into(),
        dataset: Some(Dataset::Synth),
        ..Default::default()
    };
    let s = ingest::import(&mut store, std::slice::from_ref(&data), &opts, &|| {})?;
    crate::outln!(
        "2. imported {} takes, {} basic motions, {} frames into {}",
        s.takes_added,
        s.basic_motions_added,
        s.frames_added,
        db.display()
    );
    for c in store.collections(None)? {
        crate::outln!(
            "   collection `{}`: {} takes, {} basic motions, {} frames, performers {}",
            c.name,
            c.takes,
            c.basic_motions,
            c.frames,
            c.performers.join(", ")
        );
    }
    let t = engine::train(&mut store, &TrainOptions::default())?;
    crate::outln!(
        "3. trained on {} labelled motions: {} word pairs, {} words ({:.0} ms)",
        t.training_motions,
        t.pairs,
        t.words,
        t.took_ms
    );
    let seg = engine::segment(&mut store, &SegmentOptions::default())?;
    crate::outln!(
        "4. segmented {} takes into {} candidates ({:.0} ms)",
        seg.takes,
        seg.candidates,
        seg.took_ms
    );
    for q in [
        "hikite chudan tsuki",
        "jodan uke",
        "mae geri",
        "gedan barai",
    ] {
        let out = engine::search(
            &store,
            q,
            &SearchOptions {
                top: 3,
                source: Some(MotionSource::Auto),
                ..Default::default()
            },
        )?;
        crate::outln!(
            "   search `{q}` over auto candidates ({:.3} ms):",
            out.took_ms
        );
        for h in &out.hits {
            let stem = std::path::Path::new(&h.take_path)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let truth = set
                .takes
                .iter()
                .find(|t| t.name == stem)
                .and_then(|t| {
                    t.segments
                        .iter()
                        .map(|sg| {
                            (
                                buyofu::segment::agreement(
                                    (sg.start_frame, sg.end_frame),
                                    (h.start_frame as usize, h.end_frame as usize),
                                ),
                                &sg.name,
                            )
                        })
                        .max_by(|x, y| x.0.total_cmp(&y.0))
                })
                .map(|(a, n)| format!("true motion `{n}`, agreement {a:.2}"))
                .unwrap_or_default();
            crate::outln!(
                "     {}. {} frames {}..={} score {:.3}  ({truth})",
                h.rank,
                stem,
                h.start_frame,
                h.end_frame,
                h.score
            );
        }
    }
    crate::outln!(
        "   try: buyofu --db {} search \"chudan tsuki\" --explain",
        db.display()
    );
    Ok(())
}
