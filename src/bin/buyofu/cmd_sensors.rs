//! `import --format sensors`, `joints` and `sensors-sim`.

use crate::args::ImportArgs;
use crate::output;
use anyhow::{Context, bail};
use buyofu::formats::ReadOptions;
use buyofu::formats::sensors::{SensorMap, read_sensors, write_sensors};
use buyofu::ingest::{self, ImportOptions};
use buyofu::standardise::joint_centres::{SensorJoint, estimate_joint_centres};
use buyofu::store::Store;
use buyofu::synth::sensors::{SimParams, simulate};
use clap::Args;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// `buyofu joints`.
#[derive(Debug, Args)]
pub struct JointsArgs {
    /// Take id (a take imported with --format sensors).
    pub take_id: i64,
    /// Sensor-map TOML used when the take was imported [default: none].
    #[arg(long)]
    pub sensor_map: Option<PathBuf>,
    /// Print JSON (the only output format; accepted for symmetry) [default: on].
    #[arg(long)]
    pub json: bool,
}

/// Session flags of `import --format sensors` (flattened into `import`).
#[derive(Debug, Args, Clone, Default)]
pub struct SensorSessionArgs {
    /// Range-of-motion sensor takes (files or folders) used only to calibrate
    /// the sensor offsets, not stored; they join every session of the import
    /// [default: none]. Repeat the flag for several.
    #[arg(long, value_name = "FILE")]
    pub calibration: Vec<PathBuf>,
    /// Reference-pose sensor takes (files or folders): the performer standing
    /// still with straight wrists, e.g. at the start of the session (`sensors-sim
    /// --pose` makes one). Used only for the hand axes, which no motion shows;
    /// not stored; they join every session of the import [default: none: the
    /// hand axes come from the takes' hanging forearms]. Repeat for several.
    #[arg(long, value_name = "FILE")]
    pub pose: Vec<PathBuf>,
    /// Estimate each sensor take from its own frames (the paper's per-take
    /// least squares) instead of once per session (`--performer`) [default: off].
    #[arg(long)]
    pub per_take: bool,
}

/// `buyofu sensors-sim`.
#[derive(Debug, Args)]
pub struct SensorsSimArgs {
    /// The skeletal take: a .bvh or .amc file.
    #[arg(long)]
    pub from: PathBuf,
    /// ASF skeleton of an AMC take [default: a lone .asf beside the AMC].
    #[arg(long)]
    pub skeleton: Option<PathBuf>,
    /// Output sensor file (.tsv; never over a database or a special file).
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing `--out` file [default: off].
    #[arg(long)]
    pub force: bool,
    /// Random seed of the attachments and noise [default: 1].
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Position noise, standard deviation per axis, mm [default: 0].
    #[arg(long, default_value_t = 0.0)]
    pub noise_mm: f64,
    /// Orientation noise, standard deviation per axis, degrees [default: 0].
    #[arg(long, default_value_t = 0.0)]
    pub noise_deg: f64,
    /// Radius of the random sensor attachment offsets, metres [default: 0.03].
    #[arg(long, default_value_t = 0.03)]
    pub offset_m: f64,
    /// Smallest sensor attachment offset, metres: above 0, offsets have a random
    /// direction and a length uniform in this..=--offset-m (e.g. 0.03 with
    /// --offset-m 0.08) [default: 0, uniform in the ball].
    #[arg(long, default_value_t = 0.0)]
    pub offset_min_m: f64,
    /// Seed of the noise and dropout only, so that takes of one session keep
    /// the placement of --seed with independent noise [default: from --seed].
    #[arg(long)]
    pub noise_seed: Option<u64>,
    /// Probability of dropping a frame from the file [default: 0].
    #[arg(long, default_value_t = 0.0)]
    pub dropout: f64,
    /// Frame rate of an AMC take [default: 120].
    #[arg(long, default_value_t = 120.0)]
    pub amc_fps: f64,
    /// Write the performer's reference pose instead of the take: its first
    /// frame with straight wrists (the skeleton's rest rotation), held still
    /// for --pose-seconds; give it the session's --seed for the session's
    /// placement, and import it with `import --pose` [default: off].
    #[arg(long)]
    pub pose: bool,
    /// Length of the --pose take, seconds [default: 2].
    #[arg(long, default_value_t = buyofu::synth::pose::DEFAULT_POSE_SECONDS)]
    pub pose_seconds: f64,
}

pub fn import(db: &Path, a: &ImportArgs, opts: &ImportOptions) -> anyhow::Result<()> {
    let n = ingest::sensors::sensor_files(&a.paths)
        .map(|f| f.len())
        .unwrap_or(0);
    let pb = output::progress(n as u64, "importing");
    let mut store = Store::open(db)?;
    let t0 = std::time::Instant::now();
    let session = ingest::sensors::SessionOptions {
        calibration: a.sensors.calibration.clone(),
        pose: a.sensors.pose.clone(),
        per_take: a.sensors.per_take,
        ..Default::default()
    };
    let summary = buyofu::engine::register::import_sensor_sessions(
        &mut store,
        &a.paths,
        opts,
        &session,
        &|| pb.inc(1),
    )?;
    pb.finish_and_clear();
    for w in &summary.warnings {
        eprintln!("warning: {w}");
    }
    if a.json {
        output::json(&summary)?;
    } else {
        let s = &summary.summary;
        crate::outln!(
            "imported {} sensor takes, {} basic motions, {} frames into collection `{}` of {} in {:.1} s",
            s.takes_added,
            s.basic_motions_added,
            s.frames_added,
            s.collection,
            db.display(),
            t0.elapsed().as_secs_f64()
        );
        let r: Vec<String> = summary
            .joint_residuals_mm
            .iter()
            .map(|(k, v)| format!("{k} {v:.1}"))
            .collect();
        crate::outln!("joint residuals (mm, mean over takes): {}", r.join(", "));
        let c = &summary.calibration;
        crate::outln!(
            "calibration: {} calibrations over {} takes, {} frames; hand axes from {}",
            summary.sessions.len(),
            c.takes,
            c.frames,
            if c.pose_frames > 0 {
                format!("the reference pose ({} frames)", c.pose_frames)
            } else {
                c.hand_axes.to_string()
            }
        );
    }
    Ok(())
}

