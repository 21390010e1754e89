//! Import of 6-DOF sensor files (`--format sensors`): read (`formats::sensors`),
//! a calibration per session (`standardise::calibration`: the takes of one
//! performer share their sensor offsets) or per take, joint centres (eqs 1-4), body points, [`standardise_points`](crate::standardise::standardise_points),
//! then the same cutting and features as skeletal takes.

use super::datasets::{Adapter, TakeInfo};
use super::labels::Labels;
use super::{ImportOptions, IngestError, cut_take};
use crate::formats::sensors::{SensorMap, SensorTake, read_sensors};
use crate::standardise::calibration::{Calibration, CalibrationParams, calibrate};
use crate::standardise::from_sensors::{
    ExtremityAxes, ExtremityAxesFit, SensorStandardiseError, extremity_axes,
    extremity_axes_session, standardise_with_centres,
};
use crate::standardise::joint_centres::{
    JointCentres, SensorJoint, centres_from_fits, residuals_mm,
};
use crate::standardise::reference_pose::{PoseHands, STILL_SPREAD_DEG, hand_axes_from_pose};
use crate::standardise::stored_fits::fits_to_json;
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
    /// Per take, in the order of `take_ids`, the position noise measured in
    /// the file, mm per axis ([`crate::standardise::smooth::noise_mm`]): the
    /// standardised points were smoothed for it (none below
    /// [`crate::standardise::smooth::MIN_NOISE_MM`]).
    pub take_noise_mm: Vec<f64>,
    /// All calibrations of the import in one (takes and frames summed,
    /// residuals averaged, observability the worst).
    pub calibration: CalibrationSummary,
    /// Each calibration: one per session (performer), one per take with
    /// `--per-take` or without a performer.
    pub sessions: Vec<CalibrationSummary>,
    /// Joints still undetermined, with the motion that would fix them.
    pub warnings: Vec<String>,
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
            let text = super::side_file::read_side_text(p).map_err(|e| IngestError::Io {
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

/// How sensor takes are grouped for calibration.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SessionOptions {
    /// Range-of-motion takes used only for calibration (not stored); they join
    /// every session of the import (default none).
    pub calibration: Vec<PathBuf>,
    /// Reference-pose takes (default none): the performer standing still with
    /// straight wrists; used only for the hand axes
    /// (`standardise::reference_pose`), not stored. They join every session
    /// of the import, and every take of a per-take import.
    pub pose: Vec<PathBuf>,
    /// Estimate every take from its own frames only, the paper's per-take
    /// least squares (default false: one calibration per session).
    pub per_take: bool,
    /// Calibration options (default [`CalibrationParams::default`]).
    pub params: CalibrationParams,
}

/// One calibration of an import: which takes it used and how good it is.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct CalibrationSummary {
    /// The session's performer (`null`: per-take, or no performer given).
    pub performer: Option<String>,
    /// Takes whose frames were used (calibration takes included).
    pub takes: usize,
    /// Frames used.
    pub frames: usize,
    /// Per joint, RMS over the frames of the distance between the two
    /// sensors' estimates of the centre, mm.
    pub joint_residuals_mm: Residuals,
    /// Per joint, the rotation spread along its least-observed direction,
    /// radians (noise floor removed): below 0.05 the centre is poorly seen
    /// from the data (hinges are placed on their axis).
    pub observability: Residuals,
    /// Joints whose centre the motion does not determine.
    pub undetermined: Vec<String>,
    /// Where the hand axes came from: `"pose"` (reference-pose takes) or
    /// `"hanging forearms"` (the takes' own frames, weighted to hanging arms).
    pub hand_axes: &'static str,
    /// Frames of the reference-pose takes used (0 without any).
    pub pose_frames: usize,
    /// Hand directions' spread over the pose frames, degrees (`null` without a
    /// pose); above [`STILL_SPREAD_DEG`] the pose was not held still.
    pub pose_spread_deg: Option<f64>,
}

