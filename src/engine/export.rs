//! Writing a basic motion out as a BVH clip.
//!
//! When the take came from a BVH file (or with `from_source`), the source file is
//! read again and the motion's frames are written with the original skeleton
//! (an ASF/AMC take's hierarchy as converted by `formats::asf`). Otherwise the
//! standardised frames are written on a standard skeleton: one joint per body
//! point named as the point (`waist`, `r_elbow`, ...), metres, with a separate
//! "bone" joint per child so that every bone keeps its own swing rotation; the
//! clip re-imports with the built-in `buyofu` body map.

use super::EngineError;
use super::output::{Protected, check_output, resolved, write_output};
use crate::features::rotation::swing;
use crate::formats::{ReadOptions, bvh_write::write_bvh_frames, read_amc, read_asf, read_bvh};
use crate::skeleton::standard_body::{N_POINTS, Point};
use crate::skeleton::{Joint, Motion, Skeleton, SourceFormat, Take};
use crate::standardise::StandardisedTake;
use crate::store::Store;
use glam::{DQuat, DVec3};
use std::path::Path;

/// What an export wrote.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ExportSummary {
    /// Output file.
    pub file: String,
    /// Frames written.
    pub frames: usize,
    /// `source` (original skeleton) or `standard`.
    pub skeleton: String,
}

fn is_leaf(p: Point) -> bool {
    !Point::ALL.iter().any(|c| c.parent() == Some(p))
}

/// The standard-skeleton take of frames `start..=end`.
pub fn standard_take(frames: &StandardisedTake, start: usize, end: usize) -> Take {
    let mut joints = vec![Joint {
        name: "waist".into(),
        parent: None,
        offset: DVec3::ZERO,
        is_end_site: false,
    }];
    let mut point_joint = [0usize; N_POINTS];
    let mut bone_joint = [0usize; N_POINTS];
    for c in Point::ALL.iter().copied().skip(1) {
        let p = c.parent().unwrap_or(Point::Waist);
        joints.push(Joint {
            name: format!("{}_to_{}", p.name(), c.name()),
            parent: Some(point_joint[p.index()]),
            offset: DVec3::ZERO,
            is_end_site: false,
        });
        bone_joint[c.index()] = joints.len() - 1;
        let rest = c.standard_position() - p.standard_position();
        joints.push(Joint {
            name: c.name().into(),
            parent: Some(joints.len() - 1),
            offset: rest,
            is_end_site: is_leaf(c),
        });
        point_joint[c.index()] = joints.len() - 1;
    }
    let nj = joints.len();
    let n = end + 1 - start;
    let mut rotations = vec![DQuat::IDENTITY; n * nj];
    let mut translations = Vec::with_capacity(n * nj);
    for f in start..=end {
        let mut global = [DQuat::IDENTITY; N_POINTS];
        for c in Point::ALL.iter().copied().skip(1) {
            let p = c.parent().unwrap_or(Point::Waist);
            let q = c.standard_position() - p.standard_position();
            let v = frames.point(f, c) - frames.point(f, p);
            global[c.index()] = DQuat::from_mat3(&swing(q, v));
        }
        let base = (f - start) * nj;
        for c in Point::ALL.iter().copied().skip(1) {
            let p = c.parent().unwrap_or(Point::Waist);
            let parent_g = if p == Point::Waist {
                DQuat::IDENTITY
            } else {
                global[p.index()]
            };
            rotations[base + bone_joint[c.index()]] =
                (parent_g.inverse() * global[c.index()]).normalize();
        }
        for (j, joint) in joints.iter().enumerate() {
            translations.push(if j == 0 {
                frames.point(f, Point::Waist)
            } else {
                joint.offset
            });
        }
    }
    Take {
        skeleton: Skeleton { joints },
        motion: Motion {
            n_frames: n,
            n_joints: nj,
            rotations,
            translations,
        },
        fps: frames.fps,
        metres_per_unit: Some(1.0),
        format: SourceFormat::Bvh,
        warnings: Vec::new(),
    }
}

/// Writes motion `motion_id` to `out` as BVH.
pub fn export(
    store: &Store,
    motion_id: i64,
    out: &Path,
    from_source: bool,
) -> Result<ExportSummary, EngineError> {
    export_with(
        store,
        motion_id,
        out,
        &ExportOptions {
            from_source,
            overwrite: false,
        },
    )
}

/// How [`export_with`] writes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ExportOptions {
    /// Re-read the source file and keep its skeleton (default `false`).
    pub from_source: bool,
    /// Replace an existing file (default `false`). The open database, its side
    /// files and any stored take's source or skeleton file are refused even so.
    pub overwrite: bool,
}

/// Refuses a target that would destroy data ([`super::output`]): the
/// database and its side files, a stored take's source or skeleton file, a
/// special file or link, or (unless `overwrite`) any existing file.
fn check_target(store: &Store, out: &Path, overwrite: bool) -> Result<Protected, EngineError> {
    let mut protected = Protected::database(store.path());
    for t in store.takes(&[])? {
        let sources = std::iter::once(t.source_path.as_str()).chain(t.skeleton.as_deref());
        protected.files.extend(sources.map(|src| {
            (
                resolved(Path::new(src)),
                format!(
                    "is the source file of take {} ({src}); export never overwrites a stored take's files",
                    t.id
                ),
            )
        }));
    }
    check_output(out, overwrite, &protected)?;
    Ok(protected)
}

