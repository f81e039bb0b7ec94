//! The elastic Brazilian disc against Hondros' closed form (`czfem::analytical::hondros`).
//!
//! Disc of `meshes/brazilian_disc.geo` (R = 25 mm, jaw arcs of half-angle α0 = 6°), radial pressure `p` on
//! `top_jaw` and `bottom_jaw`, supports `left`/`right` u_y = 0 and `top`/`bottom` u_x = 0 (symmetry points),
//! `insert = "none"` and `insert = "all"` with α = 1e3, at two mesh sizes: the committed
//! `meshes/brazilian_disc.msh` (h = 1 mm) and the `.geo` meshed by gmsh at h = 0.5 mm.
//!
//! Constant CST stresses are compared with the full-field series at the element centroids in strips of
//! half-width 2 mm around both diameters, away from the load arcs (|y| ≤ 0.8 R on the loaded diameter,
//! |x| ≤ 0.9 R on the other). Errors are the largest stress component error relative to the splitting
//! stress σ0 = 2P/(πDt), P = 2α0Rtp the Hondros load.
//!
//! Tolerances follow from the mesh size: the CST stress error at a centroid is O(h |∇σ|). On the loaded
//! diameter |∇σ| grows from ~σ0/R at the centre to ~10 σ0/R at ρ = 0.8, on the unloaded one it stays below
//! ~σ0/R; so the bounds are multiples K·h/R (loaded: RMS 6, max 22; unloaded: RMS 1, max 2). Measured
//! (both sizes, both insertions): loaded RMS 4.2–4.4 h/R, max ≈ 17 h/R (at ρ ≈ 0.8); unloaded RMS
//! 0.46–0.55 h/R, max 0.8–1.4 h/R. Halving h halves the loaded-diameter errors (first order).
//! The centre value σ_xx(0) comes from a least-squares fit `a + b x² + c y²` of the element stresses within
//! 0.2 R; it converges like h² to 2P/(πDt)·(sin 2α0 − α0)/α0 (−0.18 % at 1 mm, −0.05 % at 0.5 mm).
//! The interfaces at α = 1e3 change these errors in the fourth digit only.

mod common;

use common::*;
use czfem::analytical::hondros::HondrosDisc;
use std::f64::consts::PI;

const R: f64 = 0.025;
const T: f64 = 0.025;
const ALPHA0: f64 = 6.0 * PI / 180.0;
/// Hondros load (N).
const P: f64 = 1e4;

fn disc() -> HondrosDisc {
    HondrosDisc::from_load_hondros(R, T, ALPHA0, P).expect("valid disc")
}

