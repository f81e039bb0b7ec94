//! `czfem converge`: the mesh study, the short form of a study file with the axes `mesh.size` (decreasing)
//! × `mesh.seed` (`1..=seeds`, a seed selects a different, equally valid triangulation of the same nominal
//! size, see [`crate::mesh::gmsh`]), for a case with `[blocks]` optionally × `blocks.seed` (`1..=block_seeds`:
//! a different block structure of the same block size, while h refines inside fixed blocks), and `[set]
//! output.vtu_every = 0` (a run writes its VTU only at the first, the peak and the last step), run by the
//! local executor.
//!
//! It writes the study folder of [`super::manifest`] (with a generated `study.toml`, so `czfem study status`
//! and `collect` work on it) and:
//! - `convergence.csv`: one row per run ([`CSV_HEADER`](super::CSV_HEADER)), sorted by decreasing size,
//!   then seed, whatever the order the runs finished in;
//! - `convergence.png`: the strength (or the peak load, for a case without a `[report] test`) and the
//!   dissipated energy against h, the mean over the seeds joined by a line and the seed range as an error
//!   bar; not written (an earlier one removed) when no row counts.
//!
//! A run that cannot be done (gmsh error, invalid model at that size, solver set-up error, even a panic) is a
//! row whose status is `failed: <reason>`; it never stops the study. A run that ends early is `stopped:
//! <reason>` with whatever it computed. A row counts for the strength when the run passed its peak (the load
//! fell below [`PAST_PEAK`](super::PAST_PEAK) of the peak afterwards), and for the dissipated energy only
//! when it completed. Rerun into the same folder, it runs only what is not done (a finished study does
//! nothing but rewrite the tables); a folder holding another study is refused.

use super::collect::gather;
use super::expand::plan;
use super::figure::{write_or_remove, XAxis};
use super::local::{self, Runner};
use super::manifest::{prepare, Manifest};
use super::record::StudyRow;
use super::spec::{Axis, Combine, Setting, StudySpec};
use super::table::write_csv;
use super::{StudyError, MAX_RUNS};
use crate::case::Case;
use std::path::Path;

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

/// Runs the mesh study; see the module documentation. `jobs` worker threads (≥ 1) take the runs in order.
pub fn converge(
    case: &Case,
    sizes: &[f64],
    seeds: usize,
    jobs: usize,
    out_dir: &Path,
) -> Result<Vec<StudyRow>, StudyError> {
    converge_with_progress(case, sizes, seeds, jobs, out_dir, &|_| {})
}

/// The block-seed axis of a study: `1..=n` for a case with `[blocks]`; refused for `n = 0` or a case
/// without blocks.
fn block_axis(case: &Case, block_seeds: Option<usize>) -> Result<Option<usize>, StudyError> {
    match block_seeds {
        None => Ok(None),
        Some(0) => Err(StudyError::Invalid {
            parameter: "block-seeds",
            message: "need at least one block seed".into(),
        }),
        Some(_) if case.blocks.is_none() => Err(StudyError::Invalid {
            parameter: "block-seeds",
            message: format!(
                "the case {} has no [blocks] table: there is no block structure to reseed",
                case.path.display()
            ),
        }),
        Some(n) => Ok(Some(n)),
    }
}

