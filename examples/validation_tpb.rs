//! Figures of the czfem–FEniCSx comparison of reference run 3 (three-point bend, cohesive ligament).
//!
//! Runs `cases/tpb_fenicsx.toml`, reads `validation/reference/tpb_curve.csv` and writes into the folder given
//! as the first argument (default `validation/figures/`):
//! - `tpb_load_deflection.png`: load P (N) against load-point deflection (mm), both codes;
//! - `tpb_load_cmod.png`: load against CMOD (mm), both codes;
//! - `tpb_energy.png`: dissipated energy (J) against deflection: the reference's state function, czfem's
//!   ledger (sum of per-step increments) and czfem's `W_ext − stored`;
//! - `tpb_difference.png`: `(P_czfem − P_FEniCSx(δ)) / P_max` at czfem's steps.
//!
//! It prints the comparison numbers as a Markdown table. Run with
//! `cargo run --release --example validation_tpb [-- OUT_DIR]` (about 20 s).

use anyhow::{anyhow, bail, Context, Result};
use czfem::case::Case;
use czfem::model::Model;
use czfem::output::plot::{self, LegendPosition, PlotSpec, Series, Style};
use czfem::run::prepare;
use czfem::solver::path::{run_path, Observer, PathSettings, StepView};
use std::path::{Path, PathBuf};

/// One converged czfem step: deflection (m, down), load (N), CMOD (m), ledger dissipation, external work and
/// stored energy (J).
struct Step {
    delta: f64,
    load: f64,
    cmod: f64,
    dissipated: f64,
    external_work: f64,
    stored: f64,
}

/// Records every step and the opening at the ligament's bottom node.
struct Recorder {
    left: usize,
    right: usize,
    steps: Vec<Step>,
}

impl Recorder {
    /// Finds the two copies of the node at the bottom of the ligament (x = 0.11 m, y = 0).
    fn new(model: &Model) -> Result<Recorder> {
        let mesh = &model.mesh;
        let copies: Vec<usize> = (0..mesh.coords.len())
            .filter(|&n| (mesh.coords[n][0] - 0.11).abs() < 1e-9 && mesh.coords[n][1].abs() < 1e-9)
            .collect();
        let [a, b] = copies[..] else {
            bail!(
                "expected two copies of the ligament's bottom node, found {}",
                copies.len()
            );
        };
        let left_half = mesh
            .region("left_half")
            .ok_or_else(|| anyhow!("the mesh has no region `left_half`"))?;
        let in_left = |n: usize| {
            mesh.triangles
                .iter()
                .zip(&mesh.triangle_region)
                .any(|(t, &r)| r == left_half && t.contains(&n))
        };
        let (left, right) = if in_left(a) { (a, b) } else { (b, a) };
        Ok(Recorder {
            left,
            right,
            steps: Vec::new(),
        })
    }
}

impl Observer for Recorder {
    fn step(&mut self, view: &StepView<'_>) -> std::io::Result<()> {
        let u = view.u_full;
        let r = view.record;
        self.steps.push(Step {
            delta: r.platen_disp_m,
            load: r.load_n,
            cmod: u[2 * self.right] - u[2 * self.left],
            dissipated: r.dissipated_j,
            external_work: r.external_work_j,
            stored: r.stored_j,
        });
        Ok(())
    }
}

/// The reference curve: columns by name.
struct Reference {
    columns: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Reference {
    fn read(path: &Path) -> Result<Reference> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.starts_with('#') && !l.trim().is_empty());
        let (_, header) = lines
            .next()
            .ok_or_else(|| anyhow!("{}: no header row", path.display()))?;
        let columns: Vec<String> = header.split(',').map(str::to_string).collect();
        let mut rows = Vec::new();
        for (i, line) in lines {
            let row = line
                .split(',')
                .map(|v| v.trim().parse::<f64>())
                .collect::<Result<Vec<f64>, _>>()
                .with_context(|| format!("{}:{}: not a number", path.display(), i + 1))?;
            if row.len() != columns.len() {
                bail!(
                    "{}:{}: {} values, header has {}",
                    path.display(),
                    i + 1,
                    row.len(),
                    columns.len()
                );
            }
            rows.push(row);
        }
        Ok(Reference { columns, rows })
    }

    fn col(&self, name: &str) -> Result<Vec<f64>> {
        let j = self
            .columns
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| anyhow!("tpb_curve.csv has no column `{name}`"))?;
        Ok(self.rows.iter().map(|r| r[j]).collect())
    }
}

/// Linear interpolation in increasing `xs`; `None` outside.
fn interp(xs: &[f64], ys: &[f64], x: f64) -> Option<f64> {
    if x < *xs.first()? || x > *xs.last()? {
        return None;
    }
    let j = xs.partition_point(|&v| v < x).max(1);
    let (x0, x1) = (xs[j - 1], xs[j]);
    let (y0, y1) = (ys[j - 1], ys[j]);
    Some(if x1 == x0 {
        y1
    } else {
        y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    })
}

fn peak(values: &[f64]) -> (usize, f64) {
    values
        .iter()
        .copied()
        .enumerate()
        .fold(
            (0, f64::NEG_INFINITY),
            |a, (i, v)| if v > a.1 { (i, v) } else { a },
        )
}

