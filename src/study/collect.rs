//! `czfem study collect DIR`: every run's record into `study.csv` (one row per manifest row, in manifest
//! order, so no run is left out or counted twice) and `study.png`. A run without a record is a row with
//! empty results and the status `missing: …`, `running: …` or `queued: …`.
//!
//! The figure is drawn against the first axis whose values are all numbers and whose key does not end in
//! `seed` (else the first numeric axis); the other axes make the spread at each value.

use super::expand::value_as_f64;
use super::figure::{write_or_remove, XAxis};
use super::manifest::{Manifest, ManifestRun};
use super::record::StudyRow;
use super::state::{study_states, RunState};
use super::table::write_study_csv;
use super::StudyError;
use std::path::{Path, PathBuf};

/// One run as collect sees it.
#[derive(Clone, Debug)]
pub struct Entry {
    pub run: ManifestRun,
    pub state: RunState,
    /// The record, or an empty row whose status says why there is none.
    pub row: StudyRow,
}

/// What [`collect`] wrote.
#[derive(Clone, Debug)]
pub struct Collected {
    pub entries: Vec<Entry>,
    pub csv: PathBuf,
    /// `None` when no row counts (or no axis is numeric).
    pub figure: Option<PathBuf>,
}

/// The value of the run's parameter `key` as a number.
fn param(run: &ManifestRun, key: &str) -> Option<f64> {
    run.params
        .iter()
        .find(|p| p.key == key)
        .and_then(|p| value_as_f64(&p.value))
}

/// Every run of the study with its state and row.
pub fn gather(dir: &Path, manifest: &Manifest) -> Vec<Entry> {
    let states = study_states(dir, manifest);
    manifest
        .runs
        .iter()
        .zip(states)
        .map(|(run, state)| {
            let row = match &state {
                RunState::Done(r) | RunState::Failed(r) => r.clone(),
                other => StudyRow {
                    block_seed: param(run, "blocks.seed").map(|s| s as u64),
                    ..StudyRow::empty(
                        param(run, "mesh.size"),
                        param(run, "mesh.seed").map(|s| s as u64),
                        run.dir.clone(),
                        format!("{}: {}", other.word(), other.detail()),
                    )
                },
            };
            Entry {
                run: run.clone(),
                state,
                row,
            }
        })
        .collect()
}

/// The axis the figure is drawn against (see the module documentation).
pub fn figure_axis(manifest: &Manifest) -> Option<&str> {
    let numeric = |key: &str| manifest.runs.iter().all(|r| param(r, key).is_some());
    let numeric_axes: Vec<&str> = manifest
        .axes
        .iter()
        .map(String::as_str)
        .filter(|k| numeric(k))
        .collect();
    numeric_axes
        .iter()
        .find(|k| !k.ends_with("seed"))
        .or(numeric_axes.first())
        .copied()
}

/// Writes `study.csv` and `study.png` of the study in `dir`.
pub fn collect(dir: &Path, manifest: &Manifest) -> Result<Collected, StudyError> {
    let entries = gather(dir, manifest);
    let csv = dir.join("study.csv");
    let rows: Vec<(&ManifestRun, &StudyRow)> = entries.iter().map(|e| (&e.run, &e.row)).collect();
    write_study_csv(&csv, &manifest.axes, &rows)?;
    let path = dir.join("study.png");
    let figure = match figure_axis(manifest) {
        Some(key) => {
            let points: Vec<(f64, &StudyRow)> = entries
                .iter()
                .filter_map(|e| param(&e.run, key).map(|x| (x, &e.row)))
                .collect();
            let x = if key == "mesh.size" {
                XAxis::mesh_size()
            } else {
                XAxis {
                    label: key.to_string(),
                    scale: 1.0,
                }
            };
            let title = |values: usize, per: usize| {
                format!(
                    "{}: {values} values of {key}, up to {per} runs each",
                    manifest.name
                )
            };
            write_or_remove(&path, &title, &x, &points)?.then_some(path)
        }
        None => {
            write_or_remove(&path, &|_, _| String::new(), &XAxis::mesh_size(), &[])?.then_some(path)
        }
    };
    Ok(Collected {
        entries,
        csv,
        figure,
    })
}
