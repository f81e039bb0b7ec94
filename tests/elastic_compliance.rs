//! Artificial compliance of elastic interfaces on every edge: a block in uniaxial tension σ.
//!
//! Under a homogeneous stress σ every interface `i` (length `L_i`, normal `n_i`) would carry the traction
//! `t_i = σ n_i` and store `½ L_i t (t_n²/k_n + t_s²/k_s)`; with `k_n = αE/L_i`, `k_s = αG/L_i` the ratio of
//! the interface energy to the bulk energy `½ σ²/E · A t` is
//!
//! `c_u = Σ_i L_i² (t_n,i²/E + t_s,i²/G) / (α A σ²/E)`,
//!
//! and the measured modulus is `E_eff = E/(1 + c)` with `c` the measured compliance ratio.
//!
//! - The homogeneous stress field with these tractions is statically admissible (it balances the loads at
//!   every node copy), so by the complementary-energy principle of the discrete system `c ≤ c_u` on any
//!   mesh, with equality where the homogeneous field is also compatible.
//! - Structured pattern (square cells of side h, every cell cut by its anti-diagonal, `n_x` cells along the
//!   load): the jumps of parallel interfaces are equal and cancel around every node, so the homogeneous
//!   field is exact. Vertical interfaces (`n_x − 1` per row) carry `(σ, 0)`, horizontal ones nothing,
//!   diagonals (length √2 h) `t_n = σ/2`, `|t_s| = σ/2`, hence
//!   `E_eff/E = 1/(1 + [(n_x − 1)/n_x + (1 + E/G)/2]/α)`, matched to round-off (1e-10 on E_eff/E).
//! - Unstructured (gmsh) mesh: the measured ratio lies below the bound and is compared with the series
//!   estimate `1/(1 + √3/α)` (which treats k_s like k_n); an isotropic edge population of an equilateral
//!   mesh gives `c ≈ (√3/4)(3 + E/G)/α` instead (2.38/α at ν = 0.25).

mod common;

use common::*;
use czfem::model::Model;

const E: f64 = 5e9;
const NU: f64 = 0.25;
const T: f64 = 0.02;

fn g_modulus() -> f64 {
    E / (2.0 * (1.0 + NU))
}

fn case_text(mesh_file: &str, size: Option<f64>, insert: &str, alpha: f64, bcs: &str) -> String {
    let size = size.map_or(String::new(), |h| format!("size = {h:e}"));
    format!(
        r#"
[mesh]
file = "{mesh_file}"
{size}

[analysis]
type = "plane_stress"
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
insert = "{insert}"

{bcs}

[control]
mode = "load"
load_steps = 1
target_load_factor = 1.0
"#
    )
}

/// The bound `c_u` of the module documentation for the uniaxial stress `σ_xx = s`, from the model's own
/// interface geometry and stiffnesses.
fn uniform_stress_compliance(model: &Model, s: f64, area: f64) -> f64 {
    let mut interface_energy = 0.0;
    for (i, frame) in model.frames.iter().enumerate() {
        let (kn, ks) = model.laws[i].stiffness();
        let t = [s * frame.normal[0], 0.0];
        let tn = t[0] * frame.normal[0] + t[1] * frame.normal[1];
        let ts = t[0] * frame.tangent[0] + t[1] * frame.tangent[1];
        interface_energy += 0.5 * frame.length * model.thickness * (tn * tn / kn + ts * ts / ks);
    }
    interface_energy / (0.5 * s * s / E * area * model.thickness)
}

/// Measured compliance ratio `E/E_eff − 1` from the work-conjugate mean displacements of the end faces.
fn measured_compliance(model: &Model, sol: &Solution, s: f64, lx: f64) -> f64 {
    let stretch = curve_mean(model, &sol.u, "right", 0) - curve_mean(model, &sol.u, "left", 0);
    let e_eff = s * lx / stretch;
    E / e_eff - 1.0
}

