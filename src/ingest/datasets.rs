//! Built-in dataset adapters: names, performers, skeletons and segments from the
//! layout of known public datasets (see each dataset's README in `shared/data`).
//!
//! - `bandai`: `dataset-N_{content}_{style}_{take}.bvh`; name = `{content} {style}`
//!   (hyphens in the content split into words later); performer = the
//!   `inferred_session_group` column of `index.tsv` in a parent folder, when present.
//! - `hdm05`: `HDM_{actor}_{class}_{nnn}_120.amc`; name = class; performer = actor;
//!   skeleton = `../asf/HDM_{actor}.asf` beside the `amc` folder.
//! - `mocap6`: CMU takes `{subject}_{trial}.amc`; segments from `segments.tsv` in a
//!   parent folder (1-based AMC frames there, 0-based here); performer = subject;
//!   skeleton = `../asf/stand-in-vicon.asf` unless `--skeleton` is given.
//! - `synth`: buyofu's synthetic performers: performer = parent folder name,
//!   labels from `labels.tsv` (and `truth.tsv` is ignored) in a parent folder.

use super::IngestError;
use super::labels::{Label, Labels};
use crate::features::Part;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A known dataset layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dataset {
    /// Bandai Namco Research Motiondataset (BVH).
    Bandai,
    /// HDM05 cut clips (ASF/AMC).
    Hdm05,
    /// CMU mocap6 long exercise takes (AMC, segments.tsv).
    Mocap6,
    /// buyofu's synthetic performers (`buyofu synth`).
    Synth,
}

impl Dataset {
    /// Every dataset with its name (the CLI's `--dataset` value).
    pub const ALL: [(Dataset, &'static str); 4] = [
        (Dataset::Bandai, "bandai"),
        (Dataset::Hdm05, "hdm05"),
        (Dataset::Mocap6, "mocap6"),
        (Dataset::Synth, "synth"),
    ];

    /// The dataset of this name (`bandai`, `hdm05`, `mocap6`, `synth`).
    pub fn from_name(name: &str) -> Option<Dataset> {
        Dataset::ALL.iter().find(|d| d.1 == name).map(|d| d.0)
    }
}

/// What an adapter knows of one file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TakeInfo {
    /// Performer.
    pub performer: Option<String>,
    /// ASF skeleton for an AMC file.
    pub skeleton: Option<PathBuf>,
    /// Name of the whole take as one basic motion (when no segments).
    pub whole_name: Option<String>,
    /// Labelled segments.
    pub segments: Option<Vec<Label>>,
}

fn find_upwards(start: &Path, name: &str, levels: usize) -> Option<PathBuf> {
    let mut dir = if start.is_dir() {
        Some(start)
    } else {
        start.parent()
    };
    for _ in 0..=levels {
        let d = dir?;
        let c = d.join(name);
        if c.is_file() {
            return Some(c);
        }
        dir = d.parent();
    }
    None
}

fn stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// An adapter with its side files loaded once.
#[derive(Debug, Default)]
pub struct Adapter {
    kind: Option<Dataset>,
    bandai_groups: BTreeMap<PathBuf, BTreeMap<String, String>>,
    mocap6_segments: BTreeMap<PathBuf, Labels>,
    synth_labels: BTreeMap<PathBuf, Labels>,
}

impl Adapter {
    /// An adapter for `kind` (`None`: no dataset conventions).
    pub fn new(kind: Option<Dataset>) -> Adapter {
        Adapter {
            kind,
            ..Default::default()
        }
    }

