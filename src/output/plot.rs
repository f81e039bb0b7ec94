//! Figures as PNG files (plotters, bitmap backend): line plots, error-bar plots for convergence studies and
//! crack patterns.
//!
//! Every function validates its input first (empty or non-finite data, bad ranges, non-positive values on a
//! logarithmic axis give a [`PlotError`], never a panic), widens zero-width ranges, and writes atomically
//! through [`crate::fsio::write_atomic_via`]: it draws into a hidden temporary file in the target directory
//! and renames it over `path` only when the image is complete. Target files must end in `.png`.
//!
//! Defaults: white background, DejaVu Sans (fontconfig "sans-serif"), 1200 × 800 px, fonts scaled with the
//! image, light grid, framed plotting area, colours from [`PALETTE`].

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use plotters::chart::MeshStyle;
use plotters::coord::combinators::{BindKeyPoints, LogCoord, WithKeyPoints};
use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
pub use plotters::style::RGBColor;
use thiserror::Error;

/// Default image size (px).
pub const DEFAULT_SIZE: (u32, u32) = (1200, 800);
/// Smallest accepted image side (px): below it the axes and labels do not fit.
pub const MIN_SIDE: u32 = 320;
/// Largest accepted image side (px).
pub const MAX_SIDE: u32 = 10_000;

/// Default series colours, in order (the "tab10" palette).
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Colour of tension cracks in [`crack_pattern`].
pub const TENSION_COLOR: RGBColor = RGBColor(214, 39, 40);
/// Colour of shear cracks in [`crack_pattern`].
pub const SHEAR_COLOR: RGBColor = RGBColor(31, 119, 180);
/// Colour of softening (not yet fully cracked) interfaces in [`crack_pattern`].
pub const SOFTENING_COLOR: RGBColor = RGBColor(185, 185, 185);

/// Why a figure could not be made. Every variant names the target file.
#[derive(Debug, Error)]
pub enum PlotError {
    /// Nothing to draw.
    #[error("plot {path:?}: {what} is empty")]
    Empty { path: PathBuf, what: String },
    /// A data value is NaN or infinite.
    #[error("plot {path:?}: {what}, point {index}, is not finite: {value:?}")]
    NonFinite {
        path: PathBuf,
        what: String,
        index: usize,
        value: Vec<f64>,
    },
    /// A value on a logarithmic axis is not positive.
    #[error("plot {path:?}: {what}, point {index}: {axis} = {value} cannot be shown on a logarithmic axis")]
    NonPositiveOnLogAxis {
        path: PathBuf,
        what: String,
        index: usize,
        axis: &'static str,
        value: f64,
    },
    /// An explicit axis range is unusable.
    #[error("plot {path:?}: {axis} range [{lo}, {hi}] is invalid: {reason}")]
    InvalidRange {
        path: PathBuf,
        axis: &'static str,
        lo: f64,
        hi: f64,
        reason: &'static str,
    },
    /// An error bar whose values are not ordered `min ≤ mean ≤ max`.
    #[error("plot {path:?}: {what}, point {index}: expected min ≤ mean ≤ max, got {min} / {mean} / {max}")]
    UnorderedErrorBar {
        path: PathBuf,
        what: String,
        index: usize,
        min: f64,
        mean: f64,
        max: f64,
    },
    /// More quantities than the layout can show.
    #[error("plot {path:?}: an error-bar plot shows one or two quantities, got {count}")]
    QuantityCount { path: PathBuf, count: usize },
    /// Image size outside `MIN_SIDE..=MAX_SIDE`.
    #[error("plot {path:?}: image size {width}×{height} px is outside {MIN_SIDE}..={MAX_SIDE} px per side")]
    InvalidSize {
        path: PathBuf,
        width: u32,
        height: u32,
    },
    /// The target is not a `.png` file name.
    #[error("plot {path:?}: the file name must end in .png")]
    NotPng { path: PathBuf },
    /// Creating, writing or renaming the file failed, or the target is not a regular file.
    #[error("plot: {0}")]
    Io(crate::fsio::FileError),
    /// plotters reported an error (e.g. no usable font) or failed internally.
    #[error("plot {path:?}: drawing failed: {message}")]
    Draw { path: PathBuf, message: String },
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    /// Points joined in order by a line.
    #[default]
    Line,
    /// A marker at each point.
    Markers,
    /// Both.
    LineMarkers,
}

/// One curve of a [`line_plot`]. Points are drawn in the given order, so a curve may turn back on itself
/// (snap-back).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text; an empty label keeps the series out of the legend.
    pub label: String,
    /// `(x, y)` in the units of the axis labels.
    pub points: Vec<(f64, f64)>,
    pub style: Style,
    /// `None`: the next colour of [`PALETTE`].
    pub color: Option<RGBColor>,
}

impl Series {
    /// A series with the palette colour.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Self {
        Self {
            label: label.into(),
            points,
            style,
            color: None,
        }
    }

    /// The same series in colour `color`.
    pub fn with_color(mut self, color: RGBColor) -> Self {
        self.color = Some(color);
        self
    }
}

/// Where the legend goes inside the plotting area.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPosition {
    /// The corner or edge middle the data leave emptiest (upper right on ties).
    #[default]
    Auto,
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
    /// No legend.
    Hidden,
}

/// A line plot: see [`line_plot`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlotSpec {
    pub title: String,
    /// Axis label with unit, e.g. `"displacement (mm)"`.
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Fixed x range `(lo, hi)`; `None`: the data range plus 3 %. Data outside is clipped.
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    pub log_x: bool,
    pub log_y: bool,
    pub legend: LegendPosition,
    /// Image size (px).
    pub size: (u32, u32),
}

impl PlotSpec {
    /// A linear plot without series, automatic ranges and legend position, [`DEFAULT_SIZE`].
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            x_range: None,
            y_range: None,
            log_x: false,
            log_y: false,
            legend: LegendPosition::default(),
            size: DEFAULT_SIZE,
        }
    }
}

/// One x position of an [`ErrorBarSeries`]: the mean and the extremes of the runs there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorBarPoint {
    pub x: f64,
    pub mean: f64,
    pub min: f64,
    pub max: f64,
}

/// One quantity of an [`error_bar_plot`], e.g. the peak load against the mesh size.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorBarSeries {
    /// Legend text.
    pub label: String,
    /// Label of this quantity's y axis, with unit.
    pub y_label: String,
    pub points: Vec<ErrorBarPoint>,
    /// `None`: [`PALETTE`] colour by position.
    pub color: Option<RGBColor>,
}

/// How two quantities share an [`error_bar_plot`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ErrorBarLayout {
    /// One panel, the first quantity on the left axis, the second on the right axis.
    #[default]
    TwoAxes,
    /// Two panels stacked, sharing the x range.
    TwoPanels,
}

