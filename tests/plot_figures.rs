//! The figure writers: each makes a decodable, non-blank PNG of the requested size, atomically, and refuses
//! bad input with a typed error. Set `CZFEM_FIGURE_DIR` to keep copies of the figures for inspection.

use std::path::{Path, PathBuf};

use czfem::analytical::bar::{BarParams, CohesiveBar, SofteningShape};
use czfem::output::plot::{
    crack_pattern, error_bar_plot, line_plot, CrackKind, CrackPatternSpec, ErrorBarLayout,
    ErrorBarPoint, ErrorBarSeries, ErrorBarSpec, PlotError, PlotSpec, RGBColor, Series, Style,
    SHEAR_COLOR, SOFTENING_COLOR, TENSION_COLOR,
};

/// Decodes `path`, checks its size, and returns the pixels.
fn decode(path: &Path, size: (u32, u32)) -> image::RgbImage {
    let bytes = std::fs::read(path).expect("the figure exists");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
        .expect("the PNG decodes")
        .to_rgb8();
    assert_eq!(img.dimensions(), size);
    img
}

/// Fraction of non-white pixels in the central part of the image (where the plotting area is).
fn ink(img: &image::RgbImage) -> f64 {
    let (w, h) = img.dimensions();
    let (mut n, mut total) = (0usize, 0usize);
    for y in h / 5..4 * h / 5 {
        for x in w / 5..4 * w / 5 {
            total += 1;
            if img.get_pixel(x, y).0 != [255, 255, 255] {
                n += 1;
            }
        }
    }
    n as f64 / total as f64
}

/// Number of pixels within a small distance of `c` left of `x_max` (px).
fn pixels_of(img: &image::RgbImage, c: RGBColor, x_max: u32) -> usize {
    img.enumerate_pixels()
        .filter(|(x, _, _)| *x < x_max)
        .map(|(_, _, p)| p)
        .filter(|p| {
            let d = |a: u8, b: u8| (i32::from(a) - i32::from(b)).abs();
            d(p.0[0], c.0) + d(p.0[1], c.1) + d(p.0[2], c.2) < 30
        })
        .count()
}

/// The only entries of the directory are the expected figures: no temporary file is left behind.
fn only_files(dir: &Path, names: &[&str]) {
    let mut found: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    found.sort();
    let mut want: Vec<String> = names.iter().map(|s| s.to_string()).collect();
    want.sort();
    assert_eq!(found, want);
}

fn keep(path: &Path) {
    keep_as(path, &path.file_name().unwrap().to_string_lossy());
}

fn keep_as(path: &Path, name: &str) {
    if let Some(dir) = std::env::var_os("CZFEM_FIGURE_DIR") {
        let dir = PathBuf::from(dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::copy(path, dir.join(name)).unwrap();
    }
}

fn snap_back_curve(length: f64) -> Vec<(f64, f64)> {
    let bar = CohesiveBar::new(BarParams {
        length,
        area: 2.5e-3,
        youngs_modulus: 5e9,
        normal_stiffness: 2.5e12,
        tensile_strength: 2e6,
        fracture_energy: 20.0,
        softening: SofteningShape::Bilinear,
        elastic_interfaces: 0,
        elastic_stiffness: 0.0,
    })
    .unwrap();
    bar.curve(400)
        .into_iter()
        .map(|(u, f)| (1e3 * u, 1e-3 * f))
        .collect()
}

#[test]
fn line_plot_draws_snap_back_curves() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("load_displacement.png");
    let mut spec = PlotSpec::new(
        "Bar with one cohesive crack (bilinear softening)",
        "end displacement u (mm)",
        "force F (kN)",
    );
    spec.series = vec![
        Series::new("L = 20 mm", snap_back_curve(0.02), Style::Line),
        Series::new("L = 100 mm (snap-back)", snap_back_curve(0.1), Style::Line),
        Series::new(
            "computed",
            snap_back_curve(0.1).into_iter().step_by(25).collect(),
            Style::Markers,
        ),
    ];
    line_plot(&path, &spec).unwrap();
    let img = decode(&path, (1200, 800));
    assert!(ink(&img) > 0.01, "ink {}", ink(&img));
    only_files(dir.path(), &["load_displacement.png"]);
    keep(&path);

    // Overwrites atomically; log axes, explicit (clipping) ranges, a custom colour and size.
    let mut spec = PlotSpec::new("Log axes", "h (mm)", "error (-)");
    spec.series = vec![
        Series::new(
            "rate 2",
            (1..=6)
                .map(|i| (f64::from(i), 0.01 * f64::from(i * i)))
                .collect(),
            Style::LineMarkers,
        )
        .with_color(RGBColor(0, 0, 0)),
        Series::new("", vec![(0.5, 1.0), (20.0, 1e-3)], Style::Line),
    ];
    spec.log_x = true;
    spec.log_y = true;
    spec.y_range = Some((1e-3, 1.0));
    spec.size = (900, 600);
    line_plot(&path, &spec).unwrap();
    assert!(ink(&decode(&path, (900, 600))) > 0.005);
    only_files(dir.path(), &["load_displacement.png"]);
    keep_as(&path, "log_axes.png");
}

