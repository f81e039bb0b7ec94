//! Mesh convergence at fixed blocks, the coarse variant of `cases/brazilian_blocks.toml` (Voronoi blocks of
//! d = 5 mm, block seed 1) meshed inside the blocks at h = d/2 and h = d/3 and run by the command line to 200
//! steps: neither locks (each passes its peak before step 150, and its equilibria past the peak come down to
//! 0.92 of it by step 200; measured 0.87 and 0.91), and the Brazilian strength changes by less than 3 %
//! between the two sizes (measured 0.19 %). docs/results_blocks.md has the study at h = d … d/4 and 3 block
//! seeds. Needs gmsh.

use std::path::{Path, PathBuf};

/// Block size of the coarse variant (m).
const BLOCK: f64 = 5e-3;

/// The committed case with the block and element sizes and the step limit replaced, the mesh path made
/// absolute.
fn coarse_case(dir: &Path, h: f64) -> PathBuf {
    let root = env!("CARGO_MANIFEST_DIR");
    let text =
        std::fs::read_to_string(Path::new(root).join("cases/brazilian_blocks.toml")).unwrap();
    let mut section = String::new();
    let mut replaced = 0;
    let lines: Vec<String> = text
        .lines()
        .map(|l| {
            if l.starts_with('[') {
                section = l.trim().to_string();
            }
            let edit = match section.as_str() {
                "[mesh]" if l.starts_with("size =") => Some(format!("size = {h:e}")),
                "[blocks]" if l.starts_with("size =") => Some(format!("size = {BLOCK:e}")),
                "[stop]" if l.starts_with("max_steps") => Some("max_steps = 200".to_string()),
                _ => None,
            };
            match edit {
                Some(e) => {
                    replaced += 1;
                    e
                }
                None => l.replace("../meshes/", &format!("{root}/meshes/")),
            }
        })
        .collect();
    assert_eq!(
        replaced, 3,
        "the case no longer has the keys this test edits"
    );
    let path = dir.join(format!("coarse_blocks_{h:e}.toml"));
    std::fs::write(&path, lines.join("\n")).unwrap();
    path
}

/// Runs the coarse disc at element size `h`; returns the equilibria `(step, load N)` of path.csv (relaxation
/// steps left out) and the Brazilian strength (Pa) of summary.json.
fn run(dir: &Path, h: f64) -> (Vec<(usize, f64)>, f64) {
    let case = coarse_case(dir, h);
    let out = dir.join(format!("out_{h:e}"));
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_czfem"))
        .args(["run", case.to_str().unwrap(), "--out"])
        .arg(&out)
        .arg("--quiet")
        .output()
        .expect("czfem runs");
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!stderr.contains("panicked"), "h = {h}: {stderr}");
    let csv = std::fs::read_to_string(out.join("path.csv")).expect("path.csv");
    let mut header = csv.lines().next().unwrap().split(',');
    let column = |name: &str, header: &mut std::str::Split<'_, char>| {
        header
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let (step_col, load_col, mode_col) = (
        column("step", &mut header.clone()),
        column("load_N", &mut header.clone()),
        column("control_mode", &mut header),
    );
    let equilibria: Vec<(usize, f64)> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| f[mode_col] != "relaxation")
        .map(|f| (f[step_col].parse().unwrap(), f[load_col].parse().unwrap()))
        .collect();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let bts = summary["brazilian_strength_Pa"]
        .as_f64()
        .unwrap_or_else(|| panic!("h = {h}: no strength in {summary}"));
    (equilibria, bts)
}

#[test]
fn the_coarse_block_disc_converges_at_fixed_blocks_without_locking() {
    let dir = tempfile::tempdir().unwrap();
    let mut strengths = Vec::new();
    for h in [BLOCK / 2.0, BLOCK / 3.0] {
        let (eq, bts) = run(dir.path(), h);
        let &(peak_step, peak) = eq
            .iter()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .expect("equilibria");
        assert!(
            peak_step < 150,
            "h = {h}: no peak before step 150 (locking?): {peak_step}"
        );
        let lowest = eq
            .iter()
            .filter(|e| e.0 > peak_step)
            .map(|e| e.1)
            .fold(f64::INFINITY, f64::min);
        assert!(
            lowest <= 0.92 * peak,
            "h = {h}: past the peak the equilibria come down only to {:.3} of it",
            lowest / peak
        );
        println!(
            "h = {h:e} m: peak {peak:.1} N at step {peak_step}, BTS {bts:.4e} Pa, down to {:.3} of the peak",
            lowest / peak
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