/// A convergence-study figure: see [`error_bar_plot`].
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorBarSpec {
    pub title: String,
    /// x axis label with unit, e.g. `"element size h (mm)"`.
    pub x_label: String,
    /// One or two quantities.
    pub quantities: Vec<ErrorBarSeries>,
    pub layout: ErrorBarLayout,
    pub log_x: bool,
    /// Image size (px).
    pub size: (u32, u32),
}

/// Classification of a drawn interface in [`crack_pattern`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CrackKind {
    /// Fully cracked, opening dominated (red).
    Tension,
    /// Fully cracked, slip dominated (blue).
    Shear,
    /// Softening, not yet fully cracked (light grey).
    Softening,
}

/// A crack-pattern figure: see [`crack_pattern`]. Coordinates in m; the axes show mm.
#[derive(Debug, Clone, PartialEq)]
pub struct CrackPatternSpec {
    pub title: String,
    /// Boundary segments of the specimen (m), drawn in black.
    pub outline: Vec<[(f64, f64); 2]>,
    /// Interface segments (m) with their state.
    pub cracks: Vec<([(f64, f64); 2], CrackKind)>,
    /// Image size (px).
    pub size: (u32, u32),
}

/// Draws `spec` as a line plot to the PNG file `path`.
pub fn line_plot(path: &Path, spec: &PlotSpec) -> Result<(), PlotError> {
    check_target(path, spec.size)?;
    if spec.series.is_empty() {
        return Err(empty(path, "the list of series"));
    }
    for s in &spec.series {
        check_points(path, &series_name(s), &s.points, spec.log_x, spec.log_y)?;
    }
    let all = || spec.series.iter().flat_map(|s| s.points.iter());
    let x = Axis::new(path, "x", all().map(|p| p.0), spec.x_range, spec.log_x)?;
    let y = Axis::new(path, "y", all().map(|p| p.1), spec.y_range, spec.log_y)?;
    write_png(path, spec.size, |root| {
        let fonts = Fonts::for_size(spec.size);
        let area = root.titled(&spec.title, fonts.title_style()).map_err(de)?;
        match (x.log, y.log) {
            (false, false) => draw_lines(&area, spec, x, y, x.lo..x.hi, y.lo..y.hi, fonts),
            (true, false) => draw_lines(&area, spec, x, y, log_coord(x), y.lo..y.hi, fonts),
            (false, true) => draw_lines(&area, spec, x, y, x.lo..x.hi, log_coord(y), fonts),
            (true, true) => draw_lines(&area, spec, x, y, log_coord(x), log_coord(y), fonts),
        }
    })
}

