//! Shared parameter sets and helpers of the law-point integration tests.
#![allow(dead_code)]

use czfem::law::gbk::GbkParams;
use czfem::law::path::{run_law_path, Control, PathPoint, PathTarget};
use czfem::law::softening::Softening;
use czfem::law::spec::CohesiveSpec;

/// Stiffness of the closed-form tests: α = 50 on a 10 mm interface of E = 5 GPa, ν = 0.25 blocks.
pub const KN: f64 = 2.5e13;
pub const KS: f64 = 1.0e13;

/// SR1 of docs/cohesive_law.md with the given shape.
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

use czfem::law::gbk::{gbk_update, GbkResponse, GbkState};
use nalgebra::Vector2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// One random segment target (and substep count) from the current jump and committed state: opening,
/// tension with shear, compression, shear of either sign, random mixed moves, open-then-shear, return to the
/// plastic offset. Scales: elastic limits σt_e0/kn, c0/ks and softening lengths GfI/σt0, GfII/c0.
pub fn random_segment(
    rng: &mut ChaCha8Rng,
    p: &GbkParams,
    q: &GbkState,
    u: Vector2<f64>,
    min_sub: usize,
    max_sub: usize,
) -> Vec<(Vector2<f64>, usize)> {
    let dn = p.effective_tensile_strength(0.0) / p.kn();
    let ds = p.c0() / p.ks();
    let wi = p.gf_i() / p.sigma_t0();
    let wii = p.gf_ii() / p.c0();
    let sgn = |rng: &mut ChaCha8Rng| if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
    let n = |rng: &mut ChaCha8Rng| rng.gen_range(min_sub..=max_sub);
    let x: f64 = rng.gen();
    if x < 0.18 {
        let un = q.u_pn + q.u_fc + rng.gen_range(0.3..1.5) * dn + rng.gen_range(0.0..1.5) * wi;
        vec![(
            Vector2::new(un, u.y + rng.gen_range(-0.3..0.3) * ds),
            n(rng),
        )]
    } else if x < 0.32 {
        let un = q.u_pn + q.u_fc + rng.gen_range(0.2..1.2) * dn + rng.gen_range(0.0..0.3) * wi;
        let us = u.y + sgn(rng) * (rng.gen_range(0.5..2.0) * ds + rng.gen_range(0.0..0.3) * wii);
        vec![(Vector2::new(un, us), n(rng))]
    } else if x < 0.47 {
        let un = q.u_pn - rng.gen_range(0.1..3.0) * p.c0() / p.kn();
        vec![(Vector2::new(un, u.y), n(rng))]
    } else if x < 0.69 {
        let us = u.y + sgn(rng) * (rng.gen_range(0.3..3.0) * ds + rng.gen_range(0.0..1.0) * wii);
        vec![(
            Vector2::new(u.x + rng.gen_range(-0.05..0.05) * dn, us),
            n(rng),
        )]
    } else if x < 0.84 {
        let du = Vector2::new(
            rng.gen_range(-1.0..1.0) * (dn + wi),
            rng.gen_range(-1.0..1.0) * (ds + 0.5 * wii),
        );
        vec![(u + du, n(rng))]
    } else if x < 0.95 {
        let un = q.u_pn + q.u_fc + rng.gen_range(0.0..1.0) * wi + rng.gen_range(0.0..1.0) * dn;
        let us = u.y + sgn(rng) * rng.gen_range(0.5..3.0) * (ds + 0.3 * wii);
        vec![
            (Vector2::new(un, u.y), n(rng)),
            (Vector2::new(un, us), n(rng)),
        ]
    } else {
        vec![(Vector2::new(q.u_pn, q.u_ps), n(rng))]
    }
}

/// Run a random history of `segments` segments from the virgin state, committing every step; `f` sees the
/// committed state before the step, the previous and the new jump and the response.
pub fn walk(
    rng: &mut ChaCha8Rng,
    p: &GbkParams,
    segments: usize,
    max_sub: usize,
    f: impl FnMut(&GbkState, Vector2<f64>, Vector2<f64>, &GbkResponse),
) {
    walk_fine(rng, p, segments, 1, max_sub, f)
}

/// [`walk`] with substeps no longer than `du_max` (componentwise, m) — fine enough for energy sums.
pub fn walk_resolved(
    rng: &mut ChaCha8Rng,
    p: &GbkParams,
    segments: usize,
    du_max: Vector2<f64>,
    mut f: impl FnMut(&GbkState, Vector2<f64>, Vector2<f64>, &GbkResponse),
) {
    let mut q = GbkState::default();
    let mut u = Vector2::zeros();
    for _ in 0..segments {
        for (target, _) in random_segment(rng, p, &q, u, 1, 1) {
            let start = u;
            let d = target - start;
            let nsub = ((d.x.abs() / du_max.x).max(d.y.abs() / du_max.y).ceil() as usize).max(1);
            for k in 1..=nsub {
                let v = start + d * (k as f64 / nsub as f64);
                let r = gbk_update(p, &q, v).unwrap_or_else(|e| panic!("{e}"));
                f(&q, u, v, &r);
                q = r.state;
                u = v;
            }
        }
    }
}

/// [`walk`] with at least `min_sub` substeps per segment.
pub fn walk_fine(
    rng: &mut ChaCha8Rng,
    p: &GbkParams,
    segments: usize,
    min_sub: usize,
    max_sub: usize,
    mut f: impl FnMut(&GbkState, Vector2<f64>, Vector2<f64>, &GbkResponse),
) {
    let mut q = GbkState::default();
    let mut u = Vector2::zeros();
    for _ in 0..segments {
        for (target, nsub) in random_segment(rng, p, &q, u, min_sub, max_sub) {
            let start = u;
            for k in 1..=nsub {
                let v = start + (target - start) * (k as f64 / nsub as f64);
                let r = gbk_update(p, &q, v).unwrap_or_else(|e| panic!("{e}"));
                f(&q, u, v, &r);
                q = r.state;
                u = v;
            }
        }
    }
}
