//! Irreversibility, symmetry, re-evaluation, dissipation and energy properties of the GBK update, and the
//! open-crack shear decision, on random reachable histories and on targeted paths.

mod law_common;

use czfem::analytical::single_interface::{held_normal_envelope, mode_i_peak};
use czfem::law::gbk::{
    gbk_stored_energy, gbk_update, gbk_yield, gbk_yield_tolerance, GbkParams, GbkState, Regime,
};
use czfem::law::path::Control::{Jump, Traction};
use czfem::law::softening::Softening;
use czfem::law::spec::OpenShear;
use law_common::*;
use nalgebra::{Matrix2, Vector2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The nine closed-form sets under both open-shear treatments.
fn variants() -> Vec<(String, GbkParams)> {
    let mut v = Vec::new();
    for (name, p) in all_sets() {
        v.push((
            format!("{name}/dilatant"),
            p.with_open_shear(OpenShear::Dilatant),
        ));
        v.push((name, p));
    }
    v
}

#[test]
fn history_variables_never_heal() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut steps = 0;
    for (name, p) in variants() {
        walk(&mut rng, &p, 150, 25, |q, _, _, r| {
            let s = &r.state;
            assert!(
                s.kappa >= q.kappa && s.kappa_n >= q.kappa_n && s.kappa_s >= q.kappa_s,
                "{name}: {q:?} -> {s:?}"
            );
            assert!(
                s.d >= q.d && s.d <= 1.0 && s.u_fc >= 0.0,
                "{name}: {q:?} -> {s:?}"
            );
            steps += 1;
        });
    }
    assert!(steps > 20_000);
}

#[test]
fn reversing_slip_does_not_reduce_kappa_nor_regain_strength() {
    for (name, p) in all_sets() {
        let sn = -0.5 * p.c0();
        let us1 = 0.3 * c_end(&p) + held_normal_envelope(&p, sn, 0.0) / p.ks();
        let pts = run(
            &p,
            &[
                (Traction(sn), Jump(0.0), 10),
                (Traction(sn), Jump(us1), 300),
                (Traction(sn), Jump(-us1), 600),
            ],
        );
        for w in pts.windows(2) {
            assert!(
                w[1].state.kappa >= w[0].state.kappa,
                "{name}: kappa decreased"
            );
        }
        let rev = &pts[310];
        let (k_rev, tau_rev) = (rev.state.kappa, rev.traction.y);
        assert!(k_rev > 0.0 && tau_rev > 0.0);
        let back = &pts[311..];
        // the reverse shear never exceeds the strength reached at reversal, and softening resumes in reverse
        let peak_back = back.iter().map(|q| -q.traction.y).fold(f64::MIN, f64::max);
        let env_rev = held_normal_envelope(&p, sn, k_rev);
        assert!(
            peak_back <= env_rev + 1e-9 * p.c0(),
            "{name}: reverse peak {peak_back:e} > {env_rev:e}"
        );
        assert!((tau_rev - env_rev).abs() <= 1e-9 * p.c0(), "{name}");
        assert!(
            back.last().map(|q| q.state.kappa).unwrap_or(0.0) > k_rev,
            "{name}: no softening in reverse"
        );
        for q in back {
            let env = held_normal_envelope(&p, sn, q.state.kappa);
            assert!(
                q.traction.y.abs() <= env + 1e-9 * p.c0(),
                "{name}: above the envelope in reverse"
            );
        }
    }
}

#[test]
fn negative_slip_mirrors_positive_slip() {
    let mirror = Matrix2::new(1.0, 0.0, 0.0, -1.0);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for (name, p) in variants() {
        let mut qm = GbkState::default();
        let mut n = 0;
        walk(&mut rng, &p, 60, 20, |_, _, v, r| {
            let vm = Vector2::new(v.x, -v.y);
            let rm = gbk_update(&p, &qm, vm).unwrap_or_else(|e| panic!("{e}"));
            let scale_t = p.c0().max(r.traction.norm());
            let scale_k = p.kn().max(p.ks());
            let tag = format!("{name} step {n}: {r:?} vs {rm:?}");
            assert_eq!(r.regime, rm.regime, "{tag}");
            assert!(
                (r.traction - mirror * rm.traction).amax() <= 1e-12 * scale_t,
                "{tag}"
            );
            assert!(
                (r.tangent - mirror * rm.tangent * mirror).amax() <= 1e-10 * scale_k,
                "{tag}"
            );
            let (s, sm) = (r.state, rm.state);
            let len = s.kappa.max(1e-9);
            for (a, b) in [
                (s.u_pn, sm.u_pn),
                (s.u_ps, -sm.u_ps),
                (s.u_fc, sm.u_fc),
                (s.kappa, sm.kappa),
                (s.kappa_n, sm.kappa_n),
                (s.kappa_s, sm.kappa_s),
            ] {
                assert!((a - b).abs() <= 1e-12 * len, "{tag}");
            }
            assert!((s.d - sm.d).abs() <= 1e-12 && s.open == sm.open, "{tag}");
            assert!(
                (r.dissipation - rm.dissipation).abs() <= 1e-10 * r.dissipation.abs().max(1e-9),
                "{tag}"
            );
            qm = rm.state;
            n += 1;
        });
    }
}

