//! What a run leaves in its output folder (issue classes: O(N²) rewrites of growing files, stale files of an
//! earlier run, a summary that lies after a failed write). The runs are elastic load-controlled steps of
//! the single-interface block: milliseconds each.

use czfem::case::Case;
use czfem::run::{run, RunOptions};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The mode-I block under `steps` equal elastic load steps (one Newton iteration each, as the step-size
/// rule aims at) to half its strength, a VTU every `vtu_every` steps.
fn elastic_case(steps: usize, vtu_every: usize, figures: bool) -> Case {
    let text = std::fs::read_to_string(root().join("cases/verification/mode_i.toml")).unwrap();
    let head = &text[..text.find("[control]").unwrap()];
    let text = format!(
        "{head}[control]\nmode = \"load\"\nplaten = \"pull\"\nload_steps = {steps}\n\
         target_load_factor = 1e6\noptimal_iterations = 1\n[output]\nvtu_every = {vtu_every}\nfigures = {figures}\n"
    );
    Case::parse(&text, &root().join("cases/verification/elastic.toml")).unwrap()
}

fn options(dir: &Path) -> RunOptions {
    RunOptions {
        out_dir: Some(dir.to_path_buf()),
        quiet: true,
        dump_tangent: None,
        ..RunOptions::default()
    }
}

fn status(dir: &Path) -> (String, u64) {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    (
        v["status"].as_str().unwrap().to_string(),
        v["steps"].as_u64().unwrap(),
    )
}

fn vtus(dir: &Path) -> usize {
    std::fs::read_dir(dir.join("steps"))
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .ends_with(".vtu")
        })
        .count()
}

/// Bytes this thread has written so far (Linux `/proc/thread-self/io`, `wchar`): the run's writes happen
/// on the calling thread.
fn written_bytes() -> u64 {
    let io = std::fs::read_to_string("/proc/thread-self/io").expect("Linux /proc is needed");
    io.lines()
        .find_map(|l| l.strip_prefix("wchar: "))
        .unwrap()
        .trim()
        .parse()
        .unwrap()
}

fn folder_bytes(dir: &Path) -> u64 {
    let mut total = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let m = e.metadata().unwrap();
        total += if m.is_dir() {
            folder_bytes(&e.path())
        } else {
            m.len()
        };
    }
    total
}

#[test]
fn growing_files_cost_linear_io() {
    let dir = tempfile::tempdir().unwrap();
    let n = 1500;
    let before = written_bytes();
    let r = run(&elastic_case(n, 1, false), &options(dir.path())).unwrap();
    let written = written_bytes() - before;
    assert_eq!(r.summary.status, "completed");
    assert_eq!(vtus(dir.path()), n + 1);
    let pvd = std::fs::read_to_string(dir.path().join("result.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), n + 1);
    // every VTU once, the PVD, path.csv and the manifest a bounded number of times over
    let kept = folder_bytes(dir.path());
    assert!(
        written < 3 * kept,
        "{written} bytes written for {kept} bytes of results"
    );
}

#[test]
fn a_rerun_clears_its_own_earlier_files_and_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run(&elastic_case(20, 1, true), &options(d)).unwrap();
    assert_eq!(vtus(d), 21);
    assert!(d.join("energy.png").is_file());
    std::fs::write(d.join("notes.txt"), "mine").unwrap();
    std::fs::write(d.join("steps/step_99999.vtu"), "mine too").unwrap();
    run(&elastic_case(5, 1, false), &options(d)).unwrap();
    assert_eq!(vtus(d), 7, "6 new step files and the user's own");
    assert!(!d.join("steps/step_00020.vtu").exists());
    assert!(!d.join("energy.png").exists(), "a figure of the old run");
    assert_eq!(
        std::fs::read_to_string(d.join("notes.txt")).unwrap(),
        "mine"
    );
    let csv = std::fs::read_to_string(d.join("path.csv")).unwrap();
    assert_eq!(csv.lines().count(), 7);
    // a rerun that fails at set-up leaves no old result beside its own "stopped" summary
    let mut broken = elastic_case(5, 1, false);
    broken.mesh.file = PathBuf::from("missing.msh");
    assert!(run(&broken, &options(d)).is_err());
    let (s, _) = status(d);
    assert!(
        s.starts_with("stopped: set-up failed") && s.contains("missing.msh"),
        "{s}"
    );
    assert!(!d.join("path.csv").exists());
    assert_eq!(vtus(d), 1);
}

#[test]
fn a_failed_write_at_the_end_leaves_the_true_status_and_the_results() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // a directory where the energy figure goes: the last write of the run fails
    std::fs::create_dir_all(d.join("energy.png")).unwrap();
    let e = run(&elastic_case(12, 0, true), &options(d)).err().unwrap();
    assert!(e.to_string().contains("energy.png"), "{e}");
    let (s, steps) = status(d);
    assert!(s.starts_with("stopped: writing the results failed"), "{s}");
    assert!(s.contains("energy.png") && s.contains("completed"), "{s}");
    assert_eq!(steps, 12);
    let text = std::fs::read_to_string(d.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(
        (v["peak_load_N"].as_f64().unwrap() - 1e6).abs() < 1e-3,
        "{text}"
    );
    assert_eq!(
        std::fs::read_to_string(d.join("path.csv"))
            .unwrap()
            .lines()
            .count(),
        14
    );
    // a write failing during the run: the summary keeps the steps done so far
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir_all(d.join("path.csv")).unwrap();
    assert!(run(&elastic_case(30, 0, false), &options(d)).is_err());
    let (s, steps) = status(d);
    assert!(s.starts_with("stopped:") && s.contains("path.csv"), "{s}");
    assert!(steps >= 9, "{steps}");
}
