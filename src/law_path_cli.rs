//! `czfem law-path CASE PATH.csv`: one integration point of a case's cohesive law driven along a prescribed
//! path (the law-point driver [`crate::law::path`]), with the stiffness resolved as the FE model would.
//!
//! The path CSV prescribes per row `u_n` (m) or `sigma` (Pa) and `u_s` (m) or `tau` (Pa), optionally
//! `substeps` (see [`crate::law::path`]). The output CSV has the columns of
//! [`crate::law::path::write_path_csv`]; a PNG of traction (MPa) against jump (µm) is written beside it
//! (same name, `.png`).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};

use crate::case::Case;
use crate::law::gbk::GbkParams;
use crate::law::path::{parse_path_csv, run_law_path, write_path_csv, PathTarget};
use crate::law::spec::{CohesiveSpec, LawKind};
use crate::output::plot::{line_plot, PlotSpec, Series, Style};

/// The interface length (m) the command line assumes for `stiffness = { alpha = … }`: 1 mm.
pub const DEFAULT_LENGTH: f64 = 1e-3;

/// Most points one law path may have (the sum of its rows' `substeps`): the points are kept in memory for
/// the CSV and the figure (about 200 bytes each).
pub const MAX_POINTS: u64 = 1_000_000;

/// Whether `a` and `b` are the same existing file (symlinks followed).
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

/// Refuses an output CSV (or its figure beside it) that is one of the inputs: the case file or the path.
pub fn check_output(case: &Case, path_csv: &Path, out_csv: &Path) -> anyhow::Result<()> {
    let figure = out_csv.with_extension("png");
    for out in [out_csv, figure.as_path()] {
        for (input, what) in [
            (path_csv, "the path CSV"),
            (case.path.as_path(), "the case file"),
        ] {
            if same_file(out, input) {
                bail!(
                    "--out {}: {} would overwrite {what} {}; choose another output file",
                    out_csv.display(),
                    out.display(),
                    input.display()
                );
            }
        }
    }
    Ok(())
}

/// Reads the path CSV (a regular file of at most [`crate::fsio::MAX_TEXT_BYTES`]) and bounds its points.
fn read_targets(path_csv: &Path) -> anyhow::Result<Vec<PathTarget>> {
    let text = crate::fsio::read_text_bounded(path_csv, crate::fsio::MAX_TEXT_BYTES, "a path CSV")?;
    let targets = parse_path_csv(&text, path_csv)?;
    let mut total: u64 = 1;
    for t in &targets {
        total = total.saturating_add(t.substeps as u64);
        if total > MAX_POINTS {
            bail!(
                "{}:{}: the path reaches {total} points at this row (substeps {}), more than the {MAX_POINTS} \
                 one law path may have; use fewer substeps",
                path_csv.display(),
                t.line,
                t.substeps
            );
        }
    }
    Ok(targets)
}

/// What [`law_path`] reports.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LawPathSummary {
    /// The material whose cohesive law was run.
    pub material: String,
    /// Normal and shear stiffness used (Pa/m).
    pub kn: f64,
    pub ks: f64,
    /// Converged points written (step 0, the virgin state, included).
    pub points: usize,
    /// Largest tensile normal traction (Pa; 0 if never in tension).
    pub peak_sigma: f64,
    /// Largest |τ| (Pa).
    pub peak_tau: f64,
    /// Σ ΔD along the path (J/m²).
    pub dissipated: f64,
    /// ∫ t·du along the path (J/m²).
    pub work: f64,
    /// κ at the end (m).
    pub kappa: f64,
    /// The figure written beside the output CSV.
    pub figure: PathBuf,
}

/// The `(name, spec, E, ν)` of the material to run: `material` if given, else the only one with a
/// `[materials.NAME.cohesive]` table.
fn pick<'a>(
    case: &'a Case,
    material: Option<&str>,
) -> anyhow::Result<(&'a str, &'a CohesiveSpec, f64, f64)> {
    let with: Vec<&str> = case
        .materials
        .iter()
        .filter(|(_, m)| m.cohesive.is_some())
        .map(|(n, _)| n.as_str())
        .collect();
    let name = match material {
        Some(n) => match case.materials.get_key_value(n) {
            Some((k, _)) => k.as_str(),
            None => bail!(
                "{}: no material `{n}`; materials: {:?}",
                case.path.display(),
                case.materials.keys().collect::<Vec<_>>()
            ),
        },
        None => match with.as_slice() {
            [one] => one,
            [] => bail!(
                "{}: no material has a [materials.NAME.cohesive] table",
                case.path.display()
            ),
            many => bail!(
                "{}: several materials have a cohesive law ({many:?}); choose one with --material",
                case.path.display()
            ),
        },
    };
    let m = &case.materials[name];
    let Some(spec) = m.cohesive.as_ref() else {
        bail!(
            "{}: material `{name}` has no [materials.{name}.cohesive] table; materials with one: {with:?}",
            case.path.display()
        );
    };
    Ok((name, spec, m.young, m.poisson))
}