#[test]
fn unload_reload_in_shear_returns_to_the_envelope() {
    for (name, p) in all_sets() {
        let sn = -0.75 * p.c0();
        let us1 = 0.3 * c_end(&p) + held_normal_envelope(&p, sn, 0.0) / p.ks();
        let pts = run(
            &p,
            &[
                (Traction(sn), Jump(0.0), 10),
                (Traction(sn), Jump(us1), 300),
                (Traction(sn), Traction(0.0), 20),
                (Traction(sn), Jump(us1), 20),
                (Traction(sn), Jump(1.05 * us1), 50),
            ],
        );
        let star = pts[310];
        assert!(
            pts[311..=350].iter().all(|q| q.regime == Regime::Elastic),
            "{name}: unload/reload not elastic"
        );
        assert!(pts[330].traction.y.abs() <= 1e-9 * p.c0());
        assert!(
            pts[311..=350]
                .iter()
                .all(|q| q.traction.y <= star.traction.y + 1e-9 * p.c0()),
            "{name}: regained"
        );
        assert!(
            (pts[350].traction.y - star.traction.y).abs() <= 1e-9 * p.c0(),
            "{name}: does not meet u*"
        );
        assert!(pts[351].regime != Regime::Elastic, "{name}");
        for q in &pts[351..] {
            let env = held_normal_envelope(&p, sn, q.state.kappa);
            assert!(
                (q.traction.y - env).abs() <= 1e-9 * p.c0() && q.traction.y <= star.traction.y,
                "{name}"
            );
        }
    }
}

#[test]
fn committed_state_reevaluates_to_its_traction_and_stays_elastic() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut inelastic = 0;
    for (name, p) in variants() {
        walk(&mut rng, &p, 120, 25, |_, _, v, r| {
            let again = gbk_update(&p, &r.state, v).unwrap_or_else(|e| panic!("{e}"));
            let tag = format!("{name}: {r:?} re-evaluated {again:?}");
            assert_eq!(again.regime, Regime::Elastic, "{tag}");
            assert!(
                (again.traction - r.traction).amax() <= 1e-9 * p.c0(),
                "{tag}"
            );
            assert_eq!(again.dissipation, 0.0);
            assert_eq!(again.state, r.state, "{tag}");
            let f = gbk_yield(&p, r.traction, r.state.kappa);
            assert!(
                f <= gbk_yield_tolerance(&p, &r.state, v, r.traction),
                "{tag}: F = {f:e}"
            );
            if r.regime != Regime::Elastic {
                inelastic += 1;
            }
        });
    }
    assert!(inelastic > 5000, "{inelastic}");
}

#[test]
fn dissipation_increment_properties() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let (mut elastic, mut plastic, mut checked) = (0, 0, 0);
    for (name, p0) in variants() {
        for beta in [0.0, 0.5, 1.0] {
            let p = p0.with_plastic_fraction(beta).unwrap();
            walk(&mut rng, &p, 60, 20, |q, _, v, r| {
                let psi_a = gbk_stored_energy(&p, q, v);
                let psi_b = gbk_stored_energy(&p, &r.state, v);
                let du = Vector2::new(r.state.u_pn - q.u_pn, r.state.u_ps - q.u_ps);
                let roundoff = 64.0
                    * f64::EPSILON
                    * (psi_a + psi_b + 0.5 * (p.kn() + p.ks()) * du.norm_squared());
                if r.regime == Regime::Elastic {
                    assert_eq!(r.dissipation, 0.0, "{name}");
                    elastic += 1;
                } else {
                    assert!(
                        r.dissipation >= -roundoff,
                        "{name} beta {beta}: dD = {:e} < 0 ({r:?})",
                        r.dissipation
                    );
                    checked += 1;
                }
                if beta == 1.0 && r.regime != Regime::Elastic {
                    // pure plasticity: all inelastic displacement is plastic, ΔD = t·Δu_i
                    let w = r.traction.dot(&du);
                    let tol = 1e-9 * r.traction.norm() * du.norm() + roundoff;
                    assert!(
                        (r.dissipation - w).abs() <= tol,
                        "{name}: dD {:e} vs t.du_i {w:e}",
                        r.dissipation
                    );
                    plastic += 1;
                }
            });
        }
    }
    assert!(
        elastic > 1000 && plastic > 1000 && checked > 5000,
        "{elastic} {plastic} {checked}"
    );
}

