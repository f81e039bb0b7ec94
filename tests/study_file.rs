//! `czfem study STUDY.toml` with the local executor, on the bar of tests/study_common (gmsh on PATH).
//!
//! Closed form: the stress in the bar is uniform, so the whole crack reaches σt0 at once and the peak load is
//! σt0·H·t; `materials.rock.cohesive.sigma_t0 = [1e6, 0.5e6]` zipped with `GfI = [400, 200]` (the same
//! separation opening) must give 200 N and 100 N. Checked too: the
//! manifest and resolved cases, one row per run in study.csv, a rerun that does nothing, and the errors that
//! stop a study before anything is written (a misspelt key, a value the case refuses, Slurm without sbatch).

mod study_common;
use study_common::*;

#[test]
fn a_dotted_key_axis_sets_the_case_key() {
    require_gmsh();
    let dir = tempfile::tempdir().expect("tempdir");
    write_bar_case(dir.path());
    write_study(
        dir.path(),
        "strength",
        "combine = \"zip\"",
        "materials.rock.cohesive.sigma_t0 = [1e6, 0.5e6]\nmaterials.rock.cohesive.GfI = [400, 200]",
    );
    let out = czfem_ok(
        dir.path(),
        &["study", "strength.toml", "--out", "s", "--jobs", "2"],
    );
    assert!(out.contains("2 done"), "{out}");
    let s = dir.path().join("s");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(s.join("manifest.json")).expect("manifest"))
            .expect("json");
    let runs = manifest["runs"].as_array().expect("runs");
    assert_eq!(runs.len(), 2);
    assert_eq!(
        runs[1]["params"][0]["key"],
        "materials.rock.cohesive.sigma_t0"
    );
    assert_eq!(runs[1]["params"][0]["value"].as_f64(), Some(0.5e6));
    assert_eq!(runs[1]["dir"], "runs/0001_sigma_t05e5_GfI200");
    let resolved = std::fs::read_to_string(s.join(runs[1]["case"].as_str().expect("case")))
        .expect("resolved case");
    let resolved: toml::Table = toml::from_str(&resolved).expect("toml");
    assert_eq!(
        resolved["materials"]["rock"]["cohesive"]["sigma_t0"].as_float(),
        Some(0.5e6)
    );
    assert_eq!(
        resolved["materials"]["rock"]["cohesive"]["GfI"].as_integer(),
        Some(200)
    );
    assert_eq!(resolved["output"]["vtu_every"].as_integer(), Some(0));

    let (header, rows) = read_csv(&s.join("study.csv"));
    let axes = [
        "materials.rock.cohesive.sigma_t0",
        "materials.rock.cohesive.GfI",
    ];
    assert_eq!(&header[..4], ["index", "label", axes[0], axes[1]]);
    assert_eq!(rows.len(), 2);
    for (row, sigma) in rows.iter().zip([1e6, 0.5e6]) {
        assert_eq!(cell(&header, row, "status"), "completed");
        let peak: f64 = cell(&header, row, "peak_load_N").parse().expect("peak");
        assert!(
            (peak / (sigma * CRACK_AREA) - 1.0).abs() < 1e-6,
            "peak {peak} N for σt0 = {sigma}"
        );
        let run_dir = cell(&header, row, "run_dir");
        assert!(run_dir.starts_with("runs/000"), "{run_dir}");
        assert!(s.join(run_dir).join("summary.json").is_file());
    }
    assert!(s.join("study.png").is_file());

    // A finished study rerun does nothing.
    let record = std::fs::read(
        s.join(cell(&header, &rows[0], "run_dir"))
            .join("study_row.json"),
    )
    .expect("record");
    let again = czfem_ok(dir.path(), &["study", "strength.toml", "--out", "s"]);
    assert!(again.contains("nothing to do"), "{again}");
    let after = std::fs::read(
        s.join(cell(&header, &rows[0], "run_dir"))
            .join("study_row.json"),
    )
    .expect("record");
    assert_eq!(record, after);
}

