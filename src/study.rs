//! Mesh-convergence studies (`czfem converge`): one case remeshed at several element sizes and gmsh seeds.
//!
//! [`converge`] meshes the case's `.geo` (or the `.geo` beside its `.msh`) with gmsh at every size `h` (m) and
//! every seed `1..=seeds` (a seed selects a different, equally valid triangulation of the same nominal size,
//! see [`crate::mesh::gmsh`]), runs the case on each mesh in `jobs` worker threads, and writes into `out_dir`:
//! - `runs/h<H>mm_seed<S>/`: the full outputs of every run ([`crate::run::run`]). In a study a run writes its
//!   VTU only at the first, the peak and the last step (`[output] vtu_every = 0`);
//! - `convergence.csv`: one row per run ([`CSV_HEADER`]; units in the names; a missing value is an empty
//!   cell), sorted by decreasing size, then seed, whatever the order the runs finished in;
//! - `convergence.png`: the strength (or the peak load, for a case without a `[report] test`) and the
//!   dissipated energy against h, the mean over the seeds joined by a line and the seed range as an error bar.
//!
//! A run that cannot be done (gmsh error, invalid model at that size, solver set-up error, even a panic) is a
//! row whose status is `failed: <reason>`; it never stops the study. A run that ends early is `stopped:
//! <reason>` with whatever it computed. A row counts for the strength when the run passed its peak (the load
//! fell below [`PAST_PEAK`] of the peak afterwards), and for the dissipated energy only when it completed (its
//! stop rule ended it). The figure is drawn when at least one row counts; otherwise it is not written.

use crate::case::Case;
use crate::output::atomic::write_atomic;
use crate::output::plot::{self, ErrorBarLayout, ErrorBarPoint, ErrorBarSeries, ErrorBarSpec};
use crate::run::{run, RunOptions};
use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// The header row of `convergence.csv`.
pub const CSV_HEADER: &str =
    "size_m,seed,triangles,interfaces,dofs,peak_load_N,strength_Pa,dissipated_J,\
steps,newton_iterations,wall_s,status,final_load_N,cutbacks,external_work_J,stored_J,energy_imbalance_rel,run_dir";

/// A run counts for the strength once its load has fallen below this fraction of its peak.
pub const PAST_PEAK: f64 = 0.95;

/// Errors that stop a study before it starts, or when its tables cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A parameter of the study itself is unusable.
    #[error("converge: `{parameter}`: {message}")]
    Invalid {
        parameter: &'static str,
        message: String,
    },
    /// The case cannot be remeshed.
    #[error("converge: case {case}: {message}")]
    Case { case: PathBuf, message: String },
    #[error("converge: {context}: {source}")]
    Io {
        context: String,
        source: std::io::Error,
    },
    #[error("converge: {0}")]
    Output(#[from] crate::output::atomic::OutputError),
    #[error("converge: {0}")]
    Plot(#[from] crate::output::plot::PlotError),
}

/// One run of a study (a row of `convergence.csv`). Counts and results are `None` when the run did not
/// get that far.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StudyRow {
    /// Element size h given to gmsh (m).
    pub size: f64,
    /// gmsh seed (1, 2, …).
    pub seed: u64,
    pub triangles: Option<usize>,
    pub interfaces: Option<usize>,
    pub dofs: Option<usize>,
    /// Largest load of the path (N, for the case's thickness).
    pub peak_load_n: Option<f64>,
    /// `brazilian_strength_Pa` or `ucs_Pa` of the run's summary (Pa); `None` without a `[report] test`.
    pub strength_pa: Option<f64>,
    /// Dissipated energy at the end of the run (J).
    pub dissipated_j: Option<f64>,
    pub steps: Option<usize>,
    pub newton_iterations: Option<usize>,
    /// Wall-clock time of the run, meshing included (s).
    pub wall_s: f64,
    /// `"completed"`, `"stopped: <reason>"` or `"failed: <reason>"`.
    pub status: String,
    /// Load at the last converged step (N).
    pub final_load_n: Option<f64>,
    pub cutbacks: Option<usize>,
    /// External work and stored energy at the end (J): `W − stored` is the dissipated energy by the energy
    /// balance, which does not carry the ledger's first-order step error (validation/README.md, run 3).
    pub external_work_j: Option<f64>,
    pub stored_j: Option<f64>,
    /// `(W − stored − dissipated) / W` at the end.
    pub energy_imbalance_rel: Option<f64>,
    /// The run's output folder.
    pub run_dir: PathBuf,
}

