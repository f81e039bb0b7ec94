//! Patch tests of the elastic pipeline (case → model → assembly → LU → path step).
//!
//! - Continuous CST meshes (`insert = "none"`) reproduce homogeneous stress states exactly (to round-off):
//!   uniaxial and biaxial tension (traction loads, roller supports), a pressure patch on straight faces and a
//!   pure-shear patch held only against rigid-body motion; plane stress and plane strain.
//! - With interfaces on every edge the error with respect to the continuum falls like 1/α.
//! - A single straight interface under uniform tension opens by exactly σ/k_n and under shear slips by τ/k_s.
//!
//! Tolerances: "round-off" means `1e-11` relative to the largest displacement and `1e-9` relative to the
//! applied stress. The direct solve of these small systems loses a few of the 16 digits; the measured
//! errors are 1e-15 to 5e-14, so the bounds leave a margin of more than 100.

mod common;

use common::*;
use czfem::law::elastic::Analysis;

const E: f64 = 5e9;
const NU: f64 = 0.25;
const T: f64 = 0.02;

/// Case text for the generated block: bulk `rock`, elastic interfaces with stiffness factor `alpha`.
fn block_case(analysis: &str, insert: &str, alpha: f64, bcs: &str) -> String {
    format!(
        r#"
[mesh]
file = "generated.msh"   # not read: the tests build the mesh

[analysis]
type = "{analysis}"
thickness = {T}

[materials.rock]
young = {E:e}
poisson = {NU}

[materials.rock.cohesive]
law = "elastic"
stiffness = {{ alpha = {alpha:e} }}

[regions]
block = "rock"

[interfaces]
insert = {insert}

{bcs}

[control]
mode = "load"
load_steps = 1
target_load_factor = 1.0
"#
    )
}

/// Homogeneous displacement `u = ε·x` plus an infinitesimal rotation `ω` about the origin.
fn homogeneous(strain: [f64; 3], omega: f64, x: [f64; 2]) -> [f64; 2] {
    let g = 0.5 * strain[2];
    [
        strain[0] * x[0] + (g - omega) * x[1],
        (g + omega) * x[0] + strain[1] * x[1],
    ]
}

/// Largest displacement error relative to the largest exact displacement, and largest stress error
/// relative to `scale`, of a solution against the homogeneous state `(stress, ω)`.
fn patch_errors(
    model: &czfem::model::Model,
    sol: &Solution,
    stress: [f64; 3],
    strain: [f64; 3],
    omega: f64,
    scale: f64,
) -> (f64, f64) {
    let mut du: f64 = 0.0;
    let mut umax: f64 = 0.0;
    for (n, x) in model.mesh.coords.iter().enumerate() {
        let w = homogeneous(strain, omega, *x);
        for (c, wc) in w.iter().enumerate() {
            du = du.max((sol.u[2 * n + c] - wc).abs());
            umax = umax.max(wc.abs());
        }
    }
    let ds = max_abs(
        sol.stresses
            .iter()
            .flat_map(|s| (0..3).map(move |c| s[c] - stress[c])),
    );
    (du / umax, ds / scale)
}

