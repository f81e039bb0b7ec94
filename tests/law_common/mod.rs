//! Shared parameter sets and helpers of the law-point integration tests.
#![allow(dead_code)]

use czfem::law::gbk::GbkParams;
use czfem::law::path::{run_law_path, Control, PathPoint, PathTarget};
use czfem::law::softening::Softening;
use czfem::law::spec::CohesiveSpec;

/// Stiffness of the closed-form tests: α = 50 on a 10 mm interface of E = 5 GPa, ν = 0.25 blocks.
pub const KN: f64 = 2.5e13;
pub const KS: f64 = 1.0e13;

/// SR1 of model.md with the given shape.
pub fn sr1_spec(shape: Softening) -> CohesiveSpec {
    CohesiveSpec {
        softening: shape,
        ..CohesiveSpec::sr1()
    }
}

/// Strongly frictional set: φ = 60°, σt0 = 1 MPa, c0 = 4 MPa, GfI = 10, GfII = 150 (no cap).
pub fn frictional_spec(shape: Softening) -> CohesiveSpec {
    CohesiveSpec {
        sigma_t0: 1.0e6,
        c0: 4.0e6,
        phi_deg: 60.0,
        gf_i: 10.0,
        gf_ii: 150.0,
        softening: shape,
        ..CohesiveSpec::sr1()
    }
}

/// Capped set: c0 = 2 MPa < μσt0 = tan 30°·4 MPa, so σt_e = c0/μ from the start.
pub fn capped_spec(shape: Softening) -> CohesiveSpec {
    CohesiveSpec {
        sigma_t0: 4.0e6,
        c0: 2.0e6,
        phi_deg: 30.0,
        gf_i: 20.0,
        gf_ii: 100.0,
        softening: shape,
        ..CohesiveSpec::sr1()
    }
}

pub fn build(spec: &CohesiveSpec, kn: f64, ks: f64) -> GbkParams {
    GbkParams::new(spec, kn, ks).unwrap_or_else(|e| panic!("{e}"))
}

/// The nine (set, shape) combinations at the closed-form stiffness.
pub fn all_sets() -> Vec<(String, GbkParams)> {
    let mut v = Vec::new();
    for shape in Softening::ALL {
        v.push((
            format!("SR1/{}", shape.name()),
            build(&sr1_spec(shape), KN, KS),
        ));
        v.push((
            format!("frictional/{}", shape.name()),
            build(&frictional_spec(shape), KN, KS),
        ));
        v.push((
            format!("capped/{}", shape.name()),
            build(&capped_spec(shape), KN, KS),
        ));
    }
    v
}

/// κ at which the cohesion law has ended (or is negligible, exponential: c = e^{-30} c0).
pub fn c_end(p: &GbkParams) -> f64 {
    let e = p.softening().end(p.c0(), p.gf_ii());
    if e.is_finite() {
        e
    } else {
        30.0 * p.gf_ii() / p.c0()
    }
}

/// κ at which the tensile law has ended (exponential: e^{-40}).
pub fn t_end(p: &GbkParams) -> f64 {
    let e = p.softening().end(p.sigma_t0(), p.gf_i());
    if e.is_finite() {
        e
    } else {
        40.0 * p.gf_i() / p.sigma_t0()
    }
}

pub fn run(p: &GbkParams, rows: &[(Control, Control, usize)]) -> Vec<PathPoint> {
    let t: Vec<PathTarget> = rows
        .iter()
        .map(|&(n, s, k)| PathTarget::new(n, s, k))
        .collect();
    run_law_path(p, &t).unwrap_or_else(|e| panic!("{e}"))
}