/// A motion's clip, ready to write: the take (re-read source or standard
/// skeleton), the frame range of it to write, and `source` or `standard`.
struct Clip {
    take: Take,
    range: std::ops::Range<usize>,
    kind: &'static str,
}

/// Writes a basic motion as a BVH clip (see the module docs), refusing targets
/// that would destroy data (see [`ExportOptions::overwrite`]). The file is
/// written beside the target and renamed into place, so a failure never leaves
/// a half-written clip or a truncated old file.
pub fn export_with(
    store: &Store,
    motion_id: i64,
    out: &Path,
    opts: &ExportOptions,
) -> Result<ExportSummary, EngineError> {
    let protected = check_target(store, out, opts.overwrite)?;
    let Clip { take, range, kind } = clip(store, motion_id, opts.from_source)?;
    let range_len = range.len();
    write_output(out, opts.overwrite, &protected, |w| {
        write_bvh_frames(&take, range, w)
    })?;
    Ok(ExportSummary {
        file: out.display().to_string(),
        frames: range_len,
        skeleton: kind.into(),
    })
}

/// The clip of motion `motion_id` (see the module docs for which skeleton).
fn clip(store: &Store, motion_id: i64, from_source: bool) -> Result<Clip, EngineError> {
    let m = store
        .motion(motion_id)?
        .ok_or(crate::store::StoreError::NoSuchMotion(motion_id))?;
    let t = store
        .take(m.take)?
        .ok_or(crate::store::StoreError::NoSuchTake(m.take))?;
    let (start, end) = (m.start_frame.max(0) as usize, m.end_frame.max(0) as usize);
    let use_source =
        from_source || (t.format == SourceFormat::Bvh && Path::new(&t.source_path).is_file());
    let (take, kind) = if use_source {
        let take = source_take(&t)?;
        if end >= take.motion.n_frames {
            return Err(EngineError::File {
                file: t.source_path.clone(),
                message: format!(
                    "the source file now has {} frames, the motion ends at frame {end}",
                    take.motion.n_frames
                ),
            });
        }
        (take, "source")
    } else {
        let frames = store.take_frames(t.id)?;
        (standard_take(&frames, start, end), "standard")
    };
    let range = if kind == "source" {
        start..end + 1
    } else {
        0..end + 1 - start
    };
    Ok(Clip { take, range, kind })
}

/// The BVH text of motion `motion_id`, in memory (the HTTP server's download):
/// the same clip [`export_with`] writes, with what it holds.
pub fn export_bytes(
    store: &Store,
    motion_id: i64,
    from_source: bool,
) -> Result<(Vec<u8>, ExportSummary), EngineError> {
    let Clip { take, range, kind } = clip(store, motion_id, from_source)?;
    let frames = range.len();
    let mut bytes = Vec::new();
    write_bvh_frames(&take, range, &mut bytes).map_err(|source| EngineError::Io {
        file: format!("motion_{motion_id}.bvh"),
        source,
    })?;
    Ok((
        bytes,
        ExportSummary {
            file: format!("motion_{motion_id}.bvh"),
            frames,
            skeleton: kind.into(),
        },
    ))
}

/// A glTF take's animation read again: its source path is the file and the
/// animation's name joined by `#`.
fn gltf_source(
    t: &crate::store::TakeRecord,
    read: &ReadOptions,
) -> Result<Take, crate::formats::FormatError> {
    let (file, name) = t
        .source_path
        .rsplit_once('#')
        .unwrap_or((&t.source_path, ""));
    let takes = crate::formats::read_gltf(Path::new(file), read)?;
    takes
        .into_iter()
        .find(|g| g.name == name)
        .map(|g| g.take)
        .ok_or_else(|| crate::formats::FormatError::Missing {
            file: file.to_string(),
            pos: crate::formats::Pos { line: 1, column: 1 },
            expected: format!("the animation `{name}`"),
        })
}

/// Reads a take's source file again (BVH, AMC with its ASF skeleton, or a
/// glTF animation), as
/// imported: file units, the file's own up axis. Sensor takes have no skeleton
/// to re-read ([`EngineError::File`]).
pub fn source_take(t: &crate::store::TakeRecord) -> Result<Take, EngineError> {
    let read = ReadOptions {
        lenient: true,
        amc_fps: t.fps,
        ..Default::default()
    };
    Ok(match t.format {
        SourceFormat::Bvh => read_bvh(Path::new(&t.source_path), &read)?,
        SourceFormat::Amc => {
            let sk = t.skeleton.as_deref().ok_or_else(|| EngineError::File {
                file: t.source_path.clone(),
                message: "no ASF skeleton recorded for this take".into(),
            })?;
            let asf = read_asf(Path::new(sk), &read)?;
            read_amc(Path::new(&t.source_path), &asf, &read)?
        }
        SourceFormat::Gltf => gltf_source(t, &read)?,
        other @ SourceFormat::Sensors => {
            return Err(EngineError::File {
                file: t.source_path.clone(),
                message: format!(
                    "a `{other}` take has no source skeleton to re-read; export the standard skeleton"
                ),
            });
        }
    })
}