fn analyses() -> [(Analysis, &'static str); 2] {
    [
        (Analysis::PlaneStress, "plane_stress"),
        (Analysis::PlaneStrain, "plane_strain"),
    ]
}

#[test]
fn uniaxial_tension_is_exact() {
    let (lx, ly, s) = (0.06, 0.04, 1.5e6);
    let mesh = block(6, 4, lx, ly, Diagonal::Alternating, 0.2, 1);
    let bcs = format!(
        r#"
[[supports]]
group = "left"
x = 0.0
[[supports]]
group = "origin"
y = 0.0
[[loads]]
group = "right"
type = "traction"
value = [{s:e}, 0.0]
"#
    );
    for (analysis, name) in analyses() {
        let case = parse_case(&block_case(name, "\"none\"", 1e3, &bcs));
        let model = model_on(&case, &mesh);
        let sol = solve(&model, &case);
        let stress = [s, 0.0, 0.0];
        let strain = strain_of(analysis, E, NU, stress);
        let (eu, es) = patch_errors(&model, &sol, stress, strain, 0.0, s);
        println!("uniaxial {name}: displacement error {eu:.2e}, stress error {es:.2e}");
        assert!(eu < 1e-11 && es < 1e-9, "{name}: {eu:e}, {es:e}");
        // The left face reacts the applied force (the force of the support on the body, along −x).
        let rx = group_force(&model, &sol, "left", 0);
        assert!(
            (rx + s * ly * T).abs() < 1e-9 * s * ly * T,
            "{name}: reaction {rx} N"
        );
    }
}

#[test]
fn biaxial_tension_is_exact() {
    let (lx, ly, sx, sy) = (0.05, 0.03, 2e6, -0.7e6);
    let mesh = block(5, 5, lx, ly, Diagonal::Main, 0.22, 2);
    let bcs = format!(
        r#"
[[supports]]
group = "left"
x = 0.0
[[supports]]
group = "bottom"
y = 0.0
[[loads]]
group = "right"
type = "traction"
value = [{sx:e}, 0.0]
[[loads]]
group = "top"
type = "traction"
value = [0.0, {sy:e}]
"#
    );
    for (analysis, name) in analyses() {
        let case = parse_case(&block_case(name, "\"none\"", 1e3, &bcs));
        let model = model_on(&case, &mesh);
        let sol = solve(&model, &case);
        let stress = [sx, sy, 0.0];
        let strain = strain_of(analysis, E, NU, stress);
        let (eu, es) = patch_errors(&model, &sol, stress, strain, 0.0, sx);
        println!("biaxial {name}: displacement error {eu:.2e}, stress error {es:.2e}");
        assert!(eu < 1e-11 && es < 1e-9, "{name}: {eu:e}, {es:e}");
    }
}

/// Pressure (positive pushing into the body) on straight faces of a continuous mesh: the load's normal must
/// point out of the body on every segment, whichever triangle owns the segment's first node.
#[test]
fn pressure_patch_is_exact() {
    let (lx, ly, p) = (0.04, 0.04, 3e6);
    let mesh = block(4, 6, lx, ly, Diagonal::Alternating, 0.2, 3);
    // The same mesh with every boundary segment reversed (clockwise) and the triangles' corners rotated, so
    // that the first corner of a triangle is often a boundary node: the outward normal must not depend on
    // the segment orientation nor on the corner order.
    let mut reoriented = mesh.clone();
    for c in &mut reoriented.curves {
        c.edges.iter_mut().for_each(|e| e.reverse());
        c.edges.reverse();
    }
    for (t, tri) in reoriented.triangles.iter_mut().enumerate() {
        tri.rotate_left(t % 3);
    }
    let bcs = format!(
        r#"
[[supports]]
group = "left"
x = 0.0
[[supports]]
group = "bottom"
y = 0.0
[[loads]]
group = "right"
type = "pressure"
pressure = {p:e}
[[loads]]
group = "top"
type = "pressure"
pressure = {p:e}
"#
    );
    for (analysis, name) in analyses() {
        for (insert, mesh) in [
            ("\"none\"", &mesh),
            ("\"all\"", &mesh),
            ("\"none\"", &reoriented),
            ("\"all\"", &reoriented),
        ] {
            let case = parse_case(&block_case(name, insert, 1e3, &bcs));
            let model = model_on(&case, mesh);
            let sol = solve(&model, &case);
            let stress = [-p, -p, 0.0];
            let strain = strain_of(analysis, E, NU, stress);
            let (eu, es) = patch_errors(&model, &sol, stress, strain, 0.0, p);
            println!("pressure {name} insert {insert}: displacement error {eu:.2e}, stress error {es:.2e}");
            if insert == "\"none\"" {
                assert!(eu < 1e-11 && es < 1e-9, "{name}: {eu:e}, {es:e}");
            } else {
                // Interfaces add an O(1/α) compliance; the loads must still push inwards.
                assert!(eu < 1e-2 && es < 1e-2, "{name} laced: {eu:e}, {es:e}");
            }
        }
    }
}

/// Pure shear by tractions on all four faces, held only against rigid-body motion (origin pinned, u_x of the
/// top-right corner held): statically determinate, so the supports react nothing and `u = (0, γ x)`.
#[test]
fn shear_patch_is_exact() {
    let (lx, ly, tau) = (0.05, 0.03, 1e6);
    let mesh = block(5, 4, lx, ly, Diagonal::Alternating, 0.2, 4);
    let bcs = format!(
        r#"
[[supports]]
group = "origin"
x = 0.0
y = 0.0
[[supports]]
group = "top_right"
x = 0.0
[[loads]]
group = "right"
type = "traction"
value = [0.0, {tau:e}]
[[loads]]
group = "left"
type = "traction"
value = [0.0, {m:e}]
[[loads]]
group = "top"
type = "traction"
value = [{tau:e}, 0.0]
[[loads]]
group = "bottom"
type = "traction"
value = [{m:e}, 0.0]
"#,
        m = -tau
    );
    for (analysis, name) in analyses() {
        let case = parse_case(&block_case(name, "\"none\"", 1e3, &bcs));
        let model = model_on(&case, &mesh);
        let sol = solve(&model, &case);
        let stress = [0.0, 0.0, tau];
        let strain = strain_of(analysis, E, NU, stress);
        // u_x(lx, ly) = (γ/2 − ω) ly = 0
        let omega = 0.5 * strain[2];
        let (eu, es) = patch_errors(&model, &sol, stress, strain, omega, tau);
        println!("shear {name}: displacement error {eu:.2e}, stress error {es:.2e}");
        // The homogeneous field (with the supports' values) is only possible when the supports react
        // nothing, so exactness also shows the loads are self-equilibrated as assembled.
        assert!(eu < 1e-11 && es < 1e-9, "{name}: {eu:e}, {es:e}");
    }
}

/// Interfaces on every edge of an irregular mesh: the displacement and stress errors against the exact
/// homogeneous state fall like 1/α (α = k_n h / E).
#[test]
fn laced_error_falls_like_one_over_alpha() {
    let (lx, ly, s) = (0.08, 0.04, 1e6);
    let mesh = block(8, 4, lx, ly, Diagonal::Alternating, 0.2, 5);
    let bcs = format!(
        r#"
[[supports]]
group = "left"
x = 0.0
[[supports]]
group = "origin"
y = 0.0
[[loads]]
group = "right"
type = "traction"
value = [{s:e}, 0.0]
"#
    );
    let stress = [s, 0.0, 0.0];
    let strain = strain_of(Analysis::PlaneStress, E, NU, stress);
    let alphas = [1e2, 1e3, 1e4, 1e5];
    let mut errors = Vec::new();
    for &alpha in &alphas {
        let case = parse_case(&block_case("plane_stress", "\"all\"", alpha, &bcs));
        let model = model_on(&case, &mesh);
        assert_eq!(model.mesh.coords.len(), 3 * mesh.triangles.len());
        let sol = solve(&model, &case);
        let (eu, es) = patch_errors(&model, &sol, stress, strain, 0.0, s);
        println!(
            "α = {alpha:.0e}: displacement error {eu:.4e} (×α = {:.4}), stress error {es:.4e} (×α = {:.4})",
            eu * alpha,
            es * alpha
        );
        errors.push((eu, es));
    }
    for k in 0..alphas.len() - 1 {
        for (name, a, b) in [
            ("displacement", errors[k].0, errors[k + 1].0),
            ("stress", errors[k].1, errors[k + 1].1),
        ] {
            let ratio = a / b;
            // First order in 1/α: the ratio is 10 up to the O(1/α) correction of the coarsest pair.
            assert!(
                (ratio - 10.0).abs() < 0.5,
                "{name} error ratio {ratio} between α = {:e} and {:e}",
                alphas[k],
                alphas[k + 1]
            );
        }
    }
}

fn single_interface_case(kn: f64, ks: f64, bcs: &str) -> String {
    format!(
        r#"
[mesh]
file = "../../../meshes/single_interface.geo"
size = 0.25

[analysis]
type = "plane_stress"
thickness = {T}

[materials.rock]
young = {E:e}
poisson = {NU}

[materials.rock.cohesive]
law = "elastic"
stiffness = {{ kn = {kn:e}, ks = {ks:e} }}

[regions]
left_block = "rock"
right_block = "rock"

[interfaces]
insert = {{ curves = ["interface"] }}

{bcs}

[control]
mode = "load"
load_steps = 1
target_load_factor = 1.0
"#
    )
}

/// Jumps right − left (global components) of every interface point: `(Δu_x, Δu_y)` (m).
fn right_minus_left(model: &czfem::model::Model, sol: &Solution) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for f in &model.mesh.interfaces {
        for k in 0..2 {
            let (a, b) = (f.nodes[k], f.nodes[2 + k]);
            let sign = if model.mesh.coords[a][0] == 1.0 {
                // side A is the left block when A's triangle lies at x < 1
                let ta = f.triangles[0];
                let cx: f64 = model.mesh.triangles[ta]
                    .iter()
                    .map(|&n| model.mesh.coords[n][0])
                    .sum::<f64>()
                    / 3.0;
                if cx < 1.0 {
                    1.0
                } else {
                    -1.0
                }
            } else {
                panic!("interface node off the line x = 1")
            };
            out.push([0, 1].map(|c| sign * (sol.u[2 * b + c] - sol.u[2 * a + c])));
        }
    }
    out
}

