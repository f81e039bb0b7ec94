//! Executing one run of a study and recording it.
//!
//! [`run_one`] writes `started.json` (host, pid, Slurm task) into the run folder, runs the resolved case
//! there, and writes `study_row.json` ([`StudyRow`]) last, atomically. A run folder without
//! `study_row.json` is therefore not done, whatever else it holds: a run killed midway (an array task
//! cancelled, timed out or out of memory) leaves `started.json` and a `summary.json` whose status is still
//! `running`, never a record that looks complete. A run that cannot be done (invalid model, gmsh error, a
//! panic) is recorded too, with the status `failed: <reason>`.

use super::manifest::{Manifest, ManifestRun};
use super::{create_dir, io_err, StudyError, PAST_PEAK};
use crate::case::Case;
use crate::output::atomic::write_bytes_atomic;
use crate::run::{run, RunOptions};
use serde::{Deserialize, Serialize};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The record of a finished run, in its folder.
pub const ROW_FILE: &str = "study_row.json";

/// Written when a run starts.
pub const STARTED_FILE: &str = "started.json";

/// One run of a study (a row of `convergence.csv`). Counts and results are `None` when the run did not
/// get that far.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyRow {
    /// Element size h given to gmsh (m); `None` when the run used its mesh file's own size.
    pub size: Option<f64>,
    /// gmsh seed; `None` when the run did not set one.
    pub seed: Option<u64>,
    /// Block-structure seed (`[blocks] seed`); `None` for a case without blocks.
    #[serde(default)]
    pub block_seed: Option<u64>,
    pub triangles: Option<usize>,
    pub interfaces: Option<usize>,
    pub dofs: Option<usize>,
    /// Largest load of the path (N, for the case's thickness).
    pub peak_load_n: Option<f64>,
    /// `brazilian_strength_Pa` or `ucs_Pa` of the run's summary (Pa); `None` without a `[report] test`.
    pub strength_pa: Option<f64>,
    /// Dissipated energy at the end of the run (J).
    pub dissipated_j: Option<f64>,
    pub steps: Option<usize>,
    pub newton_iterations: Option<usize>,
    /// Wall-clock time of the run, meshing included (s).
    pub wall_s: f64,
    /// `"completed"`, `"stopped: <reason>"`, `"failed: <reason>"` (or, from collect, `"missing: …"`).
    pub status: String,
    /// Load at the last converged step (N).
    pub final_load_n: Option<f64>,
    pub cutbacks: Option<usize>,
    /// External work and stored energy at the end (J): `W − stored` is the dissipated energy by the energy
    /// balance, which does not carry the ledger's first-order step error (validation/README.md, run 3).
    pub external_work_j: Option<f64>,
    pub stored_j: Option<f64>,
    /// `(W − stored − dissipated) / W` at the end.
    pub energy_imbalance_rel: Option<f64>,
    /// The run's output folder, relative to the study folder.
    pub run_dir: PathBuf,
}

impl StudyRow {
    /// A row with no results.
    pub fn empty(
        size: Option<f64>,
        seed: Option<u64>,
        run_dir: PathBuf,
        status: String,
    ) -> StudyRow {
        StudyRow {
            size,
            seed,
            block_seed: None,
            triangles: None,
            interfaces: None,
            dofs: None,
            peak_load_n: None,
            strength_pa: None,
            dissipated_j: None,
            steps: None,
            newton_iterations: None,
            wall_s: 0.0,
            status,
            final_load_n: None,
            cutbacks: None,
            external_work_j: None,
            stored_j: None,
            energy_imbalance_rel: None,
            run_dir,
        }
    }

    /// The run completed (its stop rule ended it).
    pub fn completed(&self) -> bool {
        self.status == "completed"
    }

    /// The run ended by itself (completed or stopped with its results so far): it is done, rerunning it would
    /// give the same row.
    pub fn done(&self) -> bool {
        self.completed() || self.status.starts_with("stopped")
    }

    /// The run passed its peak: its load fell below [`PAST_PEAK`] of the peak afterwards.
    pub fn past_peak(&self) -> bool {
        match (self.peak_load_n, self.final_load_n) {
            (Some(p), Some(f)) => p > 0.0 && f < PAST_PEAK * p,
            _ => false,
        }
    }