#[test]
fn degenerate_but_valid_data_is_drawn() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("flat.png");
    for points in [
        vec![(1.0, 2.0)],                         // one point
        vec![(0.0, 5.0), (1.0, 5.0), (2.0, 5.0)], // zero-width y range
        vec![(3.0, 0.0), (3.0, 1.0)],             // zero-width x range
        vec![(1e-9, 1e-12), (2e-9, 3e-12)],       // tiny values
        vec![(1e-20, 1e-20), (2e-20, 3e-20)],     // spans below f64::EPSILON
        vec![(-1e300, 1e300), (1e300, -1e300)],   // huge values
    ] {
        let mut spec = PlotSpec::new("degenerate", "x (m)", "y (m)");
        spec.series = vec![Series::new("s", points.clone(), Style::Line)];
        line_plot(&path, &spec).unwrap_or_else(|e| panic!("{points:?}: {e}"));
        assert!(ink(&decode(&path, (1200, 800))) > 0.001, "{points:?}");
    }
}

#[test]
fn line_plot_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.png");
    let spec_with = |points: Vec<(f64, f64)>| {
        let mut s = PlotSpec::new("t", "x", "y");
        s.series = vec![Series::new("s", points, Style::Line)];
        s
    };
    let err = |spec: &PlotSpec, p: &Path| line_plot(p, spec).unwrap_err();

    assert!(matches!(
        err(&PlotSpec::new("t", "x", "y"), &path),
        PlotError::Empty { .. }
    ));
    assert!(matches!(
        err(&spec_with(vec![]), &path),
        PlotError::Empty { .. }
    ));
    match err(&spec_with(vec![(0.0, 1.0), (1.0, f64::NAN)]), &path) {
        PlotError::NonFinite { index, what, .. } => {
            assert_eq!(index, 1);
            assert!(what.contains("`s`"));
        }
        other => panic!("{other}"),
    }
    assert!(matches!(
        err(&spec_with(vec![(f64::INFINITY, 1.0)]), &path),
        PlotError::NonFinite { .. }
    ));
    let mut log = spec_with(vec![(1.0, 1.0), (2.0, 0.0)]);
    log.log_y = true;
    assert!(matches!(
        err(&log, &path),
        PlotError::NonPositiveOnLogAxis {
            axis: "y",
            index: 1,
            ..
        }
    ));
    let mut range = spec_with(vec![(1.0, 1.0)]);
    range.x_range = Some((2.0, 2.0));
    assert!(matches!(
        err(&range, &path),
        PlotError::InvalidRange { axis: "x", .. }
    ));
    let mut size = spec_with(vec![(1.0, 1.0)]);
    size.size = (10, 800);
    assert!(matches!(err(&size, &path), PlotError::InvalidSize { .. }));
    let good = spec_with(vec![(1.0, 1.0), (2.0, 3.0)]);
    assert!(matches!(
        err(&good, &dir.path().join("figure.svg")),
        PlotError::NotPng { .. }
    ));
    assert!(matches!(
        err(&good, &dir.path().join("missing/figure.png")),
        PlotError::Io { .. }
    ));
    // Nothing was written, not even a temporary file.
    only_files(dir.path(), &[]);
}

fn study(offset: f64, spread: f64) -> Vec<ErrorBarPoint> {
    [8.0, 4.0, 2.0, 1.0, 0.5]
        .iter()
        .map(|&h: &f64| {
            let mean = offset * (1.0 + 0.1 * h.sqrt());
            ErrorBarPoint {
                x: h,
                mean,
                min: mean * (1.0 - spread * h / 8.0),
                max: mean * (1.0 + 1.5 * spread * h / 8.0),
            }
        })
        .collect()
}

