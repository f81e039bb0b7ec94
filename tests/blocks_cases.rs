//! The coarse variants of the block cases run end to end with the command line (need gmsh):
//! - `cases/brazilian_blocks.toml` (d = 5 mm, h = 2.5 mm) passes its peak, and equilibria past the peak (not
//!   relaxation steps) come down to 0.85 of it within 250 steps (measured: the peak at step 106, 0.79 of it by
//!   step 250);
//! - `cases/ucs_blocks_inner.toml` (d = 8 mm, h = 4 mm), interfaces inside the blocks as well as on their
//!   boundaries, passes its peak early and softens: equilibria come down to half of it within 900 steps
//!   (measured: the peak at step 71, 0.4 of it by step 645, the 20 % stop at step 767), where the same blocks
//!   with interfaces on their boundaries only still carry a rising load at step 1500;
//! - mesh convergence at fixed blocks: the coarse block disc (d = 5 mm, block seed 1) at h = d/2 and d/3, 200
//!   steps each, locks at neither size (each passes its peak before step 150, and its equilibria past the
//!   peak come down to 0.92 of it by step 200; measured 0.87 and 0.91), and its Brazilian strength changes by
//!   less than 3 % between the two (measured 0.19 %). validation/convergence/README.md has the study at
//!   h = d … d/4 and 3 block seeds.

use std::path::Path;

/// The committed case `name` with the element and block sizes and the step limit replaced, the mesh path
/// made absolute.
fn coarse_case(dir: &Path, name: &str, h: f64, d: f64, max_steps: usize) -> std::path::PathBuf {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string(Path::new(root).join(format!("cases/{name}.toml"))).unwrap();
    let mut section = String::new();
    let mut replaced = 0;
    let lines: Vec<String> = text
        .lines()
        .map(|l| {
            if l.starts_with('[') {
                section = l.trim().to_string();
            }
            let edit = match (
                section.as_str(),
                l.starts_with("size =") || l.starts_with("max_steps"),
            ) {
                ("[mesh]", true) => Some(format!("size = {h:e}")),
                ("[blocks]", true) => Some(format!("size = {d:e}")),
                ("[stop]", true) => Some(format!("max_steps = {max_steps}")),
                _ => None,
            };
            replaced += usize::from(edit.is_some());
            edit.unwrap_or_else(|| l.replace("../meshes/", &format!("{root}/meshes/")))
        })
        .collect();
    assert_eq!(
        replaced, 3,
        "{name}: the case no longer has the keys this test edits"
    );
    let path = dir.join("coarse_blocks.toml");
    std::fs::write(&path, lines.join("\n")).unwrap();
    path
}

/// Runs `case` into `out` with the command line; path.csv's rows as (step, load_N, relaxation step).
fn run(case: &Path, out: &Path) -> (Vec<(usize, f64, bool)>, String) {
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_czfem"))
        .args([
            "run",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr).to_string();
    assert!(!stderr.contains("panicked"), "{stderr}");
    // columns: step, lambda, load_N, control_mode, …
    let csv = std::fs::read_to_string(out.join("path.csv")).unwrap();
    let rows = csv
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[0].parse().unwrap(),
                f[2].parse().unwrap(),
                f[3] == "relaxation",
            )
        })
        .collect();
    (rows, stderr)
}

/// The peak of the equilibria (step, load) and the lowest equilibrium load after it.
fn peak_and_after(rows: &[(usize, f64, bool)]) -> (usize, f64, f64) {
    let equilibria: Vec<&(usize, f64, bool)> = rows.iter().filter(|r| !r.2).collect();
    let (k, peak) = equilibria
        .iter()
        .enumerate()
        .map(|(k, r)| (k, r.1))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    let after = equilibria[k..]
        .iter()
        .map(|r| r.1)
        .fold(f64::INFINITY, f64::min);
    (equilibria[k].0, peak, after)
}

#[test]
fn the_coarse_block_disc_passes_its_peak() {
    let dir = tempfile::tempdir().unwrap();
    let case = coarse_case(dir.path(), "brazilian_blocks", 2.5e-3, 5e-3, 250);
    let (rows, stderr) = run(&case, &dir.path().join("out"));
    assert!(rows.len() > 200, "the run stopped early: {stderr}");
    let (peak_step, peak, after) = peak_and_after(&rows);
    assert!(
        peak_step < 200,
        "no peak before step 200 (locking?): {peak_step}"
    );
    assert!(
        after <= 0.85 * peak,
        "post-peak equilibria only down to {:.3} of the peak",
        after / peak
    );
    // the peak lies in the range of a 2 MPa tensile strength disc (BTS = 2P/(πDt), D = 50 mm, t = 25 mm)
    let bts = 2.0 * peak / (std::f64::consts::PI * 0.05 * 0.025);
    assert!((1.5e6..4.0e6).contains(&bts), "BTS {bts}");
}

#[test]
fn the_coarse_block_ucs_with_inner_interfaces_softens() {
    let dir = tempfile::tempdir().unwrap();
    let case = coarse_case(dir.path(), "ucs_blocks_inner", 4e-3, 8e-3, 900);
    let out = dir.path().join("out");
    let (rows, stderr) = run(&case, &out);
    let (peak_step, peak, after) = peak_and_after(&rows);
    assert!(
        peak_step < 200,
        "no peak before step 200 (the load still rising?): {peak_step}; {stderr}"
    );
    assert!(
        after <= 0.5 * peak,
        "post-peak equilibria only down to {:.3} of the peak; {stderr}",
        after / peak
    );
    // UCS = P/W of a specimen of 2 MPa tensile strength and 6 MPa cohesion on its block boundaries
    let ucs = peak / 0.05;
    assert!((15e6..40e6).contains(&ucs), "UCS {ucs}");
    // the peak's softening interfaces split by mode are those of the peak step (an equilibrium)
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let n = |k: &str| summary[k].as_u64().unwrap();
    assert_eq!(summary["peak_step"].as_u64().unwrap() as usize, peak_step);
    assert_eq!(
        n("softening_tension_at_peak") + n("softening_shear_at_peak"),
        n("softening_at_peak")
    );
    assert!(out.join(format!("steps/step_{peak_step:05}.vtu")).exists());
}

#[test]
fn the_coarse_block_disc_converges_at_fixed_blocks_without_locking() {
    let d = 5e-3;
    let dir = tempfile::tempdir().unwrap();
    let mut strengths = Vec::new();
    for h in [d / 2.0, d / 3.0] {
        let case = coarse_case(dir.path(), "brazilian_blocks", h, d, 200);
        let out = dir.path().join(format!("out_{h:e}"));
        let (rows, stderr) = run(&case, &out);
        let (peak_step, peak, after) = peak_and_after(&rows);
        assert!(
            peak_step < 150,
            "h = {h}: no peak before step 150 (locking?): {peak_step}; {stderr}"
        );
        assert!(
            after <= 0.92 * peak,
            "h = {h}: past the peak the equilibria come down only to {:.3} of it",
            after / peak
        );
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        let bts = summary["brazilian_strength_Pa"]
            .as_f64()
            .unwrap_or_else(|| panic!("h = {h}: no strength in {summary}"));
        println!(
            "h = {h:e} m: peak {peak:.1} N at step {peak_step}, BTS {bts:.4e} Pa, down to {:.3} of the peak",
            after / peak
        );
        strengths.push(bts);
    }
    let change = (strengths[1] - strengths[0]).abs() / strengths[1];
    assert!(
        change < 0.03,
        "the strength changes by {:.2} % from h = d/2 to d/3",
        100.0 * change
    );
}
