//! Every file czfem reads or writes goes through here: bounded reads of regular files, and the one atomic
//! writer. The module depends on nothing else in the crate, so any module may use it.
//!
//! **Reads** ([`read_bounded`]): only regular files (a symlink is followed) are read, and at most a stated
//! number of bytes: `/dev/zero`, a FIFO or a directory given as an input is refused with its kind named,
//! and a file larger than the limit is refused before it is read (the read itself stops at the limit too,
//! should the file grow meanwhile).
//!
//! **Writes** ([`write_atomic`], [`write_atomic_via`]): the content goes into a temporary file
//! `.<stem>.tmp-<pid>-<n>.<ext>` next to the target (same file system), which is renamed over the target
//! only once it is complete; a reader therefore sees the old complete file or the new complete file, never
//! a half written one, even if czfem crashes. The temporary file is removed on every failure. The target
//! must be absent or a regular file: a device, FIFO, socket, directory or symlink is refused (a rename would
//! replace it by a regular file; following a symlink could write outside the output folder). The data are
//! not fsync'ed (a run writes hundreds of step files and fsync costs tens of ms each): the guarantee covers
//! a crash of czfem, not a power loss of the machine.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Largest case file, path CSV or manifest read (bytes): far above any real one.
pub const MAX_TEXT_BYTES: u64 = 16 << 20;
/// Largest `.msh` file read (bytes): about 8 million triangles in MSH 4.1 ASCII.
pub const MAX_MESH_BYTES: u64 = 1 << 30;

/// Errors of reading and writing files.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// Reading failed (the OS error is the cause and is printed once, by the error chain).
    #[error("cannot read {}: {}", path.display(), describe(cause))]
    Read { path: PathBuf, cause: io::Error },
    /// Writing, flushing or renaming failed.
    #[error("cannot write {}: {}", path.display(), describe(cause))]
    Write { path: PathBuf, cause: io::Error },
    /// The path exists but is not a regular file.
    #[error("{}: is {kind}, not a regular file; czfem {action} regular files only", path.display())]
    NotRegular {
        path: PathBuf,
        kind: &'static str,
        action: &'static str,
    },
    /// A file to read is larger than its limit.
    #[error("{}: {size} bytes is more than the {limit} bytes accepted for {what}", path.display())]
    TooLarge {
        path: PathBuf,
        size: u64,
        limit: u64,
        what: &'static str,
    },
}

impl FileError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            FileError::Read { path, .. }
            | FileError::Write { path, .. }
            | FileError::NotRegular { path, .. }
            | FileError::TooLarge { path, .. } => path,
        }
    }

    /// The error as an `io::Error` whose text omits the path (for error types that name the path
    /// themselves).
    pub fn into_io(self) -> io::Error {
        let text = self.to_string();
        let prefix = format!("{}: ", self.path().display());
        let reason = match &self {
            FileError::Read { cause, .. } | FileError::Write { cause, .. } => describe(cause),
            _ => text.strip_prefix(&prefix).unwrap_or(&text).to_string(),
        };
        let kind = match &self {
            FileError::Read { cause, .. } | FileError::Write { cause, .. } => cause.kind(),
            _ => io::ErrorKind::InvalidInput,
        };
        io::Error::new(kind, reason)
    }
}

/// An OS error in words: "does not exist" only for a missing file, the OS text otherwise (a symlink loop says
/// so, a permission problem says so).
pub fn describe(e: &io::Error) -> String {
    match e.kind() {
        io::ErrorKind::NotFound => "no such file or directory".into(),
        _ => {
            let text = e.to_string();
            // "Too many levels of symbolic links (os error 40)": keep the words, drop the number
            match text.find(" (os error") {
                Some(i) => text[..i].to_string(),
                None => text,
            }
        }
    }
}

