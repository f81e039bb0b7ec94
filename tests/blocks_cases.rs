//! The coarse variant of `cases/brazilian_blocks.toml` (d = 5 mm, h = 2.5 mm) run end to end with the
//! command line: it passes its peak, and equilibria past the peak (not relaxation steps) come down to
//! 0.85 of it within 250 steps (measured: the peak at step 106, 0.79 of it by step 250). Needs gmsh.

use std::path::Path;

/// The committed case with the block and element sizes and the step limit replaced, the mesh path made
/// absolute.
fn coarse_case(dir: &Path) -> std::path::PathBuf {
    let root = env!("CARGO_MANIFEST_DIR");
    let text =
        std::fs::read_to_string(Path::new(root).join("cases/brazilian_blocks.toml")).unwrap();
    let mut section = String::new();
    let lines: Vec<String> = text
        .lines()
        .map(|l| {
            if l.starts_with('[') {
                section = l.trim().to_string();
            }
            match (
                section.as_str(),
                l.starts_with("size =") || l.starts_with("max_steps"),
            ) {
                ("[mesh]", true) => "size = 2.5e-3".to_string(),
                ("[blocks]", true) => "size = 5e-3".to_string(),
                ("[stop]", true) => "max_steps = 250".to_string(),
                _ => l.replace("../meshes/", &format!("{root}/meshes/")),
            }
        })
        .collect();
    let path = dir.join("coarse_blocks.toml");
    std::fs::write(&path, lines.join("\n")).unwrap();
    path
}

#[test]
fn the_coarse_block_disc_passes_its_peak() {
    let dir = tempfile::tempdir().unwrap();
    let case = coarse_case(dir.path());
    let out = dir.path().join("out");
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
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    // columns: step, lambda, load_N, control_mode, …
    let csv = std::fs::read_to_string(out.join("path.csv")).unwrap();
    let rows: Vec<(usize, f64, bool)> = csv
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
    assert!(rows.len() > 200, "the run stopped early: {stderr}");
    let equilibria: Vec<&(usize, f64, bool)> = rows.iter().filter(|r| !r.2).collect();
    let (k, peak) = equilibria
        .iter()
        .enumerate()
        .map(|(k, r)| (k, r.1))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    let peak_step = equilibria[k].0;
    assert!(
        peak_step < 200,
        "no peak before step 200 (locking?): {peak_step}"
    );
    let after = equilibria[k..]
        .iter()
        .map(|r| r.1)
        .fold(f64::INFINITY, f64::min);
    assert!(
        after <= 0.85 * peak,
        "post-peak equilibria only down to {:.3} of the peak",
        after / peak
    );
    // the peak lies in the range of a 2 MPa tensile strength disc (BTS = 2P/(πDt), D = 50 mm, t = 25 mm)
    let bts = 2.0 * peak / (std::f64::consts::PI * 0.05 * 0.025);
    assert!((1.5e6..4.0e6).contains(&bts), "BTS {bts}");
}
