//! The law-point driver on the example paths of `tests/data/law/`: read, run, write atomically, read back.

mod law_common;

use std::path::PathBuf;

use czfem::analytical::single_interface::{held_normal_peak, held_normal_residual};
use czfem::law::gbk::Regime;
use czfem::law::path::{read_path_csv, run_law_path, write_path_csv, Control};
use czfem::law::softening::Softening;
use law_common::*;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/law")
        .join(name)
}

/// Parse an output CSV into its header and numeric rows (the regime column kept as text).
fn read_output(path: &std::path::Path) -> (Vec<String>, Vec<(Vec<f64>, String)>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let nums = f[..f.len() - 1]
                .iter()
                .map(|x| x.parse::<f64>().unwrap())
                .collect();
            (nums, f[f.len() - 1].to_string())
        })
        .collect();
    (header, rows)
}

#[test]
fn mode_i_example() {
    let p = build(&sr1_spec(Softening::Bilinear), KN, KS);
    let targets = read_path_csv(data("mode_i.csv")).unwrap();
    assert_eq!(targets.len(), 2);
    assert_eq!(targets[0].normal, Control::Jump(8e-8));
    assert_eq!(targets[1].line, 4);
    let pts = run_law_path(&p, &targets).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("mode_i_out.csv");
    write_path_csv(&out, &pts).unwrap();
    let (header, rows) = read_output(&out);
    assert_eq!(
        header.join(","),
        "step,u_n,u_s,sigma,tau,kappa,damage,u_pn,u_ps,u_fc,D,dissipated,stored,regime"
    );
    assert_eq!(rows.len(), 4002);
    assert!(
        (rows[1].0[3] - 2e6).abs() < 1e-3,
        "peak sigma {}",
        rows[1].0[3]
    );
    assert_eq!(rows[1].1, "elastic");
    assert_eq!(rows[2].1, "tension");
    let last = &rows.last().unwrap().0;
    assert!((last[11] - 20.0).abs() < 0.02, "dissipated {}", last[11]);
    assert_eq!(last[3], 0.0);
    // numbers written with round-trip precision
    assert_eq!(last[11], pts.last().unwrap().dissipated);
    // only the output file in the directory: the temporary was renamed
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn held_shear_example() {
    let p = build(&sr1_spec(Softening::Bilinear), KN, KS);
    let pts = run_law_path(&p, &read_path_csv(data("held_shear.csv")).unwrap()).unwrap();
    let tmax = pts.iter().map(|q| q.traction.y).fold(f64::MIN, f64::max);
    let tp = held_normal_peak(&p, -3e6);
    // the path samples the peak only up to the slip increment (5e-8 m, i.e. ≤ ks·5e-8 = 0.5 MPa below)
    assert!(
        tmax <= tp * (1.0 + 1e-12) && tmax > tp - p.ks() * 5e-8,
        "{tmax} vs {tp}"
    );
    let last = pts.last().unwrap();
    assert!((last.traction.y - held_normal_residual(&p, -3e6)).abs() < 1e-9 * p.c0());
    assert!(pts
        .iter()
        .skip(1)
        .all(|q| (q.traction.x + 3e6 * (q.step.min(10) as f64 / 10.0)).abs() < 1e-6));
    assert!(pts.iter().any(|q| q.regime == Regime::CompressionShear));
}

#[test]
fn unload_reload_example() {
    let p = build(&sr1_spec(Softening::Bilinear), KN, KS);
    let pts = run_law_path(&p, &read_path_csv(data("unload_reload.csv")).unwrap()).unwrap();
    let star = pts[1000];
    assert!(pts[1001..=1041].iter().all(|q| q.regime == Regime::Elastic));
    assert!(
        pts[1001].traction.x < 0.0,
        "u_n = 0 is below the plastic offset: contact"
    );
    assert!((pts[1041].traction.x - star.traction.x).abs() < 1e-9 * p.c0());
    assert!(pts[1042].regime == Regime::Tension && pts[1042].traction.x < star.traction.x);
    assert!(pts.iter().all(|q| q.traction.y.abs() < 1e-6));
}

#[test]
fn missing_file_and_bad_directory_are_reported() {
    let e = read_path_csv(data("no_such_file.csv"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no_such_file.csv"), "{e}");
    let p = build(&sr1_spec(Softening::Linear), KN, KS);
    let pts = run_law_path(&p, &read_path_csv(data("mode_i.csv")).unwrap()).unwrap();
    let e = write_path_csv("/nonexistent_dir_czfem/out.csv", &pts)
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent_dir_czfem/out.csv"), "{e}");
}
