//! Runs the taught cases of cases/verification/ (SR1, one interface element) through `czfem::run::run`,
//! draws `docs/figures/verification_*.png` (FE curve, law-point curve on the same path, closed-form peak) and
//! prints the markdown table of docs/verification.md.
//!
//! `cargo run --release --example verification [OUT_DIR]` (default `docs/figures`).

use anyhow::{Context, Result};
use czfem::analytical::single_interface::{
    held_normal_peak, held_normal_residual, inclined_peak, inclined_traction, mode_i_peak,
    mode_i_work,
};
use czfem::case::{Case, LoadKind};
use czfem::law::gbk::GbkParams;
use czfem::law::path::{run_law_path, Control, PathTarget};
use czfem::model::InterfaceLaw;
use czfem::output::plot::{line_plot, PlotSpec, Series, Style};
use czfem::run::{run, RunOptions, RunResult};
use std::path::{Path, PathBuf};

fn run_case(root: &Path, stem: &str, tmp: &Path) -> Result<(Case, RunResult, GbkParams)> {
    let path = root.join("cases/verification").join(format!("{stem}.toml"));
    let case = Case::load(&path)?;
    let options = RunOptions {
        out_dir: Some(tmp.join(stem)),
        quiet: true,
        dump_tangent: None,
        ..RunOptions::default()
    };
    let r = run(&case, &options).with_context(|| stem.to_string())?;
    let p = match r.model.laws.first() {
        Some(InterfaceLaw::Gbk(p)) => (**p).clone(),
        _ => anyhow::bail!("{stem}: no GBK interface"),
    };
    Ok((case, r, p))
}

fn area(r: &RunResult) -> f64 {
    r.model.frames.iter().map(|f| f.length).sum::<f64>() * r.model.thickness
}

/// FE (x, load / area) with x from `x_of`, in µm and MPa.
fn fe_curve(
    r: &RunResult,
    x_of: impl Fn(&czfem::solver::path::StepRecord) -> f64,
) -> Vec<(f64, f64)> {
    let a = area(r);
    r.outcome
        .records
        .iter()
        .map(|s| (x_of(s) * 1e6, s.load_n / a * 1e-6))
        .collect()
}

fn law_curve(
    p: &GbkParams,
    rows: Vec<PathTarget>,
    pick: impl Fn(&czfem::law::path::PathPoint) -> (f64, f64),
) -> Result<Vec<(f64, f64)>> {
    let pts = run_law_path(p, &rows)?;
    Ok(pts
        .iter()
        .map(|q| {
            let (x, y) = pick(q);
            (x * 1e6, y * 1e-6)
        })
        .collect())
}

fn figure(out: &Path, name: &str, title: &str, x: &str, series: Vec<Series>) -> Result<()> {
    let mut spec = PlotSpec::new(title, x, "traction (MPa)");
    spec.series = series;
    spec.size = (900, 600);
    line_plot(&out.join(format!("verification_{name}.png")), &spec)?;
    Ok(())
}

/// The Markdown table of closed form, FE and law point printed at the end.
struct Table(Vec<String>);

impl Table {
    fn row(&mut self, case: &str, what: &str, cf: f64, fe: f64, lp: f64) {
        self.0.push(format!(
            "| {case} | {what} | {cf:.6e} | {fe:.6e} | {lp:.6e} | {:.1e} |",
            (fe - cf).abs() / cf.abs()
        ));
    }
}

