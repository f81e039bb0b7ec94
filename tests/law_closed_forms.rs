//! Law-point checks of every closed form of docs/cohesive_law.md ("Closed forms") for SR1, a strongly
//! frictional set and a capped set (c0 < μσt0), each with the three softening shapes.

mod law_common;

use czfem::analytical::single_interface::{
    held_normal_envelope, held_normal_peak, held_normal_residual, inclined_peak, inclined_traction,
    mode_i_peak, mode_i_work, mode_ii_work,
};
use czfem::law::gbk::{gbk_yield, GbkParams, Regime};
use czfem::law::path::{run_law_path, Control, PathTarget};
use law_common::*;
use nalgebra::Vector2;

use Control::{Jump, Traction};

fn on_surface(p: &GbkParams, t: Vector2<f64>, kappa: f64) -> f64 {
    gbk_yield(p, t, kappa).abs() / p.c0()
}

#[test]
fn mode_i_peak_and_work() {
    for (name, p) in all_sets() {
        let (peak, u_peak) = mode_i_peak(&p);
        if name.starts_with("capped") {
            // cap active from the start: the Mode-I peak is c0/μ, not σt0
            assert!(
                (peak - p.c0() / p.mu()).abs() < 1e-12 * peak && peak < 0.9 * p.sigma_t0(),
                "{name}"
            );
        } else {
            assert_eq!(peak, p.sigma_t0(), "{name}");
        }
        let end = t_end(&p);
        let pts = run(
            &p,
            &[
                (Jump(u_peak), Jump(0.0), 1),
                (Jump(u_peak + 1.05 * end), Jump(0.0), 40_000),
            ],
        );
        let pk = &pts[1];
        assert_eq!(pk.regime, Regime::Elastic, "{name}");
        assert!(
            (pk.traction.x - peak).abs() <= 1e-9 * peak,
            "{name}: peak {} vs {peak}",
            pk.traction.x
        );
        assert!(
            on_surface(&p, pk.traction, 0.0) <= 1e-9,
            "{name}: F at peak"
        );
        assert!(
            pts[2].regime != Regime::Elastic && pts[2].traction.x < peak,
            "{name}: no softening after peak"
        );
        let smax = pts.iter().map(|q| q.traction.x).fold(f64::MIN, f64::max);
        assert!(smax <= peak * (1.0 + 1e-12), "{name}: overshoot {smax}");
        // softening points stay on the envelope σ = σt_e(κ)
        for q in &pts[2..] {
            assert!(
                (q.traction.x - p.effective_tensile_strength(q.state.kappa)).abs() <= 1e-9 * p.c0(),
                "{name}"
            );
            assert_eq!(q.traction.y, 0.0);
        }
        let last = pts.last().unwrap();
        let w_ref = mode_i_work(&p);
        if !name.starts_with("capped") {
            // GfI plus the energy of the rounded end of the tension curve (< 1e-6 GfI)
            let expected = p.gf_i() + p.tension_rounding_energy();
            assert!(p.tension_rounding_energy() < 1e-6 * p.gf_i());
            assert!(
                (w_ref - expected).abs() < 1e-9 * p.gf_i(),
                "{name}: {w_ref} vs {expected}"
            );
        }
        let rel = (last.dissipated - w_ref).abs() / w_ref;
        assert!(
            rel < 1e-3,
            "{name}: dissipated {} vs {w_ref} (rel {rel:e})",
            last.dissipated
        );
        let rel_w = (last.work - w_ref).abs() / w_ref;
        assert!(rel_w < 1e-3, "{name}: work {} vs {w_ref}", last.work);
        assert!(last.stored < 1e-6 * w_ref, "{name}: stored {}", last.stored);
        println!("{name}: Mode-I peak {peak:.6e} Pa, dissipated {:.6} J/m² (ref {w_ref:.6}, rel {rel:.1e})", last.dissipated);
    }
}

