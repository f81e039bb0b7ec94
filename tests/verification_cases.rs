//! The taught cases of cases/verification/ run end to end through `czfem::run::run` (as `czfem run` does):
//! each completes, writes path.csv, summary.json and its figures, and its peak is the closed form.

use czfem::analytical::single_interface::{
    held_normal_peak, inclined_peak, inclined_traction, mode_i_peak,
};
use czfem::case::{Case, LoadKind};
use czfem::law::gbk::GbkParams;
use czfem::model::InterfaceLaw;
use czfem::run::{run, RunOptions};
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Rows of path.csv as (header → value) lookups.
fn path_rows(dir: &std::path::Path) -> Vec<std::collections::HashMap<String, f64>> {
    let text = std::fs::read_to_string(dir.join("path.csv")).unwrap_or_else(|e| panic!("{e}"));
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap_or_default()
        .split(',')
        .map(str::to_string)
        .collect();
    lines
        .map(|l| {
            header
                .iter()
                .zip(l.split(','))
                .filter_map(|(h, v)| v.parse::<f64>().ok().map(|v| (h.clone(), v)))
                .collect()
        })
        .collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn every_taught_case_runs_and_hits_its_closed_form() {
    let dir = root().join("cases/verification");
    let mut names: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    names.sort();
    assert_eq!(names.len(), 10, "cases: {names:?}");
    let out = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    for path in names {
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let case = Case::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let options = RunOptions {
            out_dir: Some(out.path().join(&stem)),
            quiet: true,
            dump_tangent: None,
            ..RunOptions::default()
        };
        let r = run(&case, &options).unwrap_or_else(|e| panic!("{stem}: {e}"));
        assert_eq!(r.summary.status, "completed", "{stem}");
        for f in [
            "path.csv",
            "summary.json",
            "result.pvd",
            "load_displacement.png",
        ] {
            assert!(r.out_dir.join(f).is_file(), "{stem}: no {f}");
        }
        let p: GbkParams = match r.model.laws.first() {
            Some(InterfaceLaw::Gbk(p)) => (**p).clone(),
            _ => panic!("{stem}: no GBK interface"),
        };
        let rows = path_rows(&r.out_dir);
        assert_eq!(rows.len(), r.summary.steps + 1, "{stem}: path.csv rows");
        // the first target is the elastic limit: the step that lands on it carries the closed-form peak load
        let t0 = case
            .control
            .targets
            .as_ref()
            .and_then(|t| t.first())
            .copied()
            .unwrap_or(f64::NAN);
        let sign = r
            .model
            .load_platen
            .map_or(1.0, |i| r.model.platens[i].force.signum());
        let value = |row: &std::collections::HashMap<String, f64>| {
            if case.control.monitor.is_some() {
                row.get("monitor_m").copied().unwrap_or(f64::NAN)
            } else {
                row.get("platen_disp_m").copied().unwrap_or(f64::NAN) * sign
            }
        };
        let first = rows
            .iter()
            .find(|row| (value(row) - t0).abs() <= 1e-9 * t0.abs())
            .and_then(|row| row.get("load_N").copied())
            .unwrap_or_else(|| panic!("{stem}: the first target {t0:e} was not visited"));
        let area = r.model.frames.iter().map(|f| f.length).sum::<f64>() * r.model.thickness;
        let expected = if stem == "mode_i" || stem == "mode_i_cycles" {
            mode_i_peak(&p).0 * area
        } else if stem.starts_with("mode_ii") {
            let sn = case
                .loads
                .iter()
                .find(|l| l.kind == LoadKind::Traction)
                .and_then(|l| l.value)
                .map_or(f64::NAN, |v| v[0]);
            held_normal_peak(&p, sn) * area
        } else if stem.starts_with("mixed") {
            let d = case.platens[0]
                .direction
                .unit()
                .unwrap_or_else(|e| panic!("{e}"));
            let th = d[1].atan2(d[0]);
            let th_t = (p.ks() * th.sin()).atan2(p.kn() * th.cos());
            let t = inclined_traction(inclined_peak(&p, th_t, true).unwrap_or(f64::NAN), th_t);
            (t.x * d[0] + t.y * d[1]) * area
        } else {
            let n = r.model.frames[0].normal;
            let th = n[1].abs().atan2(n[0].abs());
            let pk = inclined_peak(&p, th, stem.ends_with("tension")).unwrap_or(f64::NAN);
            (pk * area * th.cos()).abs()
        };
        assert!(
            rel(first, expected) < 1e-6,
            "{stem}: load at the first target {first} N vs closed form {expected} N"
        );
        if !stem.starts_with("mixed") {
            // the elastic limit is the peak of the curve (mixed paths harden in t·d after first yield)
            assert!(
                rel(r.summary.peak_load_N, expected) < 1e-6,
                "{stem}: peak {} vs {expected}",
                r.summary.peak_load_N
            );
        }
        if stem == "mode_i" {
            assert!(
                rel(r.summary.external_work_J, p.gf_i() * area) < 1e-3,
                "{stem}"
            );
        }
        println!(
            "{stem}: {} steps, load at the elastic limit {first:.6e} N (closed form {expected:.6e})",
            r.summary.steps
        );
    }
}
