//! The bar with one cohesive crack through its snap-back: runs `cases/bar_snapback.toml` and
//! `cases/bar_no_snapback.toml` in `auto` mode (to full separation) and the snap-back bar under load and
//! displacement control (they stop at the peak) and under displacement control with relaxation steps
//! (it snaps at the held end displacement to full separation), draws the computed points over the closed form of
//! `czfem::analytical::bar` into `docs/figures/bar_snapback.png`, and prints the markdown table of steps and
//! Newton iterations of docs/solver.md (the bar cases and `cases/multi_crack.toml`).
//!
//! `cargo run --release --example bar_figure [OUT_DIR]` (default `docs/figures`).

use anyhow::{bail, Context, Result};
use czfem::analytical::bar::CohesiveBar;
use czfem::case::Case;
use czfem::model::Model;
use czfem::output::plot::{line_plot, LegendPosition, PlotSpec, RGBColor, Series, Style};
use czfem::run::{prepare, Silent};
use czfem::solver::path::{run_path, PathOutcome, PathSettings};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A committed case with text replacements (each must match once).
fn load(root: &Path, file: &str, edits: &[(&str, &str)]) -> Result<Case> {
    let path = root.join("cases").join(file);
    let mut text = std::fs::read_to_string(&path).with_context(|| path.display().to_string())?;
    for (from, to) in edits {
        if text.matches(from).count() != 1 {
            bail!("{file}: `{from}` does not occur exactly once");
        }
        text = text.replacen(from, to, 1);
    }
    Ok(Case::parse(&text, &path)?)
}

struct Run {
    label: String,
    model: Model,
    outcome: PathOutcome,
    wall_s: f64,
}