impl StudyRow {
    /// The run completed (its stop rule ended it).
    pub fn completed(&self) -> bool {
        self.status == "completed"
    }

    /// The run passed its peak: its load fell below [`PAST_PEAK`] of the peak afterwards.
    pub fn past_peak(&self) -> bool {
        match (self.peak_load_n, self.final_load_n) {
            (Some(p), Some(f)) => p > 0.0 && f < PAST_PEAK * p,
            _ => false,
        }
    }

    /// The strength, or the peak load for a case without a test kind, when the run passed its peak.
    pub fn strength_or_peak(&self) -> Option<f64> {
        if self.past_peak() {
            self.strength_pa.or(self.peak_load_n)
        } else {
            None
        }
    }

    /// The dissipated energy when the run completed.
    pub fn final_dissipation(&self) -> Option<f64> {
        if self.completed() {
            self.dissipated_j
        } else {
            None
        }
    }
}

/// Statistics over the seeds at one size.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SizeStats {
    /// Element size (m).
    pub size: f64,
    /// Runs at this size, and those that count for each quantity.
    pub runs: usize,
    pub strength_runs: usize,
    pub dissipation_runs: usize,
    /// Strength (Pa) or peak load (N): mean, min, max and the sample standard deviation over the seeds.
    pub strength: Option<Spread>,
    /// Dissipated energy (J).
    pub dissipation: Option<Spread>,
    /// Mean triangle count.
    pub triangles: Option<f64>,
}

/// Mean, extremes and sample standard deviation (0 for a single value) of a set of values.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Spread {
    pub mean: f64,
    pub min: f64,
    pub max: f64,
    pub std: f64,
}

impl Spread {
    /// `None` for an empty set.
    pub fn of(values: &[f64]) -> Option<Spread> {
        if values.is_empty() {
            return None;
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let std = if values.len() > 1 {
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
        } else {
            0.0
        };
        // The rounded mean of equal values may lie an ulp outside them.
        Some(Spread {
            mean: mean.clamp(min, max),
            min,
            max,
            std,
        })
    }

    /// Half the range relative to the mean, `(max − min) / (2 |mean|)`.
    pub fn half_range_rel(&self) -> f64 {
        0.5 * (self.max - self.min) / self.mean.abs().max(f64::MIN_POSITIVE)
    }
}

/// Groups `rows` by size (decreasing) and summarises each size over its seeds.
pub fn size_stats(rows: &[StudyRow]) -> Vec<SizeStats> {
    let mut by_size: BTreeMap<u64, Vec<&StudyRow>> = BTreeMap::new();
    for r in rows {
        by_size.entry(r.size.to_bits()).or_default().push(r);
    }
    let mut stats: Vec<SizeStats> = by_size
        .into_values()
        .filter_map(|group| {
            let size = group.first()?.size;
            let strengths: Vec<f64> = group.iter().filter_map(|r| r.strength_or_peak()).collect();
            let energies: Vec<f64> = group.iter().filter_map(|r| r.final_dissipation()).collect();
            let tris: Vec<f64> = group
                .iter()
                .filter_map(|r| r.triangles.map(|t| t as f64))
                .collect();
            Some(SizeStats {
                size,
                runs: group.len(),
                strength_runs: strengths.len(),
                dissipation_runs: energies.len(),
                strength: Spread::of(&strengths),
                dissipation: Spread::of(&energies),
                triangles: Spread::of(&tris).map(|s| s.mean),
            })
        })
        .collect();
    stats.sort_by(|a, b| b.size.total_cmp(&a.size));
    stats
}

/// Parses the `--sizes` list of the command line: comma-separated positive lengths in m, e.g.
/// `"2.5e-3,1.25e-3,0.6e-3"`.
pub fn parse_sizes(text: &str) -> Result<Vec<f64>, StudyError> {
    let sizes = text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<f64>().map_err(|_| StudyError::Invalid {
                parameter: "sizes",
                message: format!("`{s}` is not a number (give sizes in m, e.g. 2.5e-3,1.25e-3)"),
            })
        })
        .collect::<Result<Vec<f64>, _>>()?;
    check_sizes(&sizes)?;
    Ok(sizes)
}

