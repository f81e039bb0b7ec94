//! The errors of the output writers, and their atomic write: [`crate::fsio::write_atomic`] (the one atomic
//! writer of the project: temporary file beside the target, renamed over it when complete; regular files
//! only) with its errors as [`OutputError`].

use crate::fsio::{self, FileError};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Errors of the output writers.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Writing or renaming failed, or the target is not a regular file.
    #[error(transparent)]
    Io(#[from] FileError),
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

/// Writes `path` atomically: `fill` writes the content into a buffered temporary file.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<(), OutputError>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    Ok(fsio::write_atomic(path, fill)?)
}

/// Writes `bytes` to `path` atomically.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_atomic(path, |w| w.write_all(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_keep_the_file_and_the_cause() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("b.txt");
        write_bytes_atomic(&p, b"complete").unwrap();
        let err = write_atomic(&p, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("simulated failure"))
        })
        .unwrap_err();
        assert!(matches!(err, OutputError::Io(FileError::Write { .. })));
        assert!(err.to_string().contains("simulated failure"), "{err}");
        assert!(err.to_string().contains("b.txt"), "{err}");
        assert_eq!(std::fs::read(&p).unwrap(), b"complete");
    }
}