fn run(label: &str, case: &Case) -> Result<Run> {
    let model = prepare(case, None, None).with_context(|| label.to_string())?;
    let settings = PathSettings {
        control: case.control.clone(),
        stop: case.stop.clone(),
    };
    let t0 = Instant::now();
    let outcome = run_path(&model, &settings, &mut Silent).with_context(|| label.to_string())?;
    Ok(Run {
        label: label.to_string(),
        model,
        outcome,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// The closed form of a bar case ([`CohesiveBar::of_case`]).
fn analytic(case: &Case, model: &Model) -> Result<CohesiveBar> {
    Ok(CohesiveBar::of_case(case, model)?)
}

/// (u in µm, F in kN).
fn scaled(points: impl IntoIterator<Item = (f64, f64)>) -> Vec<(f64, f64)> {
    points
        .into_iter()
        .map(|(u, f)| (1e6 * u, 1e-3 * f))
        .collect()
}

fn computed(r: &Run) -> Vec<(f64, f64)> {
    scaled(
        r.outcome
            .records
            .iter()
            .map(|x| (x.platen_disp_m, x.load_n)),
    )
}

/// One row of the table: steps, iterations, cut-backs, rejections, switches, ledger, time.
fn row(r: &Run) -> String {
    let o = &r.outcome;
    let steps = o.records.len() - 1;
    let max_it = o.records.iter().map(|x| x.iterations).max().unwrap_or(0);
    let ledger = o
        .records
        .iter()
        .skip(1)
        .map(|x| {
            (x.external_work_j - x.stored_j - x.dissipated_j - x.relaxation_j).abs()
                / x.external_work_j.abs()
        })
        .fold(0.0, f64::max);
    let switches: Vec<String> = o
        .mode_switches
        .iter()
        .map(|(s, _, b)| format!("{b}@{s}"))
        .collect();
    let status = if o.completed() {
        "completed".to_string()
    } else {
        o.status().split(';').next().unwrap_or_default().to_string()
    };
    format!(
        "| {} | {} | {} | {:.2} | {} | {} | {} | {} | {:.2} % | {:.2} | {} |",
        r.label,
        steps,
        o.newton_iterations,
        o.newton_iterations as f64 / steps.max(1) as f64,
        max_it,
        o.cutbacks,
        o.accuracy_rejections,
        if switches.is_empty() {
            "–".to_string()
        } else {
            switches.join(", ")
        },
        100.0 * ledger,
        1e3 * r.wall_s,
        status
    )
}

/// The figure: the computed paths of the snap-back and the no-snap-back bar over their closed forms, where
/// load and displacement control stop, and the relaxation steps.
fn figure(
    out: &Path,
    [(snap, bar_snap), (nosnap, bar_nosnap)]: [(&Run, &CohesiveBar); 2],
    stops: &[Run],
    relaxed: &Run,
) -> Result<()> {
    let grey = RGBColor(120, 120, 120);
    let blue = RGBColor(31, 119, 180);
    let red = RGBColor(214, 39, 40);
    let green = RGBColor(44, 160, 44);
    let black = RGBColor(0, 0, 0);
    let purple = RGBColor(148, 103, 189);
    let mut spec = PlotSpec::new(
        "Bar with one cohesive crack (linear softening): closed form and czfem",
        "end displacement u (µm)",
        "end force F (kN)",
    );
    let stop_points: Vec<(f64, f64)> = stops
        .iter()
        .filter_map(|r| r.outcome.records.last())
        .map(|x| (x.platen_disp_m, x.load_n))
        .collect();
    // Computed points thinned to every 8th step (plus the peak) so that the closed form, drawn on top, shows.
    let thin = |r: &Run| {
        let pts = computed(r);
        let peak = r.outcome.peak_step;
        pts.into_iter()
            .enumerate()
            .filter(|(i, _)| i % 8 == 0 || *i == peak)
            .map(|(_, p)| p)
            .collect::<Vec<_>>()
    };
    spec.series = vec![
        Series::new(
            "czfem auto, GfI = 20 J/m²: load → indirect (opening) → dissipation control",
            thin(snap),
            Style::Markers,
        )
        .with_color(red),
        Series::new("czfem auto, GfI = 200 J/m²", thin(nosnap), Style::Markers).with_color(green),
        Series::new(
            "closed form, GfI = 200 J/m² (no snap-back)",
            scaled(bar_nosnap.curve(400)),
            Style::Line,
        )
        .with_color(grey),
        Series::new(
            "closed form, GfI = 20 J/m², L > 2E GfI/σt0² (snap-back)",
            scaled(bar_snap.curve(400)),
            Style::Line,
        )
        .with_color(blue),
        Series::new(
            "load and displacement control stop here (GfI = 20 J/m²)",
            scaled(stop_points),
            Style::Markers,
        )
        .with_color(black),
        Series::new(
            "displacement control + relaxation: snaps at the held u (damped, not equilibria)",
            scaled(
                relaxed
                    .outcome
                    .records
                    .iter()
                    .filter(|x| x.is_relaxation())
                    .map(|x| (x.platen_disp_m, x.load_n)),
            ),
            Style::Markers,
        )
        .with_color(purple),
    ];
    spec.legend = LegendPosition::UpperRight;
    spec.x_range = Some((0.0, 210.0));
    spec.y_range = Some((0.0, 46.0));
    let path = out.join("bar_snapback.png");
    line_plot(&path, &spec)?;
    println!("wrote {}", path.display());
    Ok(())
}

fn main() -> Result<()> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("docs/figures"));
    std::fs::create_dir_all(&out)?;
    let to_separation = [("load_fraction = 0.01 ", "load_fraction = 1e-4 ")];

    let snap_case = load(&root, "bar_snapback.toml", &to_separation)?;
    let snap = run("bar_snapback, auto (to separation)", &snap_case)?;
    let bar_snap = analytic(&snap_case, &snap.model)?;
    let nosnap_case = load(&root, "bar_no_snapback.toml", &to_separation)?;
    let nosnap = run("bar_no_snapback, auto (to separation)", &nosnap_case)?;
    let bar_nosnap = analytic(&nosnap_case, &nosnap.model)?;
    let mut stops = Vec::new();
    for mode in ["load", "displacement"] {
        let c = load(
            &root,
            "bar_snapback.toml",
            &[("mode = \"auto\"", &format!("mode = \"{mode}\""))],
        )?;
        stops.push(run(&format!("bar_snapback, {mode}"), &c)?);
    }
    let c = load(
        &root,
        "bar_snapback.toml",
        &[
            ("mode = \"auto\"", "mode = \"displacement\""),
            (
                "monitor = \"opening\"\n",
                "monitor = \"opening\"\nrelaxation = true\n",
            ),
        ],
    )?;
    let relaxed = run("bar_snapback, displacement + relaxation", &c)?;
    let c = load(
        &root,
        "bar_no_snapback.toml",
        &[("mode = \"auto\"", "mode = \"displacement\"")],
    )?;
    let nosnap_disp = run("bar_no_snapback, displacement", &c)?;
    let committed = run(
        "bar_snapback, auto (as committed)",
        &load(&root, "bar_snapback.toml", &[])?,
    )?;
    let multi = run("multi_crack, auto", &load(&root, "multi_crack.toml", &[])?)?;

    figure(
        &out,
        [(&snap, &bar_snap), (&nosnap, &bar_nosnap)],
        &stops,
        &relaxed,
    )?;

    // Errors against the closed form and the table.
    for (r, bar) in [(&snap, &bar_snap), (&nosnap, &bar_nosnap)] {
        let d = r
            .outcome
            .records
            .iter()
            .map(|x| bar.distance(x.platen_disp_m, x.load_n))
            .fold(0.0, f64::max);
        let last = r.outcome.records.last().unwrap();
        println!(
            "{}: max distance to the closed form {d:.2e} (of the peak), D/(GfI A) − 1 = {:+.2e}, W/(GfI A) − 1 = \
             {:+.2e}",
            r.label,
            last.dissipated_j / bar.dissipated_energy() - 1.0,
            last.external_work_j / bar.dissipated_energy() - 1.0
        );
    }
    println!();
    println!(
        "| run | steps | Newton iterations | per step | max | cut-backs | accuracy rejections | switches (to@step) \
         | max ledger | wall (ms) | status |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for r in [
        &snap,
        &committed,
        &nosnap,
        &stops[0],
        &stops[1],
        &relaxed,
        &nosnap_disp,
        &multi,
    ] {
        println!("{}", row(r));
    }
    Ok(())
}
