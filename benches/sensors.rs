//! Sensor import speed: read (text parse) + calibrate + joint centres +
//! standardise, frames per second, on virtual sensors (5 mm / 1 degree noise,
//! 3-8 cm offsets) attached to synthetic takes. `per_take`: each take
//! calibrated alone; `session`: four takes calibrated once together.
use buyofu::formats::ReadOptions;
use buyofu::formats::sensors::{SensorMap, parse_sensors, write_sensors};
use buyofu::standardise::StandardiseParams;
use buyofu::standardise::calibration::{CalibrationParams, calibrate};
use buyofu::standardise::from_sensors::{
    ExtremityAxes, extremity_axes_session, standardise_sensors, standardise_with_centres,
};
use buyofu::standardise::joint_centres::centres_from_fits;

use buyofu::ingest::ImportOptions;
use buyofu::ingest::sensors::{SessionOptions, prepare_sessions};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

mod common;

fn bench(c: &mut Criterion) {
    let set = common::synth_rows::one_performer(4);
    let texts: Vec<String> = common::synth_rows::sensor_session(&set, 4, 3, 5.0, 1.0)
        .iter()
        .map(|s| write_sensors(&s.sensors))
        .collect();
    let frames: usize = set
        .takes
        .iter()
        .take(4)
        .map(|t| t.take.motion.n_frames)
        .sum();
    eprintln!("sensors bench: 4 takes, {frames} frames");
    let read = |t: &String| {
        parse_sensors(
            t.as_bytes(),
            "bench.tsv",
            &SensorMap::default(),
            &ReadOptions::default(),
        )
        .expect("parse")
    };
    // One session pass; returns the time of each step (read, calibrate,
    // centres and axes, standardise).
    let session_pass = || {
        let t0 = std::time::Instant::now();
        let takes: Vec<_> = texts.iter().map(read).collect();
        let t1 = std::time::Instant::now();
        let refs: Vec<_> = takes.iter().collect();
        let cal = calibrate(&refs, &CalibrationParams::default()).expect("calibrate");
        let t2 = std::time::Instant::now();
        let centres: Vec<_> = takes
            .iter()
            .map(|t| centres_from_fits(t, &cal.fits).expect("centres"))
            .collect();
        let pairs: Vec<_> = takes.iter().zip(centres.iter()).collect();
        let axes = extremity_axes_session(&pairs, ExtremityAxes::Calibrated);
        let t3 = std::time::Instant::now();
        for (t, c) in takes.iter().zip(centres) {
            standardise_with_centres(t, c, &axes, &StandardiseParams::default())
                .expect("standardise");
        }
        let t4 = std::time::Instant::now();
        [t1 - t0, t2 - t1, t3 - t2, t4 - t3].map(|d| d.as_secs_f64() * 1e3)
    };
    let ms = session_pass();
    eprintln!(
        "read {:.1} ms, calibrate {:.1} ms, centres+axes {:.1} ms, standardise {:.1} ms",
        ms[0], ms[1], ms[2], ms[3]
    );
    let mut g = c.benchmark_group("sensors");
    g.sample_size(10);
    g.throughput(Throughput::Elements(frames as u64));
    g.bench_function("per_take_read_calibrate_standardise", |b| {
        b.iter(|| {
            for t in &texts {
                let take = read(t);
                standardise_sensors(
                    &take,
                    &StandardiseParams::default(),
                    ExtremityAxes::Calibrated,
                )
                .expect("standardise");
            }
        })
    });
    g.bench_function("session_read_calibrate_standardise", |b| {
        b.iter(session_pass)
    });
    // What `import --format sensors` does before it writes the store
    // (`ingest::sensors::prepare_sessions`: the files read in parallel, each
    // session calibrated once, every take estimated, standardised and cut in
    // parallel), on the same four takes as files: one session (`--performer`)
    // and each take alone (`--per-take`).
    let dir = tempfile::tempdir().expect("temp dir");
    let files: Vec<std::path::PathBuf> = texts
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let p = dir.path().join(format!("take{i}.tsv"));
            std::fs::write(&p, t).expect("write a take");
            p
        })
        .collect();
    let opts = ImportOptions {
        performer: Some("bench".into()),
        ..Default::default()
    };
    for (name, per_take) in [
        ("import_session_prepare", false),
        ("import_per_take_prepare", true),
    ] {
        let session = SessionOptions {
            per_take,
            ..Default::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| prepare_sessions(&files, &opts, &session, &|| {}).expect("prepare"))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