/// Draws a convergence study to the PNG file `path`: for each quantity the mean against x (line and
/// markers) and a vertical bar from min to max at every x. Points are sorted by x. With two quantities on
/// [`ErrorBarLayout::TwoAxes`] the legend marks them "(left axis)" and "(right axis)".
pub fn error_bar_plot(path: &Path, spec: &ErrorBarSpec) -> Result<(), PlotError> {
    check_target(path, spec.size)?;
    let count = spec.quantities.len();
    if count == 0 {
        return Err(empty(path, "the list of quantities"));
    }
    if count > 2 {
        return Err(PlotError::QuantityCount {
            path: path.to_path_buf(),
            count,
        });
    }
    let mut sorted = spec.quantities.clone();
    for q in &mut sorted {
        check_error_bars(path, q, spec.log_x)?;
        q.points.sort_by(|a, b| a.x.total_cmp(&b.x));
    }
    let xs = || sorted.iter().flat_map(|q| q.points.iter().map(|p| p.x));
    let x = Axis::new(path, "x", xs(), None, spec.log_x)?;
    let mut ys = Vec::with_capacity(count);
    for q in &sorted {
        let values = q.points.iter().flat_map(|p| [p.min, p.max]);
        ys.push(Axis::new(path, "y", values, None, false)?);
    }
    write_png(path, spec.size, |root| {
        let fonts = Fonts::for_size(spec.size);
        let area = root.titled(&spec.title, fonts.title_style()).map_err(de)?;
        let panels: Vec<(Vec<usize>, DrawingArea<BitMapBackend<'_>, Shift>)> =
            match (count, spec.layout) {
                (2, ErrorBarLayout::TwoPanels) => {
                    let (top, bottom) = area.split_vertically(area.dim_in_pixel().1 / 2);
                    vec![(vec![0], top), (vec![1], bottom)]
                }
                (2, ErrorBarLayout::TwoAxes) => vec![(vec![0, 1], area)],
                _ => vec![(vec![0], area)],
            };
        // Stacked panels share the left label width so that their plotting areas line up.
        let left = |i: usize| {
            ys.get(i)
                .map_or(0, |y| y_area_for(&sample_labels(*y), fonts))
        };
        let stacked = panels.len() > 1;
        for (which, panel) in &panels {
            let layout = PanelLayout {
                fonts,
                left_area: if stacked {
                    left(0).max(left(1))
                } else {
                    left(0)
                },
            };
            let qs: Vec<(&ErrorBarSeries, Axis, RGBColor)> = which
                .iter()
                .filter_map(|&i| {
                    let q = sorted.get(i)?;
                    let color = q.color.unwrap_or(PALETTE[i % PALETTE.len()]);
                    Some((q, *ys.get(i)?, color))
                })
                .collect();
            if x.log {
                draw_error_panel(panel, spec, &qs, x, || log_coord(x), layout)?;
            } else {
                draw_error_panel(panel, spec, &qs, x, || x.lo..x.hi, layout)?;
            }
        }
        Ok(())
    })
}

/// Draws a crack pattern to the PNG file `path`: the specimen outline in black, softening interfaces light
/// grey, shear cracks blue and tension cracks red on top, with equal scales on both axes (in mm) and a legend
/// with the count of each kind.
pub fn crack_pattern(path: &Path, spec: &CrackPatternSpec) -> Result<(), PlotError> {
    check_target(path, spec.size)?;
    if spec.outline.is_empty() {
        return Err(empty(path, "the specimen outline"));
    }
    for (i, seg) in spec.outline.iter().enumerate() {
        check_segment(path, "outline segment", i, seg)?;
    }
    for (i, (seg, _)) in spec.cracks.iter().enumerate() {
        check_segment(path, "crack segment", i, seg)?;
    }
    // Data box in mm over the outline and the cracks.
    let mm = |p: (f64, f64)| (1e3 * p.0, 1e3 * p.1);
    let pts = || {
        spec.outline
            .iter()
            .chain(spec.cracks.iter().map(|(s, _)| s))
            .flat_map(|s| [mm(s[0]), mm(s[1])])
    };
    let x = Axis::new(path, "x", pts().map(|p| p.0), None, false)?;
    let y = Axis::new(path, "y", pts().map(|p| p.1), None, false)?;
    let count = |k: CrackKind| spec.cracks.iter().filter(|c| c.1 == k).count();
    let counts = [
        (CrackKind::Tension, count(CrackKind::Tension)),
        (CrackKind::Shear, count(CrackKind::Shear)),
        (CrackKind::Softening, count(CrackKind::Softening)),
    ];
    write_png(path, spec.size, |root| {
        let fonts = Fonts::for_size(spec.size);
        let area = root.titled(&spec.title, fonts.title_style()).map_err(de)?;
        let (w, h) = area.dim_in_pixel();
        // Legend rows, and a side strip wide enough for the longest (at least 24 % of the width).
        let rows: Vec<(String, RGBColor)> = std::iter::once(("Outline".to_string(), BLACK))
            .chain(counts.iter().map(|&(kind, n)| {
                let (name, color) = match kind {
                    CrackKind::Tension => ("Tension", TENSION_COLOR),
                    CrackKind::Shear => ("Shear", SHEAR_COLOR),
                    CrackKind::Softening => ("Softening", SOFTENING_COLOR),
                };
                (format!("{name} ({n})"), color)
            }))
            .collect();
        let chars = rows.iter().map(|r| r.0.chars().count()).max().unwrap_or(0);
        let text_w = (chars as f64 * 0.62 * fonts.legend).ceil() as u32 + 100;
        let legend_w = ((w as f64 * 0.24).round() as u32).max(text_w).min(w / 2);
        let (plot_area, legend_area) = area.split_horizontally(w.saturating_sub(legend_w));
        // Equal aspect: the plotting area is what ChartBuilder leaves after the margins and label areas.
        let y_area = y_area_for(&sample_labels(y), fonts);
        let (pw, ph) = (
            f64::from(
                w.saturating_sub(legend_w)
                    .saturating_sub(2 * fonts.margin + y_area)
                    .max(1),
            ),
            f64::from(h.saturating_sub(2 * fonts.margin + fonts.x_area).max(1)),
        );
        let (dx, dy) = (x.hi - x.lo, y.hi - y.lo);
        let scale = (pw / dx).min(ph / dy); // px per mm
        let (cx, cy) = (0.5 * (x.lo + x.hi), 0.5 * (y.lo + y.hi));
        let (hx, hy) = (0.5 * pw / scale, 0.5 * ph / scale);
        let mut chart = ChartBuilder::on(&plot_area)
            .margin(fonts.margin)
            .x_label_area_size(fonts.x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(cx - hx..cx + hx, cy - hy..cy + hy)
            .map_err(de)?;
        let xf = tick_formatter(cx - hx, cx + hx);
        let yf = tick_formatter(cy - hy, cy + hy);
        style_mesh(&mut chart.configure_mesh(), fonts)
            .x_desc("x (mm)")
            .y_desc("y (mm)")
            .x_label_formatter(&xf)
            .y_label_formatter(&yf)
            .disable_mesh()
            .draw()
            .map_err(de)?;
        frame(&plot_area, chart.plotting_area())?;
        let width = fonts.line;
        for (kind, color) in [
            (CrackKind::Softening, SOFTENING_COLOR),
            (CrackKind::Shear, SHEAR_COLOR),
            (CrackKind::Tension, TENSION_COLOR),
        ] {
            chart
                .draw_series(spec.cracks.iter().filter(|c| c.1 == kind).map(|(s, _)| {
                    PathElement::new(vec![mm(s[0]), mm(s[1])], color.stroke_width(width))
                }))
                .map_err(de)?;
        }
        chart
            .draw_series(
                spec.outline
                    .iter()
                    .map(|s| PathElement::new(vec![mm(s[0]), mm(s[1])], BLACK.stroke_width(width))),
            )
            .map_err(de)?;
        // Legend: a framed box at the top of the side strip.
        let row_h = (fonts.legend * 1.9).round() as i32;
        let (x0, y0) = (10, fonts.margin as i32 + 10);
        let box_w = legend_w as i32 - 30;
        let box_h = row_h * rows.len() as i32 + 16;
        legend_area
            .draw(&Rectangle::new(
                [(x0, y0), (x0 + box_w, y0 + box_h)],
                BLACK.stroke_width(1),
            ))
            .map_err(de)?;
        let text = ("sans-serif", fonts.legend).into_font().color(&BLACK);
        for (i, (label, color)) in rows.iter().enumerate() {
            let yc = y0 + 8 + row_h * i as i32 + row_h / 2;
            legend_area
                .draw(&PathElement::new(
                    vec![(x0 + 12, yc), (x0 + 48, yc)],
                    color.stroke_width(width + 1),
                ))
                .map_err(de)?;
            legend_area
                .draw(&Text::new(
                    label.clone(),
                    (x0 + 60, yc - (fonts.legend * 0.55) as i32),
                    text.clone(),
                ))
                .map_err(de)?;
        }
        Ok(())
    })
}

// ---------------------------------------------------------------------------------------------------------
// Validation

fn empty(path: &Path, what: &str) -> PlotError {
    PlotError::Empty {
        path: path.to_path_buf(),
        what: what.to_string(),
    }
}

fn series_name(s: &Series) -> String {
    if s.label.is_empty() {
        "an unlabelled series".to_string()
    } else {
        format!("series `{}`", s.label)
    }
}

fn check_target(path: &Path, (width, height): (u32, u32)) -> Result<(), PlotError> {
    let is_png = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png || path.file_name().is_none() {
        return Err(PlotError::NotPng {
            path: path.to_path_buf(),
        });
    }
    let ok = |s: u32| (MIN_SIDE..=MAX_SIDE).contains(&s);
    if !ok(width) || !ok(height) {
        return Err(PlotError::InvalidSize {
            path: path.to_path_buf(),
            width,
            height,
        });
    }
    Ok(())
}

fn check_points(
    path: &Path,
    what: &str,
    points: &[(f64, f64)],
    log_x: bool,
    log_y: bool,
) -> Result<(), PlotError> {
    if points.is_empty() {
        return Err(empty(path, what));
    }
    for (index, &(x, y)) in points.iter().enumerate() {
        if !(x.is_finite() && y.is_finite()) {
            return Err(PlotError::NonFinite {
                path: path.to_path_buf(),
                what: what.to_string(),
                index,
                value: vec![x, y],
            });
        }
        for (log, axis, value) in [(log_x, "x", x), (log_y, "y", y)] {
            if log && value <= 0.0 {
                return Err(PlotError::NonPositiveOnLogAxis {
                    path: path.to_path_buf(),
                    what: what.to_string(),
                    index,
                    axis,
                    value,
                });
            }
        }
    }
    Ok(())
}

fn check_error_bars(path: &Path, q: &ErrorBarSeries, log_x: bool) -> Result<(), PlotError> {
    let what = format!("quantity `{}`", q.label);
    if q.points.is_empty() {
        return Err(empty(path, &what));
    }
    for (index, p) in q.points.iter().enumerate() {
        let values = [p.x, p.mean, p.min, p.max];
        if values.iter().any(|v| !v.is_finite()) {
            return Err(PlotError::NonFinite {
                path: path.to_path_buf(),
                what,
                index,
                value: values.to_vec(),
            });
        }
        if log_x && p.x <= 0.0 {
            return Err(PlotError::NonPositiveOnLogAxis {
                path: path.to_path_buf(),
                what,
                index,
                axis: "x",
                value: p.x,
            });
        }
        if !(p.min <= p.mean && p.mean <= p.max) {
            return Err(PlotError::UnorderedErrorBar {
                path: path.to_path_buf(),
                what,
                index,
                min: p.min,
                mean: p.mean,
                max: p.max,
            });
        }
    }
    Ok(())
}

fn check_segment(
    path: &Path,
    what: &str,
    index: usize,
    seg: &[(f64, f64); 2],
) -> Result<(), PlotError> {
    let values = [seg[0].0, seg[0].1, seg[1].0, seg[1].1];
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(PlotError::NonFinite {
            path: path.to_path_buf(),
            what: what.to_string(),
            index,
            value: values.to_vec(),
        })
    }
}

// ---------------------------------------------------------------------------------------------------------
// Axes

/// A drawable axis range (`lo < hi`, both finite, positive when logarithmic).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Axis {
    lo: f64,
    hi: f64,
    log: bool,
}