/// Runs the cohesive law of `material` (or of the only material with one) of `case` along the path in
/// `path_csv`, writes the points to `out_csv` and a traction–jump PNG beside it, and returns a summary.
///
/// `length` (m) is the interface length that `stiffness = { alpha = … }` needs (`k_n = α E / h`); it is
/// ignored by the other stiffness forms.
pub fn law_path(
    case: &Case,
    material: Option<&str>,
    length: f64,
    path_csv: &Path,
    out_csv: &Path,
) -> anyhow::Result<LawPathSummary> {
    let (name, spec, young, poisson) = pick(case, material)?;
    let key = format!("{}: materials.{name}.cohesive", case.path.display());
    if spec.law != LawKind::Gbk {
        bail!(
            "{key}: law = \"{}\" has no strength to drive; law-path needs law = \"gbk\"",
            spec.law.name()
        );
    }
    let shear = young / (2.0 * (1.0 + poisson));
    let (kn, ks) = spec
        .stiffness
        .resolve(spec, young, shear, length)
        .with_context(|| format!("{key}.stiffness (interface length {length:e} m)"))?;
    let p = GbkParams::new(spec, kn, ks).with_context(|| key.clone())?;
    check_output(case, path_csv, out_csv)?;
    let targets = read_targets(path_csv)?;
    let points = run_law_path(&p, &targets)?;
    write_path_csv(out_csv, &points)?;
    let figure = out_csv.with_extension("png");
    let mut plot = PlotSpec::new(
        format!(
            "{} — cohesive law `{name}` along {}",
            case.name(),
            file_name(path_csv)
        ),
        "jump (µm)",
        "traction (MPa)",
    );
    plot.series = vec![
        Series::new(
            "σ against u_n",
            points
                .iter()
                .map(|q| (q.jump.x * 1e6, q.traction.x * 1e-6))
                .collect(),
            Style::Line,
        ),
        Series::new(
            "τ against u_s",
            points
                .iter()
                .map(|q| (q.jump.y * 1e6, q.traction.y * 1e-6))
                .collect(),
            Style::Line,
        ),
    ];
    line_plot(&figure, &plot)?;
    let last = points
        .last()
        .with_context(|| format!("{}: the path gave no point", path_csv.display()))?;
    Ok(LawPathSummary {
        material: name.to_string(),
        kn,
        ks,
        points: points.len(),
        peak_sigma: points.iter().map(|q| q.traction.x).fold(0.0, f64::max),
        peak_tau: points
            .iter()
            .map(|q| q.traction.y.abs())
            .fold(0.0, f64::max),
        dissipated: last.dissipated,
        work: last.work,
        kappa: last.state.kappa,
        figure,
    })
}

