//! Elastic validation figures and the elastic benchmark.
//!
//! `cargo run --release --example validation_elastic` writes to `validation/figures/`:
//! - `hondros_loaded_diameter.png`, `hondros_unloaded_diameter.png`: element stresses in 2 mm strips
//!   around the two diameters of the Brazilian disc (radial pressure on the jaw arcs, h = 1 mm and 0.5 mm,
//!   `insert = "none"`, and `insert = "all"` with α = 1e3 at 1 mm) against Hondros' closed form;
//! - `fenicsx_disc_difference.png`: |u_czfem − u_FEniCSx| / max|u| of every node (P1) and node copy (DG,
//!   α = 50 and 1000) against its radius;
//! - `fenicsx_disc_compliance.png`: the stiffness ratio K_laced/K_P1 of the disc against α, czfem and the
//!   FEniCSx references, with the estimate 1/(1 + √3/α) and the first-order prediction from the P1 field.
//!
//! `cargo run --release --example validation_elastic -- bench [SIZES_MM] [REPEATS] [auto|lu]` runs the
//! benchmark of `czfem::bench` (sizes in mm, comma-separated; default 2,1,0.5,0.3 and 3 repeats).
//! It needs gmsh on PATH (the 0.5 mm disc and the benchmark meshes).

use anyhow::{anyhow, bail, Context, Result};
use czfem::analytical::hondros::HondrosDisc;
use czfem::case::Case;
use czfem::model::Model;
use czfem::output::plot::{line_plot, LegendPosition, PlotSpec, Series, Style, PALETTE};
use czfem::solver::path::{run_path, Observer, PathSettings, StepView};
use std::collections::HashMap;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn main() -> ExitCode {
    if let Some(code) = czfem::bench::child_entry() {
        return code;
    }
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("bench") => bench(&args[1..]),
        None => figures(),
        Some(other) => Err(anyhow!(
            "unknown argument `{other}`; use no argument (figures) or `bench`"
        )),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn bench(args: &[String]) -> Result<()> {
    let sizes = args
        .first()
        .map_or("2,1,0.5,0.3", String::as_str)
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .map(|mm| mm * 1e-3)
                .with_context(|| format!("size `{s}` (mm)"))
        })
        .collect::<Result<Vec<f64>>>()?;
    let repeats = match args.get(1) {
        Some(s) => s.parse().with_context(|| format!("repeats `{s}`"))?,
        None => 3,
    };
    let method = match args.get(2).map(String::as_str) {
        None | Some("auto") => czfem::linsolve::Method::Auto,
        Some("lu") => czfem::linsolve::Method::Lu,
        Some(other) => bail!("method `{other}`: expected `auto` or `lu`"),
    };
    let rows = czfem::bench::run_benchmark_with(&sizes, repeats, method)?;
    println!("{}", czfem::bench::BenchTable(rows.clone()));
    for r in &rows {
        println!("{}", serde_json::to_string(r)?);
    }
    Ok(())
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The converged state of the last step of a run.
struct Solved {
    model: Model,
    u: Vec<f64>,
    f: Vec<f64>,
    stresses: Vec<[f64; 3]>,
    bulk_energy: f64,
}

/// The fields of one converged step.
struct Fields {
    u: Vec<f64>,
    f: Vec<f64>,
    stresses: Vec<[f64; 3]>,
    bulk_energy: f64,
}

#[derive(Default)]
struct Capture {
    last: Option<Fields>,
}

impl Observer for Capture {
    fn step(&mut self, view: &StepView<'_>) -> std::io::Result<()> {
        self.last = Some(Fields {
            u: view.u_full.to_vec(),
            f: view.f_full.to_vec(),
            stresses: view.system.assembler.stresses(view.model, view.u_full),
            bulk_energy: view.state.energies.bulk,
        });
        Ok(())
    }
}

/// Parses `text` as a case file in the crate root's `validation/` folder and solves it.
fn solve(text: &str) -> Result<Solved> {
    let case = Case::parse(text, &root().join("validation/inline.toml"))?;
    let model = czfem::run::prepare(&case, None, None)?;
    let settings = PathSettings {
        control: case.control.clone(),
        stop: case.stop.clone(),
    };
    let mut capture = Capture::default();
    let outcome = run_path(&model, &settings, &mut capture)?;
    if !outcome.completed() {
        bail!("run did not complete: {}", outcome.status());
    }
    let fields = capture.last.ok_or_else(|| anyhow!("no converged step"))?;
    Ok(Solved {
        model,
        u: fields.u,
        f: fields.f,
        stresses: fields.stresses,
        bulk_energy: fields.bulk_energy,
    })
}