impl Axis {
    /// The explicit range if given (checked), else the range of `values` padded by 3 % (of the decades on
    /// a log axis), a zero width widened to ±50 % of the value (±1 at zero; ×/÷ 2 on a log axis).
    /// `values` must be finite (and positive on a log axis): the callers check the data first.
    fn new(
        path: &Path,
        axis: &'static str,
        values: impl Iterator<Item = f64>,
        explicit: Option<(f64, f64)>,
        log: bool,
    ) -> Result<Self, PlotError> {
        let invalid = |lo, hi, reason| PlotError::InvalidRange {
            path: path.to_path_buf(),
            axis,
            lo,
            hi,
            reason,
        };
        if let Some((lo, hi)) = explicit {
            if !(lo.is_finite() && hi.is_finite()) {
                return Err(invalid(lo, hi, "bounds must be finite"));
            }
            if lo >= hi {
                return Err(invalid(lo, hi, "needs lo < hi"));
            }
            if log && lo <= 0.0 {
                return Err(invalid(lo, hi, "a logarithmic axis needs lo > 0"));
            }
            if !(hi - lo).is_finite() {
                return Err(invalid(lo, hi, "the span overflows"));
            }
            return Ok(Self { lo, hi, log });
        }
        let (mut lo, mut hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(empty(path, &format!("the {axis} data")));
        }
        if log {
            let (l, h) = (lo.log10(), hi.log10());
            let (l, h) = if h - l < 1e-9 {
                (l - 2f64.log10(), h + 2f64.log10())
            } else {
                let pad = 0.03 * (h - l);
                (l - pad, h + pad)
            };
            lo = 10f64.powf(l);
            hi = 10f64.powf(h);
        } else {
            let mag = lo.abs().max(hi.abs());
            if hi - lo <= 1e-12 * mag || hi == lo {
                let half = if mag > 0.0 { 0.5 * mag } else { 1.0 };
                lo -= half;
                hi += half;
            } else {
                let pad = 0.03 * (hi - lo);
                lo -= pad;
                hi += pad;
            }
        }
        if !(lo.is_finite() && hi.is_finite() && (hi - lo).is_finite() && lo < hi) {
            return Err(invalid(lo, hi, "the data span cannot be represented"));
        }
        Ok(Self { lo, hi, log })
    }

    /// Drawing coordinate: `log10(v)` on a log axis.
    fn forward(self, v: f64) -> f64 {
        if self.log {
            v.log10()
        } else {
            v
        }
    }

    fn inverse(self, t: f64) -> f64 {
        if self.log {
            10f64.powf(t)
        } else {
            t
        }
    }

    fn contains(self, v: f64) -> bool {
        let (lo, hi) = (self.forward(self.lo), self.forward(self.hi));
        let t = self.forward(v);
        let eps = 1e-9 * (hi - lo);
        t >= lo - eps && t <= hi + eps
    }
}

/// Tick labels for a linear axis on `[lo, hi]`: fixed notation with the decimals the 1-2-5 tick step needs,
/// scientific when the magnitude is ≥ 1e5 or < 1e-3; trailing zeros trimmed.
fn tick_formatter(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let step = (hi - lo) / 12.0;
    let mag = lo.abs().max(hi.abs());
    move |&v: &f64| {
        if v == 0.0 || v.abs() < 1e-9 * step {
            return "0".to_string();
        }
        if !(1e-3..1e5).contains(&mag) {
            let exp = v.abs().log10().floor();
            let rel = step / 10f64.powf(exp);
            let decimals = (1.0 - rel.log10().floor()).clamp(0.0, 6.0) as usize;
            trim_scientific(&format!("{v:.decimals$e}"))
        } else {
            let decimals = (1.0 - step.log10().floor()).clamp(0.0, 10.0) as usize;
            trim_fixed(format!("{v:.decimals$}"))
        }
    }
}

/// Bold (labelled) and light tick values of a logarithmic axis on `[lo, hi]` (`0 < lo < hi`): 1-2-5 per
/// decade up to 2.5 decades, every decade up to 10, every k-th decade beyond; light lines at the integer
/// multiples of each decade. Unlike plotters' own choice it labels values below the first full decade.
fn log_key_points(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let decades = hi.log10() - lo.log10();
    let inside = |v: &f64| *v >= lo * (1.0 - 1e-12) && *v <= hi * (1.0 + 1e-12);
    let multiples: &[f64] = if decades <= 2.5 {
        &[1.0, 2.0, 5.0]
    } else {
        &[1.0]
    };
    let every = ((decades / 10.0).ceil() as i32).max(1);
    let bold: Vec<f64> = (a..=b)
        .filter(|e| e.rem_euclid(every) == 0)
        .flat_map(|e| multiples.iter().map(move |m| m * 10f64.powi(e)))
        .filter(inside)
        .collect();
    let light = if decades <= 6.0 {
        (a..=b)
            .flat_map(|e| (1..10).map(move |m| f64::from(m) * 10f64.powi(e)))
            .filter(inside)
            .collect()
    } else {
        Vec::new()
    };
    (bold, light)
}

