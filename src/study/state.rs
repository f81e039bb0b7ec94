//! The state of every run of a study, from the runs' own files and, when the study was submitted to Slurm
//! and `squeue` is on PATH, from the queue.
//!
//! In order: a run with a record (`study_row.json`) is done or failed; a run that the queue lists is queued or
//! running; a run whose `started.json` names this host and a live process other than this one is running
//! (a local executor);
//! every other run is missing (never started, or killed before it finished: cancelled, timed out, out of
//! memory, its node lost). A run that started on another host, with no queue to ask, is taken as running
//! (it cannot be checked from here), so it is not resubmitted by mistake.

use super::manifest::{Manifest, ManifestRun};
use super::record::{host_name, read_row, read_started, StudyRow};
use super::slurm;
use std::collections::BTreeMap;
use std::path::Path;

/// What is known of one run.
#[derive(Clone, Debug, PartialEq)]
pub enum RunState {
    /// Recorded, ended by itself (completed or stopped).
    Done(StudyRow),
    /// Recorded with a `failed:` status.
    Failed(StudyRow),
    /// Running (the string says where).
    Running(String),
    /// Waiting in the Slurm queue.
    Queued(String),
    /// Not running and not recorded (the string says what is known).
    Missing(String),
}

impl RunState {
    /// One word for tables: done, failed, running, queued, missing.
    pub fn word(&self) -> &'static str {
        match self {
            RunState::Done(_) => "done",
            RunState::Failed(_) => "failed",
            RunState::Running(_) => "running",
            RunState::Queued(_) => "queued",
            RunState::Missing(_) => "missing",
        }
    }

    /// Whether `--only-missing` runs it again (failed and missing runs).
    pub fn needs_run(&self) -> bool {
        matches!(self, RunState::Failed(_) | RunState::Missing(_))
    }

    /// The detail: the row's status or what is known.
    pub fn detail(&self) -> String {
        match self {
            RunState::Done(r) | RunState::Failed(r) => r.status.clone(),
            RunState::Running(s) | RunState::Queued(s) | RunState::Missing(s) => s.clone(),
        }
    }
}

/// The state of every run of the manifest, in order.
pub fn study_states(dir: &Path, manifest: &Manifest) -> Vec<RunState> {
    let queue = slurm::queue_states(dir);
    let accounting = if queue.is_some() {
        slurm::accounting_states(dir)
    } else {
        BTreeMap::new()
    };
    let host = host_name();
    manifest
        .runs
        .iter()
        .map(|run| run_state(dir, run, queue.as_ref(), &accounting, &host))
        .collect()
}

fn run_state(
    dir: &Path,
    run: &ManifestRun,
    queue: Option<&BTreeMap<usize, (String, String)>>,
    accounting: &BTreeMap<usize, (String, String)>,
    host: &str,
) -> RunState {
    if let Some(row) = read_row(dir, run) {
        return if row.done() {
            RunState::Done(row)
        } else {
            RunState::Failed(row)
        };
    }
    if let Some((task, state)) = queue.and_then(|q| q.get(&run.index)) {
        let text = format!("Slurm task {task} {state}");
        return match state.as_str() {
            "PENDING" | "REQUEUED" | "SUSPENDED" => RunState::Queued(text),
            _ => RunState::Running(text),
        };
    }
    let started = read_started(dir, run);
    let last_job = accounting
        .get(&run.index)
        .map(|(task, state)| format!("; Slurm task {task} ended {state}"))
        .unwrap_or_default();
    match started {
        // This very process records its runs before it asks again, so its own pid is not a live run.
        Some(s)
            if s.host == host
                && s.pid != std::process::id()
                && Path::new(&format!("/proc/{}", s.pid)).exists() =>
        {
            RunState::Running(format!("process {} on {}", s.pid, s.host))
        }
        Some(s) if s.host != host && queue.is_none() => RunState::Running(format!(
            "started on {} (pid {}), not recorded yet; no Slurm queue to check from here",
            s.host, s.pid
        )),
        Some(s) => RunState::Missing(format!(
            "started on {}{} but not recorded: killed or cancelled before it finished{last_job}",
            s.host,
            s.slurm_task
                .map_or_else(String::new, |t| format!(" as Slurm task {t}"))
        )),
        None => RunState::Missing(format!("never started{last_job}")),
    }
}

/// Counts of each state word, in the order done, failed, running, queued, missing.
pub fn counts(states: &[RunState]) -> [(&'static str, usize); 5] {
    let mut out = [
        ("done", 0),
        ("failed", 0),
        ("running", 0),
        ("queued", 0),
        ("missing", 0),
    ];
    for s in states {
        if let Some(slot) = out.iter_mut().find(|(w, _)| *w == s.word()) {
            slot.1 += 1;
        }
    }
    out
}