#[test]
fn shear_at_held_normal_stress_peak_and_residual() {
    for (name, p) in all_sets() {
        for sn in [-0.25 * p.c0(), -0.75 * p.c0(), -2.0 * p.c0()] {
            let tp = held_normal_peak(&p, sn);
            let a0 = p.c0() - p.mu() * p.effective_tensile_strength(0.0);
            assert!((tp - ((p.c0() - p.mu() * sn).powi(2) - a0 * a0).sqrt()).abs() < 1e-9 * tp);
            let us_peak = tp / p.ks();
            let us_end = 1.2 * c_end(&p) + held_normal_residual(&p, sn) / p.ks();
            let pts = run(
                &p,
                &[
                    (Traction(sn), Jump(0.0), 10),
                    (Traction(sn), Jump(us_peak), 1),
                    (Traction(sn), Jump(us_end), 20_000),
                ],
            );
            let tag = format!("{name} sigma_N = {sn:e}");
            let pk = &pts[11];
            assert_eq!(pk.regime, Regime::Elastic, "{tag}");
            assert!(
                (pk.traction.y - tp).abs() <= 1e-9 * tp,
                "{tag}: peak {} vs {tp}",
                pk.traction.y
            );
            assert!(on_surface(&p, pk.traction, 0.0) <= 1e-9, "{tag}: F at peak");
            assert!(
                pts[12].regime != Regime::Elastic && pts[12].traction.y < tp,
                "{tag}"
            );
            let tmax = pts.iter().map(|q| q.traction.y).fold(f64::MIN, f64::max);
            assert!(tmax <= tp * (1.0 + 1e-12), "{tag}: overshoot");
            for q in &pts[1..] {
                let goal = if q.step <= 10 {
                    sn * q.step as f64 / 10.0
                } else {
                    sn
                };
                assert!(
                    (q.traction.x - goal).abs() <= 1e-9 * p.c0(),
                    "{tag}: sigma not held"
                );
            }
            for q in &pts[12..] {
                let env = held_normal_envelope(&p, sn, q.state.kappa);
                assert!(
                    (q.traction.y - env).abs() <= 1e-9 * p.c0(),
                    "{tag}: off the envelope at {}",
                    q.step
                );
                assert!(on_surface(&p, q.traction, q.state.kappa) <= 1e-9, "{tag}");
            }
            let last = pts.last().unwrap();
            let res = held_normal_residual(&p, sn);
            assert!(
                (last.traction.y - res).abs() <= 1e-9 * p.c0(),
                "{tag}: residual {} vs {res}",
                last.traction.y
            );
            assert!(
                last.state.kappa >= c_end(&p),
                "{tag}: did not reach the residual"
            );
        }
    }
}

#[test]
fn mode_ii_work_matches_the_envelope_integral() {
    for (name, p) in all_sets() {
        for sn in [-0.25 * p.c0(), -0.75 * p.c0(), -2.0 * p.c0()] {
            let k_end = c_end(&p);
            let r = mode_ii_work(&p, sn, k_end);
            let pts = run(
                &p,
                &[
                    (Traction(sn), Jump(0.0), 10),
                    (Traction(sn), Jump(r.u_s), 20_000),
                ],
            );
            let last = pts.last().unwrap();
            let tag = format!("{name} sigma_N = {sn:e}");
            let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
            assert!(
                rel(last.work, r.work) < 5e-3,
                "{tag}: work {} vs {}",
                last.work,
                r.work
            );
            assert!(
                rel(last.dissipated + last.stored, r.work) < 5e-3,
                "{tag}: energy balance"
            );
            assert!(
                rel(last.dissipated, r.dissipated) < 5e-3,
                "{tag}: dissipated {} vs {}",
                last.dissipated,
                r.dissipated
            );
            assert!(
                rel(last.state.kappa, k_end) < 5e-3,
                "{tag}: kappa {} vs {k_end}",
                last.state.kappa
            );
            assert!(rel(last.traction.y, r.tau) < 5e-3, "{tag}");
            let dil_ref = r.u_n - sn / p.kn();
            if dil_ref > 1e-3 * k_end {
                assert!(
                    rel(last.state.u_pn, dil_ref) < 5e-3,
                    "{tag}: dilatancy {} vs {dil_ref}",
                    last.state.u_pn
                );
            }
            println!(
                "{tag}: W {:.5} J/m² (ref {:.5}, rel {:.1e}), D {:.5} (ref {:.5})",
                last.work,
                r.work,
                rel(last.work, r.work),
                last.dissipated,
                r.dissipated
            );
        }
    }
}

#[test]
fn inclined_interface_under_uniaxial_load() {
    for (name, p) in all_sets() {
        let phi = p.mu().atan();
        for deg in [0.0, 15.0, 25.0, 40.0, 50.0, 65.0, 75.0, 85.0] {
            let th = f64::to_radians(deg);
            for tension in [true, false] {
                let tag = format!(
                    "{name} theta = {deg}° {}",
                    if tension { "tension" } else { "compression" }
                );
                let Some(pk) = inclined_peak(&p, th, tension) else {
                    assert!(!tension && th <= phi, "{tag}: no peak");
                    // no peak in compression for θ ≤ φ: stays elastic up to a huge load
                    let t = inclined_traction(-20.0 * p.c0(), th);
                    let pts = run(&p, &[(Traction(t.x), Traction(t.y), 50)]);
                    assert!(pts.iter().all(|q| q.regime == Regime::Elastic), "{tag}");
                    continue;
                };
                assert!(tension || th > phi, "{tag}: compressive peak below phi");
                let t = inclined_traction(pk, th);
                let pts = run(&p, &[(Traction(t.x), Traction(t.y), 20)]);
                let last = pts.last().unwrap();
                assert!(pts.iter().all(|q| q.regime == Regime::Elastic), "{tag}");
                assert!(
                    on_surface(&p, last.traction, 0.0) <= 1e-9,
                    "{tag}: F = {:e}",
                    gbk_yield(&p, last.traction, 0.0)
                );
                assert!(
                    (last.jump.x - t.x / p.kn()).abs() <= 1e-12 * t.norm() / p.kn() + 1e-20,
                    "{tag}"
                );
                // 1e-6 beyond the peak the prescribed traction cannot be held
                let t2 = inclined_traction(pk * (1.0 + 1e-6), th);
                let rows = [PathTarget::new(Traction(t2.x), Traction(t2.y), 1)];
                let err = run_law_path(&p, &rows).expect_err(&tag).to_string();
                assert!(err.contains("cannot be reached"), "{tag}: {err}");
            }
        }
    }
}