#[test]
fn error_bar_plots_in_both_layouts() {
    let dir = tempfile::tempdir().unwrap();
    let quantities = [
        ErrorBarSeries {
            label: "peak load".into(),
            y_label: "peak load (kN)".into(),
            points: study(12.0, 0.1),
            color: None,
        },
        ErrorBarSeries {
            label: "dissipated energy".into(),
            y_label: "dissipated energy (J)".into(),
            points: study(0.8, 0.2),
            color: None,
        },
    ];
    for (name, layout, log_x, n) in [
        ("conv_axes.png", ErrorBarLayout::TwoAxes, false, 2),
        ("conv_panels.png", ErrorBarLayout::TwoPanels, true, 2),
        ("conv_single.png", ErrorBarLayout::TwoAxes, true, 1),
    ] {
        let path = dir.path().join(name);
        let spec = ErrorBarSpec {
            title: "Brazilian disc: mesh convergence (5 seeds per size)".into(),
            x_label: "element size h (mm)".into(),
            quantities: quantities[..n].to_vec(),
            layout,
            log_x,
            size: (1200, 800),
        };
        error_bar_plot(&path, &spec).unwrap();
        let img = decode(&path, (1200, 800));
        assert!(ink(&img) > 0.005, "{name}: ink {}", ink(&img));
        keep(&path);
    }
    only_files(
        dir.path(),
        &["conv_axes.png", "conv_panels.png", "conv_single.png"],
    );
}

#[test]
fn error_bar_plot_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.png");
    let q = |points: Vec<ErrorBarPoint>| ErrorBarSeries {
        label: "q".into(),
        y_label: "q (-)".into(),
        points,
        color: None,
    };
    let spec = |qs: Vec<ErrorBarSeries>, log_x: bool| ErrorBarSpec {
        title: "t".into(),
        x_label: "x".into(),
        quantities: qs,
        layout: ErrorBarLayout::TwoAxes,
        log_x,
        size: (1200, 800),
    };
    let p = |x, mean, min, max| ErrorBarPoint { x, mean, min, max };
    let run = |s: ErrorBarSpec| error_bar_plot(&path, &s).unwrap_err();
    assert!(matches!(run(spec(vec![], false)), PlotError::Empty { .. }));
    assert!(matches!(
        run(spec(vec![q(vec![])], false)),
        PlotError::Empty { .. }
    ));
    assert!(matches!(
        run(spec(vec![q(study(1.0, 0.1)); 3], false)),
        PlotError::QuantityCount { count: 3, .. }
    ));
    assert!(matches!(
        run(spec(vec![q(vec![p(1.0, 2.0, 2.5, 3.0)])], false)),
        PlotError::UnorderedErrorBar { index: 0, .. }
    ));
    assert!(matches!(
        run(spec(vec![q(vec![p(1.0, f64::NAN, 0.0, 1.0)])], false)),
        PlotError::NonFinite { .. }
    ));
    assert!(matches!(
        run(spec(vec![q(vec![p(0.0, 1.0, 0.5, 2.0)])], true)),
        PlotError::NonPositiveOnLogAxis { axis: "x", .. }
    ));
    only_files(dir.path(), &[]);
}

/// A 50 mm disc outline and a fan of interfaces of the three kinds.
fn disc_pattern() -> CrackPatternSpec {
    let r = 0.025;
    let n = 96;
    let at = |i: usize, rr: f64| {
        let a = i as f64 * std::f64::consts::TAU / n as f64;
        (rr * a.cos(), rr * a.sin())
    };
    let outline = (0..n).map(|i| [at(i, r), at(i + 1, r)]).collect();
    let mut cracks = Vec::new();
    // A vertical tension crack along the loaded diameter, shear cracks near the platens, softening around.
    for k in 0..20 {
        let y0 = -0.9 * r + k as f64 * 0.09 * r;
        let wiggle = 0.0008 * (k as f64 * 1.7).sin();
        cracks.push(([(wiggle, y0), (-wiggle, y0 + 0.09 * r)], CrackKind::Tension));
        cracks.push((
            [(0.002 + wiggle, y0), (0.003, y0 + 0.09 * r)],
            CrackKind::Softening,
        ));
    }
    for s in [-1.0, 1.0] {
        for k in 0..4 {
            let d = 0.002 * k as f64;
            cracks.push((
                [(-0.004 + d, s * 0.021), (-0.001 + d, s * 0.0235)],
                CrackKind::Shear,
            ));
            cracks.push((
                [(0.004 - d, s * 0.021), (0.001 - d, s * 0.0235)],
                CrackKind::Shear,
            ));
        }
    }
    CrackPatternSpec {
        title: "Brazilian disc: crack pattern at the end of the run".into(),
        outline,
        cracks,
        size: (1200, 800),
    }
}