#[test]
fn structured_pattern_matches_the_series_formula() {
    let (nx, ny, h, s) = (10, 4, 0.005, 1e6);
    let (lx, ly) = (nx as f64 * h, ny as f64 * h);
    let mesh = block(nx, ny, lx, ly, Diagonal::Anti, 0.0, 0);
    // Equal and opposite tractions; held only against rigid-body motion at two corners that belong to one
    // triangle each (statically determinate: the supports react nothing).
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
value = [{s:e}, 0.0]
[[loads]]
group = "left"
type = "traction"
value = [{m:e}, 0.0]
"#,
        m = -s
    );
    for alpha in [50.0, 1000.0] {
        let case = parse_case(&case_text("generated.msh", None, "all", alpha, &bcs));
        let model = model_on(&case, &mesh);
        for g in ["origin", "top_right"] {
            assert_eq!(group_nodes(&model, g).len(), 1, "{g} has one copy");
        }
        let sol = solve(&model, &case);
        // The homogeneous stress is exact in every triangle...
        let ds = max_abs(sol.stresses.iter().flat_map(|st| [st[0] - s, st[1], st[2]]));
        assert!(ds < 1e-9 * s, "α = {alpha}: stress deviation {ds} Pa");
        // ...and every interface carries its homogeneous traction, so its jump is t/k.
        for (i, f) in model.frames.iter().enumerate() {
            let (kn, ks) = model.laws[i].stiffness();
            let tn = s * f.normal[0] * f.normal[0];
            let ts = s * f.normal[0] * f.tangent[0];
            for k in 0..2 {
                let j = sol.jumps[i][k];
                let scale = s / kn;
                assert!(
                    (j[0] - tn / kn).abs() < 1e-9 * scale && (j[1] - ts / ks).abs() < 1e-9 * scale,
                    "interface {i} (normal {:?}): jump {j:?} vs ({}, {})",
                    f.normal,
                    tn / kn,
                    ts / ks
                );
            }
        }
        let closed_form = (((nx - 1) as f64 / nx as f64) + 0.5 * (1.0 + E / g_modulus())) / alpha;
        let bound = uniform_stress_compliance(&model, s, lx * ly);
        let measured = measured_compliance(&model, &sol, s, lx);
        println!(
            "structured α = {alpha}: E_eff/E measured {:.12}, series formula {:.12} (compliance ×α: {:.10} vs {:.10})",
            1.0 / (1.0 + measured),
            1.0 / (1.0 + closed_form),
            measured * alpha,
            closed_form * alpha
        );
        assert!((bound - closed_form).abs() < 1e-12 * closed_form);
        // E_eff/E to round-off: the stretch carries ~1e-12 relative error at α = 1000 (condition ~αE/h²),
        // i.e. ~3e-9 of the small compliance itself.
        let (ratio, want) = (1.0 / (1.0 + measured), 1.0 / (1.0 + closed_form));
        assert!(
            (ratio - want).abs() < 1e-10,
            "α = {alpha}: E_eff/E = {ratio} vs {want}"
        );
        // Energy: the bulk and interface energies are those of the homogeneous field.
        let bulk = 0.5 * s * s / E * lx * ly * T;
        assert!((sol.bulk_energy - bulk).abs() < 1e-9 * bulk);
        assert!((sol.interface_energy - closed_form * bulk).abs() < 1e-8 * closed_form * bulk);
    }
}

#[test]
fn unstructured_mesh_stays_below_the_bound() {
    let (lx, ly, s) = (0.1, 0.02, 1e6);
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
    let continuum = parse_case(&case_text("block.geo", Some(2e-3), "none", 50.0, &bcs));
    let cmodel = model_of(&continuum);
    let csol = solve(&cmodel, &continuum);
    // The continuum reproduces E exactly (uniaxial stress is a patch test).
    let c0 = measured_compliance(&cmodel, &csol, s, lx);
    assert!(c0.abs() < 1e-11, "continuum compliance {c0}");
    for alpha in [50.0, 1000.0] {
        let case = parse_case(&case_text("block.geo", Some(2e-3), "all", alpha, &bcs));
        let model = model_of(&case);
        let sol = solve(&model, &case);
        let measured = measured_compliance(&model, &sol, s, lx);
        let bound = uniform_stress_compliance(&model, s, lx * ly);
        let model_md = 3f64.sqrt() / alpha;
        let isotropic = 0.25 * 3f64.sqrt() * (3.0 + E / g_modulus()) / alpha;
        println!(
            "unstructured α = {alpha}: {} triangles, E_eff/E = {:.6} (compliance ×α = {:.4}); bound ×α = {:.4}; \
             series estimate 1/(1+√3/α) = {:.6}; isotropic estimate ×α = {:.4}",
            model.mesh.triangles.len(),
            1.0 / (1.0 + measured),
            measured * alpha,
            bound * alpha,
            1.0 / (1.0 + model_md),
            isotropic * alpha
        );
        assert!(
            measured > 0.0 && measured <= bound * (1.0 + 1e-9),
            "{measured} vs bound {bound}"
        );
        // The mesh relaxes little below the homogeneous field: the bound is within 10 % of the measurement.
        assert!(measured > 0.9 * bound, "{measured} vs bound {bound}");
        // the series estimate ignores the weaker shear springs (k_s = αG/h): the measured compliance lies
        // between it and the isotropic estimate with k_s, within the mesh's departure from equilateral.
        assert!(
            measured > model_md && measured < 1.15 * isotropic,
            "α = {alpha}: compliance ×α {} outside [{}, {}]",
            measured * alpha,
            model_md * alpha,
            1.15 * isotropic * alpha
        );
    }
}