/// A logarithmic plotters coordinate on the axis' range with [`log_key_points`].
fn log_coord(axis: Axis) -> WithKeyPoints<LogCoord<f64>> {
    let (bold, light) = log_key_points(axis.lo, axis.hi);
    (axis.lo..axis.hi)
        .log_scale()
        .with_key_points(bold)
        .with_light_points(light)
}

/// Tick labels for a logarithmic axis: three significant digits.
fn log_tick_label(v: f64) -> String {
    if v <= 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let exp = v.log10().floor();
    if (-3.0..5.0).contains(&exp) {
        let decimals = (2.0 - exp).max(0.0) as usize;
        trim_fixed(format!("{v:.decimals$}"))
    } else {
        trim_scientific(&format!("{v:.2e}"))
    }
}

fn trim_fixed(s: String) -> String {
    if s.contains('.') {
        let t = s.trim_end_matches('0').trim_end_matches('.');
        if t == "-0" {
            "0".to_string()
        } else {
            t.to_string()
        }
    } else {
        s
    }
}

fn trim_scientific(s: &str) -> String {
    match s.split_once('e') {
        Some((m, e)) => format!("{}e{e}", trim_fixed(m.to_string())),
        None => s.to_string(),
    }
}

/// Liang–Barsky clipping of the segment `a`–`b` to the box `[x0, x1] × [y0, y1]`.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    (x0, x1, y0, y1): (f64, f64, f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x0),
        (dx, x1 - a.0),
        (-dy, a.1 - y0),
        (dy, y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    // Unclipped ends are returned exactly (the run bookkeeping compares them).
    let p = if t0 == 0.0 {
        a
    } else {
        (a.0 + t0 * dx, a.1 + t0 * dy)
    };
    let q = if t1 == 1.0 {
        b
    } else {
        (a.0 + t1 * dx, a.1 + t1 * dy)
    };
    Some((p, q))
}

/// The visible runs of a polyline after clipping to the axes' box (in drawing coordinates, so straight
/// segments stay straight on log axes), in data coordinates.
fn clipped_runs(points: &[(f64, f64)], x: Axis, y: Axis) -> Vec<Vec<(f64, f64)>> {
    let bounds = (
        x.forward(x.lo),
        x.forward(x.hi),
        y.forward(y.lo),
        y.forward(y.hi),
    );
    let back = |p: (f64, f64)| (x.inverse(p.0), y.inverse(p.1));
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for w in points.windows(2) {
        let (a, b) = (
            (x.forward(w[0].0), y.forward(w[0].1)),
            (x.forward(w[1].0), y.forward(w[1].1)),
        );
        match clip_segment(a, b, bounds) {
            Some((p, q)) => {
                if current.is_empty() {
                    current.push(back(p));
                } else if p != a {
                    // Re-entered the box: start a new run.
                    runs.push(std::mem::take(&mut current));
                    current.push(back(p));
                }
                current.push(back(q));
                if q != b {
                    runs.push(std::mem::take(&mut current));
                }
            }
            None => {
                if !current.is_empty() {
                    runs.push(std::mem::take(&mut current));
                }
            }
        }
    }
    if !current.is_empty() {
        runs.push(current);
    }
    runs
}

// ---------------------------------------------------------------------------------------------------------
// Drawing

/// Font sizes and layout lengths (px) scaled with the image.
#[derive(Debug, Clone, Copy)]
struct Fonts {
    title: f64,
    axis: f64,
    tick: f64,
    legend: f64,
    margin: u32,
    x_area: u32,
    line: u32,
    marker: i32,
}

impl Fonts {
    fn for_size((w, h): (u32, u32)) -> Self {
        let s = (f64::from(w) / 1200.0).min(f64::from(h) / 800.0).max(0.3);
        let px = |v: f64| (v * s).round().max(1.0) as u32;
        Self {
            title: (30.0 * s).max(20.0),
            axis: (22.0 * s).max(16.0),
            tick: (18.0 * s).max(14.0),
            legend: (19.0 * s).max(14.0),
            margin: px(22.0),
            x_area: px(70.0),
            line: px(2.0).max(2),
            marker: (5.0 * s).round().max(3.0) as i32,
        }
    }

    fn title_style(&self) -> TextStyle<'static> {
        ("sans-serif", self.title).into_font().color(&BLACK)
    }
}

type DrawResult = Result<(), String>;

fn de<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Creates the file atomically ([`crate::fsio::write_atomic_via`]): plotters draws into the temporary file
/// beside the target, which is renamed over `path` once complete. A panic inside plotters is caught and
/// reported as [`PlotError::Draw`].
fn write_png<F>(path: &Path, size: (u32, u32), draw: F) -> Result<(), PlotError>
where
    F: FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> DrawResult,
{
    let mut failure: Option<String> = None;
    let written = crate::fsio::write_atomic_via(path, |tmp| {
        let drawn = catch_unwind(AssertUnwindSafe(|| {
            let root = BitMapBackend::new(tmp, size).into_drawing_area();
            root.fill(&WHITE).map_err(de)?;
            draw(&root)?;
            root.present().map_err(de)
        }));
        let message = match drawn {
            Ok(Ok(())) => return Ok(()),
            Ok(Err(message)) => message,
            Err(panic) => panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .map_or_else(
                    || "plotters panicked".to_string(),
                    |m| format!("plotters panicked: {m}"),
                ),
        };
        failure = Some(message.clone());
        Err(std::io::Error::other(message))
    });
    match (written, failure) {
        (Ok(()), _) => Ok(()),
        (Err(_), Some(message)) => Err(PlotError::Draw {
            path: path.to_path_buf(),
            message,
        }),
        (Err(e), None) => Err(PlotError::Io(e)),
    }
}

fn style_mesh<'a, 'b, 'c, X, Y, DB>(
    mesh: &'c mut MeshStyle<'a, 'b, X, Y, DB>,
    fonts: Fonts,
) -> &'c mut MeshStyle<'a, 'b, X, Y, DB>
where
    X: Ranged,
    Y: Ranged,
    DB: DrawingBackend,
{
    mesh.axis_desc_style(("sans-serif", fonts.axis))
        .label_style(("sans-serif", fonts.tick))
        .light_line_style(RGBColor(240, 240, 240).stroke_width(1))
        .bold_line_style(RGBColor(215, 215, 215).stroke_width(1))
        .axis_style(BLACK.stroke_width(1))
        .x_labels(10)
        .y_labels(8)
        .max_light_lines(4)
}