#[test]
fn bad_studies_fail_before_anything_is_written() {
    let dir = tempfile::tempdir().expect("tempdir");
    write_bar_case(dir.path());
    for (axes, words) in [
        (
            "materials.rok.cohesive.sigma_t0 = [1e6]",
            &["materials.rok", "misspelt"][..],
        ),
        ("stop.max_stepz = [3]", &["max_stepz"][..]),
        (
            "materials.rock.young = [1e9, -1.0]",
            &["run 1", "young"][..],
        ),
        ("platens.3.force = [1.0]", &["no index 3"][..]),
    ] {
        write_study(dir.path(), "bad", "", axes);
        let o = czfem(dir.path(), &["study", "bad.toml", "--out", "bad_out"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{axes}");
        assert!(err.starts_with("error: "), "{err}");
        for w in words {
            assert!(err.contains(w), "{axes}: {w} in {err}");
        }
        assert!(
            !dir.path().join("bad_out").exists(),
            "{axes}: nothing written"
        );
    }
}

#[test]
fn slurm_without_sbatch_fails_at_once() {
    let dir = tempfile::tempdir().expect("tempdir");
    write_bar_case(dir.path());
    write_study(dir.path(), "s", "", "mesh.seed = [1, 2]");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_czfem"))
        .current_dir(dir.path())
        .env("PATH", dir.path().join("no-bin"))
        .args(["study", "s.toml", "--out", "o", "--executor", "slurm"])
        .output()
        .expect("run");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("sbatch") && err.contains("apt-get install slurm-client"),
        "{err}"
    );
    assert!(!dir.path().join("o").exists());
}

#[test]
fn a_dry_run_writes_the_manifest_and_collect_lists_every_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    write_bar_case(dir.path());
    write_study(
        dir.path(),
        "zip",
        "combine = \"zip\"",
        "mesh.size = [0.01, 0.005]\nmesh.seed = [1, 2]",
    );
    let out = czfem_ok(
        dir.path(),
        &["study", "zip.toml", "--out", "z", "--dry-run"],
    );
    assert!(out.contains("2 runs"), "{out}");
    let z = dir.path().join("z");
    assert!(z.join("cases/0000_h10mm_seed1.toml").is_file());
    assert!(z.join("cases/0001_h5mm_seed2.toml").is_file());
    assert!(z.join("study.toml").is_file());
    let status = czfem_ok(dir.path(), &["study", "status", "z"]);
    assert!(
        status.contains("2 missing") && status.contains("never started"),
        "{status}"
    );
    assert!(status.contains("logs/1.log"), "{status}");
    let collected = czfem_ok(dir.path(), &["study", "collect", "z"]);
    assert!(collected.contains("2 missing"), "{collected}");
    let (header, rows) = read_csv(&z.join("study.csv"));
    assert_eq!(rows.len(), 2, "one row per run, done or not");
    assert!(cell(&header, &rows[1], "status").starts_with("missing: never started"));
    assert_eq!(cell(&header, &rows[1], "mesh.size"), "0.005");
    // Rerunning an unfinished study needs --only-missing.
    let o = czfem(dir.path(), &["study", "zip.toml", "--out", "z"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--only-missing"));
}

#[test]
fn converge_is_a_mesh_study_that_status_and_collect_read() {
    require_gmsh();
    let dir = tempfile::tempdir().expect("tempdir");
    write_bar_case(dir.path());
    let args = [
        "converge", "bar.toml", "--sizes", "0.01", "--seeds", "2", "--jobs", "2",
    ];
    czfem_ok(dir.path(), &[&args[..], &["--out", "c"]].concat());
    let (header, rows) = read_csv(&dir.path().join("c/convergence.csv"));
    assert_eq!(header.join(","), czfem::study::CSV_HEADER);
    assert_eq!(rows.len(), 2);
    for (row, seed) in rows.iter().zip(["1", "2"]) {
        assert_eq!(cell(&header, row, "status"), "completed");
        assert_eq!(cell(&header, row, "seed"), seed);
        assert!(cell(&header, row, "run_dir").ends_with(&format!("_h10mm_seed{seed}")));
    }
    assert!(dir.path().join("c/convergence.png").is_file());
    let status = czfem_ok(dir.path(), &["study", "status", "c"]);
    assert!(status.contains("2 runs: 2 done"), "{status}");
    // Counts far beyond the limit are refused with a message, not an allocation abort.
    let o = czfem(
        dir.path(),
        &[
            "converge",
            "bar.toml",
            "--sizes",
            "0.01",
            "--seeds",
            "4294967296",
            "--out",
            "big",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.starts_with("error: ") && err.contains("limit of 10000 runs"),
        "{err}"
    );
    assert!(!dir.path().join("big").exists());
}

#[test]
fn a_run_killed_midway_is_missing_and_leaves_no_complete_looking_record() {
    require_gmsh();
    let dir = tempfile::tempdir().expect("tempdir");
    write_bar_case(dir.path());
    // 8000 triangles: seconds of work after its summary.json appears, time enough to kill it midway.
    write_study(dir.path(), "fine", "", "mesh.size = [0.001]");
    czfem_ok(
        dir.path(),
        &["study", "fine.toml", "--out", "f", "--dry-run"],
    );
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_czfem"))
        .current_dir(dir.path())
        .args(["study", "run-one", "f/manifest.json", "0"])
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("run-one");
    let run_dir = dir.path().join("f/runs/0000_h1mm");
    let start = std::time::Instant::now();
    while !run_dir.join("summary.json").is_file() {
        assert!(start.elapsed().as_secs() < 60, "no summary.json after 60 s");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().expect("kill");
    child.wait().expect("wait");
    assert!(
        !run_dir.join("study_row.json").exists(),
        "killed before its record"
    );
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(run_dir.join("summary.json")).expect("summary"),
    )
    .expect("a complete file (written atomically)");
    assert_eq!(summary["status"], "running", "it does not look complete");
    let status = czfem_ok(dir.path(), &["study", "status", "f"]);
    assert!(
        status.contains("1 missing") && status.contains("killed"),
        "{status}"
    );
    czfem_ok(dir.path(), &["study", "collect", "f"]);
    let (header, rows) = read_csv(&dir.path().join("f/study.csv"));
    assert_eq!(rows.len(), 1);
    assert!(cell(&header, &rows[0], "status").starts_with("missing: started on"));
    assert_eq!(cell(&header, &rows[0], "peak_load_N"), "");
}