/// Mode I and Mode I with a cycle: σ against the opening.
fn mode_i(root: &Path, out: &Path, tmp: &Path, table: &mut Table) -> Result<()> {
    for stem in ["mode_i", "mode_i_cycles"] {
        let (_, r, p) = run_case(root, stem, tmp)?;
        let fe = fe_curve(&r, |s| s.monitor_m);
        let rows: Vec<PathTarget> = r.outcome.records[1..]
            .iter()
            .map(|s| PathTarget::new(Control::Jump(s.monitor_m), Control::Jump(0.0), 1))
            .collect();
        let law = law_curve(&p, rows, |q| (q.jump.x, q.traction.x))?;
        let (peak, u_peak) = mode_i_peak(&p);
        let fe_peak = r.summary.peak_load_N / area(&r);
        let lp_peak = law.iter().map(|q| q.1 * 1e6).fold(f64::MIN, f64::max);
        table.row(stem, "peak σ (Pa)", peak, fe_peak, lp_peak);
        if stem == "mode_i" {
            let w_lp = run_law_path(
                &p,
                &r.outcome.records[1..]
                    .iter()
                    .map(|s| PathTarget::new(Control::Jump(s.monitor_m), Control::Jump(0.0), 1))
                    .collect::<Vec<_>>(),
            )?
            .last()
            .map_or(0.0, |q| q.work);
            table.row(
                stem,
                "work to separation (J/m²)",
                mode_i_work(&p),
                r.summary.external_work_J / area(&r),
                w_lp,
            );
        }
        figure(
            out,
            stem,
            &format!("{stem}: SR1, single interface"),
            "opening u_n (µm)",
            vec![
                Series::new("FE (czfem run)", fe, Style::Markers),
                Series::new("law point, same path", law, Style::Line),
                Series::new(
                    "closed-form peak",
                    vec![(u_peak * 1e6, peak * 1e-6)],
                    Style::Markers,
                ),
            ],
        )?;
    }
    Ok(())
}

/// Mode II at three held normal stresses: τ against the slip.
fn mode_ii(root: &Path, out: &Path, tmp: &Path, table: &mut Table) -> Result<()> {
    let mut series = Vec::new();
    for stem in [
        "mode_ii_held_1.5MPa",
        "mode_ii_held_4.5MPa",
        "mode_ii_held_12MPa",
    ] {
        let (case, r, p) = run_case(root, stem, tmp)?;
        let sn = case
            .loads
            .iter()
            .find(|l| l.kind == LoadKind::Traction)
            .and_then(|l| l.value)
            .map_or(0.0, |v| v[0]);
        let fe = fe_curve(&r, |s| s.platen_disp_m);
        let rows: Vec<PathTarget> = r.outcome.records[1..]
            .iter()
            .map(|s| PathTarget::new(Control::Traction(sn), Control::Jump(s.platen_disp_m), 1))
            .collect();
        let law = law_curve(&p, rows, |q| (q.jump.y, q.traction.y.abs()))?;
        let tp = held_normal_peak(&p, sn);
        let lp_peak = law.iter().map(|q| q.1 * 1e6).fold(f64::MIN, f64::max);
        table.row(
            stem,
            "peak τ (Pa)",
            tp,
            r.summary.peak_load_N / area(&r),
            lp_peak,
        );
        let res = held_normal_residual(&p, sn);
        let x_end = fe.last().map_or(0.0, |q| q.0);
        let lbl = format!("σ_N = {:.1} MPa", sn * 1e-6);
        series.push(Series::new(format!("FE, {lbl}"), fe, Style::Markers));
        series.push(Series::new(format!("law point, {lbl}"), law, Style::Line));
        series.push(Series::new(
            format!("closed-form peak and residual μ|σ_N|, {lbl}"),
            vec![(tp / p.ks() * 1e6, tp * 1e-6), (x_end, res * 1e-6)],
            Style::Markers,
        ));
    }
    figure(
        out,
        "mode_ii",
        "Mode II at held normal stress: SR1, single interface",
        "slip u_s (µm)",
        series,
    )?;
    Ok(())
}