/// A black frame around the plotting area `inner`, drawn on `outer` (which contains it).
fn frame<C: plotters::coord::CoordTranslate>(
    outer: &DrawingArea<BitMapBackend<'_>, Shift>,
    inner: &DrawingArea<BitMapBackend<'_>, C>,
) -> DrawResult {
    let (xr, yr) = inner.get_pixel_range();
    let (bx, by) = outer.get_base_pixel();
    outer
        .draw(&Rectangle::new(
            [
                (xr.start - bx, yr.start - by),
                (xr.end - 1 - bx, yr.end - 1 - by),
            ],
            BLACK.stroke_width(1),
        ))
        .map_err(de)
}

/// Legend corner: the requested one, or for `Auto` the corner or edge middle whose legend-sized box holds the fewest of
/// the `samples` (normalised to the plotting area, `(0, 0)` lower left).
fn label_position(
    p: LegendPosition,
    samples: &[(f64, f64)],
    legend_px: (f64, f64),
    plot_px: (u32, u32),
) -> Option<SeriesLabelPosition> {
    match p {
        LegendPosition::Auto => {
            let bw = (legend_px.0 / f64::from(plot_px.0.max(1))).min(1.0);
            let bh = (legend_px.1 / f64::from(plot_px.1.max(1))).min(1.0);
            let (cx, cy) = (0.5 - 0.5 * bw, 0.5 - 0.5 * bh);
            let corners = [
                (SeriesLabelPosition::UpperRight, 1.0 - bw, 1.0 - bh),
                (SeriesLabelPosition::UpperLeft, 0.0, 1.0 - bh),
                (SeriesLabelPosition::LowerRight, 1.0 - bw, 0.0),
                (SeriesLabelPosition::LowerLeft, 0.0, 0.0),
                (SeriesLabelPosition::UpperMiddle, cx, 1.0 - bh),
                (SeriesLabelPosition::LowerMiddle, cx, 0.0),
                (SeriesLabelPosition::MiddleRight, 1.0 - bw, cy),
                (SeriesLabelPosition::MiddleLeft, 0.0, cy),
            ];
            let count = |x0: f64, y0: f64| {
                samples
                    .iter()
                    .filter(|&&(u, v)| u >= x0 && u <= x0 + bw && v >= y0 && v <= y0 + bh)
                    .count()
            };
            let mut best = (SeriesLabelPosition::UpperRight, usize::MAX);
            for (pos, x0, y0) in corners {
                let n = count(x0, y0);
                if n < best.1 {
                    best = (pos, n);
                }
            }
            Some(best.0)
        }
        LegendPosition::UpperRight => Some(SeriesLabelPosition::UpperRight),
        LegendPosition::UpperLeft => Some(SeriesLabelPosition::UpperLeft),
        LegendPosition::LowerRight => Some(SeriesLabelPosition::LowerRight),
        LegendPosition::LowerLeft => Some(SeriesLabelPosition::LowerLeft),
        LegendPosition::Hidden => None,
    }
}

/// Points along the polyline (each segment at 8 places) normalised to the axes' box: the input of the
/// automatic legend placement.
fn normalised_samples(points: &[(f64, f64)], x: Axis, y: Axis, out: &mut Vec<(f64, f64)>) {
    let (x0, x1) = (x.forward(x.lo), x.forward(x.hi));
    let (y0, y1) = (y.forward(y.lo), y.forward(y.hi));
    let norm = |p: (f64, f64)| {
        (
            (x.forward(p.0) - x0) / (x1 - x0),
            (y.forward(p.1) - y0) / (y1 - y0),
        )
    };
    if let [only] = points {
        out.push(norm(*only));
    }
    for w in points.windows(2) {
        let (a, b) = (norm(w[0]), norm(w[1]));
        out.extend((0..8).map(|k| {
            let t = f64::from(k) / 8.0;
            (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
        }));
    }
    if let Some(&last) = points.last() {
        out.push(norm(last));
    }
}

/// Estimated legend box (px) for `labels` with plotters' layout (symbol area 40 px, margins).
fn legend_size(labels: &[&str], fonts: Fonts) -> (f64, f64) {
    let chars = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0);
    let w = chars as f64 * 0.62 * fonts.legend + 40.0 + 20.0 + f64::from(fonts.margin);
    let h = labels.len() as f64 * 1.35 * fonts.legend + 20.0 + f64::from(fonts.margin);
    (w, h)
}

/// Width (px) of the y label area that fits the tick labels of `[lo, hi]` and the rotated axis title.
fn y_area_for(labels: &[String], fonts: Fonts) -> u32 {
    let chars = labels.iter().map(|l| l.chars().count()).max().unwrap_or(1);
    (chars as f64 * 0.62 * fonts.tick + 1.4 * fonts.axis + 24.0).round() as u32
}

/// The tick values plotters will label on a linear axis: multiples of the smallest 1-2-5 step giving at
/// most `max_n` ticks in `[lo, hi]`.
fn nice_ticks(lo: f64, hi: f64, max_n: usize) -> Vec<f64> {
    let span = hi - lo;
    if !(span > 0.0 && span.is_finite()) {
        return vec![lo];
    }
    let mut decade = 10f64.powf((span / max_n as f64).log10().floor());
    loop {
        for m in [1.0, 2.0, 5.0] {
            let step = m * decade;
            let first = (lo / step).ceil();
            let last = (hi / step).floor();
            if last - first + 1.0 <= max_n as f64 {
                return (0..=((last - first).max(0.0) as usize))
                    .map(|k| (first + k as f64) * step)
                    .collect();
            }
        }
        decade *= 10.0;
    }
}

/// Tick labels of an axis as plotters will draw them (approximately), for sizing the label area.
fn sample_labels(axis: Axis) -> Vec<String> {
    if axis.log {
        let (a, b) = (
            axis.lo.log10().floor() as i32,
            axis.hi.log10().ceil() as i32,
        );
        (a..=b)
            .flat_map(|e| [1.0, 2.0, 5.0].map(|m| m * 10f64.powi(e)))
            .filter(|v| *v >= axis.lo && *v <= axis.hi)
            .map(log_tick_label)
            .collect()
    } else {
        let f = tick_formatter(axis.lo, axis.hi);
        nice_ticks(axis.lo, axis.hi, 8).iter().map(f).collect()
    }
}

