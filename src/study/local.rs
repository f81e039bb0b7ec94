//! The local executor: `jobs` worker threads take the given runs in order, each through
//! [`record::run_one`] (the same path as a Slurm array task), each run's log in `logs/<index>.log`.

use super::manifest::{Manifest, ManifestRun};
use super::record::{self, StudyRow};
use super::{create_dir, StudyError};
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Runs `indices` of the study in `dir` with `jobs` (≥ 1) worker threads; `progress` sees every row as its
/// run is recorded (from the worker thread). Returns the rows in the order of `indices`.
pub fn execute(
    dir: &Path,
    manifest: &Manifest,
    indices: &[usize],
    jobs: usize,
    progress: &(dyn Fn(&ManifestRun, &StudyRow) + Sync),
) -> Result<Vec<StudyRow>, StudyError> {
    if jobs == 0 {
        return Err(StudyError::Invalid {
            parameter: "jobs",
            message: "need at least one worker".into(),
        });
    }
    create_dir(&dir.join("logs"))?;
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<StudyRow, StudyError>>>> =
        Mutex::new((0..indices.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..jobs.min(indices.len()) {
            scope.spawn(|| loop {
                let slot = next.fetch_add(1, Ordering::Relaxed);
                let Some(&index) = indices.get(slot) else {
                    break;
                };
                let result = run_logged(dir, manifest, index);
                if let (Ok(row), Some(run)) = (&result, manifest.run(index)) {
                    progress(run, row);
                }
                // A poisoned lock only means another worker panicked while holding it; the data is a
                // plain vector of finished results and stays valid.
                let mut guard = results.lock().unwrap_or_else(|e| e.into_inner());
                if let Some(s) = guard.get_mut(slot) {
                    *s = Some(result);
                }
            });
        }
    });
    let results = results.into_inner().unwrap_or_else(|e| e.into_inner());
    results
        .into_iter()
        .zip(indices)
        .map(|(r, &index)| {
            r.unwrap_or_else(|| {
                Err(StudyError::Folder {
                    dir: dir.to_path_buf(),
                    message: format!("the worker thread ended before recording run {index}"),
                })
            })
        })
        .collect()
}

/// [`record::run_one`] with its log lines appended to `logs/<index>.log`.
fn run_logged(dir: &Path, manifest: &Manifest, index: usize) -> Result<StudyRow, StudyError> {
    let log_path = manifest
        .run(index)
        .map(|r| dir.join(r.log()))
        .unwrap_or_else(|| dir.join("logs/unknown.log"));
    let mut file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&log_path)
        .ok();
    record::run_one(dir, manifest, index, &mut |line| {
        if let Some(f) = file.as_mut() {
            // A log line that cannot be written loses only the log; the record is what counts.
            let _ = writeln!(f, "{line}");
        }
    })
}