    /// The strength, or the peak load for a case without a test kind, when the run passed its peak.
    pub fn strength_or_peak(&self) -> Option<f64> {
        if self.past_peak() {
            self.strength_pa.or(self.peak_load_n)
        } else {
            None
        }
    }

    /// The dissipated energy when the run completed.
    pub fn final_dissipation(&self) -> Option<f64> {
        if self.completed() {
            self.dissipated_j
        } else {
            None
        }
    }
}

/// `started.json`: who ran a run, to tell a live run from a killed one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Started {
    pub host: String,
    pub pid: u32,
    /// `<array job>_<task>` (or the job id) under Slurm.
    pub slurm_task: Option<String>,
    /// Seconds since the Unix epoch.
    pub unix_s: u64,
}

/// This machine's host name.
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|h| h.trim().to_string())
        .unwrap_or_default()
}

fn slurm_task() -> Option<String> {
    let var = |k: &str| std::env::var(k).ok().filter(|v| !v.is_empty());
    match (var("SLURM_ARRAY_JOB_ID"), var("SLURM_ARRAY_TASK_ID")) {
        (Some(job), Some(task)) => Some(format!("{job}_{task}")),
        _ => var("SLURM_JOB_ID"),
    }
}

/// Reads a run's record, if it has one (an unreadable record counts as none: the run is not done).
pub fn read_row(study_dir: &Path, run: &ManifestRun) -> Option<StudyRow> {
    let text = std::fs::read_to_string(study_dir.join(&run.dir).join(ROW_FILE)).ok()?;
    serde_json::from_str(&text).ok()
}

/// Reads a run's `started.json`.
pub fn read_started(study_dir: &Path, run: &ManifestRun) -> Option<Started> {
    let text = std::fs::read_to_string(study_dir.join(&run.dir).join(STARTED_FILE)).ok()?;
    serde_json::from_str(&text).ok()
}

fn remove_if_present(path: &Path) -> Result<(), StudyError> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(StudyError::Io {
            context: format!("removing {}", path.display()),
            source: e,
        }),
        _ => Ok(()),
    }
}

fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), StudyError> {
    let text = serde_json::to_string_pretty(value).map_err(std::io::Error::other);
    let text = text.map_err(io_err(format!("encoding {}", path.display())))?;
    write_bytes_atomic(path, text.as_bytes())?;
    Ok(())
}

/// Executes run `index` of the study in `study_dir` and records it (see the module documentation); `log`
/// receives the lines of the run's log. An error means the run could not be recorded (unknown index, the
/// record could not be written); a failed run is an `Ok` row with a `failed:` status.
pub fn run_one(
    study_dir: &Path,
    manifest: &Manifest,
    index: usize,
    log: &mut dyn FnMut(&str),
) -> Result<StudyRow, StudyError> {
    let run = manifest.run(index).ok_or_else(|| StudyError::Folder {
        dir: study_dir.to_path_buf(),
        message: format!(
            "the manifest has no run {index} (it has runs 0 to {})",
            manifest.runs.len().saturating_sub(1)
        ),
    })?;
    let dir = study_dir.join(&run.dir);
    create_dir(&dir)?;
    let record = dir.join(ROW_FILE);
    remove_if_present(&record)?;
    let started = Started {
        host: host_name(),
        pid: std::process::id(),
        slurm_task: slurm_task(),
        unix_s: std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs()),
    };
    write_json(&dir.join(STARTED_FILE), &started)?;
    log(&format!(
        "czfem {} study {}: run {index} ({}) started on {} (pid {}{})",
        env!("CARGO_PKG_VERSION"),
        manifest.name,
        super::expand::describe(&run.params),
        started.host,
        started.pid,
        started
            .slurm_task
            .as_ref()
            .map_or_else(String::new, |t| format!(", Slurm task {t}"))
    ));
    let clock = Instant::now();
    let mut row = match Case::load(&study_dir.join(&run.case)) {
        Ok(case) => execute(&case, &dir),
        Err(e) => StudyRow::empty(
            None,
            None,
            PathBuf::new(),
            one_line(&format!("failed: {e}")),
        ),
    };
    row.wall_s = clock.elapsed().as_secs_f64();
    row.run_dir = run.dir.clone();
    write_json(&record, &row)?;
    log(&format!(
        "run {index}: {} ({:.1} s); recorded in {}",
        row.status,
        row.wall_s,
        run.dir.join(ROW_FILE).display()
    ));
    Ok(row)
}