#[test]
fn crack_pattern_keeps_the_shape_and_colours() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cracks.png");
    let spec = disc_pattern();
    crack_pattern(&path, &spec).unwrap();
    let img = decode(&path, (1200, 800));
    assert!(ink(&img) > 0.005);
    for c in [TENSION_COLOR, SHEAR_COLOR, SOFTENING_COLOR] {
        assert!(pixels_of(&img, c, 850) > 50, "colour {c:?} drawn");
    }
    keep(&path);
    only_files(dir.path(), &["cracks.png"]);

    // An intact specimen (no cracks) is a valid picture too.
    let mut intact = spec.clone();
    intact.cracks.clear();
    crack_pattern(&path, &intact).unwrap();
    // Left of the legend strip (which keeps its red sample, "Tension (0)").
    assert_eq!(
        pixels_of(&decode(&path, (1200, 800)), TENSION_COLOR, 850),
        0
    );
}

#[test]
fn crack_pattern_has_equal_scales() {
    // A wide 100 mm × 40 mm specimen with a 10 mm tension-crack ring in it: the ring must come out round
    // whatever the image proportions.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("aspect.png");
    let (a, b) = (0.05, 0.02);
    let corners = [(-a, -b), (a, -b), (a, b), (-a, b)];
    let n = 120;
    let ring = |i: usize| {
        let t = i as f64 * std::f64::consts::TAU / n as f64;
        (0.01 * t.cos(), 0.01 * t.sin())
    };
    for size in [(1200, 800), (700, 900)] {
        let spec = CrackPatternSpec {
            title: "aspect".into(),
            outline: (0..4).map(|i| [corners[i], corners[(i + 1) % 4]]).collect(),
            cracks: (0..n)
                .map(|i| ([ring(i), ring(i + 1)], CrackKind::Tension))
                .collect(),
            size,
        };
        crack_pattern(&path, &spec).unwrap();
        let img = decode(&path, size);
        let (mut x0, mut x1, mut y0, mut y1) = (u32::MAX, 0, u32::MAX, 0);
        let c = TENSION_COLOR;
        let d = |u: u8, v: u8| (i32::from(u) - i32::from(v)).abs();
        for (x, y, p) in img.enumerate_pixels() {
            // Ring pixels; the legend sample sits in the right-hand strip, excluded.
            let red = d(p.0[0], c.0) + d(p.0[1], c.1) + d(p.0[2], c.2) < 30;
            if red && f64::from(x) < 0.7 * f64::from(size.0) {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
        assert!(x1 > x0 && y1 > y0, "{size:?}: ring drawn");
        let (w, h) = (f64::from(x1 - x0), f64::from(y1 - y0));
        assert!(w > 20.0, "{size:?}: ring {w} px wide");
        assert!((w - h).abs() <= 3.0, "{size:?}: ring {w} × {h} px");
        keep(&path);
    }
}

#[test]
fn crack_pattern_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.png");
    let mut spec = disc_pattern();
    spec.outline.clear();
    assert!(matches!(
        crack_pattern(&path, &spec),
        Err(PlotError::Empty { .. })
    ));
    let mut spec = disc_pattern();
    spec.cracks[3].0[1].1 = f64::NAN;
    match crack_pattern(&path, &spec) {
        Err(PlotError::NonFinite { index, .. }) => assert_eq!(index, 3),
        other => panic!("{other:?}"),
    }
    let mut spec = disc_pattern();
    spec.size = (100, 100);
    assert!(matches!(
        crack_pattern(&path, &spec),
        Err(PlotError::InvalidSize { .. })
    ));
    only_files(dir.path(), &[]);
}