fn centroid(model: &Model, t: usize) -> [f64; 2] {
    let x = model.triangle_coords(t);
    [
        (x[0][0] + x[1][0] + x[2][0]) / 3.0,
        (x[0][1] + x[1][1] + x[2][1]) / 3.0,
    ]
}

fn figures() -> Result<()> {
    let out = root().join("validation/figures");
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    hondros_figures(&out)?;
    fenicsx_figures(&out)?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------------
// Hondros

const R: f64 = 0.025;
const T: f64 = 0.025;
const P_HONDROS: f64 = 1e4;

fn hondros_case(mesh: &str, insert: &str, pressure: f64) -> String {
    hondros_text(&root(), mesh, insert, pressure)
}

/// `cases/hondros_disc.toml` with its `[mesh]` table body, insertion rule and jaw pressure replaced: the
/// shipped case is the one source of the Hondros disc for the tests and the validation figures.
fn hondros_text(root: &std::path::Path, mesh: &str, insert: &str, pressure: f64) -> String {
    let path = root.join("cases/hondros_disc.toml");
    let shipped = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let mut case: toml::Table = shipped.parse().expect("cases/hondros_disc.toml is TOML");
    let mesh: toml::Table = mesh.parse().expect("a [mesh] table body");
    case.insert("mesh".into(), mesh.into());
    let interfaces = case.get_mut("interfaces").and_then(|v| v.as_table_mut());
    interfaces
        .expect("an [interfaces] table")
        .insert("insert".into(), insert.into());
    let loads = case.get_mut("loads").and_then(|v| v.as_array_mut());
    for load in loads.expect("[[loads]]") {
        let load = load.as_table_mut().expect("a load table");
        load.insert("pressure".into(), pressure.into());
    }
    toml::to_string(&case).expect("a TOML table serialises")
}

fn hondros_figures(out: &Path) -> Result<()> {
    let disc = HondrosDisc::from_load_hondros(R, T, 6f64.to_radians(), P_HONDROS)?;
    let s0 = 2.0 * P_HONDROS / (PI * 2.0 * R * T);
    // (label, nominal h, [mesh] body, insert, colour)
    // Drawn in this order: the laced mesh lies under the continuous one of the same size (they agree to
    // ~1e-3 σ0), the finer mesh on top.
    let runs = [
        (
            "h = 1 mm, interfaces α = 1e3 (under h = 1 mm)",
            1e-3,
            "file = \"../meshes/brazilian_disc.msh\"",
            "all",
            PALETTE[3],
        ),
        (
            "h = 1 mm",
            1e-3,
            "file = \"../meshes/brazilian_disc.msh\"",
            "none",
            PALETTE[0],
        ),
        (
            "h = 0.5 mm",
            5e-4,
            "file = \"../meshes/brazilian_disc.geo\"\nsize = 5e-4",
            "none",
            PALETTE[2],
        ),
    ];
    let mut data: Vec<HondrosRun> = Vec::new();
    for (label, h, mesh, insert, color) in runs {
        let solved = solve(&hondros_case(mesh, insert, disc.pressure()))
            .with_context(|| format!("Hondros disc, {label}"))?;
        let [(loaded_narrow, unloaded_narrow), (loaded_all, unloaded_all)] =
            diameter_samples(&disc, &solved, h, s0)?;
        data.push((label, h, color, loaded_narrow, unloaded_narrow));
        data.push((label, h, color, loaded_all, unloaded_all));
    }
    hondros_stress_figures(out, &disc, s0, &data)?;
    hondros_error_figures(out, &data)
}

/// Centroid samples of one diameter: (coordinate / R, σxx/σ0, σyy/σ0, largest component error / σ0).
type Samples = Vec<(f64, f64, f64, f64)>;

/// One run of the Hondros disc: label, nominal h, colour, samples of the loaded and the unloaded diameter.
type HondrosRun<'a> = (
    &'a str,
    f64,
    czfem::output::plot::RGBColor,
    Samples,
    Samples,
);