fn check_sizes(sizes: &[f64]) -> Result<(), StudyError> {
    if sizes.is_empty() {
        return Err(StudyError::Invalid {
            parameter: "sizes",
            message: "no size given".into(),
        });
    }
    for (i, &h) in sizes.iter().enumerate() {
        if !(h.is_finite() && h > 0.0) {
            return Err(StudyError::Invalid {
                parameter: "sizes",
                message: format!("size {} is {h}: sizes are positive lengths in m", i + 1),
            });
        }
        if sizes[..i].contains(&h) {
            return Err(StudyError::Invalid {
                parameter: "sizes",
                message: format!("size {h} m is given twice"),
            });
        }
    }
    Ok(())
}

/// The run folder name of size `h` (m) and `seed`: `h2.5mm_seed1`.
pub fn run_dir_name(size: f64, seed: u64) -> String {
    let mm = format!("{:.6}", size * 1e3);
    let mm = mm.trim_end_matches('0').trim_end_matches('.');
    format!("h{mm}mm_seed{seed}")
}

/// Runs the study; see the module documentation. `jobs` worker threads (≥ 1) take the runs in order.
pub fn converge(
    case: &Case,
    sizes: &[f64],
    seeds: usize,
    jobs: usize,
    out_dir: &Path,
) -> Result<Vec<StudyRow>, StudyError> {
    converge_with_progress(case, sizes, seeds, jobs, out_dir, &|_| {})
}

/// [`converge`], calling `progress` with every row as its run finishes (from the worker thread).
pub fn converge_with_progress(
    case: &Case,
    sizes: &[f64],
    seeds: usize,
    jobs: usize,
    out_dir: &Path,
    progress: &(dyn Fn(&StudyRow) + Sync),
) -> Result<Vec<StudyRow>, StudyError> {
    check_sizes(sizes)?;
    if seeds == 0 {
        return Err(StudyError::Invalid {
            parameter: "seeds",
            message: "need at least one seed".into(),
        });
    }
    if jobs == 0 {
        return Err(StudyError::Invalid {
            parameter: "jobs",
            message: "need at least one worker".into(),
        });
    }
    let mesh = case.mesh_path();
    let geo = if mesh.extension().is_some_and(|e| e == "geo") {
        mesh.clone()
    } else {
        mesh.with_extension("geo")
    };
    if !geo.is_file() {
        return Err(StudyError::Case {
            case: case.path.clone(),
            message: format!(
                "a study remeshes the geometry, but {} does not exist (the case's mesh is {})",
                geo.display(),
                mesh.display()
            ),
        });
    }
    let runs_dir = out_dir.join("runs");
    std::fs::create_dir_all(&runs_dir).map_err(|source| StudyError::Io {
        context: format!("creating {}", runs_dir.display()),
        source,
    })?;
    let mut study_case = case.clone();
    study_case.output.vtu_every = 0;
    study_case.output.dir = None;
    let mut sorted = sizes.to_vec();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let work: Vec<(f64, u64)> = sorted
        .iter()
        .flat_map(|&h| (1..=seeds as u64).map(move |s| (h, s)))
        .collect();

    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<StudyRow>>> = Mutex::new(vec![None; work.len()]);
    std::thread::scope(|scope| {
        for _ in 0..jobs.min(work.len()) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(size, seed)) = work.get(i) else {
                    break;
                };
                let row = run_one(
                    &study_case,
                    size,
                    seed,
                    &runs_dir.join(run_dir_name(size, seed)),
                );
                progress(&row);
                // A poisoned lock only means another worker panicked while holding it; the data is a
                // plain vector of finished rows and stays valid.
                let mut guard = results.lock().unwrap_or_else(|e| e.into_inner());
                if let Some(slot) = guard.get_mut(i) {
                    *slot = Some(row);
                }
            });
        }
    });
    let results = results.into_inner().unwrap_or_else(|e| e.into_inner());
    let rows: Vec<StudyRow> = results
        .into_iter()
        .zip(&work)
        .map(|(row, &(size, seed))| {
            row.unwrap_or_else(|| StudyRow {
                status: "failed: the worker thread ended before recording this run".into(),
                ..empty_row(size, seed, runs_dir.join(run_dir_name(size, seed)), 0.0)
            })
        })
        .collect();
    write_csv(&out_dir.join("convergence.csv"), &rows)?;
    let figure = out_dir.join("convergence.png");
    if !write_figure(&figure, case, &rows)? {
        // No run counts: do not leave the figure of an earlier study in place.
        match std::fs::remove_file(&figure) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(StudyError::Io {
                    context: format!("removing the stale {}", figure.display()),
                    source: e,
                })
            }
            _ => {}
        }
    }
    Ok(rows)
}

