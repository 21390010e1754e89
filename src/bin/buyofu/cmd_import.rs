//! `import`, `synth` and `demo`.

use crate::args::{DemoArgs, ImportArgs, SynthArgs};
use crate::output;
use anyhow::{Context, bail};
use buyofu::ingest::{self, ImportOptions, datasets::Dataset};
use buyofu::standardise::units::unit_by_name;
use buyofu::store::Store;
use std::path::{Path, PathBuf};

pub fn run(db: &Path, a: ImportArgs) -> anyhow::Result<()> {
    let mut opts = ImportOptions {
        collection: a.collection.clone(),
        dataset: a.dataset,
        labels: a.labels.clone(),
        skeleton: a.skeleton.clone(),
        performer: a.performer.clone(),
        body_map: a.body_map.clone(),
        ..Default::default()
    };
    opts.read.lenient = a.lenient;
    if !(a.amc_fps.is_finite() && a.amc_fps > 0.0) {
        bail!("--amc-fps must be a positive number, got {}", a.amc_fps);
    }
    opts.read.amc_fps = a.amc_fps;
    if let Some(u) = &a.units {
        opts.standardise.metres_per_unit = Some(
            unit_by_name(u)
                .with_context(|| format!("--units: expected m, cm, mm or inch, got `{u}`"))?,
        );
    }
    let n = ingest::discover::motion_files(&a.paths)
        .map(|f| f.len())
        .unwrap_or(0);
    let pb = output::progress(n as u64, "importing");
    let mut store = Store::open(db)?;
    let t0 = std::time::Instant::now();
    let summary = ingest::import(&mut store, &a.paths, &opts, &|| pb.inc(1))?;
    pb.finish_and_clear();
    if a.json {
        output::json(&summary)?;
    } else {
        println!(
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
    println!("wrote {} takes to {}", set.takes.len(), a.out.display());
    Ok(())
}

pub fn demo(a: DemoArgs) -> anyhow::Result<()> {
    let data = a.dir.join("data");
    let db = a.dir.join("buyofu-demo.db");
    if db.exists() {
        for suffix in ["", "-wal", "-shm"] {
            let mut p = db.clone().into_os_string();
            p.push(suffix);
            let _ = std::fs::remove_file(PathBuf::from(p));
        }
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
    println!(
        "1. synthesised {} takes of {} performers in {}",
        set.takes.len(),
        params.performers,
        data.display()
    );
    let mut store = Store::open(&db)?;
    let opts = ImportOptions {
        collection: "demo".into(),
        dataset: Some(Dataset::Synth),
        ..Default::default()
    };
    let s = ingest::import(&mut store, std::slice::from_ref(&data), &opts, &|| {})?;
    println!(
        "2. imported {} takes, {} basic motions, {} frames into {}",
        s.takes_added,
        s.basic_motions_added,
        s.frames_added,
        db.display()
    );
    for c in store.collections(None)? {
        println!(
            "   collection `{}`: {} takes, {} basic motions, {} frames, performers {}",
            c.name,
            c.takes,
            c.basic_motions,
            c.frames,
            c.performers.join(", ")
        );
    }
    let motions = store.motions(&Default::default())?;
    let mut names: Vec<&str> = motions.iter().filter_map(|m| m.name.as_deref()).collect();
    names.sort();
    names.dedup();
    println!("   {} distinct basic-motion names, e.g.:", names.len());
    for n in names.iter().take(6) {
        println!("     {n}");
    }
    Ok(())
}
