//! Import of 6-DOF sensor files (`--format sensors`): read (`formats::sensors`),
//! joint centres (eqs 1-4), body points, [`standardise_points`](crate::standardise::standardise_points),
//! then the same cutting and features as skeletal takes.

use super::datasets::{Adapter, TakeInfo};
use super::labels::Labels;
use super::{ImportOptions, IngestError, cut_take};
use crate::formats::sensors::{SensorMap, read_sensors};
use crate::standardise::from_sensors::{
    ExtremityAxes, SensorStandardiseError, standardise_sensors,
};
use crate::standardise::joint_centres::SensorJoint;
use crate::store::{ImportSummary, NewTake, Store};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Joint residuals of one take: joint name -> RMS mismatch, mm.
pub type Residuals = BTreeMap<String, f64>;

/// What a sensor import added, plus the joint residuals.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct SensorImportSummary {
    /// The usual summary.
    #[serde(flatten)]
    pub summary: ImportSummary,
    /// Per joint, the mean over the imported takes of the per-take residual
    /// (RMS over frames of the distance between the two sensors' estimates of
    /// the joint centre), millimetres. A large value flags a badly attached sensor.
    pub joint_residuals_mm: Residuals,
    /// The same per take, in the order of `take_ids`.
    pub take_residuals_mm: Vec<Residuals>,
}

fn is_sensor_file(p: &Path) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("tsv") || e.eq_ignore_ascii_case("sensors"))
}

/// Every `.tsv` and `.sensors` file under `paths` (folders recursively, sorted).
/// A file named explicitly must have one of those extensions.
pub fn sensor_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>, IngestError> {
    super::discover::files_matching(
        paths,
        &is_sensor_file,
        "expected a .tsv or .sensors sensor file (or a folder of them) with --format sensors",
    )
}

/// Reads the sensor map of `opts` (an empty map when none is given).
pub fn load_sensor_map(opts: &ImportOptions) -> Result<SensorMap, IngestError> {
    match &opts.sensor_map {
        None => Ok(SensorMap::default()),
        Some(p) => {
            let file = p.display().to_string();
            let text = std::fs::read_to_string(p).map_err(|e| IngestError::Io {
                file: file.clone(),
                source: e,
            })?;
            SensorMap::from_toml(&text, &file)
                .map_err(|message| IngestError::Adapter { file, message })
        }
    }
}

fn standardise_error(file: &str, e: SensorStandardiseError) -> IngestError {
    match e {
        SensorStandardiseError::Standardise(error) => IngestError::Standardise {
            file: file.to_string(),
            error,
        },
        other => IngestError::Adapter {
            file: file.to_string(),
            message: other.to_string(),
        },
    }
}

/// Reads, estimates, standardises and cuts every sensor file under `paths`, in
/// parallel, without touching a store. Returns the takes and each take's joint
/// residuals (mm).
pub fn prepare_sensors(
    paths: &[PathBuf],
    opts: &ImportOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<(Vec<NewTake>, Vec<Residuals>), IngestError> {
    let files = sensor_files(paths)?;
    if files.is_empty() {
        return Err(IngestError::Adapter {
            file: paths
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
            message: "no .tsv or .sensors files found".into(),
        });
    }
    let map = load_sensor_map(opts)?;
    let mut labels = Labels::default();
    for l in &opts.labels {
        let read = Labels::read(l)?;
        labels.file = read.file.clone();
        labels.merge(read);
    }
    let mut adapter = Adapter::new(opts.dataset);
    let mut infos = Vec::with_capacity(files.len());
    for f in &files {
        let mut info = if opts.dataset.is_some() {
            adapter.info(f)?
        } else {
            TakeInfo::default()
        };
        info.skeleton = None;
        infos.push(info);
    }
    files
        .par_iter()
        .zip(infos.par_iter())
        .map(|(path, info)| {
            let file = path.display().to_string();
            let take = read_sensors(path, &map, &opts.read)?;
            let st = standardise_sensors(&take, &opts.standardise, ExtremityAxes::Calibrated)
                .map_err(|e| standardise_error(&file, e))?;
            let residuals: Residuals = st
                .centres
                .fits
                .iter()
                .map(|f| (f.joint.name().to_string(), f.residual_mm))
                .collect();
            let t = cut_take(path, info, "sensors", st.take, &labels, opts)?;
            progress();
            Ok((t, residuals))
        })
        .collect::<Result<Vec<_>, IngestError>>()
        .map(|v| v.into_iter().unzip())
}

/// Imports sensor files into `store` in one transaction; nothing is written on error.
pub fn import_sensors(
    store: &mut Store,
    paths: &[PathBuf],
    opts: &ImportOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<SensorImportSummary, IngestError> {
    let mut opts = opts.clone();
    if let Some(stored) = store.feature_params()? {
        opts.features = stored;
    }
    let (takes, residuals) = prepare_sensors(paths, &opts, progress)?;
    store.set_feature_params(&opts.features)?;
    let summary = store.import(&opts.collection, &takes, |_| {})?;
    let mut mean = Residuals::new();
    for j in SensorJoint::ALL {
        let v: Vec<f64> = residuals
            .iter()
            .filter_map(|r| r.get(j.name()).copied())
            .collect();
        if !v.is_empty() {
            mean.insert(j.name().to_string(), v.iter().sum::<f64>() / v.len() as f64);
        }
    }
    Ok(SensorImportSummary {
        summary,
        joint_residuals_mm: mean,
        take_residuals_mm: residuals,
    })
}
