//! The local executor: `jobs` worker threads take the given runs in order, each through
//! [`record::run_one`] (the same path as a Slurm array task), each run's log in `logs/<index>.log`.
//!
//! [`Runner::Process`] runs every run in a child process `czfem study run-one DIR/manifest.json INDEX
//! --force`, as a Slurm array task does: the same code path under both executors, and a run that aborts,
//! runs out of memory or is killed loses only itself (it stays missing), never the whole study.
//! [`Runner::InProcess`] calls [`record::run_one`] in the worker thread (for the library and its tests,
//! whose binary is not czfem).

use super::manifest::{Manifest, ManifestRun};
use super::record::{self, StudyRow};
use super::{create_dir, StudyError};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// How the local executor runs one run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Runner {
    /// In the worker thread.
    InProcess,
    /// In a child process of this czfem executable.
    Process(PathBuf),
}

/// Runs `indices` of the study in `dir` with `jobs` (≥ 1) worker threads; `progress` sees every row as its
/// run ends (from the worker thread). Returns the rows in the order of `indices`.
pub fn execute(
    dir: &Path,
    manifest: &Manifest,
    indices: &[usize],
    jobs: usize,
    runner: &Runner,
    progress: &(dyn Fn(&ManifestRun, &StudyRow) + Sync),
) -> Result<Vec<StudyRow>, StudyError> {
    if jobs == 0 {
        return Err(StudyError::Invalid {
            parameter: "jobs",
            message: "need at least one worker".into(),
        });
    }
    create_dir(&dir.join("logs"))?;
    let _lock = Lock::take(dir)?;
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
                let result = match runner {
                    Runner::InProcess => run_logged(dir, manifest, index),
                    Runner::Process(exe) => run_child(exe, dir, manifest, index, jobs),
                };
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

/// Runs `index` in a child process, its output appended to the run's log; the row is the child's record,
/// or (no record: the child aborted or was killed) a row saying so, which leaves the run missing.
fn run_child(
    exe: &Path,
    dir: &Path,
    manifest: &Manifest,
    index: usize,
    jobs: usize,
) -> Result<StudyRow, StudyError> {
    let run = manifest.run(index).ok_or_else(|| StudyError::Folder {
        dir: dir.to_path_buf(),
        message: format!("the manifest has no run {index}"),
    })?;
    let log_path = dir.join(run.log());
    let open = || {
        std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&log_path)
            .map_err(super::io_err(format!("opening {}", log_path.display())))
    };
    let mut command = Command::new(exe);
    command
        .args(["study", "run-one"])
        .arg(dir.join(super::manifest::MANIFEST))
        .arg(index.to_string())
        .arg("--force")
        .stdin(Stdio::null())
        .stdout(open()?)
        .stderr(open()?);
    if std::env::var_os("RAYON_NUM_THREADS").is_none() {
        // The runs share the cores: each child gets its part, as a Slurm task gets its --cpus-per-task.
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        command.env("RAYON_NUM_THREADS", (cores / jobs).max(1).to_string());
    }
    let status = command
        .status()
        .map_err(super::io_err(format!("starting {}", exe.display())))?;
    Ok(record::read_row(dir, run).unwrap_or_else(|| {
        StudyRow::empty(
            None,
            None,
            run.dir.clone(),
            format!(
                "missing: the run's process ended ({status}) without recording it; see {}",
                run.log().display()
            ),
        )
    }))
}

/// `DIR/local.lock`: one local executor per study folder at a time, so two never run the same run at once.
struct Lock {
    path: PathBuf,
}

impl Lock {
    /// Takes the lock, or fails naming the live czfem process that holds it (a stale lock of a process
    /// that is gone is taken over).
    fn take(dir: &Path) -> Result<Lock, StudyError> {
        let path = dir.join("local.lock");
        let me = format!("{} {}", record::host_name(), std::process::id());
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    f.write_all(me.as_bytes())
                        .map_err(super::io_err(format!("writing {}", path.display())))?;
                    return Ok(Lock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let holder = std::fs::read_to_string(&path).unwrap_or_default();
                    let mut parts = holder.split_whitespace();
                    let (host, pid) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""));
                    let alive =
                        host == record::host_name() && Path::new("/proc").join(pid).exists();
                    if alive && !pid.is_empty() {
                        return Err(StudyError::Folder {
                            dir: dir.to_path_buf(),
                            message: format!(
                                "czfem process {pid} is running this study's runs here already \
                                 ({}); wait for it, or stop it",
                                path.display()
                            ),
                        });
                    }
                    // A lock left by a process that is gone.
                    let _ = std::fs::remove_file(&path);
                }
                Err(e) => return Err(super::io_err(format!("creating {}", path.display()))(e)),
            }
        }
        Err(StudyError::Folder {
            dir: dir.to_path_buf(),
            message: format!("cannot take {}", path.display()),
        })
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_local_executor_per_folder() {
        let dir = tempfile::tempdir().unwrap();
        let lock = Lock::take(dir.path()).unwrap();
        let e = Lock::take(dir.path())
            .err()
            .expect("held by a live process");
        assert!(e.to_string().contains("running this study"), "{e}");
        drop(lock);
        assert!(!dir.path().join("local.lock").exists());
        // A lock whose process is gone is taken over.
        let stale = format!("{} 4294967295", record::host_name());
        std::fs::write(dir.path().join("local.lock"), stale).unwrap();
        let _again = Lock::take(dir.path()).unwrap();
    }
}
