//! The study figure: the strength (or the peak load, for a case without a `[report] test`) and the
//! dissipated energy against one axis, the mean over the other axes (the seeds) joined by a line and their
//! range as an error bar (`output::plot::error_bar_plot`). Only the rows that count are drawn
//! ([`StudyRow::strength_or_peak`], [`StudyRow::final_dissipation`]).

use super::record::StudyRow;
use super::stats::{group_stats, SizeStats, Spread};
use super::StudyError;
use crate::output::plot::{self, ErrorBarLayout, ErrorBarPoint, ErrorBarSeries, ErrorBarSpec};
use std::path::Path;

/// The x axis of a figure: its label and the factor from the axis value to the plotted x.
pub struct XAxis {
    pub label: String,
    pub scale: f64,
}

impl XAxis {
    /// The mesh size in mm.
    pub fn mesh_size() -> XAxis {
        XAxis {
            label: "element size h (mm)".into(),
            scale: 1e3,
        }
    }
}

/// Draws the figure of `points` (x value, row) to `path`; returns whether it was written (not when no row
/// counts). `title` is given the counts: `(values, runs per value)`.
pub fn write_figure(
    path: &Path,
    title: &dyn Fn(usize, usize) -> String,
    x: &XAxis,
    points: &[(f64, &StudyRow)],
) -> Result<bool, StudyError> {
    let stats = group_stats(points);
    let has_strength = points.iter().any(|(_, r)| r.strength_pa.is_some());
    let (label, unit, scale) = if has_strength {
        ("strength", "MPa", 1e-6)
    } else {
        ("peak load", "N", 1.0)
    };
    let series = |f: &dyn Fn(&SizeStats) -> Option<Spread>, scale: f64| -> Vec<ErrorBarPoint> {
        stats
            .iter()
            .filter_map(|s| {
                f(s).map(|v| ErrorBarPoint {
                    x: s.size * x.scale,
                    mean: v.mean * scale,
                    min: v.min * scale,
                    max: v.max * scale,
                })
            })
            .collect()
    };
    let mut quantities = Vec::new();
    let strength = series(&|s| s.strength, scale);
    if !strength.is_empty() {
        quantities.push(ErrorBarSeries {
            label: format!("{label} (mean, seed range)"),
            y_label: format!("{label} ({unit})"),
            points: strength,
            color: None,
        });
    }
    let energy = series(&|s| s.dissipation, 1e3);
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
    let (lo, hi) = stats
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
            (lo.min(s.size), hi.max(s.size))
        });
    let per_value = stats.iter().map(|s| s.runs).max().unwrap_or(0);
    let spec = ErrorBarSpec {
        title: title(stats.len(), per_value),
        x_label: x.label.clone(),
        quantities,
        layout: ErrorBarLayout::TwoPanels,
        log_x: lo > 0.0 && hi >= 3.0 * lo,
        size: plot::DEFAULT_SIZE,
    };
    plot::error_bar_plot(path, &spec)?;
    Ok(true)
}

/// [`write_figure`], removing an earlier figure at `path` when no row counts (a stale figure must not
/// stand for this study).
pub fn write_or_remove(
    path: &Path,
    title: &dyn Fn(usize, usize) -> String,
    x: &XAxis,
    points: &[(f64, &StudyRow)],
) -> Result<bool, StudyError> {
    if write_figure(path, title, x, points)? {
        return Ok(true);
    }
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(StudyError::Io {
            context: format!("removing the stale {}", path.display()),
            source: e,
        }),
        _ => Ok(false),
    }
}
