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

/// True for `.gltf` and `.glb` files.
pub fn is_gltf(p: &Path) -> bool {
    has_ext(p, "gltf") || has_ext(p, "glb")
}

fn is_motion_file(p: &Path) -> bool {
    has_ext(p, "bvh") || has_ext(p, "amc") || is_gltf(p)
}

/// Every `.bvh`, `.amc`, `.gltf` and `.glb` file under `paths` (folders
/// recursively), sorted per folder. A file named explicitly must have one of
/// those extensions.
pub fn motion_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>, IngestError> {
    Ok(discover_motion_files(paths)?.files)
}

/// [`motion_files`] with the entries that were passed over and why.
pub fn discover_motion_files(paths: &[PathBuf]) -> Result<Discovered, IngestError> {
    discover(
        paths,
        &is_motion_file,
        "expected a .bvh, .amc, .gltf or .glb file (or a folder of them)",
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
    Ok(discover(paths, wanted, expected)?.files)
}

/// What a walk found: the files to read, and the entries passed over with the
/// reason (a FIFO or device named like a motion file, a second link to a file
/// already found, a folder link that loops).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Discovered {
    /// Files to read, each real file once, in walk order.
    pub files: Vec<PathBuf>,
    /// (entry, why it was skipped).
    pub skipped: Vec<(PathBuf, String)>,
}

/// A walk's memory: real folders entered and real files taken (canonical
/// paths), so that symbolic links are followed without loops or repeats.
#[derive(Default)]
struct Walk {
    dirs: std::collections::HashSet<PathBuf>,
    files: std::collections::HashSet<PathBuf>,
    /// (device, inode) of each file taken, with its path: a hard link is
    /// another name for the same file, which canonical paths do not show.
    inodes: std::collections::HashMap<(u64, u64), PathBuf>,
    out: Discovered,
}

fn utf8_name(p: &Path) -> Result<(), IngestError> {
    if p.to_str().is_none() {
        return Err(IngestError::Adapter {
            file: p.display().to_string(),
            message: "the path is not valid UTF-8, which buyofu cannot store exactly; rename the file or folder".into(),
        });
    }
    Ok(())
}

impl Walk {
    /// Notes `p` as passed over, and why.
    fn skip(&mut self, p: &Path, why: String) {
        self.out.skipped.push((p.to_path_buf(), why));
    }

    /// Takes a regular file once; skips special files and repeats with a note.
    fn take_file(&mut self, p: &Path, md: &std::fs::Metadata) -> Result<(), IngestError> {
        if !md.is_file() {
            self.out.skipped.push((
                p.to_path_buf(),
                "not a regular file (a FIFO, device or socket): skipped".into(),
            ));
            return Ok(());
        }
        utf8_name(p)?;
        let real = std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            let id = (md.dev(), md.ino());
            if let Some(first) = self.inodes.get(&id)
                && !self.files.contains(&real)
            {
                let why = format!(
                    "the same file as {} (a hard link): read once",
                    first.display()
                );
                self.skip(p, why);
                return Ok(());
            }
            self.inodes.entry(id).or_insert_with(|| p.to_path_buf());
        }
        if self.files.insert(real.clone()) {
            self.out.files.push(p.to_path_buf());
        } else {
            self.skip(
                p,
                format!("the same file as {} (a link): read once", real.display()),
            );
        }
        Ok(())
    }

    fn dir(&mut self, dir: &Path, wanted: &dyn Fn(&Path) -> bool) -> Result<(), IngestError> {
        let real = std::fs::canonicalize(dir).map_err(|e| IngestError::Io {
            file: dir.display().to_string(),
            source: e,
        })?;
        if !self.dirs.insert(real.clone()) {
            let why = format!(
                "folder {} was already walked (a link loop or repeat)",
                real.display()
            );
            self.skip(dir, why);
            return Ok(());
        }
        let rd = std::fs::read_dir(dir).map_err(|e| IngestError::Io {
            file: dir.display().to_string(),
            source: e,
        })?;
        let mut entries: Vec<PathBuf> = rd.filter_map(|e| e.ok()).map(|e| e.path()).collect();
        entries.sort();
        for e in entries {
            // Follows links; a dangling link is skipped with a note.
            let md = match std::fs::metadata(&e) {
                Ok(m) => m,
                Err(err) => {
                    if wanted(&e) {
                        self.out
                            .skipped
                            .push((e.clone(), format!("cannot be read: {err}")));
                    }
                    continue;
                }
            };
            if md.is_dir() {
                self.dir(&e, wanted)?;
            } else if wanted(&e) {
                self.take_file(&e, &md)?;
            }
        }
        Ok(())
    }
}

/// Walks `paths` (see [`Discovered`]); a file named explicitly that `wanted`
/// refuses is an error saying `expected`.
pub fn discover(
    paths: &[PathBuf],
    wanted: &dyn Fn(&Path) -> bool,
    expected: &str,
) -> Result<Discovered, IngestError> {
    let mut w = Walk::default();
    for p in paths {
        let md = std::fs::metadata(p).map_err(|e| IngestError::Io {
            file: p.display().to_string(),
            source: e,
        })?;
        if md.is_dir() {
            w.dir(p, wanted)?;
        } else if wanted(p) {
            w.take_file(p, &md)?;
        } else {
            return Err(IngestError::Adapter {
                file: p.display().to_string(),
                message: expected.into(),
            });
        }
    }
    Ok(w.out)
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
