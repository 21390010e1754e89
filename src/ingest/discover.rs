//! Finding motion files under the paths a user gives.

use super::IngestError;
use std::path::{Path, PathBuf};

fn has_ext(p: &Path, ext: &str) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

/// True for `.amc` files.
pub fn is_amc(p: &Path) -> bool {
    has_ext(p, "amc")
}

fn is_motion_file(p: &Path) -> bool {
    has_ext(p, "bvh") || has_ext(p, "amc")
}

/// Every `.bvh` and `.amc` file under `paths` (folders recursively), sorted per
/// folder. A file named explicitly must have one of those extensions.
pub fn motion_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>, IngestError> {
    files_matching(
        paths,
        &is_motion_file,
        "expected a .bvh or .amc file (or a folder of them)",
    )
}

/// Every file under `paths` that `wanted` accepts (folders recursively, sorted
/// per folder); a file named explicitly that `wanted` refuses is an error saying
/// `expected`.
pub fn files_matching(
    paths: &[PathBuf],
    wanted: &dyn Fn(&Path) -> bool,
    expected: &str,
) -> Result<Vec<PathBuf>, IngestError> {
    let mut out = Vec::new();
    for p in paths {
        let md = std::fs::metadata(p).map_err(|e| IngestError::Io {
            file: p.display().to_string(),
            source: e,
        })?;
        if md.is_dir() {
            walk(p, wanted, &mut out)?;
        } else if wanted(p) {
            out.push(p.clone());
        } else {
            return Err(IngestError::Adapter {
                file: p.display().to_string(),
                message: expected.into(),
            });
        }
    }
    Ok(out)
}

fn walk(
    dir: &Path,
    wanted: &dyn Fn(&Path) -> bool,
    out: &mut Vec<PathBuf>,
) -> Result<(), IngestError> {
    let rd = std::fs::read_dir(dir).map_err(|e| IngestError::Io {
        file: dir.display().to_string(),
        source: e,
    })?;
    let mut entries: Vec<PathBuf> = rd.filter_map(|e| e.ok()).map(|e| e.path()).collect();
    entries.sort();
    for e in entries {
        if e.is_dir() {
            walk(&e, wanted, out)?;
        } else if wanted(&e) {
            out.push(e);
        }
    }
    Ok(())
}

/// The only `.asf` file in the AMC's folder or a sibling `asf` folder, if exactly one.
pub fn lone_asf_beside(amc: &Path) -> Option<PathBuf> {
    let dir = amc.parent()?;
    for d in [
        dir.to_path_buf(),
        dir.parent().map(|p| p.join("asf")).unwrap_or_default(),
    ] {
        if let Ok(rd) = std::fs::read_dir(&d) {
            let asfs: Vec<PathBuf> = rd
                .filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| has_ext(p, "asf"))
                .collect();
            if asfs.len() == 1 {
                return asfs.into_iter().next();
            }
        }
    }
    None
}