/// The study `converge` runs (checked: sizes, seeds, block seeds, jobs, run count, a `.geo` to remesh).
pub fn mesh_study(
    case: &Case,
    sizes: &[f64],
    seeds: usize,
    block_seeds: Option<usize>,
    jobs: usize,
    out_dir: &Path,
) -> Result<StudySpec, StudyError> {
    check_sizes(sizes)?;
    if seeds == 0 {
        return Err(StudyError::Invalid {
            parameter: "seeds",
            message: "need at least one seed".into(),
        });
    }
    let block_seeds = block_axis(case, block_seeds)?;
    if jobs == 0 {
        return Err(StudyError::Invalid {
            parameter: "jobs",
            message: "need at least one worker".into(),
        });
    }
    match sizes
        .len()
        .checked_mul(seeds)
        .and_then(|n| n.checked_mul(block_seeds.unwrap_or(1)))
    {
        Some(n) if n <= MAX_RUNS => {}
        _ => {
            return Err(StudyError::Invalid {
                parameter: "seeds",
                message: format!(
                "{} sizes × {seeds} seeds{} is more than the limit of {MAX_RUNS} runs per study",
                sizes.len(),
                block_seeds.map_or(String::new(), |b| format!(" × {b} block seeds"))
            ),
            })
        }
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
    let mut sorted = sizes.to_vec();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let key = |s: &str| s.split('.').map(String::from).collect::<Vec<_>>();
    let mut axes = vec![
        Axis {
            key: key("mesh.size"),
            values: sorted.into_iter().map(toml::Value::Float).collect(),
        },
        Axis {
            key: key("mesh.seed"),
            values: (1..=seeds as i64).map(toml::Value::Integer).collect(),
        },
    ];
    if let Some(n) = block_seeds {
        axes.push(Axis {
            key: key("blocks.seed"),
            values: (1..=n as i64).map(toml::Value::Integer).collect(),
        });
    }
    Ok(StudySpec {
        file: out_dir.join("study.toml"),
        name: case.name(),
        case: case.path.clone(),
        combine: Combine::Product,
        axes,
        set: vec![Setting {
            key: key("output.vtu_every"),
            value: toml::Value::Integer(0),
        }],
    })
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
    converge_with(
        case,
        sizes,
        seeds,
        None,
        jobs,
        out_dir,
        &Runner::InProcess,
        progress,
    )
}

/// [`converge_with_progress`] with `block_seeds` block structures per size and gmsh seed (a case with
/// `[blocks]`; `None`: the case's own) and each run executed by `runner` (`czfem converge` runs child
/// processes).
#[allow(clippy::too_many_arguments)]
pub fn converge_with(
    case: &Case,
    sizes: &[f64],
    seeds: usize,
    block_seeds: Option<usize>,
    jobs: usize,
    out_dir: &Path,
    runner: &Runner,
    progress: &(dyn Fn(&StudyRow) + Sync),
) -> Result<Vec<StudyRow>, StudyError> {
    let spec = mesh_study(case, sizes, seeds, block_seeds, jobs, out_dir)?;
    let plan = plan(&spec)?;
    let axes: Vec<String> = spec.axes.iter().map(|a| a.key.join(".")).collect();
    let manifest = Manifest::of(&spec.name, "product", axes, &plan);
    prepare(out_dir, &manifest, &plan, &spec.to_toml())?;
    let todo: Vec<usize> = gather(out_dir, &manifest)
        .iter()
        .filter(|e| e.state.needs_run())
        .map(|e| e.run.index)
        .collect();
    local::execute(out_dir, &manifest, &todo, jobs, runner, &|_, row| {
        progress(row)
    })?;
    let rows: Vec<StudyRow> = gather(out_dir, &manifest)
        .into_iter()
        .map(|e| e.row)
        .collect();
    write_csv(&out_dir.join("convergence.csv"), &rows)?;
    let points: Vec<(f64, &StudyRow)> =
        rows.iter().filter_map(|r| r.size.map(|h| (h, r))).collect();
    let name = case.name();
    let title = |n: usize, per: usize| {
        match block_seeds {
        Some(b) => format!(
            "{name}: mesh convergence at fixed blocks ({n} sizes × {per} runs: {} seeds × {b} block seeds)",
            per / b.max(1)
        ),
        None => format!("{name}: mesh convergence ({n} sizes × {per} seeds)"),
    }
    };
    write_or_remove(
        &out_dir.join("convergence.png"),
        &title,
        &XAxis::mesh_size(),
        &points,
    )?;
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