/// Samples of the loaded and the unloaded diameter of one solved disc (element size `h`, splitting stress
/// `s0`): first from a strip of half the element size (values), then from 2 mm (errors).
fn diameter_samples(
    disc: &HondrosDisc,
    solved: &Solved,
    h: f64,
    s0: f64,
) -> Result<[(Samples, Samples); 2]> {
    let (mut loaded, mut unloaded) = (Vec::new(), Vec::new());
    for (t, s) in solved.stresses.iter().enumerate() {
        let c = centroid(&solved.model, t);
        let (near_loaded, near_unloaded) = (c[0].abs() < 2e-3, c[1].abs() < 2e-3);
        if !(near_loaded || near_unloaded) {
            continue;
        }
        let exact = disc.field(c[0], c[1])?;
        let e = (s[0] - exact.0)
            .abs()
            .max((s[1] - exact.1).abs())
            .max((s[2] - exact.2).abs())
            / s0;
        // Values are drawn from a strip of half the element size (smooth lines); errors from 2 mm.
        if near_loaded {
            loaded.push((c[1] / R, s[0] / s0, s[1] / s0, e, c[0].abs() < 0.5 * h));
        }
        if near_unloaded {
            unloaded.push((c[0] / R, s[0] / s0, s[1] / s0, e, c[1].abs() < 0.5 * h));
        }
    }
    let finish = |mut v: Vec<(f64, f64, f64, f64, bool)>| -> (Samples, Samples) {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        let all = v.iter().map(|p| (p.0, p.1, p.2, p.3)).collect();
        let narrow = v
            .iter()
            .filter(|p| p.4)
            .map(|p| (p.0, p.1, p.2, p.3))
            .collect();
        (narrow, all)
    };
    let (loaded_narrow, loaded_all) = finish(loaded);
    let (unloaded_narrow, unloaded_all) = finish(unloaded);
    Ok([(loaded_narrow, unloaded_narrow), (loaded_all, unloaded_all)])
}

