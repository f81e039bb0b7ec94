//! Bulk stiffness scatter (`[materials.NAME] young_heterogeneity`): the per-triangle factors on E are a
//! seeded lognormal of mean 1 and the requested coefficient of variation, and the elastic response obeys the
//! closed-form bounds of a heterogeneous solid.
//!
//! The check: the UCS specimen (50 × 100 mm, plane strain, no interfaces) between frictionless rigid platens.
//! A uniform stress σ_yy = σ and a uniform strain are both admissible there, so the apparent modulus
//! σ/ε lies between the Reuss and Voigt means of the triangles' plane-strain moduli E′ f_t (area-weighted:
//! `1/⟨1/f⟩ ≤ E_app/E′ ≤ ⟨f⟩`), and equals E′ without scatter. Units: SI (m, Pa, N per m of depth).

mod common;

use common::*;
use czfem::element::triangle::signed_area;

const YOUNG: f64 = 5e9;
const POISSON: f64 = 0.25;
const FORCE: f64 = -1e6;

fn ucs_elastic(scatter: &str) -> String {
    format!(
        r#"
[mesh]
file = "../../../meshes/ucs_specimen.msh"

[analysis]
type = "plane_strain"
thickness = 1.0

[materials.rock]
young = {YOUNG:e}
poisson = {POISSON}
{scatter}

[regions]
rock = "rock"

[interfaces]
insert = "none"

[[platens]]
name = "top_platen"
group = "top"
direction = "y"
force = {FORCE:e}

[[platens]]
name = "bottom_platen"
group = "bottom"
direction = "y"
fixed = true

[[supports]]
group = "bottom_centre"
x = 0.0

[control]
mode = "load"
load_steps = 1
target_load_factor = 1.0
"#
    )
}

/// Apparent modulus σ/ε (Pa) and the triangles' stresses of the compressed specimen.
fn compress(scatter: &str) -> (f64, Vec<[f64; 3]>, czfem::model::Model) {
    let case = parse_case(&ucs_elastic(scatter));
    let model = model_of(&case);
    let sol = solve(&model, &case);
    let top = &model.platens[model.platen("top_platen").unwrap()];
    let shortening = -sol.a[top.master.unwrap() as usize];
    let (w, h) = (0.05, 0.1);
    let modulus = (-FORCE / (w * case.analysis.thickness)) / (shortening / h);
    (modulus, sol.stresses, model)
}

#[test]
fn factors_are_a_seeded_unit_mean_lognormal() {
    let model = |s: &str| model_of(&parse_case(&ucs_elastic(s)));
    let f = model("young_heterogeneity = { cov = 0.3, seed = 3 }").triangle_young_factor;
    let n = f.len() as f64;
    let mean = f.iter().sum::<f64>() / n;
    let sd = (f.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    println!("{} factors: mean {mean:.4}, cov {:.4}", f.len(), sd / mean);
    // three standard errors of the mean (0.3/√n) and of the standard deviation (≈ 0.3·√(1 + 2·0.3²)/√(2n))
    assert!((mean - 1.0).abs() < 3.0 * 0.3 / n.sqrt(), "mean {mean}");
    assert!((sd / mean - 0.3).abs() < 0.03, "cov {}", sd / mean);
    assert!(f.iter().all(|&x| x > 0.0 && x.is_finite()));
    assert_eq!(
        f,
        model("young_heterogeneity = { cov = 0.3, seed = 3 }").triangle_young_factor,
        "same seed, same factors"
    );
    let other = model("young_heterogeneity = { cov = 0.3, seed = 4 }").triangle_young_factor;
    assert!(f.iter().zip(&other).filter(|(a, b)| a != b).count() == f.len());
    for s in ["", "young_heterogeneity = { cov = 0.0, seed = 3 }"] {
        assert!(model(s).triangle_young_factor.iter().all(|&x| x == 1.0));
    }
}

#[test]
fn apparent_modulus_lies_between_the_reuss_and_voigt_means() {
    let plane = YOUNG / (1.0 - POISSON * POISSON);
    let (homogeneous, s0, _) = compress("");
    assert!(
        (homogeneous / plane - 1.0).abs() < 1e-9,
        "homogeneous: {homogeneous} against E' = {plane}"
    );
    let sigma = -FORCE / 0.05;
    assert!(max_abs(s0.iter().map(|s| s[0])) < 1e-6 * sigma);

    let (scattered, s, model) = compress("young_heterogeneity = { cov = 0.3, seed = 3 }");
    let f = &model.triangle_young_factor;
    let (mut a, mut af, mut a_over_f) = (0.0, 0.0, 0.0);
    for (t, &ft) in f.iter().enumerate() {
        let at = signed_area(&model.triangle_coords(t)).abs();
        a += at;
        af += at * ft;
        a_over_f += at / ft;
    }
    let (voigt, reuss) = (af / a, a / a_over_f);
    let ratio = scattered / plane;
    println!("E_app/E' = {ratio:.5}; Reuss {reuss:.5}, Voigt {voigt:.5}");
    assert!(
        reuss * (1.0 - 1e-9) <= ratio && ratio <= voigt * (1.0 + 1e-9),
        "E_app/E' = {ratio} outside [{reuss}, {voigt}]"
    );
    // the scatter matters: strictly inside, by more than the round-off
    assert!(ratio < voigt - 1e-3 && ratio > reuss + 1e-3);
    // and the mechanism of tensile splitting in compression: local lateral tension
    let tension = s.iter().map(|s| s[0]).fold(f64::NEG_INFINITY, f64::max);
    println!(
        "largest lateral tension: {:.3} of the axial stress",
        tension / sigma
    );
    assert!(tension > 0.05 * sigma, "largest sigma_xx {tension:e} Pa");
}