#[allow(clippy::too_many_arguments)]
fn draw_lines<XR, YR>(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    spec: &PlotSpec,
    x: Axis,
    y: Axis,
    x_range: XR,
    y_range: YR,
    fonts: Fonts,
) -> DrawResult
where
    XR: AsRangedCoord<Value = f64>,
    YR: AsRangedCoord<Value = f64>,
    XR::CoordDescType: ValueFormatter<f64>,
    YR::CoordDescType: ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(area)
        .margin(fonts.margin)
        .x_label_area_size(fonts.x_area)
        .y_label_area_size(y_area_for(&sample_labels(y), fonts))
        .build_cartesian_2d(x_range, y_range)
        .map_err(de)?;
    let xf = tick_formatter(x.lo, x.hi);
    let yf = tick_formatter(y.lo, y.hi);
    let xl = |v: &f64| log_tick_label(*v);
    let yl = |v: &f64| log_tick_label(*v);
    let xfmt: &dyn Fn(&f64) -> String = if x.log { &xl } else { &xf };
    let yfmt: &dyn Fn(&f64) -> String = if y.log { &yl } else { &yf };
    style_mesh(&mut chart.configure_mesh(), fonts)
        .x_desc(spec.x_label.as_str())
        .y_desc(spec.y_label.as_str())
        .x_label_formatter(xfmt)
        .y_label_formatter(yfmt)
        .draw()
        .map_err(de)?;
    let mut labelled = false;
    for (i, s) in spec.series.iter().enumerate() {
        let color = s.color.unwrap_or(PALETTE[i % PALETTE.len()]);
        let line_style = color.stroke_width(fonts.line);
        let marker_style = color.filled();
        let r = fonts.marker;
        let lines = matches!(s.style, Style::Line | Style::LineMarkers) && s.points.len() > 1;
        let markers = matches!(s.style, Style::Markers | Style::LineMarkers) || s.points.len() == 1;
        let visible: Vec<(f64, f64)> = if markers {
            s.points
                .iter()
                .copied()
                .filter(|&(px, py)| x.contains(px) && y.contains(py))
                .collect()
        } else {
            Vec::new()
        };
        let runs = if lines {
            clipped_runs(&s.points, x, y)
        } else {
            Vec::new()
        };
        for run in runs {
            chart
                .draw_series(std::iter::once(PathElement::new(run, line_style)))
                .map_err(de)?;
        }
        let anno = chart
            .draw_series(visible.iter().map(|&p| Circle::new(p, r, marker_style)))
            .map_err(de)?;
        if !s.label.is_empty() {
            labelled = true;
            // The same element type for every style: a marker-only sample hides its line under the dot,
            // a line-only sample its (zero-radius) dot on the line.
            anno.label(s.label.as_str()).legend(move |(lx, ly)| {
                let line = if lines {
                    PathElement::new(vec![(0, 0), (30, 0)], line_style)
                } else {
                    PathElement::new(vec![(15, 0), (15, 0)], marker_style)
                };
                let dot = if markers {
                    Circle::new((15, 0), r, marker_style)
                } else {
                    Circle::new((15, 0), 0, line_style)
                };
                EmptyElement::at((lx, ly)) + line + dot
            });
        }
    }
    frame(area, chart.plotting_area())?;
    let mut samples = Vec::new();
    for s in &spec.series {
        normalised_samples(&s.points, x, y, &mut samples);
    }
    let labels: Vec<&str> = spec
        .series
        .iter()
        .map(|s| s.label.as_str())
        .filter(|l| !l.is_empty())
        .collect();
    let position = label_position(
        spec.legend,
        &samples,
        legend_size(&labels, fonts),
        chart.plotting_area().dim_in_pixel(),
    );
    if let (true, Some(pos)) = (labelled, position) {
        chart
            .configure_series_labels()
            .position(pos)
            .margin(fonts.margin / 2)
            .legend_area_size(40)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", fonts.legend))
            .draw()
            .map_err(de)?;
    }
    Ok(())
}

/// The line through the means, the min–max bars and the mean markers of one quantity.
type ErrorElements = (
    PathElement<(f64, f64)>,
    Vec<ErrorBar<f64, f64, plotters::element::ErrorBarOrientV<f64, f64>>>,
    Vec<Circle<(f64, f64), i32>>,
);

/// The mean as line and markers plus the min–max bars of one quantity, in the chart's coordinates.
fn error_elements(q: &ErrorBarSeries, color: RGBColor, fonts: Fonts) -> ErrorElements {
    let means: Vec<(f64, f64)> = q.points.iter().map(|p| (p.x, p.mean)).collect();
    let line = PathElement::new(means.clone(), color.stroke_width(fonts.line));
    let bars = q
        .points
        .iter()
        .map(|p| {
            ErrorBar::new_vertical(
                p.x,
                p.min,
                p.mean,
                p.max,
                color.stroke_width(fonts.line),
                (fonts.marker * 3) as u32,
            )
        })
        .collect();
    let dots = means
        .into_iter()
        .map(|m| Circle::new(m, fonts.marker + 1, color.filled()))
        .collect();
    (line, bars, dots)
}

/// Sizes shared by the panels of one error-bar figure.
#[derive(Debug, Clone, Copy)]
struct PanelLayout {
    fonts: Fonts,
    /// Width of the left label area (px).
    left_area: u32,
}

