//! `czfem study --executor slurm` against a REAL Slurm (no mock): start one with `.ci/slurm-up.sh DIR` and
//! `export SLURM_CONF=DIR/slurm.conf` (.ci/run does this). These tests fail, never skip, when Slurm is absent.
//!
//! Checked: a 2 sizes × 2 seeds study of the bar (tests/study_common) submitted as one array gives the same
//! study.csv as the local executor except the wall times; an array task cancelled with scancel is reported
//! missing by status and collect (with its log), `--only-missing` submits just that run and completes the
//! study, and a finished study rerun submits nothing.

mod study_common;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};
use study_common::*;

const AXES: &str = "mesh.size = [0.01, 0.005]\nmesh.seed = [1, 2]";

fn require_slurm() {
    let o = Command::new("sinfo").args(["-h", "-o", "%T"]).output();
    let ok = o.as_ref().is_ok_and(|o| {
        let s = String::from_utf8_lossy(&o.stdout);
        o.status.success() && ["idle", "mixed", "allocated"].iter().any(|w| s.contains(w))
    });
    assert!(
        ok,
        "these tests need a running Slurm (sinfo: {:?}): apt-get install -y slurm-wlm munge, then \
         .ci/slurm-up.sh DIR and export SLURM_CONF=DIR/slurm.conf",
        o.map(|o| String::from_utf8_lossy(&o.stderr).into_owned())
    );
}

fn job_ids(study: &Path) -> Vec<String> {
    let jobs: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(study.join("slurm/jobs.json")).expect("jobs.json"),
    )
    .expect("json");
    jobs.as_array()
        .expect("list")
        .iter()
        .map(|j| j["job_id"].as_str().expect("id").to_string())
        .collect()
}

fn run(cmd: &str, args: &[&str]) {
    let o = Command::new(cmd).args(args).output().expect(cmd);
    assert!(
        o.status.success(),
        "{cmd} {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Waits (at most 120 s) until the job has left the queue.
fn wait_gone(job: &str) {
    let start = Instant::now();
    loop {
        let o = Command::new("squeue")
            .args(["-h", "-j", job, "-o", "%i"])
            .output()
            .expect("squeue");
        if !o.status.success() || o.stdout.iter().all(u8::is_ascii_whitespace) {
            return;
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "job {job} still queued after 120 s"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
}

/// study.csv without its wall-time column.
fn without_wall(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let (mut header, mut rows) = read_csv(path);
    let i = header.iter().position(|h| h == "wall_s").expect("wall_s");
    header.remove(i);
    for r in &mut rows {
        r.remove(i);
    }
    (header, rows)
}

#[test]
fn slurm_and_local_give_the_same_study() {
    require_gmsh();
    require_slurm();
    let dir = tempfile::tempdir().expect("tempdir");
    write_bar_case(dir.path());
    write_study(dir.path(), "grid", "", AXES);
    czfem_ok(
        dir.path(),
        &["study", "grid.toml", "--out", "local", "--jobs", "2"],
    );
    let out = czfem_ok(
        dir.path(),
        &[
            "study",
            "grid.toml",
            "--out",
            "slurm",
            "--executor",
            "slurm",
            "--jobs",
            "2",
            "--wait",
            "--time",
            "00:05:00",
            "--mem",
            "500M",
            "--cpus-per-task",
            "1",
        ],
    );
    assert!(
        out.contains("submitted Slurm job") && out.contains("4 done"),
        "{out}"
    );
    let s = dir.path().join("slurm");
    let script = std::fs::read_to_string(s.join("slurm/array_0.sbatch")).expect("script");
    for line in [
        "#SBATCH --array=0-3%2",
        "#SBATCH --time=00:05:00",
        "#SBATCH --mem=500M",
    ] {
        assert!(script.lines().any(|l| l == line), "{line} in {script}");
    }
    let jobs = job_ids(&s);
    assert_eq!(jobs.len(), 1);
    for i in 0..4 {
        let log = std::fs::read_to_string(s.join(format!("logs/{i}.log"))).expect("log");
        assert!(
            log.contains(&format!("Slurm task {}_{i}", jobs[0])),
            "{log}"
        );
    }
    let (lh, local) = without_wall(&dir.path().join("local/study.csv"));
    let (sh, slurm) = without_wall(&s.join("study.csv"));
    assert_eq!(lh, sh);
    assert_eq!(local.len(), 4);
    assert_eq!(local, slurm, "identical except wall times");
    for r in &slurm {
        assert_eq!(cell(&sh, r, "status"), "completed");
        let peak: f64 = cell(&sh, r, "peak_load_N").parse().expect("peak");
        assert!((peak / (1e6 * CRACK_AREA) - 1.0).abs() < 1e-6, "{peak}");
    }
}

#[test]
fn a_cancelled_task_is_missing_until_only_missing_runs_it() {
    require_gmsh();
    require_slurm();
    let dir = tempfile::tempdir().expect("tempdir");
    write_bar_case(dir.path());
    write_study(dir.path(), "grid", "", AXES);
    // Held, so that task 1 is cancelled before it can start.
    czfem_ok(
        dir.path(),
        &[
            "study",
            "grid.toml",
            "--out",
            "s",
            "--executor",
            "slurm",
            "--sbatch-arg=--hold",
        ],
    );
    let s = dir.path().join("s");
    let job = job_ids(&s).remove(0);
    run("scancel", &[&format!("{job}_1")]);
    run("scontrol", &["release", &job]);
    wait_gone(&job);

    let status = czfem_ok(dir.path(), &["study", "status", "s"]);
    assert!(status.contains("3 done, 1 missing"), "{status}");
    assert!(status.contains("logs/1.log"), "{status}");
    let collected = czfem_ok(dir.path(), &["study", "collect", "s"]);
    assert!(
        collected.contains("3 done, 1 missing") && collected.contains("logs/1.log"),
        "{collected}"
    );
    let (header, rows) = read_csv(&s.join("study.csv"));
    assert_eq!(rows.len(), 4, "every run once");
    let statuses: Vec<&str> = rows.iter().map(|r| cell(&header, r, "status")).collect();
    assert_eq!(statuses[0], "completed");
    assert!(statuses[1].starts_with("missing: "), "{statuses:?}");
    assert_eq!(&statuses[2..], ["completed", "completed"]);
    assert_eq!(cell(&header, &rows[1], "peak_load_N"), "");

    // A plain rerun refuses; --only-missing submits run 1 alone and completes the study.
    let o = czfem(
        dir.path(),
        &["study", "grid.toml", "--out", "s", "--executor", "slurm"],
    );
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("--only-missing"));
    let out = czfem_ok(
        dir.path(),
        &[
            "study",
            "grid.toml",
            "--out",
            "s",
            "--executor",
            "slurm",
            "--only-missing",
            "--wait",
        ],
    );
    assert!(out.contains("array 1,") && out.contains("4 done"), "{out}");
    let (_, rows) = read_csv(&s.join("study.csv"));
    assert!(rows
        .iter()
        .all(|r| cell(&header, r, "status") == "completed"));
    assert_eq!(job_ids(&s).len(), 2);
    // A finished study rerun submits nothing.
    let again = czfem_ok(
        dir.path(),
        &["study", "grid.toml", "--out", "s", "--executor", "slurm"],
    );
    assert!(again.contains("nothing to do"), "{again}");
    assert_eq!(job_ids(&s).len(), 2);
}