fn main() -> Result<()> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("validation/figures"));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;

    let case = Case::load(&root.join("cases/tpb_fenicsx.toml"))?;
    let model = prepare(&case, None, None)?;
    let mut rec = Recorder::new(&model)?;
    let settings = PathSettings {
        control: case.control.clone(),
        stop: case.stop.clone(),
    };
    let started = std::time::Instant::now();
    let outcome = run_path(&model, &settings, &mut rec)?;
    let wall = started.elapsed().as_secs_f64();
    let steps = rec.steps;

    let reference = Reference::read(&root.join("validation/reference/tpb_curve.csv"))?;
    let r_delta: Vec<f64> = reference.col("uy_load_m")?.iter().map(|v| -v).collect();
    let r_load = reference.col("P_full_N")?;
    let r_cmod = reference.col("cmod_m")?;
    let r_diss = reference.col("dissipated_J")?;

    let mm = 1e3;
    let every = (steps.len() / 60).max(1);
    let czfem_pts = |f: &dyn Fn(&Step) -> (f64, f64)| -> Vec<(f64, f64)> {
        steps.iter().step_by(every).map(f).collect()
    };
    let fenicsx = |x: &[f64], y: &[f64]| -> Vec<(f64, f64)> {
        x.iter().zip(y).map(|(a, b)| (a * mm, *b)).collect()
    };

    let mut spec = PlotSpec::new(
        "Three-point bend, cohesive ligament: czfem vs FEniCSx",
        "load-point deflection (mm)",
        "load P (N)",
    );
    spec.series = vec![
        Series::new(
            "FEniCSx (dolfinx 0.5, half model)",
            fenicsx(&r_delta, &r_load),
            Style::Line,
        ),
        Series::new(
            "czfem (full beam, 1.5 µm steps)",
            czfem_pts(&|s| (s.delta * mm, s.load)),
            Style::Markers,
        ),
    ];
    spec.legend = LegendPosition::UpperRight;
    plot::line_plot(&out.join("tpb_load_deflection.png"), &spec)?;

    let mut spec = PlotSpec::new(
        "Three-point bend: load against crack-mouth opening",
        "CMOD (mm)",
        "load P (N)",
    );
    spec.series = vec![
        Series::new("FEniCSx", fenicsx(&r_cmod, &r_load), Style::Line),
        Series::new(
            "czfem",
            czfem_pts(&|s| (s.cmod * mm, s.load)),
            Style::Markers,
        ),
    ];
    spec.legend = LegendPosition::UpperRight;
    plot::line_plot(&out.join("tpb_load_cmod.png"), &spec)?;

    let mut spec = PlotSpec::new(
        "Three-point bend: dissipated energy (β = 0.5)",
        "load-point deflection (mm)",
        "dissipated energy (J)",
    );
    spec.series = vec![
        Series::new(
            "FEniCSx ∫(W − ψ) t (state)",
            fenicsx(&r_delta, &r_diss),
            Style::Line,
        ),
        Series::new(
            "czfem ledger Σ ΔD (1.5 µm steps)",
            czfem_pts(&|s| (s.delta * mm, s.dissipated)),
            Style::Markers,
        ),
        Series::new(
            "czfem W_ext − stored",
            czfem_pts(&|s| (s.delta * mm, s.external_work - s.stored)),
            Style::Line,
        ),
    ];
    spec.legend = LegendPosition::LowerRight;
    plot::line_plot(&out.join("tpb_energy.png"), &spec)?;

    let (_, r_peak) = peak(&r_load);
    let diff: Vec<(f64, f64)> = steps
        .iter()
        .filter_map(|s| {
            interp(&r_delta, &r_load, s.delta).map(|p| (s.delta * mm, (s.load - p) / r_peak))
        })
        .collect();
    let mut spec = PlotSpec::new(
        "Three-point bend: czfem − FEniCSx load at equal deflection",
        "load-point deflection (mm)",
        "(P_czfem − P_FEniCSx) / P_max",
    );
    spec.series = vec![Series::new("czfem steps", diff.clone(), Style::LineMarkers)];
    spec.legend = LegendPosition::Hidden;
    plot::line_plot(&out.join("tpb_difference.png"), &spec)?;

    // Numbers.
    let loads: Vec<f64> = steps.iter().map(|s| s.load).collect();
    let (kp, p_peak) = peak(&loads);
    let (kr, _) = peak(&r_load);
    let last = steps.last().ok_or_else(|| anyhow!("no step"))?;
    let d_ref = interp(&r_delta, &r_diss, last.delta)
        .ok_or_else(|| anyhow!("czfem ended beyond the reference"))?;
    let max_diff = diff.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    let first = steps.get(1).ok_or_else(|| anyhow!("no first step"))?;
    println!("| quantity | czfem | FEniCSx | relative difference |");
    println!("| --- | --- | --- | --- |");
    println!(
        "| elastic stiffness (N/m) | {:.6e} | {:.6e} | {:.1e} |",
        first.load / first.delta,
        r_load[1] / r_delta[1],
        (first.load / first.delta) / (r_load[1] / r_delta[1]) - 1.0
    );
    println!(
        "| peak load (N) | {p_peak:.4} at δ = {:.4e} m | {r_peak:.4} at δ = {:.4e} m | {:.1e} |",
        steps[kp].delta,
        r_delta[kr],
        p_peak / r_peak - 1.0
    );
    println!("| max \\|ΔP\\|/P_max at equal δ | {max_diff:.1e} | | |");
    println!(
        "| dissipated at δ = {:.4e} m, ledger (J) | {:.5} | {d_ref:.5} | {:.1e} |",
        last.delta,
        last.dissipated,
        last.dissipated / d_ref - 1.0
    );
    println!(
        "| dissipated, W_ext − stored (J) | {:.5} | {d_ref:.5} | {:.1e} |",
        last.external_work - last.stored,
        (last.external_work - last.stored) / d_ref - 1.0
    );
    println!(
        "| steps, Newton iterations, cut-backs | {}, {}, {} | | |",
        steps.len() - 1,
        outcome.newton_iterations,
        outcome.cutbacks
    );
    println!("| status | {} | | |", outcome.status());
    println!("| wall time (s) | {wall:.1} | | |");
    println!("figures written to {}", out.display());
    Ok(())
}