    /// What the dataset says about `path`.
    pub fn info(&mut self, path: &Path) -> Result<TakeInfo, IngestError> {
        let Some(kind) = self.kind else {
            return Ok(TakeInfo::default());
        };
        let st = stem(path);
        match kind {
            Dataset::Bandai => {
                let parts: Vec<&str> = st.split('_').collect();
                if parts.len() < 4 {
                    return Err(IngestError::Adapter {
                        file: path.display().to_string(),
                        message:
                            "expected a Bandai file name `dataset-N_{content}_{style}_{take}.bvh`"
                                .into(),
                    });
                }
                let content = parts[1];
                let style = parts[2];
                let performer = match find_upwards(path, "index.tsv", 4) {
                    Some(idx) => {
                        if !self.bandai_groups.contains_key(&idx) {
                            let groups = read_bandai_index(&idx)?;
                            self.bandai_groups.insert(idx.clone(), groups);
                        }
                        self.bandai_groups[&idx].get(&st).cloned()
                    }
                    None => None,
                };
                Ok(TakeInfo {
                    performer,
                    skeleton: None,
                    whole_name: Some(format!("{content} {style}")),
                    segments: None,
                })
            }
            Dataset::Hdm05 => {
                let parts: Vec<&str> = st.split('_').collect();
                if parts.len() < 4 || parts[0] != "HDM" {
                    return Err(IngestError::Adapter {
                        file: path.display().to_string(),
                        message: "expected an HDM05 file name `HDM_{actor}_{class}_{nnn}_120.amc`"
                            .into(),
                    });
                }
                let actor = parts[1];
                let skeleton = path
                    .parent()
                    .and_then(|d| d.parent())
                    .map(|d| d.join("asf").join(format!("HDM_{actor}.asf")));
                Ok(TakeInfo {
                    performer: Some(actor.to_string()),
                    skeleton,
                    whole_name: Some(parts[2].to_string()),
                    segments: None,
                })
            }
            Dataset::Mocap6 => {
                let seg_file =
                    find_upwards(path, "segments.tsv", 3).ok_or_else(|| IngestError::Adapter {
                        file: path.display().to_string(),
                        message:
                            "no segments.tsv in this folder or its parents (the mocap6 layout)"
                                .into(),
                    })?;
                if !self.mocap6_segments.contains_key(&seg_file) {
                    let l = read_mocap6_segments(&seg_file)?;
                    self.mocap6_segments.insert(seg_file.clone(), l);
                }
                let segments = self.mocap6_segments[&seg_file].by_take.get(&st).cloned();
                let skeleton = path
                    .parent()
                    .and_then(|d| d.parent())
                    .map(|d| d.join("asf").join("stand-in-vicon.asf"));
                let performer = st.split('_').next().map(|s| s.to_string());
                Ok(TakeInfo {
                    performer,
                    skeleton,
                    whole_name: None,
                    segments,
                })
            }
            Dataset::Synth => {
                let performer = path
                    .parent()
                    .and_then(|d| d.file_name())
                    .map(|s| s.to_string_lossy().into_owned());
                let segments = match find_upwards(path, "labels.tsv", 3) {
                    Some(f) => {
                        if !self.synth_labels.contains_key(&f) {
                            let l = Labels::read(&f)?;
                            self.synth_labels.insert(f.clone(), l);
                        }
                        self.synth_labels[&f].by_take.get(&st).cloned()
                    }
                    None => None,
                };
                Ok(TakeInfo {
                    performer,
                    skeleton: None,
                    whole_name: None,
                    segments,
                })
            }
        }
    }
}

fn read_bandai_index(path: &Path) -> Result<BTreeMap<String, String>, IngestError> {
    let file = path.display().to_string();
    let text = super::side_file::read_side_text(path).map_err(|e| IngestError::Io {
        file: file.clone(),
        source: e,
    })?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split('\t').collect();
    let col = |n: &str| header.iter().position(|h| *h == n);
    let (Some(fc), Some(gc)) = (col("file"), col("inferred_session_group")) else {
        return Err(IngestError::Adapter {
            file,
            message: "line 1: expected columns `file` and `inferred_session_group`".into(),
        });
    };
    let mut out = BTreeMap::new();
    for l in lines {
        let c: Vec<&str> = l.split('\t').collect();
        if let (Some(f), Some(g)) = (c.get(fc), c.get(gc)) {
            out.insert(f.to_string(), g.to_string());
        }
    }
    Ok(out)
}

fn read_mocap6_segments(path: &Path) -> Result<Labels, IngestError> {
    let file = path.display().to_string();
    let text = super::side_file::read_side_text(path).map_err(|e| IngestError::Io {
        file: file.clone(),
        source: e,
    })?;
    let mut labels = Labels {
        file: file.clone(),
        by_take: BTreeMap::new(),
    };
    for (i, l) in text.lines().enumerate() {
        let c: Vec<&str> = l.trim_end_matches('\r').split('\t').collect();
        if i == 0 || c.len() < 8 {
            continue;
        }
        let bad = |what: &str| IngestError::Adapter {
            file: file.clone(),
            message: format!("line {}: {what}", i + 1),
        };
        let s: usize = c[6]
            .parse()
            .map_err(|_| bad("start_frame_120fps: expected a 1-based frame number"))?;
        let e: usize = c[7]
            .parse()
            .map_err(|_| bad("end_frame_120fps: expected a 1-based frame number"))?;
        if s == 0 || e < s {
            return Err(bad("expected 1 <= start_frame <= end_frame"));
        }
        labels
            .by_take
            .entry(c[0].to_string())
            .or_default()
            .push(Label {
                start_frame: s - 1,
                end_frame: e - 1,
                part: Part::Whole,
                name: c[3].to_string(),
                line: i + 1,
            });
    }
    Ok(labels)
}