/// [`CalibrationSummary::hand_axes`] without a pose.
const HAND_AXES_HANGING: &str = "hanging forearms";
/// [`CalibrationSummary::hand_axes`] with a pose.
const HAND_AXES_POSE: &str = "pose";
/// [`CalibrationSummary::hand_axes`] of a merge where the sources differ.
const HAND_AXES_MIXED: &str = "mixed";

impl CalibrationSummary {
    fn new(performer: Option<String>, c: &Calibration) -> Self {
        CalibrationSummary {
            performer,
            takes: c.takes,
            frames: c.frames,
            joint_residuals_mm: c
                .fits
                .iter()
                .map(|f| (f.joint.name().to_string(), f.residual_mm))
                .collect(),
            observability: c
                .fits
                .iter()
                .map(|f| (f.joint.name().to_string(), f.observability))
                .collect(),
            undetermined: c
                .undetermined()
                .iter()
                .map(|j| j.name().to_string())
                .collect(),
            hand_axes: HAND_AXES_HANGING,
            pose_frames: 0,
            pose_spread_deg: None,
        }
    }

    fn with_pose(mut self, pose: Option<&PoseHands>) -> Self {
        if let Some(p) = pose {
            self.hand_axes = HAND_AXES_POSE;
            self.pose_frames = p.frames;
            self.pose_spread_deg = Some(p.spread_deg);
        }
        self
    }

    /// Several calibrations in one: takes and frames summed, residuals
    /// averaged, observability the worst; the hand axes' source when all
    /// agree (else `"mixed"`), the largest pose frames and spread.
    fn merge(all: &[CalibrationSummary]) -> Self {
        let mut out = CalibrationSummary {
            hand_axes: all.first().map_or(HAND_AXES_HANGING, |s| s.hand_axes),
            ..Default::default()
        };
        for s in all {
            out.takes += s.takes;
            out.frames += s.frames;
            if s.hand_axes != out.hand_axes {
                out.hand_axes = HAND_AXES_MIXED;
            }
            out.pose_frames = out.pose_frames.max(s.pose_frames);
            out.pose_spread_deg = match (out.pose_spread_deg, s.pose_spread_deg) {
                (Some(a), Some(b)) => Some(a.max(b)),
                (a, b) => a.or(b),
            };
            for (k, v) in &s.joint_residuals_mm {
                *out.joint_residuals_mm.entry(k.clone()).or_insert(0.0) += v / all.len() as f64;
            }
            for (k, v) in &s.observability {
                let e = out.observability.entry(k.clone()).or_insert(f64::INFINITY);
                *e = e.min(*v);
            }
            for u in &s.undetermined {
                if !out.undetermined.contains(u) {
                    out.undetermined.push(u.clone());
                }
            }
        }
        if let [one] = all {
            out.performer = one.performer.clone();
        }
        out
    }
}

/// What motion would show a joint's centre (for the warning).
pub fn motion_to_fix(j: SensorJoint) -> &'static str {
    use SensorJoint as J;
    match j {
        J::Neck => "nod, tilt and turn the head",
        J::Spine => "bend the trunk forward, sideways and twist it",
        J::RShoulder | J::LShoulder => "arm circles, forward and sideways",
        J::RElbow | J::LElbow => "bend the elbow fully and turn the forearm palm up and down",
        J::RWrist | J::LWrist => "bend the wrist up, down and side to side (wrist circles)",
        J::RHip | J::LHip => "leg swings forward, sideways and in circles",
        J::RKnee | J::LKnee => "knee bends (squats, marching) with the lower leg turned in and out",
        J::RAnkle | J::LAnkle => "ankle circles (foot up, down, in and out)",
    }
}

/// Warnings naming the undetermined joints of one calibration.
fn warnings(performer: Option<&str>, what: &str, c: &Calibration, needed: f64) -> Vec<String> {
    let who = match performer {
        Some(p) if !p.is_empty() => format!("session of performer `{p}`"),
        _ => what.to_string(),
    };
    c.fits
        .iter()
        .filter(|f| !f.determined)
        .map(|f| {
            format!(
                "{}: {who}: centre not determined by the motion (rotation spread {:.3} and {:.3} rad along its two least-seen directions, {:.2} needed); add a take, or a --calibration take, with {}",
                f.joint.name(),
                f.observability,
                f.second_observability,
                needed,
                motion_to_fix(f.joint)
            )
        })
        .collect()
}