#[test]
fn contact_crossings_are_elastic_and_dissipate_nothing() {
    for (name, p) in all_sets() {
        let (_, u_peak) = mode_i_peak(&p);
        let u_star = u_peak + 0.5 * p.gf_i() / p.sigma_t0();
        let pts = run(
            &p,
            &[
                (Jump(u_star), Jump(0.0), 200),
                (Jump(-5.0 * u_peak), Jump(0.0), 40),
                (Jump(0.5 * u_star), Jump(0.0), 40),
                (Jump(-2.0 * u_peak), Jump(0.0), 40),
            ],
        );
        let u_pn = pts[200].state.u_pn;
        let later = &pts[201..];
        assert!(
            later.iter().any(|q| q.jump.x < u_pn) && later.iter().any(|q| q.jump.x > u_pn),
            "{name}: no crossing"
        );
        for q in later {
            assert_eq!(q.regime, Regime::Elastic, "{name}");
            assert_eq!(q.dissipation, 0.0, "{name}");
            assert_eq!(q.state.kappa, pts[200].state.kappa);
            if q.jump.x < u_pn {
                assert!(
                    q.traction.x < 0.0
                        && (q.traction.x - p.kn() * (q.jump.x - u_pn)).abs() <= 1e-9 * p.c0()
                );
            }
        }
        // no dissipation after the first row, and the elastic rows conserve energy: the imbalance
        // W − D − ψ stays what the softening row left (up to the trapezoid error at the contact kink)
        let last = pts.last().unwrap();
        assert_eq!(last.dissipated, pts[200].dissipated);
        let imb = |q: &czfem::law::path::PathPoint| q.work - q.dissipated - q.stored;
        let psi_max = later.iter().map(|q| q.stored).fold(0.0, f64::max);
        assert!(
            (imb(last) - imb(&pts[200])).abs() <= 1e-2 * psi_max,
            "{name}: elastic rows do not conserve energy"
        );
    }
}

/// Σ ΔD + ψ = ∫ t·du (trapezoid) along random histories whose substeps are at most 0.5 % of the elastic
/// limits (σt_e0/k_n, c0/k_s); the residual is the O(Δu) difference between the backward-Euler dissipation and
/// the trapezoid work, stated relative to the total absolute work Σ|t·Δu|.
#[test]
fn energy_balance_over_random_histories() {
    let mut rng = ChaCha8Rng::seed_from_u64(19);
    let mut worst: f64 = 0.0;
    for (name, p) in variants() {
        let du_max = Vector2::new(
            0.005 * p.effective_tensile_strength(0.0) / p.kn(),
            0.005 * p.c0() / p.ks(),
        );
        for _ in 0..2 {
            let (mut w, mut abs_w, mut d) = (0.0, 0.0, 0.0);
            let mut prev_t = Vector2::zeros();
            let mut last = (GbkState::default(), Vector2::zeros());
            walk_resolved(&mut rng, &p, 10, du_max, |_, u0, v, r| {
                let dw = 0.5 * (prev_t + r.traction).dot(&(v - u0));
                w += dw;
                abs_w += dw.abs();
                d += r.dissipation;
                prev_t = r.traction;
                last = (r.state, v);
            });
            let psi = gbk_stored_energy(&p, &last.0, last.1);
            let err = (d + psi - w).abs() / abs_w.max(1e-12);
            worst = worst.max(err);
            assert!(
                err < 2e-3,
                "{name}: sum dD + psi = {:e} vs work {w:e} (rel {err:e})",
                d + psi
            );
        }
    }
    println!("worst energy imbalance relative to the total absolute work: {worst:e}");
}

