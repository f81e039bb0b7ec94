//! The Slurm executor: one job array per submission, one array task per run, each task calling
//! `czfem study run-one DIR/manifest.json $SLURM_ARRAY_TASK_ID`.
//!
//! [`submit`] writes `slurm/array_<k>.sbatch`, submits it with `sbatch --parsable` and records the job id
//! in `slurm/jobs.json` (atomically). The array index is the run index, so Slurm's own names (`<job>_<index>`,
//! the log `logs/<index>.log`) point at the run. [`queue_states`] asks `squeue` about the recorded jobs;
//! [`accounting_states`] asks `sacct` (when accounting is enabled) how the tasks that left the queue ended.

use super::manifest::Manifest;
use super::{create_dir, io_err, StudyError};
use crate::output::atomic::write_bytes_atomic;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// What `--executor slurm` passes to sbatch.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SlurmOptions {
    /// At most this many array tasks at once (`--array=…%N`).
    pub throttle: Option<usize>,
    /// `--time`, `--mem`, `--partition`, `--account`, as given.
    pub time: Option<String>,
    pub mem: Option<String>,
    pub partition: Option<String>,
    pub account: Option<String>,
    /// `--cpus-per-task` (also the task's `RAYON_NUM_THREADS`).
    pub cpus_per_task: usize,
    /// Further sbatch options, each one argument (e.g. `--qos=short`, `--hold`).
    pub extra: Vec<String>,
}

/// One submission, as recorded in `slurm/jobs.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Job {
    pub job_id: String,
    /// The script, relative to the study folder.
    pub script: PathBuf,
    /// The array's index ranges, e.g. `0-3,7`.
    pub array: String,
}

const JOBS: &str = "slurm/jobs.json";

/// The tool is an executable file on PATH.
pub fn on_path(tool: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|paths| {
        std::env::split_paths(&paths).any(|dir| {
            let p = dir.join(tool);
            p.metadata().is_ok_and(|m| {
                m.is_file()
                    && std::os::unix::fs::PermissionsExt::mode(&m.permissions()) & 0o111 != 0
            })
        })
    })
}

/// Fails at once, saying what to install, when `sbatch` is not on PATH.
pub fn require_sbatch() -> Result<(), StudyError> {
    if on_path("sbatch") {
        Ok(())
    } else {
        Err(StudyError::Slurm(
            "--executor slurm needs the `sbatch` command on PATH, and it is not there: on a cluster, load \
             its Slurm module or run from a login node; to install Slurm's client commands on Debian or \
             Ubuntu: apt-get install slurm-client (slurm-wlm for a whole one-node Slurm); or use \
             --executor local"
                .into(),
        ))
    }
}

/// `0-3,5,7-9`: sorted distinct indices as Slurm array ranges.
pub fn array_ranges(indices: &[usize]) -> String {
    let mut sorted = indices.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    let mut parts = Vec::new();
    let mut i = 0;
    while i < sorted.len() {
        let mut j = i;
        while j + 1 < sorted.len() && sorted[j + 1] == sorted[j] + 1 {
            j += 1;
        }
        parts.push(if j > i {
            format!("{}-{}", sorted[i], sorted[j])
        } else {
            sorted[i].to_string()
        });
        i = j + 1;
    }
    parts.join(",")
}