fn file_name(p: &Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const CASE: &str = r#"
[mesh]
file = "m.msh"
[materials.rock]
young = 5e9
poisson = 0.25
[materials.rock.cohesive]
sigma_t0 = 2e6
c0 = 6e6
phi_deg = 35
GfI = 20
GfII = 200
[materials.steel]
young = 2e11
poisson = 0.3
[regions]
a = "rock"
"#;

    fn case(text: &str) -> Case {
        Case::parse(text, Path::new("case.toml")).unwrap()
    }

    #[test]
    fn mode_i_path_peak_work_and_outputs() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("path.csv");
        // SR1, α = 50 on 1 mm: k_n = 2.5e14 Pa/m, peak at 8 nm; open to 40 µm (past the end of the law)
        std::fs::write(&input, "u_n,u_s,substeps\n8e-9,0,1\n4e-5,0,4000\n").unwrap();
        let out = dir.path().join("out.csv");
        let s = law_path(&case(CASE), None, DEFAULT_LENGTH, &input, &out).unwrap();
        assert_eq!(s.material, "rock");
        assert!((s.kn - 50.0 * 5e9 / 1e-3).abs() < 1.0, "{}", s.kn);
        assert!((s.ks - 50.0 * 2e9 / 1e-3).abs() < 1.0, "{}", s.ks);
        assert_eq!(s.points, 4002);
        assert!((s.peak_sigma - 2e6).abs() < 1e-6 * 2e6, "{}", s.peak_sigma);
        assert_eq!(s.peak_tau, 0.0);
        assert!((s.work - 20.0).abs() < 1e-3 * 20.0, "{}", s.work);
        assert!(
            (s.dissipated - 20.0).abs() < 1e-2 * 20.0,
            "{}",
            s.dissipated
        );
        let text = std::fs::read_to_string(&out).unwrap();
        assert_eq!(text.lines().count(), 4003);
        let png = std::fs::read(&s.figure).unwrap();
        assert!(png.starts_with(b"\x89PNG"), "not a PNG");
        assert_eq!(s.figure, dir.path().join("out.png"));
    }

    #[test]
    fn held_stress_path_and_length_dependence() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("p.csv");
        let mu = 35f64.to_radians().tan();
        let peak = ((6e6 + mu * 2e6f64).powi(2) - (6e6 - mu * 2e6f64).powi(2)).sqrt();
        // held σ = −2 MPa, then the slip of the elastic limit τ/k_s (k_s = 1e14 Pa/m at h = 1 mm), then on
        std::fs::write(
            &input,
            format!(
                "sigma,u_s,substeps\n-2e6,0,4\n-2e6,{:e},1\n-2e6,1e-4,200\n",
                peak / 1e14
            ),
        )
        .unwrap();
        let out = dir.path().join("o.csv");
        let c = case(CASE);
        let a = law_path(&c, Some("rock"), 1e-3, &input, &out).unwrap();
        let b = law_path(&c, Some("rock"), 2e-3, &input, &out).unwrap();
        assert!(
            (a.kn / b.kn - 2.0).abs() < 1e-12,
            "α stiffness scales with 1/h"
        );
        assert!(
            (a.peak_tau - peak).abs() < 1e-9 * peak,
            "{} vs {peak}",
            a.peak_tau
        );
        assert!(a.kappa > 0.0 && a.dissipated > 0.0);
    }

    #[test]
    fn errors_name_the_problem() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("p.csv");
        std::fs::write(&input, "u_n,u_s\n1e-6,0\n").unwrap();
        let out = dir.path().join("o.csv");
        let c = case(CASE);
        let e = law_path(&c, Some("granite"), 1e-3, &input, &out).unwrap_err();
        assert!(format!("{e:#}").contains("no material `granite`"), "{e:#}");
        let e = law_path(&c, Some("steel"), 1e-3, &input, &out).unwrap_err();
        assert!(
            format!("{e:#}").contains("no [materials.steel.cohesive]"),
            "{e:#}"
        );
        let e = law_path(&c, None, 0.0, &input, &out).unwrap_err();
        assert!(format!("{e:#}").contains("interface length"), "{e:#}");
        let two = CASE.replace(
            "[materials.steel]\nyoung = 2e11\npoisson = 0.3\n",
            "[materials.steel]\nyoung = 2e11\npoisson = 0.3\n[materials.steel.cohesive]\nlaw = \"elastic\"\n",
        );
        let c2 = case(&two);
        let e = law_path(&c2, None, 1e-3, &input, &out).unwrap_err();
        assert!(format!("{e:#}").contains("several materials"), "{e:#}");
        let e = law_path(&c2, Some("steel"), 1e-3, &input, &out).unwrap_err();
        assert!(
            format!("{e:#}").contains("law-path needs law = \"gbk\""),
            "{e:#}"
        );
        let e = law_path(&c, None, 1e-3, &dir.path().join("missing.csv"), &out).unwrap_err();
        assert!(format!("{e:#}").contains("missing.csv"), "{e:#}");
        std::fs::write(&input, "u_n,u_x\n1,2\n").unwrap();
        let e = law_path(&c, None, 1e-3, &input, &out).unwrap_err();
        assert!(format!("{e:#}").contains("unknown column `u_x`"), "{e:#}");
        std::fs::write(
            &input,
            "u_n,u_s,substeps\n1e-6,0,10\n2e-6,0,1000000000000\n",
        )
        .unwrap();
        let e = law_path(&c, None, 1e-3, &input, &out).unwrap_err();
        assert!(format!("{e:#}").contains(":3: the path reaches"), "{e:#}");
        let e = law_path(&c, None, 1e-3, &input, &input).unwrap_err();
        assert!(
            format!("{e:#}").contains("would overwrite the path CSV"),
            "{e:#}"
        );
    }
}