/// Runs `case` into `dir`; never fails (a failure is the row's status).
fn execute(case: &Case, dir: &Path) -> StudyRow {
    let options = RunOptions {
        out_dir: Some(dir.to_path_buf()),
        size: None,
        seed: None,
        quiet: true,
        dump_tangent: None,
    };
    let result = catch_unwind(AssertUnwindSafe(|| run(case, &options)));
    let mut row = StudyRow::empty(
        case.mesh.size,
        case.mesh.seed,
        PathBuf::new(),
        String::new(),
    );
    row.block_seed = case.blocks.as_ref().map(|b| b.seed);
    match result {
        Ok(Ok(r)) => {
            let s = &r.summary;
            row.triangles = Some(s.triangles);
            row.interfaces = Some(s.interfaces);
            row.dofs = Some(s.dofs);
            row.peak_load_n = Some(s.peak_load_N);
            row.strength_pa = s.brazilian_strength_Pa.or(s.ucs_Pa);
            row.dissipated_j = Some(s.dissipated_J);
            row.steps = Some(s.steps);
            row.newton_iterations = Some(s.newton_iterations);
            row.cutbacks = Some(s.cutbacks);
            row.external_work_j = Some(s.external_work_J);
            row.stored_j = Some(s.stored_J);
            row.energy_imbalance_rel = Some(s.energy_imbalance_rel);
            row.final_load_n = r.outcome.records.last().map(|rec| rec.load_n);
            row.status = one_line(&s.status);
        }
        Ok(Err(e)) => {
            row.status = one_line(&format!("failed: {e}"));
            // The run may have written its model counts before it failed.
            if let Some(counts) = written_counts(&dir.join("summary.json")) {
                (row.triangles, row.interfaces, row.dofs) = counts;
            }
        }
        Err(panic) => {
            let message = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown payload".into());
            row.status = one_line(&format!("failed: panic: {message}"));
        }
    }
    row
}

type Counts = (Option<usize>, Option<usize>, Option<usize>);

/// Triangle, interface and DOF counts of a `summary.json`, if it exists and has them.
fn written_counts(path: &Path) -> Option<Counts> {
    let text = std::fs::read_to_string(path).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let get = |k: &str| v.get(k).and_then(|x| x.as_u64()).map(|x| x as usize);
    let counts = (get("triangles"), get("interfaces"), get("dofs"));
    counts.0.map(|_| counts)
}

fn one_line(text: &str) -> String {
    super::spec::one_line(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(peak: Option<f64>, fin: Option<f64>, status: &str) -> StudyRow {
        StudyRow {
            peak_load_n: peak,
            final_load_n: fin,
            strength_pa: peak.map(|p| p * 10.0),
            dissipated_j: peak.map(|p| p / 100.0),
            ..StudyRow::empty(Some(1e-3), Some(1), PathBuf::from("x"), status.into())
        }
    }

    #[test]
    fn what_counts_for_each_quantity() {
        let done = row(Some(100.0), Some(10.0), "completed");
        assert!(done.past_peak() && done.completed() && done.done());
        assert_eq!(done.strength_or_peak(), Some(1000.0));
        assert_eq!(done.final_dissipation(), Some(1.0));
        // Stopped after the peak: strength yes, dissipation no.
        let stopped = row(Some(100.0), Some(50.0), "stopped: cut-backs");
        assert!(stopped.done());
        assert_eq!(stopped.strength_or_peak(), Some(1000.0));
        assert_eq!(stopped.final_dissipation(), None);
        // Stopped before the peak was passed: nothing.
        let early = row(Some(100.0), Some(99.0), "stopped: cut-backs");
        assert_eq!(early.strength_or_peak(), None);
        let failed = row(None, None, "failed: gmsh");
        assert!(!failed.done());
        assert_eq!(failed.strength_or_peak(), None);
        assert_eq!(failed.final_dissipation(), None);
    }

    #[test]
    fn rows_round_trip_through_json() {
        let r = row(
            Some(0.1 + 0.2),
            Some(1e-300),
            "stopped: a \"quoted\" reason",
        );
        let back: StudyRow = serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap();
        assert_eq!(back, r);
    }
}
