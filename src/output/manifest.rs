//! The manifest of an output folder: `.czfem-manifest` lists, one relative path a line, every file czfem has
//! written (or is about to write) there. A run that starts in a folder first removes the files the previous
//! run listed, so no stale step VTU, `path.csv` or figure of an earlier run survives beside the new ones,
//! and nothing czfem did not write is touched: a listed name is removed only if it is still a regular file
//! inside the folder (no `..`, no absolute path, no symlink followed).
//!
//! A file is claimed before it is written ([`Manifest::claim`]), and the manifest is rewritten atomically
//! whenever a claim adds a name, so a crash never leaves a czfem file the manifest does not list. Step files
//! are claimed in blocks that grow with the run ([`Manifest::claim_block`]), which keeps the rewrites O(N).

use crate::fsio::{self, FileError};
use std::collections::BTreeSet;
use std::io::{self, Write};
use std::path::{Component, Path, PathBuf};

/// File name of the manifest inside the output folder.
pub const MANIFEST: &str = ".czfem-manifest";

const HEADER: &str =
    "# czfem: files written by czfem into this folder; a new run here removes them first";

/// The files czfem has claimed in one output folder.
#[derive(Debug)]
pub struct Manifest {
    dir: PathBuf,
    files: BTreeSet<String>,
}

/// Whether `name` is a relative path of plain components (what czfem itself writes).
fn is_own_name(name: &str) -> bool {
    let p = Path::new(name);
    !name.is_empty() && p.components().all(|c| matches!(c, Component::Normal(_)))
}

impl Manifest {
    /// Removes the files an earlier run listed in `dir`'s manifest, then starts an empty manifest.
    /// `dir` must exist.
    pub fn start(dir: &Path) -> Result<Manifest, FileError> {
        let path = dir.join(MANIFEST);
        let old = match fsio::read_text_bounded(&path, fsio::MAX_TEXT_BYTES, "a manifest") {
            Ok(text) => text,
            Err(FileError::Read { cause, .. }) if cause.kind() == io::ErrorKind::NotFound => {
                String::new()
            }
            Err(e) => return Err(e),
        };
        for name in old.lines().map(str::trim) {
            if name.starts_with('#') || !is_own_name(name) {
                continue;
            }
            let file = dir.join(name);
            let Ok(meta) = std::fs::symlink_metadata(&file) else {
                continue;
            };
            if meta.is_file() {
                std::fs::remove_file(&file)
                    .map_err(|cause| FileError::Write { path: file, cause })?;
            }
        }
        let manifest = Manifest {
            dir: dir.to_path_buf(),
            files: BTreeSet::new(),
        };
        manifest.write()?;
        Ok(manifest)
    }

    /// Whether `name` is claimed.
    pub fn contains(&self, name: &str) -> bool {
        self.files.contains(name)
    }

    /// The claimed names, sorted.
    pub fn files(&self) -> impl Iterator<Item = &str> {
        self.files.iter().map(String::as_str)
    }

    /// Claims `names` (relative to the folder) before they are written; rewrites the manifest if any is new.
    pub fn claim<I, S>(&mut self, names: I) -> Result<(), FileError>
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        let mut added = false;
        for n in names {
            let n = n.into();
            debug_assert!(is_own_name(&n), "{n}");
            added |= self.files.insert(n);
        }
        if added {
            self.write()?;
        }
        Ok(())
    }

    /// Claims `name` and, if it was not claimed yet, the names `more` yields as well: as many of them as
    /// are already claimed, at least 16 (the blocks double, so N step files cost O(log N) rewrites).
    pub fn claim_block(
        &mut self,
        name: &str,
        more: impl Iterator<Item = String>,
    ) -> Result<(), FileError> {
        if self.contains(name) {
            return Ok(());
        }
        let n = self.files.len().max(16);
        self.claim(std::iter::once(name.to_string()).chain(more.take(n)))
    }

    fn write(&self) -> Result<(), FileError> {
        fsio::write_atomic(&self.dir.join(MANIFEST), |w: &mut dyn Write| {
            writeln!(w, "{HEADER}")?;
            for f in &self.files {
                writeln!(w, "{f}")?;
            }
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    #[test]
    fn a_new_run_removes_only_listed_regular_files_inside() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        fs::create_dir(d.join("steps")).unwrap();
        let outside = tempfile::tempdir().unwrap();
        fs::write(outside.path().join("victim"), "keep").unwrap();
        let mut m = Manifest::start(d).unwrap();
        m.claim(["a.csv", "steps/s1.vtu"]).unwrap();
        for f in ["a.csv", "steps/s1.vtu", "mine.txt"] {
            fs::write(d.join(f), "x").unwrap();
        }
        // a hand-edited manifest naming files outside the folder or through a symlink
        let text = fs::read_to_string(d.join(MANIFEST)).unwrap();
        let victim = outside.path().join("victim");
        std::os::unix::fs::symlink(&victim, d.join("link")).unwrap();
        let hostile = format!("{text}../x\n{}\nlink\nsteps\n", victim.display());
        fs::write(d.join(MANIFEST), hostile).unwrap();
        let m = Manifest::start(d).unwrap();
        assert_eq!(m.files().count(), 0);
        assert!(!d.join("a.csv").exists() && !d.join("steps/s1.vtu").exists());
        assert!(
            d.join("mine.txt").is_file(),
            "a file czfem did not list is kept"
        );
        assert!(d.join("link").exists() && d.join("steps").is_dir());
        assert_eq!(fs::read_to_string(&victim).unwrap(), "keep");
    }

    #[test]
    fn blocks_grow() {
        let dir = tempfile::tempdir().unwrap();
        let mut m = Manifest::start(dir.path()).unwrap();
        let names = |from: usize| (from..).map(|k| format!("s{k}"));
        m.claim_block("s0", names(1)).unwrap();
        assert_eq!(m.files().count(), 17);
        m.claim_block("s5", names(6)).unwrap();
        assert_eq!(m.files().count(), 17, "already claimed: no rewrite");
        m.claim_block("s17", names(18)).unwrap();
        assert_eq!(m.files().count(), 35);
    }
}