/// A shell word in single quotes.
fn sh_quote(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

/// The sbatch script of an array over `indices` of the study in `dir` (absolute), run by `exe`.
pub fn script(dir: &Path, exe: &Path, name: &str, indices: &[usize], o: &SlurmOptions) -> String {
    let mut array = array_ranges(indices);
    if let Some(n) = o.throttle {
        array.push_str(&format!("%{n}"));
    }
    let job_name: String = format!("czfem-{name}")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    let mut lines = vec![
        "#!/bin/sh".to_string(),
        format!(
            "# czfem study {name}: one array task per run; written by czfem {}",
            env!("CARGO_PKG_VERSION")
        ),
        format!("#SBATCH --job-name={job_name}"),
        format!("#SBATCH --array={array}"),
        format!("#SBATCH --chdir={}", dir.display()),
        format!("#SBATCH --output={}/logs/%a.log", dir.display()),
        "#SBATCH --open-mode=append".into(),
        "#SBATCH --ntasks=1".into(),
        format!("#SBATCH --cpus-per-task={}", o.cpus_per_task.max(1)),
    ];
    for (flag, value) in [
        ("time", &o.time),
        ("mem", &o.mem),
        ("partition", &o.partition),
        ("account", &o.account),
    ] {
        if let Some(v) = value {
            lines.push(format!("#SBATCH --{flag}={v}"));
        }
    }
    lines.push(format!(
        "export RAYON_NUM_THREADS=\"${{SLURM_CPUS_PER_TASK:-{}}}\"",
        o.cpus_per_task.max(1)
    ));
    lines.push(format!(
        "exec {} study run-one {} \"$SLURM_ARRAY_TASK_ID\"",
        sh_quote(&exe.display().to_string()),
        sh_quote(&dir.join(super::manifest::MANIFEST).display().to_string())
    ));
    lines.join("\n") + "\n"
}

/// Reads `slurm/jobs.json` (empty when the study was never submitted).
pub fn read_jobs(dir: &Path) -> Vec<Job> {
    std::fs::read_to_string(dir.join(JOBS))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default()
}

/// Slurm's `MaxArraySize` (array indices must stay below it), 1001 when `scontrol` cannot tell.
fn max_array_size() -> usize {
    let out = Command::new("scontrol")
        .args(["show", "config"])
        .stderr(Stdio::null())
        .output();
    out.ok()
        .and_then(|o| {
            String::from_utf8_lossy(&o.stdout).lines().find_map(|l| {
                let (k, v) = l.split_once('=')?;
                (k.trim() == "MaxArraySize").then(|| v.trim().parse().ok())?
            })
        })
        .unwrap_or(1001)
}

/// Submits the runs `indices` of the study in `dir` as one array; returns the job id.
pub fn submit(
    dir: &Path,
    manifest: &Manifest,
    indices: &[usize],
    options: &SlurmOptions,
) -> Result<Job, StudyError> {
    require_sbatch()?;
    if let Some(&max) = indices.iter().max() {
        let limit = max_array_size();
        if max >= limit {
            return Err(StudyError::Slurm(format!(
                "run index {max} is beyond this cluster's MaxArraySize = {limit} (array indices 0 to {}): \
                 split the study into studies of at most {limit} runs",
                limit - 1
            )));
        }
    }
    let dir = std::path::absolute(dir).map_err(io_err(format!("resolving {}", dir.display())))?;
    let exe = std::env::current_exe().map_err(io_err("finding the czfem executable"))?;
    create_dir(&dir.join("slurm"))?;
    let mut jobs = read_jobs(&dir);
    let script_rel = PathBuf::from(format!("slurm/array_{}.sbatch", jobs.len()));
    let text = script(&dir, &exe, &manifest.name, indices, options);
    write_bytes_atomic(&dir.join(&script_rel), text.as_bytes())?;
    let output = Command::new("sbatch")
        .arg("--parsable")
        .args(&options.extra)
        .arg(dir.join(&script_rel))
        .output()
        .map_err(io_err("running sbatch"))?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    let job_id = stdout.trim().split(';').next().unwrap_or("").to_string();
    if !output.status.success() || job_id.is_empty() || !job_id.chars().all(|c| c.is_ascii_digit())
    {
        return Err(StudyError::Slurm(format!(
            "sbatch refused {} ({}): {}{}",
            script_rel.display(),
            output.status,
            String::from_utf8_lossy(&output.stderr).trim(),
            stdout.trim()
        )));
    }
    let job = Job {
        job_id,
        script: script_rel,
        array: array_ranges(indices),
    };
    jobs.push(job.clone());
    let json = serde_json::to_string_pretty(&jobs).map_err(std::io::Error::other);
    write_bytes_atomic(
        &dir.join(JOBS),
        json.map_err(io_err("encoding jobs.json"))?.as_bytes(),
    )?;
    Ok(job)
}

/// `<job>_<index> STATE` lines into index → (task, state), for the tasks of the recorded jobs.
fn parse_tasks(text: &str, jobs: &[Job], out: &mut BTreeMap<usize, (String, String)>) {
    for line in text.lines() {
        let mut fields = line.split(['|', ' ']).filter(|f| !f.is_empty());
        let (Some(task), Some(state)) = (fields.next(), fields.next()) else {
            continue;
        };
        let Some((job, index)) = task.split_once('_') else {
            continue;
        };
        if !jobs.iter().any(|j| j.job_id == job) {
            continue;
        }
        if let Ok(i) = index.parse::<usize>() {
            out.insert(i, (task.to_string(), state.to_string()));
        }
    }
}

/// The queued and running tasks of the study's jobs (index → (task, state)); `None` when the study was
/// never submitted or `squeue` is not on PATH. A job the controller no longer knows has no tasks.
pub fn queue_states(dir: &Path) -> Option<BTreeMap<usize, (String, String)>> {
    let jobs = read_jobs(dir);
    if jobs.is_empty() || !on_path("squeue") {
        return None;
    }
    let mut out = BTreeMap::new();
    for job in &jobs {
        let Ok(o) = Command::new("squeue")
            .args(["-h", "-r", "-j", &job.job_id, "-o", "%i %T"])
            .stderr(Stdio::null())
            .output()
        else {
            return None;
        };
        parse_tasks(&String::from_utf8_lossy(&o.stdout), &jobs, &mut out);
    }
    Some(out)
}

/// How the study's finished tasks ended, from `sacct` (index → (task, state) of the latest job); empty when
/// accounting is off or `sacct` is absent.
pub fn accounting_states(dir: &Path) -> BTreeMap<usize, (String, String)> {
    let jobs = read_jobs(dir);
    let mut out = BTreeMap::new();
    if jobs.is_empty() || !on_path("sacct") {
        return out;
    }
    for job in &jobs {
        let o = Command::new("sacct")
            .args(["-n", "-P", "-X", "-j", &job.job_id, "-o", "JobID,State"])
            .stderr(Stdio::null())
            .output();
        if let Ok(o) = o {
            if o.status.success() {
                parse_tasks(&String::from_utf8_lossy(&o.stdout), &jobs, &mut out);
            }
        }
    }
    out
}

/// Waits until the job has left the queue (polling `squeue` every 2 s).
pub fn wait(job_id: &str) -> Result<(), StudyError> {
    loop {
        let o = Command::new("squeue")
            .args(["-h", "-j", job_id, "-o", "%i"])
            .stderr(Stdio::null())
            .output()
            .map_err(io_err("running squeue"))?;
        if !o.status.success() || String::from_utf8_lossy(&o.stdout).trim().is_empty() {
            return Ok(());
        }
        std::thread::sleep(std::time::Duration::from_secs(2));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_compress_consecutive_indices() {
        assert_eq!(array_ranges(&[3, 0, 1, 2, 7, 9, 10]), "0-3,7,9-10");
        assert_eq!(array_ranges(&[5]), "5");
        assert_eq!(array_ranges(&[]), "");
    }

    #[test]
    fn the_script_passes_every_option_through() {
        let o = SlurmOptions {
            throttle: Some(4),
            time: Some("01:00:00".into()),
            mem: Some("2G".into()),
            partition: Some("short".into()),
            account: Some("rock".into()),
            cpus_per_task: 2,
            extra: vec![],
        };
        let s = script(
            Path::new("/s/d"),
            Path::new("/bin/cz fem"),
            "disc c0",
            &[0, 1, 2, 5],
            &o,
        );
        for line in [
            "#SBATCH --array=0-2,5%4",
            "#SBATCH --time=01:00:00",
            "#SBATCH --mem=2G",
            "#SBATCH --partition=short",
            "#SBATCH --account=rock",
            "#SBATCH --cpus-per-task=2",
            "#SBATCH --output=/s/d/logs/%a.log",
            "#SBATCH --job-name=czfem-disc_c0",
            "exec '/bin/cz fem' study run-one '/s/d/manifest.json' \"$SLURM_ARRAY_TASK_ID\"",
        ] {
            assert!(s.lines().any(|l| l == line), "{line} in\n{s}");
        }
        let bare = script(
            Path::new("/d"),
            Path::new("/cz"),
            "x",
            &[0],
            &SlurmOptions::default(),
        );
        assert!(
            !bare.contains("--time")
                && !bare.contains("--partition")
                && bare.contains("--array=0\n")
        );
    }

    #[test]
    fn queue_lines_map_to_run_indices() {
        let jobs = vec![Job {
            job_id: "12".into(),
            script: PathBuf::new(),
            array: String::new(),
        }];
        let mut out = BTreeMap::new();
        parse_tasks(
            "12_0 RUNNING\n12_3 PENDING\n13_1 RUNNING\n12_4|CANCELLED by 0\n",
            &jobs,
            &mut out,
        );
        assert_eq!(out.len(), 3);
        assert_eq!(out[&3], ("12_3".into(), "PENDING".into()));
        assert_eq!(out[&4].1, "CANCELLED");
    }
}