#[test]
fn mode_i_unloading_and_reloading() {
    for (name, p0) in all_sets() {
        for beta in [0.0, 0.5, 1.0] {
            let p = p0.with_plastic_fraction(beta).unwrap();
            let (_, u_peak) = mode_i_peak(&p);
            // u* within the tensile softening of every shape (the linear law ends at 2 GfI/σt0)
            let end = 3.6 * p.gf_i() / p.sigma_t0();
            for frac in [0.1, 0.3, 0.5] {
                let tag = format!("{name} beta = {beta} u* = peak + {frac}·3.6 GfI/sigma_t0");
                let u_star = u_peak + frac * end;
                let pts = run(
                    &p,
                    &[
                        (Jump(u_star), Jump(0.0), 2000),
                        (Traction(0.0), Jump(0.0), 20),
                        (Jump(u_star), Jump(0.0), 20),
                        (Jump(u_star + 0.02 * end), Jump(0.0), 40),
                    ],
                );
                let star = pts[2000];
                let (s_star, k_star) = (star.traction.x, star.state.kappa);
                assert!(s_star > 0.0, "{tag}");
                let u_in = u_star - s_star / p.kn();
                assert!(
                    (k_star - u_in).abs() <= 1e-9 * u_in,
                    "{tag}: Mode-I inelastic opening is kappa"
                );
                // unloading: elastic, along the secant towards u_pn = β u_i,n(u*)
                let unl = &pts[2001..=2020];
                assert!(unl.iter().all(|q| q.regime == Regime::Elastic), "{tag}");
                let zero = pts[2020];
                assert!(zero.traction.x.abs() <= 1e-9 * p.c0(), "{tag}");
                assert!(
                    (zero.jump.x - beta * u_in).abs() <= 1e-9 * u_in,
                    "{tag}: sigma = 0 at {} vs {}",
                    zero.jump.x,
                    beta * u_in
                );
                assert!(
                    (zero.state.u_pn - beta * u_in).abs() <= 1e-9 * u_in,
                    "{tag}"
                );
                let slope = unl[0].tangent[(0, 0)];
                for q in unl {
                    // the σ = 0 end sits on the kink between the secant and contact: its tangent is one-sided
                    if q.step < 2020 {
                        assert_eq!(q.tangent[(0, 0)], slope, "{tag}: unloading tangent changes");
                    }
                    assert!(
                        (q.traction.x - slope * (q.jump.x - beta * u_in)).abs() <= 1e-9 * p.c0(),
                        "{tag}: not linear"
                    );
                }
                if beta == 0.0 {
                    let secant = s_star / u_star;
                    assert!(
                        (slope - secant).abs() <= 1e-12 * p.kn() + 1e-9 * secant,
                        "{tag}: beta = 0 unloads to the origin"
                    );
                }
                if beta == 1.0 {
                    assert_eq!(slope, p.kn(), "{tag}: beta = 1 unloads with slope kn");
                }
                // reloading: elastic up to u*, meets the envelope there, no regained strength
                let rel = &pts[2021..=2040];
                assert!(rel.iter().all(|q| q.regime == Regime::Elastic), "{tag}");
                assert!(
                    rel.iter().all(|q| q.traction.x <= s_star + 1e-9 * p.c0()),
                    "{tag}: regained strength"
                );
                assert!(
                    (pts[2040].traction.x - s_star).abs() <= 1e-9 * p.c0(),
                    "{tag}"
                );
                let beyond = &pts[2041..];
                assert!(
                    beyond[0].regime != Regime::Elastic,
                    "{tag}: no yield beyond u*"
                );
                for q in beyond {
                    assert!(q.traction.x < s_star, "{tag}");
                    assert!(
                        (q.traction.x - p.effective_tensile_strength(q.state.kappa)).abs()
                            <= 1e-9 * p.c0(),
                        "{tag}"
                    );
                }
            }
        }
    }
}
