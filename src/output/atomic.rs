//! Atomic file writes: write a temporary file next to the target, flush it, then rename it over the target.
//! A reader therefore sees either the old complete file or the new complete file, never a half-written one,
//! even if the writer crashes. Every writer of the project goes through here. The data are not fsync'ed (a
//! run writes hundreds of step files and fsync costs tens of ms each here): the guarantee covers a crash of
//! czfem, not a power loss of the machine.
//!
//! The temporary file is `.<name>.tmp-<pid>-<n>` in the target's directory (same file system, so the rename
//! is atomic); it is removed if writing fails. The target's directory must exist.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Errors of the output writers.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Writing or renaming failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: io::Error,
    },
    /// A data array has the wrong number of values.
    #[error("{}: array \"{array}\" on {block}: expected {expected} values, found {found}", path.display())]
    ArrayLength {
        path: PathBuf,
        array: String,
        block: &'static str,
        expected: usize,
        found: usize,
    },
    /// A cell refers to a point that does not exist.
    #[error("{}: {block} cell {cell} refers to point {index}, but there are {points} points", path.display())]
    CellIndex {
        path: PathBuf,
        block: &'static str,
        cell: usize,
        index: usize,
        points: usize,
    },
    /// Any other invalid input (named array without components, non-finite time value, ...).
    #[error("{}: {message}", path.display())]
    Invalid { path: PathBuf, message: String },
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Removes the temporary file unless it was renamed into place.
struct TempGuard {
    path: PathBuf,
    armed: bool,
}

impl Drop for TempGuard {
    fn drop(&mut self) {
        if self.armed {
            let _ = fs::remove_file(&self.path);
        }
    }
}

/// Writes `path` atomically: `fill` writes the content into a buffered temporary file.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<(), OutputError>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let io_err = |source: io::Error| OutputError::Io {
        path: path.to_path_buf(),
        source,
    };
    let name = path.file_name().ok_or_else(|| {
        io_err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "not a file path",
        ))
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".tmp-{}-{n}", std::process::id()));
    let tmp = dir.join(tmp_name);
    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .map_err(io_err)?;
    let mut guard = TempGuard {
        path: tmp.clone(),
        armed: true,
    };
    let mut w = BufWriter::with_capacity(1 << 20, file);
    fill(&mut w).map_err(io_err)?;
    let file: File = w.into_inner().map_err(|e| io_err(e.into_error()))?;
    drop(file);
    fs::rename(&tmp, path).map_err(io_err)?;
    guard.armed = false;
    Ok(())
}

/// Writes `bytes` to `path` atomically.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_atomic(path, |w| w.write_all(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leftovers(dir: &Path) -> Vec<String> {
        fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp-"))
            .collect()
    }

    #[test]
    fn writes_and_replaces() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write_bytes_atomic(&p, b"first").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"first");
        write_atomic(&p, |w| write!(w, "second {}", 2)).unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "second 2");
        assert!(leftovers(dir.path()).is_empty());
    }

    #[test]
    fn failed_write_keeps_old_file_and_cleans_up() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("b.txt");
        write_bytes_atomic(&p, b"complete").unwrap();
        let err = write_atomic(&p, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("simulated failure"))
        })
        .unwrap_err();
        assert!(matches!(err, OutputError::Io { .. }));
        assert!(err.to_string().contains("simulated failure"));
        assert_eq!(fs::read(&p).unwrap(), b"complete");
        assert!(leftovers(dir.path()).is_empty());
    }

    #[test]
    fn missing_directory_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("no_such_dir").join("c.txt");
        let err = write_bytes_atomic(&p, b"x").unwrap_err();
        assert!(err.to_string().contains("no_such_dir"), "{err}");
    }
}