/// Prepared sensor takes with what their calibration found.
#[derive(Debug, Clone, Default)]
pub struct PreparedSensors {
    /// The takes, in file order.
    pub takes: Vec<NewTake>,
    /// Per take, the joint residuals (mm) of the offsets applied to it.
    pub residuals: Vec<Residuals>,
    /// Per take, the measured position noise, mm per axis.
    pub noise_mm: Vec<f64>,
    /// Every calibration made (one per session, or one per take).
    pub calibrations: Vec<CalibrationSummary>,
    /// Undetermined joints, named with the motion that would fix them.
    pub warnings: Vec<String>,
}

fn read_all(
    files: &[PathBuf],
    map: &SensorMap,
    opts: &ImportOptions,
) -> Result<Vec<SensorTake>, IngestError> {
    files
        .par_iter()
        .map(|path| read_sensors(path, map, &opts.read).map_err(IngestError::from))
        .collect()
}

/// Reads, estimates, standardises and cuts every sensor file under `paths`
/// (per-performer sessions, no calibration takes). See [`prepare_sessions`].
pub fn prepare_sensors(
    paths: &[PathBuf],
    opts: &ImportOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<(Vec<NewTake>, Vec<Residuals>), IngestError> {
    prepare_sessions(paths, opts, &SessionOptions::default(), progress)
        .map(|p| (p.takes, p.residuals))
}

/// Reads every sensor file under `paths` (and the calibration takes), groups
/// the takes into sessions by performer (`--performer`, else the dataset's;
/// takes without a performer are calibrated alone unless calibration takes
/// are given, which makes them one session), calibrates each session once
/// from all its frames, then standardises and cuts every take with its
/// session's offsets, in parallel, without touching a store.
pub fn prepare_sessions(
    paths: &[PathBuf],
    opts: &ImportOptions,
    session: &SessionOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<PreparedSensors, IngestError> {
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
    // Optional inputs: no paths, no files (an empty list is not "no .tsv found").
    let optional = |paths: &[PathBuf]| {
        if paths.is_empty() {
            Ok(Vec::new())
        } else {
            sensor_files(paths)
        }
    };
    let calib_files = optional(&session.calibration)?;
    let pose_files = optional(&session.pose)?;
    let takes = read_all(&files, &map, opts)?;
    let extra = read_all(&calib_files, &map, opts)?;
    let poses = read_all(&pose_files, &map, opts)?;
    // The pose's hand axes under one calibration's offsets (None: no pose).
    let pose_hands = |cal: &Calibration| -> Option<PoseHands> {
        let centres: Vec<(&SensorTake, JointCentres)> = poses
            .iter()
            .filter_map(|t| centres_from_fits(t, &cal.fits).ok().map(|c| (t, c)))
            .collect();
        let list: Vec<(&SensorTake, &JointCentres)> =
            centres.iter().map(|(t, c)| (*t, c)).collect();
        hand_axes_from_pose(&list)
    };
    // Session key of each take: None = calibrated alone.
    let keys: Vec<Option<String>> = infos
        .iter()
        .map(|info| {
            if session.per_take {
                return None;
            }
            opts.performer
                .clone()
                .or_else(|| info.performer.clone())
                .or_else(|| (!extra.is_empty()).then(String::new))
        })
        .collect();
    let mut sessions: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for (i, k) in keys.iter().enumerate() {
        if let Some(k) = k {
            sessions.entry(k.clone()).or_default().push(i);
        }
    }
    let session_list: Vec<(&String, &Vec<usize>)> = sessions.iter().collect();
    let calibrated: Vec<Calibration> = session_list
        .par_iter()
        .map(|(_, members)| {
            let mut refs: Vec<&SensorTake> = members.iter().map(|&i| &takes[i]).collect();
            refs.extend(extra.iter());
            calibrate(&refs, &session.params).map_err(|e| IngestError::Adapter {
                file: members
                    .iter()
                    .map(|&i| files[i].display().to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                message: format!("session calibration: {e}"),
            })
        })
        .collect::<Result<_, _>>()?;
    let mut session_of = vec![None; takes.len()];
    for (s, (_, members)) in session_list.iter().enumerate() {
        for &i in members.iter() {
            session_of[i] = Some(s);
        }
    }
    // Own calibrations (takes outside any session), then every take's centres.
    let own: Vec<Option<Calibration>> = (0..takes.len())
        .into_par_iter()
        .map(|i| match session_of[i] {
            Some(_) => Ok(None),
            None => calibrate(&[&takes[i]], &session.params)
                .map(Some)
                .map_err(|e| standardise_error(&files[i].display().to_string(), e.into())),
        })
        .collect::<Result<_, IngestError>>()?;
    let cal_of = |i: usize| -> &Calibration {
        match (session_of[i], &own[i]) {
            (Some(s), _) => &calibrated[s],
            (None, Some(c)) => c,
            // Unreachable: a take is in a session or has its own calibration.
            (None, None) => &calibrated[0],
        }
    };
    let centres: Vec<JointCentres> = (0..takes.len())
        .into_par_iter()
        .map(|i| {
            centres_from_fits(&takes[i], &cal_of(i).fits)
                .map_err(|e| standardise_error(&files[i].display().to_string(), e.into()))
        })
        .collect::<Result<_, IngestError>>()?;
    // Extremity axes: per session, over its takes and the calibration takes
    // (their centres with the session's offsets; an empty one is skipped).
    let session_pose: Vec<Option<PoseHands>> = calibrated.par_iter().map(pose_hands).collect();
    let own_pose: Vec<Option<PoseHands>> = own
        .par_iter()
        .map(|c| c.as_ref().and_then(pose_hands))
        .collect();
    let session_axes: Vec<ExtremityAxesFit> = session_list
        .iter()
        .zip(&calibrated)
        .zip(&session_pose)
        .map(|(((_, members), cal), pose)| {
            let extra_centres: Vec<(&SensorTake, JointCentres)> = extra
                .iter()
                .filter_map(|t| centres_from_fits(t, &cal.fits).ok().map(|c| (t, c)))
                .collect();
            let mut list: Vec<(&SensorTake, &JointCentres)> =
                members.iter().map(|&i| (&takes[i], &centres[i])).collect();
            list.extend(extra_centres.iter().map(|(t, c)| (*t, c)));
            let axes = extremity_axes_session(&list, ExtremityAxes::Calibrated);
            pose.as_ref().map_or(axes, |p| p.apply(&axes))
        })
        .collect();
    let per_take: Vec<(NewTake, Residuals, f64)> = centres
        .into_par_iter()
        .enumerate()
        .map(|(i, centres)| {
            let path = &files[i];
            let file = path.display().to_string();
            let take = &takes[i];
            let cal = cal_of(i);
            let residuals: Residuals = SensorJoint::ALL
                .iter()
                .zip(residuals_mm(take, &cal.fits))
                .map(|(j, r)| (j.name().to_string(), r))
                .collect();
            let axes = match session_of[i] {
                Some(s) => session_axes[s],
                None => {
                    let axes = extremity_axes(take, &centres, ExtremityAxes::Calibrated);
                    own_pose[i].as_ref().map_or(axes, |p| p.apply(&axes))
                }
            };
            let st = standardise_with_centres(take, centres, &axes, &opts.standardise)
                .map_err(|e| standardise_error(&file, e))?;
            let noise_mm = st.noise_mm;
            let mut t = cut_take(
                path,
                None,
                &infos[i],
                crate::skeleton::SourceFormat::Sensors,
                st.take,
                &labels,
                opts,
            )?;
            t.sensor_fits = Some(fits_to_json(&cal.fits));
            progress();
            Ok((t, residuals, noise_mm))
        })
        .collect::<Result<_, IngestError>>()?;
    let mut out = PreparedSensors::default();
    if !poses.is_empty() && session_pose.iter().chain(&own_pose).all(Option::is_none) {
        out.warnings.push(format!(
            "{}: no frame of the reference pose gives both forearms; the hand axes come from the takes' hanging forearms",
            pose_list(&pose_files)
        ));
    }
    for (((name, _), c), pose) in session_list.iter().zip(&calibrated).zip(&session_pose) {
        let performer = (!name.is_empty()).then(|| (*name).clone());
        out.warnings.extend(warnings(
            performer.as_deref(),
            "session",
            c,
            session.params.observable_rad,
        ));
        out.warnings.extend(pose_warning(
            &pose_files,
            performer.as_deref(),
            pose.as_ref(),
        ));
        out.calibrations
            .push(CalibrationSummary::new(performer, c).with_pose(pose.as_ref()));
    }
    for (i, (((t, r, noise), own), pose)) in
        per_take.into_iter().zip(own).zip(&own_pose).enumerate()
    {
        if let Some(c) = own {
            let who = format!("take {}", files[i].display());
            out.warnings
                .extend(warnings(None, &who, &c, session.params.observable_rad));
            out.warnings
                .extend(pose_warning(&pose_files, Some(&who), pose.as_ref()));
            out.calibrations
                .push(CalibrationSummary::new(None, &c).with_pose(pose.as_ref()));
        }
        out.takes.push(t);
        out.residuals.push(r);
        out.noise_mm.push(noise);
    }
    Ok(out)
}

fn pose_list(files: &[PathBuf]) -> String {
    files
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// A warning when the reference pose was not held still.
fn pose_warning(files: &[PathBuf], who: Option<&str>, pose: Option<&PoseHands>) -> Option<String> {
    let p = pose.filter(|p| p.moved())?;
    Some(format!(
        "{}: {}the reference pose was not held still (hand directions spread {:.1} degrees, {:.0} allowed); the hand axes use it anyway: record it again standing still with straight wrists",
        pose_list(files),
        who.map(|w| format!("{w}: ")).unwrap_or_default(),
        p.spread_deg,
        STILL_SPREAD_DEG
    ))
}

/// Imports sensor files into `store` in one transaction (per-performer
/// sessions); nothing is written on error.
pub fn import_sensors(
    store: &mut Store,
    paths: &[PathBuf],
    opts: &ImportOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<SensorImportSummary, IngestError> {
    import_sessions(store, paths, opts, &SessionOptions::default(), progress)
}

/// As [`import_sensors`], with session options (calibration takes, per-take).
pub fn import_sessions(
    store: &mut Store,
    paths: &[PathBuf],
    opts: &ImportOptions,
    session: &SessionOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<SensorImportSummary, IngestError> {
    import_sessions_with(
        store,
        paths,
        opts,
        session,
        progress,
        &|store, takes, opts| store.atomically(|store| super::store_takes(store, takes, opts)),
    )
}

/// How prepared takes are written: the store alone, or (the engine's) with
/// the dictionaries re-built in the same transaction.
pub type WriteTakes<'a> =
    dyn Fn(&mut Store, &[NewTake], &ImportOptions) -> Result<ImportSummary, IngestError> + 'a;

/// As [`import_sessions`], writing the prepared takes with `write`.
pub fn import_sessions_with(
    store: &mut Store,
    paths: &[PathBuf],
    opts: &ImportOptions,
    session: &SessionOptions,
    progress: &(dyn Fn() + Sync),
    write: &WriteTakes<'_>,
) -> Result<SensorImportSummary, IngestError> {
    let mut opts = opts.clone();
    if let Some(stored) = store.feature_params()? {
        opts.features = stored;
    }
    let prepared = prepare_sessions(paths, &opts, session, progress)?;
    let summary = write(store, &prepared.takes, &opts)?;
    let residuals = prepared.residuals;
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
        take_noise_mm: prepared.noise_mm,
        calibration: CalibrationSummary::merge(&prepared.calibrations),
        sessions: prepared.calibrations,
        warnings: prepared.warnings,
    })
}
