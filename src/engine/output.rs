//! The one guard of every command that writes a file (`export`, `sensors-sim`,
//! `eval --json`, `body-map`): a user's data is never the thing overwritten.
//!
//! - The database and its side files (`-wal`, `-shm`, `-journal`) and any
//!   stored take's source or skeleton file are refused, `--force` or not.
//! - An existing file is replaced only when asked (`overwrite`), and only a
//!   regular file: a folder, a symbolic link, a device, a FIFO or a socket is
//!   refused (renaming over it would put a regular file in its place, as a
//!   device node or a link target would silently become a BVH).
//! - A SQLite file (its first 16 bytes `SQLite format 3\0`) is refused: it is
//!   someone's database, whether or not it is the one open.
//! - The bytes go to a temporary file beside the target, renamed into place:
//!   a failure leaves neither a half-written file nor a truncated old one.

use super::EngineError;
use std::path::{Path, PathBuf};

/// What a write may not touch besides the target's own checks.
#[derive(Debug, Clone, Default)]
pub struct Protected {
    /// Files never to overwrite (resolved the same way as the target), each
    /// with what it is (the refusal says it).
    pub files: Vec<(PathBuf, String)>,
}

impl Protected {
    /// The database at `db` and its side files.
    pub fn database(db: &Path) -> Protected {
        let mut p = Protected::default();
        p.add_database(db);
        p
    }

    /// Adds the database at `db` and its side files.
    pub fn add_database(&mut self, db: &Path) {
        let base = resolved(db);
        for suffix in ["", "-wal", "-shm", "-journal"] {
            let mut side = base.clone().into_os_string();
            side.push(suffix);
            self.files.push((
                PathBuf::from(side),
                "is the open buyofu database (or one of its side files)".into(),
            ));
        }
    }
}

/// The path as it will be resolved on disk: canonical for an existing file,
/// else the canonical parent joined with the name.
pub(crate) fn resolved(p: &Path) -> PathBuf {
    if let Ok(c) = std::fs::canonicalize(p) {
        return c;
    }
    let parent = p
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    match (std::fs::canonicalize(parent), p.file_name()) {
        (Ok(d), Some(n)) => d.join(n),
        _ => p.to_path_buf(),
    }
}

fn refuse(out: &Path, message: impl Into<String>) -> EngineError {
    EngineError::File {
        file: out.display().to_string(),
        message: message.into(),
    }
}

/// Whether `out` may be written: see the module docs.
pub fn check_output(out: &Path, overwrite: bool, protected: &Protected) -> Result<(), EngineError> {
    let target = resolved(out);
    let meta = std::fs::symlink_metadata(out);
    if let Ok(m) = &meta {
        let t = m.file_type();
        if t.is_dir() {
            return Err(refuse(out, "is a folder; give a file name"));
        }
        if t.is_symlink() {
            return Err(refuse(
                out,
                "is a symbolic link; give the file itself (a link is never replaced)",
            ));
        }
        if !t.is_file() {
            return Err(refuse(
                out,
                "is not a regular file (a device, FIFO or socket); it is never replaced",
            ));
        }
    }
    if let Some((_, what)) = protected.files.iter().find(|p| p.0 == target) {
        return Err(refuse(out, format!("{what}; choose another output file")));
    }
    if meta.is_ok() {
        if is_sqlite(out) {
            return Err(refuse(
                out,
                "is a SQLite database; it is never replaced, choose another output file",
            ));
        }
        if !overwrite {
            return Err(refuse(
                out,
                "already exists; choose another name or pass --force to replace it",
            ));
        }
    }
    Ok(())
}

fn is_sqlite(p: &Path) -> bool {
    use std::io::Read;
    let mut head = [0u8; 16];
    std::fs::File::open(p)
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok()
        && &head == b"SQLite format 3\0"
}

/// Writes `out` through `write` after [`check_output`]: into a temporary file
/// beside it, renamed into place when `write` succeeds.
pub fn write_output(
    out: &Path,
    overwrite: bool,
    protected: &Protected,
    write: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> Result<(), EngineError> {
    check_output(out, overwrite, protected)?;
    let mut tmp = out.as_os_str().to_owned();
    tmp.push(format!(".buyofu-tmp-{}", std::process::id()));
    let tmp = PathBuf::from(tmp);
    let written = std::fs::File::create(&tmp).and_then(|f| {
        let mut w = std::io::BufWriter::new(f);
        write(&mut w)?;
        use std::io::Write;
        w.flush()?;
        w.get_ref().sync_all()
    });
    let renamed = written.and_then(|_| std::fs::rename(&tmp, out));
    if let Err(e) = renamed {
        let _ = std::fs::remove_file(&tmp);
        return Err(refuse(out, e.to_string()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn special_files_links_and_databases_are_never_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let none = Protected::default();
        let new = d.join("new.txt");
        write_output(&new, false, &none, |w| w.write_all(b"a")).unwrap();
        assert_eq!(std::fs::read(&new).unwrap(), b"a");
        // Existing: only with overwrite.
        assert!(write_output(&new, false, &none, |w| w.write_all(b"b")).is_err());
        write_output(&new, true, &none, |w| w.write_all(b"b")).unwrap();
        assert_eq!(std::fs::read(&new).unwrap(), b"b");
        // A symbolic link is refused and its target kept.
        #[cfg(unix)]
        {
            let link = d.join("link.txt");
            std::os::unix::fs::symlink(&new, &link).unwrap();
            assert!(write_output(&link, true, &none, |w| w.write_all(b"c")).is_err());
            assert!(
                std::fs::symlink_metadata(&link)
                    .unwrap()
                    .file_type()
                    .is_symlink()
            );
            assert_eq!(std::fs::read(&new).unwrap(), b"b");
            // A device node is refused even with overwrite.
            let dev = Path::new("/dev/null");
            assert!(check_output(dev, true, &none).is_err());
        }
        // A folder.
        assert!(check_output(d, true, &none).is_err());
        // A SQLite file, with overwrite.
        let db = d.join("other.db");
        std::fs::write(&db, b"SQLite format 3\0rest of the header").unwrap();
        assert!(write_output(&db, true, &none, |w| w.write_all(b"x")).is_err());
        assert!(
            std::fs::read(&db)
                .unwrap()
                .starts_with(b"SQLite format 3\0")
        );
        // The protected database's side file, even when missing.
        let open = d.join("open.db");
        let p = Protected::database(&open);
        assert!(check_output(&d.join("open.db-wal"), true, &p).is_err());
        assert!(check_output(&d.join("open.db2"), true, &p).is_ok());
        // A failing writer leaves nothing behind.
        let fail = d.join("fail.txt");
        assert!(write_output(&fail, false, &none, |_| Err(std::io::Error::other("x"))).is_err());
        assert!(!fail.exists());
        assert_eq!(
            std::fs::read_dir(d).unwrap().count(),
            2 + cfg!(unix) as usize
        );
    }
}