/// σxx and σyy along both diameters against the closed form.
fn hondros_stress_figures(
    out: &Path,
    disc: &HondrosDisc,
    s0: f64,
    data: &[HondrosRun],
) -> Result<()> {
    let n = 801;
    let closed = |f: &dyn Fn(f64) -> Result<(f64, f64)>| -> Result<Vec<(f64, f64, f64)>> {
        (0..n)
            .map(|i| {
                let rho = -1.0 + 2.0 * i as f64 / (n - 1) as f64;
                let (a, b) = f(rho * R)?;
                Ok((rho, a / s0, b / s0))
            })
            .collect()
    };
    let loaded_exact = closed(&|y| Ok(disc.vertical_diameter(y)?))?;
    let unloaded_exact = closed(&|x| Ok(disc.horizontal_diameter(x)?))?;
    let black = czfem::output::plot::RGBColor(0, 0, 0);
    for (file, title, axis, exact, pick, y_range) in [
        (
            "hondros_loaded_diameter.png",
            "Brazilian disc, loaded diameter x = 0: CST stresses (centroids within h/2) vs Hondros",
            "y / R",
            &loaded_exact,
            0usize,
            (-16.0, 3.0),
        ),
        (
            "hondros_unloaded_diameter.png",
            "Brazilian disc, unloaded diameter y = 0: CST stresses (centroids within h/2) vs Hondros",
            "x / R",
            &unloaded_exact,
            1usize,
            (-3.4, 1.6),
        ),
    ] {
        let mut spec = PlotSpec::new(title, axis, "σxx (upper), σyy (lower) / (2P/πDt)");
        spec.y_range = Some(y_range);
        for (label, _, color, loaded, unloaded) in data.iter().step_by(2) {
            let pts = if pick == 0 { loaded } else { unloaded };
            spec.series.push(
                Series::new(
                    format!("czfem {label}"),
                    pts.iter().map(|p| (p.0, p.1)).collect(),
                    Style::Line,
                )
                .with_color(*color),
            );
            spec.series.push(
                Series::new("", pts.iter().map(|p| (p.0, p.2)).collect(), Style::Line)
                    .with_color(*color),
            );
        }
        spec.series.push(
            Series::new(
                "Hondros (closed form)",
                exact.iter().map(|p| (p.0, p.1)).collect(),
                Style::Line,
            )
            .with_color(black),
        );
        spec.series.push(
            Series::new("", exact.iter().map(|p| (p.0, p.2)).collect(), Style::Line)
                .with_color(black),
        );
        let path = out.join(file);
        line_plot(&path, &spec)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// The stress error along both diameters.
fn hondros_error_figures(out: &Path, data: &[HondrosRun]) -> Result<()> {
    for (file, title, axis, pick, x_range) in [
        (
            "hondros_loaded_diameter_error.png",
            "Loaded diameter: CST stress error at the centroids (|x| < 2 mm) vs Hondros",
            "y / R",
            0usize,
            (-0.8, 0.8),
        ),
        (
            "hondros_unloaded_diameter_error.png",
            "Unloaded diameter: CST stress error at the centroids (|y| < 2 mm) vs Hondros",
            "x / R",
            1usize,
            (-0.9, 0.9),
        ),
    ] {
        let mut spec = PlotSpec::new(title, axis, "max |σ_ij − σ_ij Hondros| / (2P/πDt)");
        spec.x_range = Some(x_range);
        spec.log_y = true;
        for (label, _, color, loaded, unloaded) in data.iter().skip(1).step_by(2) {
            let pts = if pick == 0 { loaded } else { unloaded };
            spec.series.push(
                Series::new(
                    format!("czfem {label}"),
                    pts.iter()
                        .filter(|p| p.0.abs() <= x_range.1)
                        .map(|p| (p.0, p.3.max(1e-6)))
                        .collect(),
                    Style::Markers,
                )
                .with_color(*color),
            );
        }
        let path = out.join(file);
        line_plot(&path, &spec)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------------
// FEniCSx

fn fenicsx_case(insert: &str, alpha: f64) -> String {
    format!(
        r#"
[mesh]
file = "meshes/disc_h2.msh"
[analysis]
type = "plane_stress"
thickness = 0.025
[materials.rock]
young = 5e9
poisson = 0.25
[materials.rock.cohesive]
law = "elastic"
stiffness = {{ alpha = {alpha:e} }}
[regions]
rock = "rock"
[interfaces]
insert = "{insert}"
[[platens]]
name = "jaw"
group = "top_jaw"
direction = "y"
force = -1.0
[[supports]]
group = "bottom_jaw"
y = 0.0
[[supports]]
group = "left"
x = 0.0
[control]
mode = "displacement"
initial_increment = 1e-5
[stop]
displacement_limit = 5e-6
"#
    )
}

/// Data rows of a reference CSV (`#` comments, one header): `(header, rows)`.
fn read_csv(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>)> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty());
    let header: Vec<String> = lines
        .next()
        .ok_or_else(|| anyhow!("{}: no header", path.display()))?
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let rows = lines
        .enumerate()
        .map(|(i, l)| {
            l.split(',')
                .map(|s| {
                    s.trim()
                        .parse::<f64>()
                        .with_context(|| format!("{}: data row {i}: `{s}`", path.display()))
                })
                .collect::<Result<Vec<f64>>>()
        })
        .collect::<Result<Vec<_>>>()?;
    Ok((header, rows))
}

fn col(header: &[String], name: &str) -> Result<usize> {
    header
        .iter()
        .position(|h| h == name)
        .ok_or_else(|| anyhow!("no column `{name}`"))
}

fn json_number(path: &Path, key: &str) -> Result<f64> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text)?;
    v.get(key)
        .and_then(|x| x.as_f64())
        .ok_or_else(|| anyhow!("{}: no number `{key}`", path.display()))
}

fn jaw_reaction(s: &Solved) -> Result<f64> {
    let p = s
        .model
        .platen("jaw")
        .ok_or_else(|| anyhow!("no jaw platen"))?;
    Ok(s.model.platens[p]
        .node_dofs
        .iter()
        .map(|&(d, c)| c * s.f[d])
        .sum())
}

fn bits(x: [f64; 2]) -> (u64, u64) {
    (x[0].to_bits(), x[1].to_bits())
}