#[test]
fn single_interface_opens_by_sigma_over_kn() {
    let (kn, ks, s) = (2e12, 7e11, 1.2e6);
    let bcs = format!(
        r#"
[[supports]]
group = "left_face"
x = 0.0
[[supports]]
group = "origin"
y = 0.0
[[loads]]
group = "right_face"
type = "traction"
value = [{s:e}, 0.0]
"#
    );
    let case = parse_case(&single_interface_case(kn, ks, &bcs));
    let model = model_of(&case);
    assert_eq!(
        model.mesh.interfaces.len(),
        4,
        "h = 0.25: four interface segments"
    );
    let sol = solve(&model, &case);
    let expected = s / kn;
    for (i, j) in sol.jumps.iter().enumerate() {
        for (k, jk) in j.iter().enumerate() {
            assert!(
                (jk[0] - expected).abs() < 1e-12 * expected,
                "interface {i} point {k}: opening {} vs σ/k_n = {expected}",
                jk[0]
            );
            assert!(jk[1].abs() < 1e-12 * expected, "slip {}", jk[1]);
            assert!((sol.tractions[i][k][0] - s).abs() < 1e-9 * s);
        }
    }
    for d in right_minus_left(&model, &sol) {
        assert!((d[0] - expected).abs() < 1e-12 * expected && d[1].abs() < 1e-12 * expected);
    }
    // Right face: two unit blocks in series with the spring.
    let ux = curve_mean(&model, &sol.u, "right_face", 0);
    let want = 2.0 * s / E + s / kn;
    assert!((ux - want).abs() < 1e-12 * want, "{ux} vs {want}");
}