/// What kind of file system object `meta` describes, in words ("a directory", "a character device", ...).
pub fn kind_of(meta: &fs::Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_dir() {
        return "a directory";
    }
    if t.is_symlink() {
        return "a symbolic link";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_file() {
        "a regular file"
    } else {
        "a special file"
    }
}

/// Checks that `path` is a regular file to read (a symlink is followed) and returns its size.
pub fn regular_input(path: &Path) -> Result<u64, FileError> {
    let meta = fs::metadata(path).map_err(|cause| FileError::Read {
        path: path.to_path_buf(),
        cause,
    })?;
    if !meta.is_file() {
        return Err(FileError::NotRegular {
            path: path.to_path_buf(),
            kind: kind_of(&meta),
            action: "reads",
        });
    }
    Ok(meta.len())
}

/// Reads a regular file of at most `limit` bytes; `what` names it in the error ("a case file").
pub fn read_bounded(path: &Path, limit: u64, what: &'static str) -> Result<Vec<u8>, FileError> {
    let size = regular_input(path)?;
    let too_large = |size| FileError::TooLarge {
        path: path.to_path_buf(),
        size,
        limit,
        what,
    };
    if size > limit {
        return Err(too_large(size));
    }
    let read_err = |cause| FileError::Read {
        path: path.to_path_buf(),
        cause,
    };
    let file = File::open(path).map_err(read_err)?;
    let mut bytes = Vec::with_capacity(usize::try_from(size).unwrap_or(0));
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(read_err)?;
    if bytes.len() as u64 > limit {
        return Err(too_large(bytes.len() as u64));
    }
    Ok(bytes)
}

/// [`read_bounded`] as UTF-8 text.
pub fn read_text_bounded(path: &Path, limit: u64, what: &'static str) -> Result<String, FileError> {
    let bytes = read_bounded(path, limit, what)?;
    String::from_utf8(bytes).map_err(|e| FileError::Read {
        path: path.to_path_buf(),
        cause: io::Error::new(io::ErrorKind::InvalidData, e),
    })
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

/// The file an atomic write replaces: `path` itself if it is absent or a regular file; an error for anything
/// else. A symlink is refused too: following it could write outside the output folder, replacing it would
/// replace a file that is not a regular one.
pub fn write_target(path: &Path) -> Result<PathBuf, FileError> {
    match fs::symlink_metadata(path) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(path.to_path_buf()),
        Err(cause) => Err(FileError::Write {
            path: path.to_path_buf(),
            cause,
        }),
        Ok(meta) if meta.is_file() => Ok(path.to_path_buf()),
        Ok(meta) => Err(FileError::NotRegular {
            path: path.to_path_buf(),
            kind: kind_of(&meta),
            action: "writes",
        }),
    }
}

/// Writes `path` atomically: `fill` writes the content into a buffered temporary file.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<(), FileError>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    write_atomic_via(path, |tmp| {
        let file = OpenOptions::new().write(true).truncate(true).open(tmp)?;
        let mut w = BufWriter::with_capacity(1 << 20, file);
        fill(&mut w)?;
        w.into_inner().map_err(io::IntoInnerError::into_error)?;
        Ok(())
    })
}

/// Writes `path` atomically through a library that writes to a path itself: `fill` gets the path of the
/// (created, empty) temporary file and fills it; it is renamed over the target once `fill` succeeds.
pub fn write_atomic_via<F>(path: &Path, fill: F) -> Result<(), FileError>
where
    F: FnOnce(&Path) -> io::Result<()>,
{
    let target = write_target(path)?;
    let write_err = |cause: io::Error| FileError::Write {
        path: path.to_path_buf(),
        cause,
    };
    let name = target.file_name().ok_or_else(|| {
        write_err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "not a file path",
        ))
    })?;
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    // `.<stem>.tmp-<pid>-<n>.<ext>`: the extension kept for libraries that choose the format by it
    let stem = Path::new(name).file_stem().unwrap_or(name);
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(stem);
    tmp_name.push(format!(".tmp-{}-{n}", std::process::id()));
    if let Some(ext) = Path::new(name).extension() {
        tmp_name.push(".");
        tmp_name.push(ext);
    }
    let tmp = dir.join(tmp_name);
    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .map_err(write_err)?;
    drop(file);
    let mut guard = TempGuard {
        path: tmp.clone(),
        armed: true,
    };
    fill(&tmp).map_err(write_err)?;
    fs::rename(&tmp, &target).map_err(write_err)?;
    guard.armed = false;
    Ok(())
}

/// Writes `bytes` to `path` atomically.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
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
        assert!(matches!(err, FileError::Write { .. }));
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

    #[test]
    fn a_symlink_is_neither_followed_nor_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.txt");
        let link = dir.path().join("link.txt");
        fs::write(&real, "old").unwrap();
        std::os::unix::fs::symlink(&real, &link).unwrap();
        let e = write_bytes_atomic(&link, b"new").unwrap_err();
        assert!(e.to_string().contains("a symbolic link"), "{e}");
        assert!(fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(fs::read(&real).unwrap(), b"old");
        assert!(leftovers(dir.path()).is_empty());
    }

    #[test]
    fn directories_and_devices_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let e = write_bytes_atomic(dir.path(), b"x").unwrap_err();
        assert!(e.to_string().contains("a directory"), "{e}");
        let e = write_bytes_atomic(Path::new("/dev/null"), b"x").unwrap_err();
        assert!(e.to_string().contains("a character device"), "{e}");
        let e = read_bounded(Path::new("/dev/zero"), 10, "a test file").unwrap_err();
        assert!(e.to_string().contains("a character device"), "{e}");
    }

    #[test]
    fn reads_are_bounded() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("big.txt");
        fs::write(&p, vec![b'a'; 100]).unwrap();
        assert_eq!(read_bounded(&p, 100, "a test file").unwrap().len(), 100);
        let e = read_bounded(&p, 99, "a test file").unwrap_err();
        assert!(e.to_string().contains("100 bytes"), "{e}");
        let e = read_bounded(&dir.path().join("none"), 99, "a test file").unwrap_err();
        assert!(e.to_string().contains("no such file"), "{e}");
    }
}
