//! Writing a synthetic set to disk.
//!
//! Layout under `dir`:
//! - `<performer>/<take>.bvh` for every take (centimetres, y up);
//! - `labels.tsv`: `take<TAB>start_frame<TAB>end_frame<TAB>part<TAB>name` for the
//!   segments of labelled takes (frames 0-based, end inclusive, part `whole`);
//! - `truth.tsv`: the same columns for the unlabelled takes (evaluation only);
//! - `performers.tsv`: `take<TAB>performer` for every take.
//!
//! Each TSV starts with one `#` header line. `take` is the file stem.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use super::{SynthSet, SynthTake};
use crate::formats::bvh_write::write_bvh;

/// Paths of what [`write_set`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WrittenSet {
    /// BVH files in the order of the set's takes.
    pub bvh_files: Vec<PathBuf>,
    /// `labels.tsv`.
    pub labels: PathBuf,
    /// `truth.tsv`.
    pub truth: PathBuf,
    /// `performers.tsv`.
    pub performers: PathBuf,
}

/// Header line of `labels.tsv` / `truth.tsv`.
pub const LABELS_HEADER: &str = "#take\tstart_frame\tend_frame\tpart\tname";

fn write_segments<'a>(path: &Path, takes: impl Iterator<Item = &'a SynthTake>) -> io::Result<()> {
    let mut w = BufWriter::new(File::create(path)?);
    writeln!(w, "{LABELS_HEADER}")?;
    for t in takes {
        for s in &t.segments {
            writeln!(
                w,
                "{}\t{}\t{}\twhole\t{}",
                t.name, s.start_frame, s.end_frame, s.name
            )?;
        }
    }
    w.flush()
}

/// Writes the set under `dir` (created if missing; files overwritten).
pub fn write_set(set: &SynthSet, dir: &Path) -> io::Result<WrittenSet> {
    fs::create_dir_all(dir)?;
    let mut bvh_files = Vec::with_capacity(set.takes.len());
    for t in &set.takes {
        let sub = dir.join(&t.performer);
        fs::create_dir_all(&sub)?;
        let path = sub.join(format!("{}.bvh", t.name));
        let mut w = BufWriter::new(File::create(&path)?);
        write_bvh(&t.take, &mut w)?;
        w.flush()?;
        bvh_files.push(path);
    }
    let labels = dir.join("labels.tsv");
    write_segments(&labels, set.takes.iter().filter(|t| t.labelled))?;
    let truth = dir.join("truth.tsv");
    write_segments(&truth, set.takes.iter().filter(|t| !t.labelled))?;
    let performers = dir.join("performers.tsv");
    let mut w = BufWriter::new(File::create(&performers)?);
    writeln!(w, "#take\tperformer")?;
    for t in &set.takes {
        writeln!(w, "{}\t{}", t.name, t.performer)?;
    }
    w.flush()?;
    Ok(WrittenSet {
        bvh_files,
        labels,
        truth,
        performers,
    })
}
