//! Studies: one base case run over axes of parameters (mesh sizes, gmsh seeds, heterogeneity seeds, any
//! case key by its dotted path), locally or as one Slurm job array. docs/studies.md is the user's guide.
//!
//! A study goes through plain files in its folder, so that it is reproducible, inspectable before it runs,
//! resumable, and the same whichever executor ran it:
//! 1. [`spec`] reads the study file; [`expand`] turns it into one resolved case per run (the product or the
//!    zip of the axes, bounded by [`MAX_RUNS`]);
//! 2. [`manifest`] writes `cases/NNNN_<label>.toml` and then `manifest.json` (atomically, before anything
//!    runs): one row per run with its index, label, resolved case, output folder and parameters;
//! 3. [`record::run_one`] executes one row: it writes `runs/<dir>/started.json`, runs the case into
//!    `runs/<dir>/`, and writes `runs/<dir>/study_row.json` last, atomically, so a run without that file is
//!    not done whatever else its folder holds. [`local`] runs rows from worker threads, each in a child
//!    process `czfem study run-one`; [`slurm`] submits them as one array whose tasks call the same;
//! 4. [`state`] tells done / failed / running / queued / missing from those files (and `squeue`/`sacct`);
//!    [`collect`] writes `study.csv` (one row per manifest row, in manifest order) and `study.png`.
//!
//! `czfem converge` ([`converge()`]) is the mesh study of this machinery: axes `mesh.size` × `mesh.seed`,
//! run locally, tabulated as `convergence.csv` / `convergence.png`.

pub mod cli;
pub mod collect;
pub mod converge;
pub mod expand;
pub mod figure;
pub mod local;
pub mod manifest;
pub mod record;
pub mod slurm;
pub mod spec;
pub mod state;
pub mod stats;
pub mod table;

pub use converge::{converge, converge_with, converge_with_progress, parse_sizes};
pub use local::Runner;
pub use record::StudyRow;
pub use stats::{size_stats, summary_table, SizeStats, Spread};
pub use table::{csv_line, write_csv, CSV_HEADER};

use std::path::PathBuf;

/// The most runs one study may have. A study expands its runs (and writes one case file per run) before
/// anything runs, so the count is checked first; a larger study is split into several.
pub const MAX_RUNS: usize = 10_000;

/// A run counts for the strength once its load has fallen below this fraction of its peak.
pub const PAST_PEAK: f64 = 0.95;

/// Errors that stop a study before it starts, or when its files cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A parameter of the study itself (command line) is unusable.
    #[error("`{parameter}`: {message}")]
    Invalid {
        parameter: &'static str,
        message: String,
    },
    /// The study file is unusable.
    #[error("{}: {message}", file.display())]
    Spec { file: PathBuf, message: String },
    /// The base case cannot be used (or cannot be remeshed).
    #[error("case {}: {message}", case.display())]
    Case { case: PathBuf, message: String },
    /// The study folder does not hold what this command needs.
    #[error("study folder {}: {message}", dir.display())]
    Folder { dir: PathBuf, message: String },
    /// The scheduler refused or is missing.
    #[error("slurm: {0}")]
    Slurm(String),
    #[error("{context}: {source}")]
    Io {
        context: String,
        source: std::io::Error,
    },
    #[error(transparent)]
    File(#[from] crate::fsio::FileError),
    #[error(transparent)]
    Output(#[from] crate::output::atomic::OutputError),
    #[error(transparent)]
    Plot(#[from] crate::output::plot::PlotError),
}

/// `map_err` helper for I/O errors with a context.
pub(crate) fn io_err(context: impl Into<String>) -> impl FnOnce(std::io::Error) -> StudyError {
    let context = context.into();
    move |source| StudyError::Io { context, source }
}

/// Creates a folder and its parents.
pub(crate) fn create_dir(dir: &std::path::Path) -> Result<(), StudyError> {
    std::fs::create_dir_all(dir).map_err(io_err(format!("creating {}", dir.display())))
}

/// Reads a small text file through the bounded reader of `fsio`: a regular file of at most [`manifest::MAX_INPUT_BYTES`].
pub fn read_bounded(path: &std::path::Path) -> Result<String, StudyError> {
    Ok(crate::fsio::read_text_bounded(
        path,
        manifest::MAX_INPUT_BYTES,
        "a study or case file",
    )?)
}
