//! The study folder and its manifest.
//!
//! ```text
//! DIR/study.toml            the study file (a copy, or the one `czfem converge` made)
//! DIR/cases/NNNN_<label>.toml  the resolved case of every run
//! DIR/manifest.json         one row per run: index, label, case, dir, params (written last, atomically)
//! DIR/runs/NNNN_<label>/    every run's outputs, started.json and (last) study_row.json
//! DIR/logs/<index>.log      every run's log
//! DIR/local.lock           while a local executor runs the study (one at a time)
//! DIR/slurm/                the sbatch scripts and jobs.json (Slurm executor)
//! ```
//!
//! Paths in the manifest are relative to DIR, so the folder can be moved or copied back from a cluster. A
//! folder that already holds a manifest is reused only for the same study (same runs, same resolved cases);
//! otherwise preparing it is an error, never a silent mix of two studies.

use super::expand::{Param, Plan};
use super::{create_dir, io_err, StudyError};
use crate::output::atomic::write_bytes_atomic;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The manifest's file name in the study folder.
pub const MANIFEST: &str = "manifest.json";

/// Format version of `manifest.json`.
pub const FORMAT: u32 = 1;

/// Study and case files larger than this are refused (they are a few kB).
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

/// One row of the manifest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ManifestRun {
    pub index: usize,
    pub label: String,
    /// The resolved case file, relative to the study folder.
    pub case: PathBuf,
    /// The run's output folder, relative to the study folder.
    pub dir: PathBuf,
    pub params: Vec<Param>,
}

impl ManifestRun {
    /// The run's log file, relative to the study folder (`logs/<index>.log`, Slurm's `%a` pattern).
    pub fn log(&self) -> PathBuf {
        Path::new("logs").join(format!("{}.log", self.index))
    }
}

/// `manifest.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub format: u32,
    pub name: String,
    pub czfem_version: String,
    /// The base case file (absolute, where the study was made).
    pub base_case: PathBuf,
    pub combine: String,
    /// The axis keys, in order.
    pub axes: Vec<String>,
    pub runs: Vec<ManifestRun>,
}

impl Manifest {
    /// Builds the manifest of a plan.
    pub fn of(name: &str, combine: &str, axes: Vec<String>, plan: &Plan) -> Manifest {
        Manifest {
            format: FORMAT,
            name: name.to_string(),
            czfem_version: env!("CARGO_PKG_VERSION").into(),
            base_case: plan.base_case.clone(),
            combine: combine.to_string(),
            axes,
            runs: plan
                .runs
                .iter()
                .map(|r| ManifestRun {
                    index: r.index,
                    label: r.label.clone(),
                    case: Path::new("cases").join(format!("{}.toml", r.stem())),
                    dir: Path::new("runs").join(r.stem()),
                    params: r.params.clone(),
                })
                .collect(),
        }
    }

    /// The run of index `index`.
    pub fn run(&self, index: usize) -> Option<&ManifestRun> {
        self.runs.get(index).filter(|r| r.index == index)
    }
}

/// Whether [`prepare`] made the folder or found the same study in it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Prepared {
    New,
    Existing,
}

/// Writes the study folder for `plan` (cases, the study file, then the manifest), or checks that `dir`
/// already holds this very study.
pub fn prepare(
    dir: &Path,
    manifest: &Manifest,
    plan: &Plan,
    study_text: &str,
) -> Result<Prepared, StudyError> {
    let path = dir.join(MANIFEST);
    if path.exists() {
        let existing = read_manifest(&path)?;
        let folder_err = |message: String| StudyError::Folder {
            dir: dir.to_path_buf(),
            message: format!(
                "{message}; it holds another study: give another output folder, or delete this one"
            ),
        };
        if existing.runs.len() != manifest.runs.len() {
            return Err(folder_err(format!(
                "its manifest has {} runs, this study {}",
                existing.runs.len(),
                manifest.runs.len()
            )));
        }
        for ((old, new), planned) in existing.runs.iter().zip(&manifest.runs).zip(&plan.runs) {
            if old != new {
                return Err(folder_err(format!(
                    "run {} differs from its manifest",
                    new.index
                )));
            }
            let text = std::fs::read_to_string(dir.join(&old.case)).unwrap_or_default();
            if text != planned.case_text {
                return Err(folder_err(format!(
                    "the resolved case {} differs (the base case or the study changed)",
                    old.case.display()
                )));
            }
        }
        return Ok(Prepared::Existing);
    }
    for sub in ["cases", "runs", "logs"] {
        create_dir(&dir.join(sub))?;
    }
    for (run, planned) in manifest.runs.iter().zip(&plan.runs) {
        write_bytes_atomic(&dir.join(&run.case), planned.case_text.as_bytes())?;
    }
    write_bytes_atomic(&dir.join("study.toml"), study_text.as_bytes())?;
    let json = serde_json::to_string_pretty(manifest).map_err(std::io::Error::other);
    let json = json.map_err(io_err("encoding the manifest"))?;
    write_bytes_atomic(&path, json.as_bytes())?;
    Ok(Prepared::New)
}

/// Reads `manifest.json`.
pub fn read_manifest(path: &Path) -> Result<Manifest, StudyError> {
    let text = super::read_bounded(path)?;
    let m: Manifest = serde_json::from_str(&text).map_err(|e| StudyError::Folder {
        dir: path.parent().unwrap_or(Path::new("")).to_path_buf(),
        message: format!("{} is not a study manifest: {e}", path.display()),
    })?;
    if m.format != FORMAT {
        return Err(StudyError::Folder {
            dir: path.parent().unwrap_or(Path::new("")).to_path_buf(),
            message: format!(
                "{} has format {}, this czfem reads format {FORMAT}",
                path.display(),
                m.format
            ),
        });
    }
    if m.runs.iter().enumerate().any(|(i, r)| r.index != i) {
        return Err(StudyError::Folder {
            dir: path.parent().unwrap_or(Path::new("")).to_path_buf(),
            message: format!("{}: the run indices are not 0, 1, 2, …", path.display()),
        });
    }
    Ok(m)
}

/// The study folder and manifest of a `DIR` or `DIR/manifest.json` argument.
pub fn open(path: &Path) -> Result<(PathBuf, Manifest), StudyError> {
    let (dir, file) = if path.is_dir() {
        (path.to_path_buf(), path.join(MANIFEST))
    } else {
        let dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
        let dir = if dir.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            dir
        };
        (dir, path.to_path_buf())
    };
    if !file.is_file() {
        return Err(StudyError::Folder {
            dir,
            message: format!(
                "{} does not exist (is this a study folder?)",
                file.display()
            ),
        });
    }
    let manifest = read_manifest(&file)?;
    Ok((dir, manifest))
}