pub fn joints(db: &Path, a: JointsArgs) -> anyhow::Result<()> {
    let store = Store::open_with(db, buyofu::store::OpenMode::ReadOnly)?;
    let t = store
        .take(a.take_id)?
        .with_context(|| format!("no take with id {}", a.take_id))?;
    if t.format != buyofu::skeleton::SourceFormat::Sensors {
        bail!(
            "take {} ({}) is a {} take, not a sensor take: joint centres are estimated only for takes imported with --format sensors",
            t.id,
            t.source_path,
            t.format
        );
    }
    let map = match &a.sensor_map {
        None => SensorMap::default(),
        Some(p) => {
            let text = buyofu::ingest::side_file::read_side_text(p)
                .with_context(|| format!("reading {}", p.display()))?;
            SensorMap::from_toml(&text, &p.display().to_string()).map_err(anyhow::Error::msg)?
        }
    };
    let path = PathBuf::from(&t.source_path);
    let take = read_sensors(&path, &map, &ReadOptions::default())
        .with_context(|| format!("re-reading the source file of take {}", t.id))?;
    // The offsets the import used (a session's, when the take was one of a
    // session); takes imported before they were stored are estimated alone.
    let stored = match store.sensor_fits(t.id)? {
        Some(text) => Some(
            buyofu::standardise::stored_fits::fits_from_json(&text).map_err(|e| {
                anyhow::anyhow!(
                    "{}: the stored sensor offsets of take {} are damaged ({e}); import the take again",
                    db.display(),
                    t.id
                )
            })?,
        ),
        None => None,
    };
    let (c, offsets) = match &stored {
        Some(fits) => (
            buyofu::standardise::joint_centres::centres_from_fits(&take, fits)
                .with_context(|| t.source_path.clone())?,
            "import",
        ),
        None => (
            estimate_joint_centres(&take).with_context(|| t.source_path.clone())?,
            "estimated",
        ),
    };
    let mut out = String::with_capacity(c.n_frames * 14 * 40 + 64);
    let _ = write!(
        out,
        "{{\"fps\":{},\"offsets\":\"{offsets}\",\"joints\":{{",
        serde_json::to_string(&c.fps)?
    );
    for (k, j) in SensorJoint::ALL.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        let _ = write!(out, "\"{}\":[", j.name());
        for f in 0..c.n_frames {
            let p = c.position(f, *j);
            if f > 0 {
                out.push(',');
            }
            let _ = write!(out, "[{:.6},{:.6},{:.6}]", p.x, p.y, p.z);
        }
        out.push(']');
    }
    out.push_str("}}\n");
    use std::io::Write as _;
    match std::io::stdout().lock().write_all(out.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

pub fn sim(db: &Path, a: SensorsSimArgs) -> anyhow::Result<()> {
    let opts = ReadOptions {
        amc_fps: a.amc_fps,
        ..Default::default()
    };
    if !(a.amc_fps.is_finite() && a.amc_fps > 0.0) {
        bail!("--amc-fps must be a positive number, got {}", a.amc_fps);
    }
    let is_amc = a
        .from
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("amc"));
    let take = if is_amc {
        let asf_path = a
            .skeleton
            .clone()
            .or_else(|| ingest::discover::lone_asf_beside(&a.from))
            .with_context(|| {
                format!(
                    "{}: an AMC file needs its ASF skeleton: pass --skeleton FILE.asf",
                    a.from.display()
                )
            })?;
        let asf = buyofu::formats::read_asf(&asf_path, &opts)?;
        buyofu::formats::read_amc(&a.from, &asf, &opts)?
    } else {
        buyofu::formats::read_bvh(&a.from, &opts)?
    };
    let take = if a.pose {
        if !(a.pose_seconds.is_finite() && a.pose_seconds > 0.0 && a.pose_seconds <= 3600.0) {
            bail!(
                "--pose-seconds must be a number of seconds in (0, 3600], got {}",
                a.pose_seconds
            );
        }
        let frames = ((a.pose_seconds * take.fps).round() as usize).max(2);
        buyofu::synth::pose::reference_pose(&take, None, frames)
            .with_context(|| a.from.display().to_string())?
    } else {
        take
    };
    let params = SimParams {
        seed: a.seed,
        offset_m: a.offset_m,
        offset_min_m: a.offset_min_m,
        noise_seed: a.noise_seed,
        noise_mm: a.noise_mm,
        noise_deg: a.noise_deg,
        dropout: a.dropout,
        metres_per_unit: None,
    };
    let s = simulate(&take, None, &params).with_context(|| a.from.display().to_string())?;
    let text = write_sensors(&s.sensors);
    buyofu::engine::output::write_output(&a.out, a.force, &protected(db), |w| {
        w.write_all(text.as_bytes())
    })?;
    let dropped = s.sensors.interpolated.iter().filter(|d| **d).count();
    crate::outln!(
        "wrote {} frames ({} dropped) of 15 sensors to {}",
        s.sensors.n_frames - dropped,
        dropped,
        a.out.display()
    );
    Ok(())
}

/// What an output file may never be: the `--db` database and its side files.
pub fn protected(db: &Path) -> buyofu::engine::output::Protected {
    buyofu::engine::output::Protected::database(db)
}