fn case_text(mesh: &str, insert: &str) -> String {
    hondros_text(&root(), mesh, insert, disc().pressure())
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

/// The two meshes (label, nominal h in m, `[mesh]` table body).
const MESHES: [(&str, f64, &str); 2] = [
    (
        "h = 1 mm",
        1e-3,
        "file = \"../../../meshes/brazilian_disc.msh\"",
    ),
    (
        "h = 0.5 mm",
        5e-4,
        "file = \"../../../meshes/brazilian_disc.geo\"\nsize = 5e-4",
    ),
];

/// Errors of one run, relative to σ0.
#[derive(Debug, Clone, Copy)]
struct Errors {
    vertical_max: f64,
    vertical_rms: f64,
    horizontal_max: f64,
    horizontal_rms: f64,
    /// Centre σ_xx from a least-squares fit `a + b x² + c y²` (the symmetric quadratic) of the element
    /// stresses within 0.2 R of the centre, relative error of `a` against 2P/(πDt)·(sin 2α0 − α0)/α0.
    centre: f64,
    elements: (usize, usize),
}

fn errors(mesh: &str, insert: &str) -> Errors {
    let case = parse_case(&case_text(mesh, insert));
    let model = model_of(&case);
    let sol = solve(&model, &case);
    let d = disc();
    let s0 = 2.0 * P / (PI * 2.0 * R * T);
    let strip = 2e-3;
    let (mut vmax, mut vsum, mut vn) = (0.0f64, 0.0, 0usize);
    let (mut hmax, mut hsum, mut hn) = (0.0f64, 0.0, 0usize);
    // Normal equations of the symmetric quadratic fit σ_xx ≈ a + b x² + c y² over r < 0.2 R.
    let mut normal = nalgebra::Matrix3::<f64>::zeros();
    let mut rhs = nalgebra::Vector3::<f64>::zeros();
    for (t, s) in sol.stresses.iter().enumerate() {
        let x = model.triangle_coords(t);
        let c = [
            (x[0][0] + x[1][0] + x[2][0]) / 3.0,
            (x[0][1] + x[1][1] + x[2][1]) / 3.0,
        ];
        let on_vertical = c[0].abs() < strip && c[1].abs() <= 0.8 * R;
        let on_horizontal = c[1].abs() < strip && c[0].abs() <= 0.9 * R;
        if c[0].hypot(c[1]) < 0.2 * R {
            let area = czfem::element::triangle::signed_area(&x);
            let q = nalgebra::Vector3::new(1.0, (c[0] / R).powi(2), (c[1] / R).powi(2));
            normal += q * q.transpose() * area;
            rhs += q * (s[0] * area);
        }
        if !(on_vertical || on_horizontal) {
            continue;
        }
        let exact = d.field(c[0], c[1]).expect("centroid inside the disc");
        let e = [s[0] - exact.0, s[1] - exact.1, s[2] - exact.2]
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
            / s0;
        if on_vertical {
            vmax = vmax.max(e);
            vsum += e * e;
            vn += 1;
        }
        if on_horizontal {
            hmax = hmax.max(e);
            hsum += e * e;
            hn += 1;
        }
    }
    let centre_formula = d.centre_sigma_xx();
    let want = 2.0 * P / (PI * 2.0 * R * T) * ((2.0 * ALPHA0).sin() - ALPHA0) / ALPHA0;
    assert!((centre_formula - want).abs() < 1e-12 * want);
    Errors {
        vertical_max: vmax,
        vertical_rms: (vsum / vn as f64).sqrt(),
        horizontal_max: hmax,
        horizontal_rms: (hsum / hn as f64).sqrt(),
        centre: (normal.lu().solve(&rhs).expect("fit is well posed")[0] - want) / want,
        elements: (vn, hn),
    }
}

/// Error bounds as multiples of h/R (module documentation).
const K_LOADED_RMS: f64 = 6.0;
const K_LOADED_MAX: f64 = 22.0;
const K_UNLOADED_RMS: f64 = 1.0;
const K_UNLOADED_MAX: f64 = 2.0;
const K_CENTRE: f64 = 0.1;

#[test]
fn stresses_along_both_diameters_converge_to_hondros() {
    for insert in ["none", "all"] {
        let e: Vec<Errors> = MESHES.iter().map(|(_, _, m)| errors(m, insert)).collect();
        for ((label, h, _), e) in MESHES.iter().zip(&e) {
            let hr = h / R;
            println!(
                "insert = {insert}, {label}: loaded diameter max {:.4} rms {:.4} σ0 ({} elements); unloaded \
                 diameter max {:.4} rms {:.4} σ0 ({} elements); centre σ_xx {:+.5} relative; as multiples \
                 of h/R: {:.2} {:.2} {:.2} {:.2} {:.3}",
                e.vertical_max,
                e.vertical_rms,
                e.elements.0,
                e.horizontal_max,
                e.horizontal_rms,
                e.elements.1,
                e.centre,
                e.vertical_max / hr,
                e.vertical_rms / hr,
                e.horizontal_max / hr,
                e.horizontal_rms / hr,
                e.centre.abs() / hr
            );
            for (name, value, k) in [
                ("loaded max", e.vertical_max, K_LOADED_MAX),
                ("loaded rms", e.vertical_rms, K_LOADED_RMS),
                ("unloaded max", e.horizontal_max, K_UNLOADED_MAX),
                ("unloaded rms", e.horizontal_rms, K_UNLOADED_RMS),
                ("centre", e.centre.abs(), K_CENTRE),
            ] {
                assert!(
                    value < k * hr,
                    "insert = {insert}, {label}: {name} error {value:.4} above {k} h/R = {:.4}",
                    k * hr
                );
            }
        }
        // Convergence: halving h halves the loaded-diameter errors (first order), does not increase the
        // small unloaded-diameter maximum and cuts the centre error by more than half (second order).
        let (coarse, fine) = (e[0], e[1]);
        for (name, a, b, factor) in [
            ("loaded max", coarse.vertical_max, fine.vertical_max, 0.65),
            ("loaded rms", coarse.vertical_rms, fine.vertical_rms, 0.65),
            (
                "unloaded rms",
                coarse.horizontal_rms,
                fine.horizontal_rms,
                0.8,
            ),
            (
                "unloaded max",
                coarse.horizontal_max,
                fine.horizontal_max,
                1.0,
            ),
            ("centre", coarse.centre.abs(), fine.centre.abs(), 0.5),
        ] {
            assert!(
                b < factor * a,
                "insert = {insert}: {name} error {a:.4} → {b:.4} (must fall below ×{factor})"
            );
        }
    }
}