/// Open a crack in Mode I to `u*`, then shear it at fixed opening.
fn open_then_shear(p: &GbkParams, frac: f64, slip: f64) -> Vec<czfem::law::path::PathPoint> {
    let (_, u_peak) = mode_i_peak(p);
    let u_star = u_peak + frac * t_end(p);
    run(
        p,
        &[
            (Jump(u_star), Jump(0.0), 400),
            (Jump(u_star), Jump(slip), 2000),
        ],
    )
}

#[test]
fn shearing_an_open_crack_creates_no_compression() {
    for (name, p) in all_sets() {
        let slip = 1.2 * c_end(&p);
        let pts = open_then_shear(&p, 0.3, slip);
        let sheared = &pts[401..];
        // no compression beyond the law's yield tolerance (the open-crack ramp flow stops at σ = 0⁻)
        let tol = 1e-10 * p.c0();
        assert!(
            sheared.iter().all(|q| q.traction.x >= -tol),
            "{name}: compression from shearing an open crack"
        );
        assert!(
            sheared.iter().any(|q| q.regime == Regime::OpenShear),
            "{name}: no sliding of the open crack"
        );
        for q in sheared {
            if q.regime == Regime::OpenShear {
                // on the surface, and at most the shear strength at σ = 0 (plus what the σ slack `tol` adds
                // to the surface's τ, at most sqrt(2 μ c tol), ~2 Pa for SR1)
                let f = gbk_yield(&p, q.traction, q.state.kappa);
                assert!(
                    f.abs() <= 1e-9 * p.c0(),
                    "{name}: off the surface, F = {f:e}"
                );
                let t0 = p.shear_strength_at_zero(q.state.kappa);
                let slack = (2.0 * p.mu() * p.c0() * tol).sqrt().max(1e-9 * p.c0());
                assert!(
                    q.traction.y.abs() <= t0 + slack,
                    "{name}: slides at {:e} above tau0 = {t0:e}",
                    q.traction.y
                );
            }
        }
        if p.softening() != Softening::Exponential {
            // σt_e = 0: the fully opened crack slides freely
            let last = pts.last().unwrap();
            assert_eq!(last.traction, Vector2::zeros(), "{name}");
            assert_eq!(last.regime, Regime::FullySoftened, "{name}");
        }
        // the plain dilatant return (Cervenka's reading) drives the same path into compression
        let pd = p.with_open_shear(OpenShear::Dilatant);
        let dil = open_then_shear(&pd, 0.3, slip);
        assert!(
            dil[401..].iter().any(|q| q.traction.x < -1e-3 * p.c0()),
            "{name}: dilatant option gives no compression"
        );
    }
}

#[test]
fn a_fully_opened_crack_slides_freely_and_a_closed_one_dilates() {
    for shape in [Softening::Linear, Softening::Bilinear] {
        let p = build(&sr1_spec(shape), KN, KS);
        let (_, u_peak) = mode_i_peak(&p);
        let u_sep = u_peak + 1.1 * t_end(&p);
        let slip = 0.5 * c_end(&p);
        let pts = run(
            &p,
            &[
                (Jump(u_sep), Jump(0.0), 400),
                (Jump(u_sep), Jump(slip), 200),
                (Jump(u_sep), Jump(-slip), 200),
            ],
        );
        assert_eq!(p.effective_tensile_strength(pts[400].state.kappa), 0.0);
        assert!(
            pts[401..].iter().all(|q| q.traction == Vector2::zeros()),
            "{shape:?}: open crack carries traction"
        );
        // close the separated crack into contact, then shear it at fixed closure: dilatancy compresses it
        let u_pn = pts[400].state.u_pn;
        let pts = run(
            &p,
            &[
                (Jump(u_sep), Jump(0.0), 400),
                (Jump(u_pn - 0.2 * p.c0() / p.kn()), Jump(0.0), 20),
                (Jump(u_pn - 0.2 * p.c0() / p.kn()), Jump(slip), 400),
            ],
        );
        let s0 = pts[420].traction.x;
        assert!(s0 < 0.0 && !pts[420].state.open);
        let smin = pts[421..]
            .iter()
            .map(|q| q.traction.x)
            .fold(f64::MAX, f64::min);
        assert!(
            smin < 1.5 * s0,
            "{shape:?}: closed crack did not dilate ({s0:e} -> {smin:e})"
        );
        assert!(pts[421..]
            .iter()
            .any(|q| q.regime == Regime::CompressionShear));
    }
}