fn empty_row(size: f64, seed: u64, run_dir: PathBuf, wall_s: f64) -> StudyRow {
    StudyRow {
        size,
        seed,
        triangles: None,
        interfaces: None,
        dofs: None,
        peak_load_n: None,
        strength_pa: None,
        dissipated_j: None,
        steps: None,
        newton_iterations: None,
        wall_s,
        status: String::new(),
        final_load_n: None,
        cutbacks: None,
        external_work_j: None,
        stored_j: None,
        energy_imbalance_rel: None,
        run_dir,
    }
}

/// One run of the study; never fails (a failure is the row's status).
fn run_one(case: &Case, size: f64, seed: u64, dir: &Path) -> StudyRow {
    let started = Instant::now();
    let options = RunOptions {
        out_dir: Some(dir.to_path_buf()),
        size: Some(size),
        seed: Some(seed),
        quiet: true,
    };
    let result = catch_unwind(AssertUnwindSafe(|| run(case, &options)));
    let wall_s = started.elapsed().as_secs_f64();
    let mut row = empty_row(size, seed, dir.to_path_buf(), wall_s);
    match result {
        Ok(Ok(r)) => {
            let s = &r.summary;
            row.triangles = Some(s.triangles);
            row.interfaces = Some(s.interfaces);
            row.dofs = Some(s.dofs);
            row.peak_load_n = Some(s.peak_load_N);
            row.strength_pa = s.brazilian_strength_Pa.or(s.ucs_Pa);
            row.dissipated_j = Some(s.dissipated_J);
            row.steps = Some(s.steps);
            row.newton_iterations = Some(s.newton_iterations);
            row.cutbacks = Some(s.cutbacks);
            row.external_work_j = Some(s.external_work_J);
            row.stored_j = Some(s.stored_J);
            row.energy_imbalance_rel = Some(s.energy_imbalance_rel);
            row.final_load_n = r.outcome.records.last().map(|rec| rec.load_n);
            row.status = one_line(&s.status);
        }
        Ok(Err(e)) => {
            row.status = one_line(&format!("failed: {e}"));
            // The run may have written its model counts before it failed.
            if let Some(counts) = written_counts(&dir.join("summary.json")) {
                (row.triangles, row.interfaces, row.dofs) = counts;
            }
        }
        Err(panic) => {
            let message = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown payload".into());
            row.status = one_line(&format!("failed: panic: {message}"));
        }
    }
    row
}

type Counts = (Option<usize>, Option<usize>, Option<usize>);

/// Triangle, interface and DOF counts of a `summary.json`, if it exists and has them.
fn written_counts(path: &Path) -> Option<Counts> {
    let text = std::fs::read_to_string(path).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let get = |k: &str| v.get(k).and_then(|x| x.as_u64()).map(|x| x as usize);
    let counts = (get("triangles"), get("interfaces"), get("dofs"));
    counts.0.map(|_| counts)
}