/// Mixed mode: the platen force t·d / area against a.
fn mixed(root: &Path, out: &Path, tmp: &Path, table: &mut Table) -> Result<()> {
    let mut series = Vec::new();
    for stem in ["mixed_15deg", "mixed_45deg", "mixed_75deg"] {
        let (case, r, p) = run_case(root, stem, tmp)?;
        let d = case.platens[0]
            .direction
            .unit()
            .map_err(anyhow::Error::msg)?;
        let th = d[1].atan2(d[0]);
        let fe = fe_curve(&r, |s| s.platen_disp_m);
        let rows: Vec<PathTarget> = r.outcome.records[1..]
            .iter()
            .map(|s| {
                PathTarget::new(
                    Control::Jump(s.platen_disp_m * d[0]),
                    Control::Jump(s.platen_disp_m * d[1]),
                    1,
                )
            })
            .collect();
        let law = law_curve(&p, rows, |q| {
            (q.jump.norm(), q.traction.x * d[0] + q.traction.y * d[1])
        })?;
        let th_t = (p.ks() * th.sin()).atan2(p.kn() * th.cos());
        let t = inclined_traction(inclined_peak(&p, th_t, true).unwrap_or(f64::NAN), th_t);
        let f_cf = t.x * d[0] + t.y * d[1];
        let a_cf = t.x / (p.kn() * th.cos());
        let t0 = case
            .control
            .targets
            .as_ref()
            .and_then(|t| t.first())
            .copied()
            .unwrap_or(f64::NAN);
        let i0 = r
            .outcome
            .records
            .iter()
            .position(|s| (s.platen_disp_m - t0).abs() <= 1e-9 * t0.abs())
            .context("first target not visited")?;
        let fe_first = r.outcome.records[i0].load_n / area(&r);
        let lp_first = law.get(i0).map_or(f64::NAN, |q| q.1 * 1e6);
        table.row(stem, "t·d at first yield (Pa)", f_cf, fe_first, lp_first);
        let deg = th.to_degrees().round();
        series.push(Series::new(format!("FE, {deg}°"), fe, Style::Markers));
        series.push(Series::new(format!("law point, {deg}°"), law, Style::Line));
        series.push(Series::new(
            format!("closed-form first yield, {deg}°"),
            vec![(a_cf * 1e6, f_cf * 1e-6)],
            Style::Markers,
        ));
    }
    figure(
        out,
        "mixed",
        "Proportional jump paths: SR1, single interface",
        "jump |u| along d (µm)",
        series,
    )?;
    Ok(())
}

/// Inclined interface (θ = 50°): the uniaxial stress p = F / (L cos θ) against u_x.
fn inclined(root: &Path, out: &Path, tmp: &Path, table: &mut Table) -> Result<()> {
    let mut series = Vec::new();
    for stem in ["inclined_tension", "inclined_compression"] {
        let (_, r, p) = run_case(root, stem, tmp)?;
        let n = r.model.frames[0].normal;
        let th = n[1].abs().atan2(n[0].abs());
        let tension = stem.ends_with("tension");
        let pk = inclined_peak(&p, th, tension).unwrap_or(f64::NAN);
        let a = area(&r) * th.cos();
        let sign = if tension { 1.0 } else { -1.0 };
        let fe: Vec<(f64, f64)> = r
            .outcome
            .records
            .iter()
            .map(|s| (sign * s.platen_disp_m * 1e6, sign * s.load_n / a * 1e-6))
            .collect();
        table.row(
            stem,
            "uniaxial peak p (Pa)",
            pk,
            sign * r.summary.peak_load_N / a,
            f64::NAN,
        );
        let (s, c) = th.sin_cos();
        let ux = pk * c * (c * c / p.kn() + s * s / p.ks());
        series.push(Series::new(format!("FE, {stem}"), fe, Style::LineMarkers));
        series.push(Series::new(
            format!("closed form, {stem}"),
            vec![(ux * 1e6, pk * 1e-6)],
            Style::Markers,
        ));
    }
    let mut spec = PlotSpec::new(
        "Interface inclined at 50°: SR1, uniaxial load",
        "u_x (µm)",
        "uniaxial stress p (MPa)",
    );
    spec.series = series;
    spec.size = (900, 600);
    line_plot(&out.join("verification_inclined.png"), &spec)?;
    Ok(())
}

fn main() -> Result<()> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::args()
        .nth(1)
        .map_or_else(|| root.join("docs/figures"), PathBuf::from);
    std::fs::create_dir_all(&out)?;
    let tmp = tempfile::tempdir()?;
    let mut table = Table(vec![
        "| case | quantity | closed form | FE (1 element) | law point | rel. difference |"
            .to_string(),
        "|---|---|---|---|---|---|".to_string(),
    ]);
    mode_i(&root, &out, tmp.path(), &mut table)?;
    mode_ii(&root, &out, tmp.path(), &mut table)?;
    mixed(&root, &out, tmp.path(), &mut table)?;
    inclined(&root, &out, tmp.path(), &mut table)?;
    for line in table.0 {
        println!("{line}");
    }
    Ok(())
}
