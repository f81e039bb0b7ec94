//! Robustness of `gbk_update` under huge and tiny jumps and random histories (proptest), typed errors for
//! bad input, and parameter validation from the case-file table with messages naming the parameter.

mod law_common;

use czfem::law::gbk::{
    gbk_elastic, gbk_update, gbk_yield, gbk_yield_tolerance, GbkParams, GbkState, Regime,
    MAX_JUMP_SCALE,
};
use czfem::law::softening::Softening;
use czfem::law::spec::{CohesiveSpec, OpenShear};
use czfem::law::LawError;
use law_common::*;
use nalgebra::Vector2;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn params(set: usize, shape: usize, dilatant: bool) -> GbkParams {
    let shape = Softening::ALL[shape % 3];
    let spec = match set % 3 {
        0 => sr1_spec(shape),
        1 => frictional_spec(shape),
        _ => capped_spec(shape),
    };
    let p = build(&spec, KN, KS);
    if dilatant {
        p.with_open_shear(OpenShear::Dilatant)
    } else {
        p
    }
}

fn signed_pow(sign: bool, exp: f64) -> f64 {
    let v = 10f64.powf(exp);
    if sign {
        v
    } else {
        -v
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// Histories of absolute jumps spanning 1e-20 m to 1e12 m (and exact zeros), each reached in a few substeps.
    /// Jumps with `k|u| > 1e12 max(c0, σt0)` must be refused ([`LawError::BadInput`]). A local return may
    /// report [`LawError::ReturnFailed`] only for a grossly non-physical increment, a trial traction above
    /// `1e4 max(c0, σt0)` (e.g. metres of slip in one step, where the dilatant return is not resolvable in
    /// double precision); everything else must succeed, finite and inside the surface.
    #[test]
    fn never_nan_never_outside_typed_errors_only(
        set in 0usize..3, shape in 0usize..3, dilatant in any::<bool>(),
        steps in prop::collection::vec(
            (any::<bool>(), -20.0f64..12.0, any::<bool>(), -20.0f64..12.0, 1usize..4, 0u8..10), 1..30),
    ) {
        let p = params(set, shape, dilatant);
        let mut q = GbkState::default();
        let mut u = Vector2::zeros();
        for (sn, en, ss, es, sub, zero) in steps {
            let mut target = Vector2::new(signed_pow(sn, en), signed_pow(ss, es));
            if zero == 0 { target.x = 0.0; }
            if zero == 1 { target.y = 0.0; }
            for k in 1..=sub {
                let v = u + (target - u) * (k as f64 / sub as f64);
                let limit = MAX_JUMP_SCALE * p.c0().max(p.sigma_t0());
                let too_large = (p.kn() * v.x.abs().max(q.u_pn.abs()).max(q.u_fc)).max(p.ks() * v.y.abs().max(q.u_ps.abs())) > limit;
                let t_tr = gbk_elastic(&p, &q, v).0;
                match gbk_update(&p, &q, v) {
                    Ok(r) => {
                        prop_assert!(!too_large);
                        let s = r.state;
                        let all = [r.traction.x, r.traction.y, r.dissipation, s.u_pn, s.u_ps, s.u_fc, s.d, s.kappa, s.kappa_n, s.kappa_s]
                            .into_iter().chain(r.tangent.iter().copied());
                        for x in all { prop_assert!(x.is_finite(), "non-finite output {r:?}"); }
                        let f = gbk_yield(&p, r.traction, s.kappa);
                        let tol = gbk_yield_tolerance(&p, &s, v, r.traction);
                        prop_assert!(f <= tol, "F = {f:e} > {tol:e} for {r:?}");
                        let again = gbk_update(&p, &s, v).map_err(|e| TestCaseError::fail(e.to_string()))?;
                        prop_assert_eq!(again.regime, Regime::Elastic);
                        q = s;
                        u = v;
                    }
                    Err(LawError::BadInput { .. }) if too_large => {
                        // refused with a typed error; the committed state is untouched, continue from it
                    }
                    Err(LawError::ReturnFailed { .. })
                        if t_tr.norm() > 1e4 * p.c0().max(p.sigma_t0()) => {}
                    Err(e) => prop_assert!(false, "unexpected error {e}"),
                }
            }
        }
    }

    /// Random small-increment histories around the elastic and softening scales.
    #[test]
    fn random_histories_at_the_physical_scale(
        set in 0usize..3, shape in 0usize..3, dilatant in any::<bool>(),
        incs in prop::collection::vec((-3.0f64..3.0, -3.0f64..3.0, 1usize..20), 1..40),
    ) {
        let p = params(set, shape, dilatant);
        let ln = p.gf_i() / p.sigma_t0();
        let ls = p.gf_ii() / p.c0();
        let mut q = GbkState::default();
        let mut u = Vector2::zeros();
        for (a, b, sub) in incs {
            let target = u + Vector2::new(a * ln, b * ls);
            for k in 1..=sub {
                let v = u + (target - u) * (k as f64 / sub as f64);
                let r = gbk_update(&p, &q, v).map_err(|e| TestCaseError::fail(e.to_string()))?;
                prop_assert!(r.traction.iter().chain(r.tangent.iter()).all(|x| x.is_finite()));
                prop_assert!(r.dissipation.is_finite() && r.dissipation >= -1e-9);
                prop_assert!(gbk_yield(&p, r.traction, r.state.kappa) <= gbk_yield_tolerance(&p, &r.state, v, r.traction));
                q = r.state;
            }
            u = target;
        }
    }
}

/// A returned point lies on or inside its surface and, evaluated again at the same jump, stays elastic.
fn assert_settled(p: &GbkParams, r: &czfem::law::gbk::GbkResponse, v: Vector2<f64>) {
    let f = gbk_yield(p, r.traction, r.state.kappa);
    assert!(
        f <= gbk_yield_tolerance(p, &r.state, v, r.traction),
        "F = {f:e} for {r:?}"
    );
    let again = gbk_update(p, &r.state, v).expect("the returned state re-evaluates");
    assert_eq!(again.regime, Regime::Elastic);
}

/// The history proptest found (CI, 2026-12-14; kept in law_robustness.proptest-regressions): an exponential
/// crack opened until its strengths are nearly, not exactly, exhausted (D = 1, κ = 6.0e-4 m), closed to
/// σ_tr = 0 and then slid under a shear trial of −4.5e8 Pa. The ramp return lands 1e-6 Pa below σ = 0; the
/// answer is the σ = 0 corner (t = (0, −τ0(κ))), not a failed update.
#[test]
fn open_crack_with_a_huge_shear_trial_returns_to_the_sigma_zero_corner() {
    let p = params(0, 2, false);
    let q = GbkState {
        u_pn: 8.208082773913707e-5,
        u_ps: 2.2891545160187116e-5,
        u_fc: 8.208082773913707e-5,
        d: 1.0,
        kappa: 0.0005996926182661745,
        kappa_n: 0.00016416165547827413,
        kappa_s: 0.0005437147683426153,
        open: true,
    };
    let v = Vector2::new(1.6416165547827413e-4, -2.2367567989507564e-5);
    let t_tr = gbk_elastic(&p, &q, v).0;
    assert!(
        t_tr.x.abs() <= 1e-9 * p.sigma_t0() && t_tr.y < -1e8,
        "trial {t_tr:?}"
    );
    let r = gbk_update(&p, &q, v).expect("the sigma = 0 corner is the return");
    assert_eq!(r.traction.x, 0.0, "{r:?}");
    assert!(r.traction.y < 0.0 && r.traction.y > -1e-3 * p.c0(), "{r:?}");
    assert!(r.dissipation >= 0.0 && r.state.kappa > q.kappa, "{r:?}");
    assert_settled(&p, &r, v);
}

/// The second history proptest found (20 000 cases, 2026-12-15): 2.4 cm of accumulated slip on an exponential
/// crack leaves c ≈ 6e-304 Pa and σt = 0 (underflow), then a 3 MPa tensile trial. The hyperbola is the cone to
/// within round-off; its smooth return's Jacobian overflows, the apex `t = (σt_e, 0) ≈ 0` is the answer.
#[test]
fn exhausted_exponential_crack_under_tension_returns_to_the_apex() {
    let p = params(0, 2, false);
    let q = GbkState {
        u_pn: 1.1999850641601206e-8,
        u_ps: 2.1004855169846996e-8,
        u_fc: 0.0,
        d: 0.0,
        kappa: 0.023764735460829384,
        kappa_n: 1.1999850641661698e-8,
        kappa_s: 0.023764735460813646,
        open: false,
    };
    let v = Vector2::new(1.3271676893455778e-7, -8.98365094733137e-13);
    let t_tr = gbk_elastic(&p, &q, v).0;
    assert!(t_tr.x > 1e6 && t_tr.y < -1e5, "trial {t_tr:?}");
    assert!(p.cohesion(q.kappa) < 1e-290 && p.effective_tensile_strength(q.kappa) == 0.0);
    let r = gbk_update(&p, &q, v).expect("the apex is the return");
    assert!(r.traction.norm() <= 1e-290, "{r:?}");
    // no strength left to dissipate against: the crack opens freely
    assert!(
        r.dissipation >= 0.0 && r.dissipation < 1e-280 && r.state.kappa > q.kappa,
        "{r:?}"
    );
    assert!(r.state.open && r.state.d == 1.0, "{r:?}");
    assert_settled(&p, &r, v);
}

/// How often the tolerated local failure of huge increments actually happens (reported, bounded).
#[test]
fn huge_increments_rarely_fail_and_only_with_a_typed_error() {
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let (mut calls, mut failed, mut refused) = (0usize, 0usize, 0usize);
    for set in 0..3 {
        for shape in 0..3 {
            for dilatant in [false, true] {
                let p = params(set, shape, dilatant);
                let mut q = GbkState::default();
                for _ in 0..2000 {
                    let e = |rng: &mut ChaCha8Rng| {
                        let v = 10f64.powf(rng.gen_range(-12.0..8.0));
                        if rng.gen_bool(0.5) {
                            v
                        } else {
                            -v
                        }
                    };
                    let v = Vector2::new(e(&mut rng), e(&mut rng));
                    calls += 1;
                    match gbk_update(&p, &q, v) {
                        Ok(r) => q = r.state,
                        Err(LawError::ReturnFailed { .. }) => {
                            assert!(
                                gbk_elastic(&p, &q, v).0.norm() > 1e4 * p.c0().max(p.sigma_t0())
                            );
                            failed += 1;
                        }
                        Err(LawError::BadInput { .. }) => refused += 1,
                        Err(e) => panic!("{e}"),
                    }
                }
            }
        }
    }
    println!("huge/tiny absolute jumps: {calls} updates, {failed} local returns failed (typed), {refused} refused");
    assert!(failed * 100 < calls, "{failed} of {calls}");
}

#[test]
fn bad_input_is_a_typed_error_with_context() {
    let p = params(0, 1, false);
    let q = GbkState::default();
    for (u, needle) in [
        (Vector2::new(f64::NAN, 0.0), "non-finite jump"),
        (Vector2::new(0.0, f64::INFINITY), "non-finite jump"),
        (Vector2::new(1e10, 0.0), "jump too large"),
    ] {
        let e = gbk_update(&p, &q, u).unwrap_err();
        assert!(matches!(e, LawError::BadInput { .. }));
        let m = e.to_string();
        assert!(m.contains(needle) && m.contains("committed state"), "{m}");
    }
    for bad in [
        GbkState {
            d: 1.5,
            ..GbkState::default()
        },
        GbkState {
            kappa: -1e-9,
            ..GbkState::default()
        },
        GbkState {
            u_fc: -1.0,
            ..GbkState::default()
        },
        GbkState {
            u_pn: f64::NAN,
            ..GbkState::default()
        },
    ] {
        let e = gbk_update(&p, &bad, Vector2::new(1e-6, 0.0))
            .unwrap_err()
            .to_string();
        assert!(e.contains("committed state"), "{e}");
    }
}

#[test]
fn validation_from_the_case_file_names_the_parameter() {
    let base = "sigma_t0 = 2e6\nc0 = 6e6\nphi_deg = 35\nGfI = 20\nGfII = 200\n";
    let edit = |key: &str, val: &str| -> String {
        base.lines()
            .filter(|l| !l.starts_with(&format!("{key} ")))
            .chain(std::iter::once(format!("{key} = {val}").as_str()))
            .collect::<Vec<_>>()
            .join("\n")
    };
    for (key, val, name) in [
        ("sigma_t0", "-2e6", "sigma_t0"),
        ("sigma_t0", "0", "sigma_t0"),
        ("c0", "0", "c0"),
        ("GfI", "0", "GfI"),
        ("GfII", "-1", "GfII"),
        ("phi_deg", "0", "phi_deg"),
        ("phi_deg", "70", "phi_deg"),
        ("phi_deg", "75", "phi_deg"),
        ("plastic_fraction", "1.01", "plastic_fraction"),
        ("plastic_fraction", "-0.5", "plastic_fraction"),
        ("sigma_dil", "2e6", "sigma_dil"),
        ("u_dil", "-1e-5", "u_dil"),
        ("stiffness", "{ eta = 0.6 }", "eta"),
        ("stiffness", "{ alpha = -3 }", "alpha"),
    ] {
        let spec: CohesiveSpec =
            toml::from_str(&edit(key, val)).unwrap_or_else(|e| panic!("{key}: {e}"));
        let e = GbkParams::new(&spec, 2.5e13, 1e13).unwrap_err().to_string();
        assert!(e.contains(&format!("`{name}`")), "{key} = {val}: {e}");
    }
    // the local snap-back guard, for each stiffness and each shape
    let spec: CohesiveSpec = toml::from_str(base).unwrap();
    for shape in Softening::ALL {
        let s = CohesiveSpec {
            softening: shape,
            ..spec.clone()
        };
        let (kn_min, ks_min) = czfem::law::spec::minimum_stiffness(&s);
        let e = GbkParams::new(&s, 0.9 * kn_min, 1e14)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`kn`") && e.contains("snap-back") && e.contains(shape.name()),
            "{e}"
        );
        let e = GbkParams::new(&s, 1e14, 0.9 * ks_min)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`ks`") && e.contains("snap-back"), "{e}");
        assert!(GbkParams::new(&s, 1.01 * kn_min, 1.01 * ks_min).is_ok());
    }
    // unknown keys are refused by serde
    let e = toml::from_str::<CohesiveSpec>(&format!("{base}friction = 0.6"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("friction"), "{e}");
}