fn fenicsx_figures(out: &Path) -> Result<()> {
    let reference = root().join("validation/reference");
    let p1 = solve(&fenicsx_case("none", 50.0)).context("P1 disc")?;
    let umax_of = |rows: &[Vec<f64>], ux: usize, uy: usize| {
        rows.iter()
            .flat_map(|r| [r[ux].abs(), r[uy].abs()])
            .fold(0.0, f64::max)
    };
    let mut difference = PlotSpec::new(
        "Brazilian disc h = 2 mm: czfem against FEniCSx, every node (copy)",
        "r / R",
        "|u_czfem − u_FEniCSx| / max|u|",
    );
    difference.log_y = true;
    difference.legend = LegendPosition::UpperLeft;
    // P1 nodes by coordinates.
    let (h, rows) = read_csv(&reference.join("disc_p1_nodes.csv"))?;
    let (x, y, ux, uy) = (col(&h, "x")?, col(&h, "y")?, col(&h, "ux")?, col(&h, "uy")?);
    let index: HashMap<(u64, u64), usize> = p1
        .model
        .mesh
        .coords
        .iter()
        .enumerate()
        .map(|(i, c)| (bits(*c), i))
        .collect();
    let umax = umax_of(&rows, ux, uy);
    let floor = 1e-17;
    let mut pts = Vec::new();
    for r in &rows {
        let n = *index
            .get(&bits([r[x], r[y]]))
            .ok_or_else(|| anyhow!("no czfem node at ({}, {})", r[x], r[y]))?;
        let d = (p1.u[2 * n] - r[ux])
            .abs()
            .max((p1.u[2 * n + 1] - r[uy]).abs());
        pts.push((r[x].hypot(r[y]) / R, (d / umax).max(floor)));
    }
    difference
        .series
        .push(Series::new("insert = \"none\" vs P1", pts, Style::Markers).with_color(PALETTE[0]));
    let p1_reaction = jaw_reaction(&p1)?;
    let p1_reference = json_number(
        &reference.join("disc_p1_summary.json"),
        "reaction_top_jaw_N",
    )?;

    // DG copies by node coordinates + owning-cell centroid.
    let mut reference_ratio = Vec::new();
    for (k, alpha) in [50.0, 1000.0].into_iter().enumerate() {
        let dg =
            solve(&fenicsx_case("all", alpha)).with_context(|| format!("DG disc α = {alpha}"))?;
        let (h, rows) = read_csv(&reference.join(format!("disc_dg_alpha{alpha:.0}_dofs.csv")))?;
        let c = ["x", "y", "cx", "cy", "ux", "uy"]
            .map(|n| col(&h, n))
            .into_iter()
            .collect::<Result<Vec<usize>>>()?;
        let mut owner = vec![usize::MAX; dg.model.nodes()];
        for (t, tri) in dg.model.mesh.triangles.iter().enumerate() {
            for &n in tri {
                owner[n] = t;
            }
        }
        let mut by_node: HashMap<(u64, u64), Vec<usize>> = HashMap::new();
        for (n, xy) in dg.model.mesh.coords.iter().enumerate() {
            by_node.entry(bits(*xy)).or_default().push(n);
        }
        let umax = umax_of(&rows, c[4], c[5]);
        let mut pts = Vec::new();
        for r in &rows {
            let copies = by_node
                .get(&bits([r[c[0]], r[c[1]]]))
                .ok_or_else(|| anyhow!("no czfem node at ({}, {})", r[c[0]], r[c[1]]))?;
            let n = *copies
                .iter()
                .find(|&&n| {
                    let g = centroid(&dg.model, owner[n]);
                    (g[0] - r[c[2]]).abs() < 1e-12 && (g[1] - r[c[3]]).abs() < 1e-12
                })
                .ok_or_else(|| anyhow!("no copy in the cell at ({}, {})", r[c[2]], r[c[3]]))?;
            let d = (dg.u[2 * n] - r[c[4]])
                .abs()
                .max((dg.u[2 * n + 1] - r[c[5]]).abs());
            pts.push((r[c[0]].hypot(r[c[1]]) / R, (d / umax).max(floor)));
        }
        difference.series.push(
            Series::new(
                format!("insert = \"all\", α = {alpha:.0} vs DG"),
                pts,
                Style::Markers,
            )
            .with_color(PALETTE[1 + k]),
        );
        let dg_reference = json_number(
            &reference.join(format!("disc_dg_alpha{alpha:.0}_summary.json")),
            "reaction_top_jaw_N",
        )?;
        reference_ratio.push((alpha, dg_reference / p1_reference));
    }
    let path = out.join("fenicsx_disc_difference.png");
    line_plot(&path, &difference)?;
    println!("wrote {}", path.display());

    fenicsx_compliance_figure(out, &p1, p1_reaction, reference_ratio)
}