fn draw_error_panel<XR, MX>(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    spec: &ErrorBarSpec,
    quantities: &[(&ErrorBarSeries, Axis, RGBColor)],
    x: Axis,
    make_x: MX,
    layout: PanelLayout,
) -> DrawResult
where
    MX: Fn() -> XR,
    XR: AsRangedCoord<Value = f64>,
    XR::CoordDescType: ValueFormatter<f64>,
{
    let fonts = layout.fonts;
    let Some(&(first, y, color)) = quantities.first() else {
        return Ok(());
    };
    let second = quantities.get(1).copied();
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(fonts.margin)
        .x_label_area_size(fonts.x_area)
        .y_label_area_size(layout.left_area);
    if let Some((_, y2, _)) = second {
        builder.right_y_label_area_size(y_area_for(&sample_labels(y2), fonts));
    }
    let chart = builder
        .build_cartesian_2d(make_x(), y.lo..y.hi)
        .map_err(de)?;
    let xf = tick_formatter(x.lo, x.hi);
    let xl = |v: &f64| log_tick_label(*v);
    let xfmt: &dyn Fn(&f64) -> String = if x.log { &xl } else { &xf };
    let yf = tick_formatter(y.lo, y.hi);
    let y2 = second.map_or(y, |s| s.1);
    let yf2 = tick_formatter(y2.lo, y2.hi);
    let mut chart = chart.set_secondary_coord(make_x(), y2.lo..y2.hi);
    style_mesh(&mut chart.configure_mesh(), fonts)
        .x_desc(spec.x_label.as_str())
        .y_desc(first.y_label.as_str())
        .x_label_formatter(xfmt)
        .y_label_formatter(&yf)
        .draw()
        .map_err(de)?;
    let (line, bars, dots) = error_elements(first, color, fonts);
    chart.draw_series(bars).map_err(de)?;
    chart.draw_series(std::iter::once(line)).map_err(de)?;
    let style = color.stroke_width(fonts.line);
    let r = fonts.marker + 1;
    // With two y axes the legend says which axis belongs to which quantity.
    let (label1, label2) = match second {
        Some((q2, _, _)) => (
            format!("{} (left axis)", first.label),
            format!("{} (right axis)", q2.label),
        ),
        None => (first.label.clone(), String::new()),
    };
    chart
        .draw_series(dots)
        .map_err(de)?
        .label(label1.as_str())
        .legend(move |(lx, ly)| {
            EmptyElement::at((lx, ly))
                + PathElement::new(vec![(0, 0), (30, 0)], style)
                + Circle::new((15, 0), r, style.filled())
        });
    if let Some((q2, _, color2)) = second {
        chart
            .configure_secondary_axes()
            .axis_desc_style(("sans-serif", fonts.axis))
            .label_style(("sans-serif", fonts.tick))
            .y_desc(q2.y_label.as_str())
            .y_label_formatter(&yf2)
            .y_labels(8)
            .draw()
            .map_err(de)?;
        let (line, bars, dots) = error_elements(q2, color2, fonts);
        chart.draw_secondary_series(bars).map_err(de)?;
        chart
            .draw_secondary_series(std::iter::once(line))
            .map_err(de)?;
        let style2 = color2.stroke_width(fonts.line);
        chart
            .draw_secondary_series(dots)
            .map_err(de)?
            .label(label2.as_str())
            .legend(move |(lx, ly)| {
                EmptyElement::at((lx, ly))
                    + PathElement::new(vec![(0, 0), (30, 0)], style2)
                    + Circle::new((15, 0), r, style2.filled())
            });
    }
    frame(area, chart.plotting_area())?;
    let mut samples = Vec::new();
    for &(q, qy, _) in quantities {
        let means: Vec<(f64, f64)> = q.points.iter().map(|p| (p.x, p.mean)).collect();
        normalised_samples(&means, x, qy, &mut samples);
        for p in &q.points {
            // The bar, sampled along its length.
            let bar: Vec<(f64, f64)> = vec![(p.x, p.min), (p.x, p.max)];
            normalised_samples(&bar, x, qy, &mut samples);
        }
    }
    let labels: Vec<&str> = if second.is_some() {
        vec![label1.as_str(), label2.as_str()]
    } else {
        vec![label1.as_str()]
    };
    let position = label_position(
        LegendPosition::Auto,
        &samples,
        legend_size(&labels, fonts),
        chart.plotting_area().dim_in_pixel(),
    )
    .unwrap_or(SeriesLabelPosition::UpperRight);
    chart
        .configure_series_labels()
        .position(position)
        .margin(fonts.margin / 2)
        .legend_area_size(40)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", fonts.legend))
        .draw()
        .map_err(de)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_short_and_exact() {
        let f = tick_formatter(0.0, 1.0);
        assert_eq!(
            [0.0, 0.2, 1.0, -0.4].map(|v| f(&v)),
            ["0", "0.2", "1", "-0.4"]
        );
        let f = tick_formatter(0.0, 5e-5);
        assert_eq!([1e-5, 2.5e-5, 0.0].map(|v| f(&v)), ["1e-5", "2.5e-5", "0"]);
        let f = tick_formatter(0.0, 2e6);
        assert_eq!([1.5e6, 2e6].map(|v| f(&v)), ["1.5e6", "2e6"]);
        // Round-off in a tick value does not leak into the label.
        let f = tick_formatter(0.0, 1.0);
        assert_eq!(f(&(0.1 + 0.2)), "0.3");
        let f = tick_formatter(120.0, 180.0);
        assert_eq!(f(&150.0), "150");
        assert_eq!(
            [1000.0, 0.01, 1e-5, 2e6, 0.5].map(log_tick_label),
            ["1000", "0.01", "1e-5", "2e6", "0.5"]
        );
    }

    #[test]
    fn axis_ranges_are_padded_widened_and_checked() {
        let p = Path::new("x.png");
        let a = Axis::new(p, "x", [3.0, 3.0].into_iter(), None, false).unwrap();
        assert_eq!((a.lo, a.hi), (1.5, 4.5));
        let a = Axis::new(p, "x", [0.0].into_iter(), None, false).unwrap();
        assert_eq!((a.lo, a.hi), (-1.0, 1.0));
        let a = Axis::new(p, "x", [10.0].into_iter(), None, true).unwrap();
        assert!((a.lo - 5.0).abs() < 1e-12 && (a.hi - 20.0).abs() < 1e-12);
        let a = Axis::new(p, "x", [0.0, 10.0].into_iter(), None, false).unwrap();
        assert!((a.lo + 0.3).abs() < 1e-12 && (a.hi - 10.3).abs() < 1e-12);
        // Explicit ranges are used as given, or refused.
        let a = Axis::new(p, "y", [5.0].into_iter(), Some((0.0, 2.0)), false).unwrap();
        assert_eq!((a.lo, a.hi), (0.0, 2.0));
        for (range, log) in [
            ((1.0, 1.0), false),
            ((2.0, 1.0), false),
            ((f64::NAN, 1.0), false),
            ((0.0, 1.0), true),
            ((-f64::MAX, f64::MAX), false),
        ] {
            assert!(matches!(
                Axis::new(p, "y", [0.5].into_iter(), Some(range), log),
                Err(PlotError::InvalidRange { axis: "y", .. })
            ));
        }
        assert!(matches!(
            Axis::new(p, "x", std::iter::empty(), None, false),
            Err(PlotError::Empty { .. })
        ));
    }

    #[test]
    fn polylines_are_clipped_into_runs() {
        let x = Axis {
            lo: 0.0,
            hi: 1.0,
            log: false,
        };
        let y = x;
        // In, out through the right edge, back in through the top, ending inside.
        let pts = [(0.5, 0.5), (1.5, 0.5), (1.5, 1.5), (0.5, 0.5)];
        let runs = clipped_runs(&pts, x, y);
        assert_eq!(runs.len(), 2, "{runs:?}");
        assert_eq!(runs[0], vec![(0.5, 0.5), (1.0, 0.5)]);
        assert_eq!(runs[1], vec![(1.0, 1.0), (0.5, 0.5)]);
        // Entirely outside: nothing; entirely inside: one run with every point.
        assert!(clipped_runs(&[(2.0, 2.0), (3.0, 2.0)], x, y).is_empty());
        let inside = [(0.1, 0.1), (0.2, 0.9), (0.9, 0.2)];
        assert_eq!(clipped_runs(&inside, x, y), vec![inside.to_vec()]);
        // On a log axis the clip is straight in log space: (1, 1)–(100, 1) cut at x = 10.
        let lx = Axis {
            lo: 1.0,
            hi: 10.0,
            log: true,
        };
        let runs = clipped_runs(&[(1.0, 0.5), (100.0, 0.5)], lx, y);
        assert_eq!(runs.len(), 1);
        assert!((runs[0][1].0 - 10.0).abs() < 1e-12);
    }
}