fn one_line(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// A CSV field: quoted (RFC 4180) when it holds a comma, a quote or a line break.
fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

fn opt_e(v: Option<f64>) -> String {
    v.map(|v| format!("{v:.12e}")).unwrap_or_default()
}

/// The CSV line of `row` (without the line break).
pub fn csv_line(row: &StudyRow) -> String {
    [
        format!("{:.6e}", row.size),
        row.seed.to_string(),
        opt(row.triangles),
        opt(row.interfaces),
        opt(row.dofs),
        opt_e(row.peak_load_n),
        opt_e(row.strength_pa),
        opt_e(row.dissipated_j),
        opt(row.steps),
        opt(row.newton_iterations),
        format!("{:.3}", row.wall_s),
        csv_field(&row.status),
        opt_e(row.final_load_n),
        opt(row.cutbacks),
        opt_e(row.external_work_j),
        opt_e(row.stored_j),
        opt_e(row.energy_imbalance_rel),
        csv_field(&row.run_dir.display().to_string()),
    ]
    .join(",")
}

/// Writes `convergence.csv` (temporary file, then rename).
pub fn write_csv(path: &Path, rows: &[StudyRow]) -> Result<(), StudyError> {
    write_atomic(path, |w| {
        writeln!(w, "{CSV_HEADER}")?;
        for r in rows {
            writeln!(w, "{}", csv_line(r))?;
        }
        Ok(())
    })?;
    Ok(())
}

/// Draws `convergence.png` from the rows that count (see the module documentation); returns whether it
/// was written.
pub fn write_figure(path: &Path, case: &Case, rows: &[StudyRow]) -> Result<bool, StudyError> {
    let stats = size_stats(rows);
    let has_strength = rows.iter().any(|r| r.strength_pa.is_some());
    let (label, unit, scale) = if has_strength {
        ("strength", "MPa", 1e-6)
    } else {
        ("peak load", "N", 1.0)
    };
    let points = |f: &dyn Fn(&SizeStats) -> Option<Spread>, scale: f64| -> Vec<ErrorBarPoint> {
        stats
            .iter()
            .filter_map(|s| {
                f(s).map(|v| ErrorBarPoint {
                    x: s.size * 1e3,
                    mean: v.mean * scale,
                    min: v.min * scale,
                    max: v.max * scale,
                })
            })
            .collect()
    };
    let mut quantities = Vec::new();
    let strength = points(&|s| s.strength, scale);
    if !strength.is_empty() {
        quantities.push(ErrorBarSeries {
            label: format!("{label} (mean, seed range)"),
            y_label: format!("{label} ({unit})"),
            points: strength,
            color: None,
        });
    }
    let energy = points(&|s| s.dissipation, 1e3);
    if !energy.is_empty() {
        quantities.push(ErrorBarSeries {
            label: "dissipated energy (mean, seed range)".into(),
            y_label: "dissipated energy (mJ)".into(),
            points: energy,
            color: None,
        });
    }
    if quantities.is_empty() {
        return Ok(false);
    }
    let (lo, hi) = stats.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), s| {
        (lo.min(s.size), hi.max(s.size))
    });
    let seeds = stats.iter().map(|s| s.runs).max().unwrap_or(0);
    let spec = ErrorBarSpec {
        title: format!(
            "{}: mesh convergence ({} sizes × {seeds} seeds)",
            case.name(),
            stats.len()
        ),
        x_label: "element size h (mm)".into(),
        quantities,
        layout: ErrorBarLayout::TwoPanels,
        log_x: hi >= 3.0 * lo,
        size: plot::DEFAULT_SIZE,
    };
    plot::error_bar_plot(path, &spec)?;
    Ok(true)
}