/// The stiffness ratio K_laced/K_P1 against α: czfem, the FEniCSx DG points `reference_ratio`, the estimate
/// and the first-order prediction from the P1 field.
fn fenicsx_compliance_figure(
    out: &Path,
    p1: &Solved,
    p1_reaction: f64,
    reference_ratio: Vec<(f64, f64)>,
) -> Result<()> {
    let alphas = [
        10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0, 5000.0, 1e4,
    ];
    let mut measured = Vec::new();
    let mut first_order_c = None;
    for &alpha in &alphas {
        let s = solve(&fenicsx_case("all", alpha)).with_context(|| format!("disc α = {alpha}"))?;
        let ratio = jaw_reaction(&s)? / p1_reaction;
        measured.push((alpha, ratio));
        if first_order_c.is_none() {
            first_order_c = Some(first_order_compliance(&s.model, p1)? * alpha);
        }
        println!(
            "α = {alpha}: K_laced/K_P1 = {ratio:.8}, compliance × α = {:.4}",
            (1.0 / ratio - 1.0) * alpha
        );
    }
    let c1 = first_order_c.ok_or_else(|| anyhow!("no α"))?;
    let curve = |c: f64| -> Vec<(f64, f64)> {
        (0..=120)
            .map(|i| {
                let a = 10f64.powf(1.0 + 3.0 * i as f64 / 120.0);
                (a, 1.0 / (1.0 + c / a))
            })
            .collect()
    };
    let mut spec = PlotSpec::new(
        "Brazilian disc h = 2 mm, jaw moved 10 µm: stiffness with interfaces on every edge",
        "interface stiffness factor α = k_n h / E",
        "K_laced / K_P1",
    );
    spec.log_x = true;
    spec.legend = LegendPosition::LowerRight;
    spec.series.push(
        Series::new("estimate 1/(1 + √3/α)", curve(3f64.sqrt()), Style::Line)
            .with_color(PALETTE[7]),
    );
    spec.series.push(
        Series::new(
            format!("first order from the P1 field, 1/(1 + {c1:.3}/α)"),
            curve(c1),
            Style::Line,
        )
        .with_color(PALETTE[2]),
    );
    spec.series
        .push(Series::new("czfem", measured, Style::Markers).with_color(PALETTE[0]));
    spec.series.push(
        Series::new("FEniCSx DG reference", reference_ratio, Style::Markers).with_color(PALETTE[1]),
    );
    let path = out.join("fenicsx_disc_compliance.png");
    line_plot(&path, &spec)?;
    println!("wrote {}", path.display());
    Ok(())
}

/// `W_if / W` of the interfaces of `laced` under the P1 cell stresses (edge traction from the mean of the
/// two cells' stresses), the first-order artificial compliance.
fn first_order_compliance(laced: &Model, p1: &Solved) -> Result<f64> {
    let cells: HashMap<(u64, u64), usize> = (0..p1.model.mesh.triangles.len())
        .map(|t| (bits(centroid(&p1.model, t)), t))
        .collect();
    let stress_at = |c: [f64; 2]| -> Result<[f64; 3]> {
        cells
            .get(&bits(c))
            .map(|&t| p1.stresses[t])
            .ok_or_else(|| anyhow!("no P1 cell with centroid {c:?}"))
    };
    let mut w = 0.0;
    for (i, f) in laced.mesh.interfaces.iter().enumerate() {
        let frame = &laced.frames[i];
        let (kn, ks) = laced.laws[i].stiffness();
        let sa = stress_at(centroid(laced, f.triangles[0]))?;
        let sb = stress_at(centroid(laced, f.triangles[1]))?;
        let s = [0, 1, 2].map(|c| 0.5 * (sa[c] + sb[c]));
        let n = frame.normal;
        let t = [s[0] * n[0] + s[2] * n[1], s[2] * n[0] + s[1] * n[1]];
        let tn = t[0] * n[0] + t[1] * n[1];
        let ts = t[0] * frame.tangent[0] + t[1] * frame.tangent[1];
        w += 0.5 * frame.length * laced.thickness * (tn * tn / kn + ts * ts / ks);
    }
    Ok(w / p1.bulk_energy)
}