/// Pure shear τ (tractions on all faces): the interface slips by τ/k_s and does not open.
#[test]
fn single_interface_slips_by_tau_over_ks() {
    let (kn, ks, tau) = (2e12, 7e11, 0.8e6);
    let bcs = format!(
        r#"
[[supports]]
group = "left_face"
x = 0.0
[[supports]]
group = "origin"
y = 0.0
[[loads]]
group = "right_face"
type = "traction"
value = [0.0, {tau:e}]
[[loads]]
group = "left_face"
type = "traction"
value = [0.0, {m:e}]
[[loads]]
group = "top_face"
type = "traction"
value = [{tau:e}, 0.0]
[[loads]]
group = "bottom_face"
type = "traction"
value = [{m:e}, 0.0]
"#,
        m = -tau
    );
    let case = parse_case(&single_interface_case(kn, ks, &bcs));
    let model = model_of(&case);
    let sol = solve(&model, &case);
    let expected = tau / ks;
    for (i, j) in sol.jumps.iter().enumerate() {
        for (k, jk) in j.iter().enumerate() {
            assert!(
                (jk[1].abs() - expected).abs() < 1e-12 * expected,
                "interface {i} point {k}: slip {} vs τ/k_s = {expected}",
                jk[1]
            );
            assert!(jk[0].abs() < 1e-12 * expected, "opening {}", jk[0]);
            assert!((sol.tractions[i][k][1].abs() - tau).abs() < 1e-9 * tau);
        }
    }
    for d in right_minus_left(&model, &sol) {
        assert!(
            (d[1] - expected).abs() < 1e-12 * expected && d[0].abs() < 1e-12 * expected,
            "right − left jump {d:?} vs (0, {expected})"
        );
    }
    // The blocks shear uniformly: σ_xy = τ in every triangle.
    for s in &sol.stresses {
        assert!((s[2] - tau).abs() < 1e-9 * tau && s[0].abs() < 1e-9 * tau);
    }
}