/// A Markdown table of [`size_stats`]: per size the runs, mean triangles, strength (or peak load) and
/// dissipated energy with their seed scatter, and the change of the mean from the next coarser size.
pub fn summary_table(rows: &[StudyRow]) -> String {
    let stats = size_stats(rows);
    let has_strength = rows.iter().any(|r| r.strength_pa.is_some());
    let (name, scale, unit) = if has_strength {
        ("strength", 1e-6, "MPa")
    } else {
        ("peak load", 1.0, "N")
    };
    let mut out = format!(
        "| h (mm) | runs (peak / completed) | triangles | {name} ({unit}) | seed scatter ± | change | \
         dissipated (mJ) | seed scatter ± | change |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n"
    );
    let cell = |s: Option<Spread>, prev: Option<Spread>, scale: f64| -> [String; 3] {
        match s {
            Some(s) => [
                format!("{:.4}", s.mean * scale),
                format!("{:.2} %", 100.0 * s.half_range_rel()),
                prev.map_or_else(String::new, |p| {
                    format!("{:+.2} %", 100.0 * (s.mean / p.mean - 1.0))
                }),
            ],
            None => [String::from("–"), String::new(), String::new()],
        }
    };
    let mut prev: Option<&SizeStats> = None;
    for s in &stats {
        let a = cell(s.strength, prev.and_then(|p| p.strength), scale);
        let b = cell(s.dissipation, prev.and_then(|p| p.dissipation), 1e3);
        out.push_str(&format!(
            "| {} | {} ({} / {}) | {} | {} | {} | {} | {} | {} | {} |\n",
            format!("{:.4}", s.size * 1e3)
                .trim_end_matches('0')
                .trim_end_matches('.'),
            s.runs,
            s.strength_runs,
            s.dissipation_runs,
            s.triangles.map_or_else(String::new, |t| format!("{t:.0}")),
            a[0],
            a[1],
            a[2],
            b[0],
            b[1],
            b[2]
        ));
        prev = Some(s);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(size: f64, seed: u64, peak: Option<f64>, fin: Option<f64>, status: &str) -> StudyRow {
        StudyRow {
            peak_load_n: peak,
            final_load_n: fin,
            strength_pa: peak.map(|p| p * 10.0),
            dissipated_j: peak.map(|p| p / 100.0),
            status: status.into(),
            ..empty_row(size, seed, PathBuf::from("x"), 1.0)
        }
    }

    #[test]
    fn sizes_are_parsed_and_checked() {
        assert_eq!(
            parse_sizes("2.5e-3, 1.25e-3,0.6e-3").unwrap(),
            vec![2.5e-3, 1.25e-3, 0.6e-3]
        );
        for bad in ["", ",", "1e-3,abc", "-1e-3", "0", "1e-3,1e-3", "inf", "NaN"] {
            let e = parse_sizes(bad).unwrap_err();
            assert!(e.to_string().contains("sizes"), "{bad}: {e}");
        }
    }

    #[test]
    fn run_folder_names() {
        assert_eq!(run_dir_name(2.5e-3, 1), "h2.5mm_seed1");
        assert_eq!(run_dir_name(1e-3, 12), "h1mm_seed12");
        assert_eq!(run_dir_name(0.6e-3, 3), "h0.6mm_seed3");
        assert_eq!(run_dir_name(1.25e-3, 2), "h1.25mm_seed2");
    }

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(csv_field("completed"), "completed");
        assert_eq!(csv_field("stopped: a, b"), "\"stopped: a, b\"");
        assert_eq!(csv_field("say \"x\""), "\"say \"\"x\"\"\"");
        let r = row(1e-3, 2, None, None, "failed: no mesh, sorry");
        let line = csv_line(&r);
        assert!(line.starts_with("1.000000e-3,2,,,,,,,,,1.000,\"failed: no mesh, sorry\",,,,,,x"));
        assert_eq!(
            line.matches(',').count(),
            CSV_HEADER.matches(',').count() + 1
        );
    }

    #[test]
    fn what_counts_for_each_quantity() {
        let done = row(1e-3, 1, Some(100.0), Some(10.0), "completed");
        assert!(done.past_peak() && done.completed());
        assert_eq!(done.strength_or_peak(), Some(1000.0));
        assert_eq!(done.final_dissipation(), Some(1.0));
        // Stopped after the peak: strength yes, dissipation no.
        let stopped = row(1e-3, 2, Some(100.0), Some(50.0), "stopped: cut-backs");
        assert_eq!(stopped.strength_or_peak(), Some(1000.0));
        assert_eq!(stopped.final_dissipation(), None);
        // Stopped before the peak was passed: nothing.
        let early = row(1e-3, 3, Some(100.0), Some(99.0), "stopped: cut-backs");
        assert_eq!(early.strength_or_peak(), None);
        let failed = row(1e-3, 4, None, None, "failed: gmsh");
        assert_eq!(failed.strength_or_peak(), None);
        assert_eq!(failed.final_dissipation(), None);
    }

    #[test]
    fn statistics_per_size() {
        let rows = vec![
            row(1e-3, 1, Some(100.0), Some(1.0), "completed"),
            row(1e-3, 2, Some(104.0), Some(1.0), "completed"),
            row(1e-3, 3, None, None, "failed: x"),
            row(2e-3, 1, Some(110.0), Some(1.0), "stopped: y"),
        ];
        let s = size_stats(&rows);
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].size, 2e-3, "coarsest first");
        assert_eq!(
            (s[0].runs, s[0].strength_runs, s[0].dissipation_runs),
            (1, 1, 0)
        );
        assert!(s[0].dissipation.is_none());
        let st = s[1].strength.unwrap();
        assert_eq!((s[1].runs, s[1].strength_runs), (3, 2));
        assert!((st.mean - 1020.0).abs() < 1e-9 && st.min == 1000.0 && st.max == 1040.0);
        assert!((st.std - 40.0 / 2f64.sqrt()).abs() < 1e-9);
        assert!((st.half_range_rel() - 20.0 / 1020.0).abs() < 1e-12);
        let table = summary_table(&rows);
        assert!(table.contains("| 2 | 1 (1 / 0) |"), "{table}");
        assert!(table.contains("| 1 | 3 (2 / 2) |"), "{table}");
        assert!(
            table.contains("-7.27 %"),
            "change from 1.1e3 to 1.02e3: {table}"
        );
    }

    #[test]
    fn spread_of_equal_values_is_ordered() {
        let v = [0.1 + 0.2; 3];
        let s = Spread::of(&v).unwrap();
        assert!(s.min <= s.mean && s.mean <= s.max);
        assert_eq!(s.std, 0.0);
        assert!(Spread::of(&[]).is_none());
    }
}
