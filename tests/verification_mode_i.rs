//! FE-level Mode I on meshes/single_interface.geo with 1, 2 and 4 interface elements along the edge: the peak
//! σt_e(0) at u_n = σt_e(0)/k_n on F = 0, the softening envelope, the work to separation, the same numbers
//! from the law-point driver on the same path; then unloading to σ = 0 at u_pn = β κ*, closing into contact,
//! and reloading to the envelope with no regained strength. SR1, a strongly frictional set and a capped set
//! (c0 < μσt0, peak c0/μ), each with the three softening shapes.

mod verification_common;

use czfem::analytical::single_interface::{mode_i_peak, mode_i_work};
use czfem::law::gbk::{gbk_yield, GbkParams, Regime};
use czfem::law::path::{run_law_path, Control, PathTarget};
use czfem::law::spec::CohesiveSpec;
use verification_common::*;

/// Openings (m): the elastic limit, then along the softening curve to (almost) full separation.
fn opening_targets(p: &GbkParams) -> Vec<f64> {
    let (_, u_peak) = mode_i_peak(p);
    let f = |k: f64| p.effective_tensile_strength(k);
    let mut t = vec![u_peak];
    // κ grid with a first-order dissipation error ≤ 1.5e-7 GfI per step (≈ 0.05 % in total)
    for k in softening_grid(f, tension_end(p), 1.5e-7 * p.gf_i()) {
        // Mode I: the inelastic opening is κ, the elastic part σt_e(κ)/k_n
        t.push(k + f(k) / p.kn());
    }
    t
}

#[test]
fn mode_i_peak_envelope_and_work_for_1_2_4_elements() {
    let meshes: Vec<_> = SIZES.iter().map(|&h| single_interface(h)).collect();
    for (name, spec) in all_sets() {
        let p = params(&spec);
        let targets = opening_targets(&p);
        let (peak, u_peak) = mode_i_peak(&p);
        if name.starts_with("capped") {
            assert!((peak - p.c0() / p.mu()).abs() <= 1e-12 * peak, "{name}");
        } else {
            assert_eq!(peak, p.sigma_t0(), "{name}");
        }
        let w_ref = mode_i_work(&p);
        let mut reference: Option<Vec<Uniform>> = None;
        for mesh in &meshes {
            let loading = Loading::Opening {
                targets: targets.clone(),
            };
            let fe = run_fe(&case_text(&spec, &loading), mesh);
            let tag = format!("{name}, {} interface elements", fe.interfaces());
            let at = target_steps(&fe, &loading);
            assert_eq!(at[0], 1, "{tag}: the first step lands on the elastic limit");
            let u = fe.uniform();
            // the peak: elastic, exactly on the surface, at the closed-form opening
            let pk = u[1];
            assert_eq!(pk.regime, Regime::Elastic, "{tag}");
            assert!(close(pk.jump.x, u_peak, u_peak), "{tag}: u_n at peak");
            assert!(
                close(pk.traction.x, peak, p.c0()),
                "{tag}: peak {} vs {peak}",
                pk.traction.x
            );
            assert!(
                gbk_yield(&p, pk.traction, 0.0).abs() <= 1e-9 * p.c0(),
                "{tag}: F at the peak"
            );
            let smax = u.iter().map(|q| q.traction.x).fold(f64::MIN, f64::max);
            assert!(smax <= peak * (1.0 + REL), "{tag}: overshoot {smax}");
            assert!(
                u[2].regime != Regime::Elastic && u[2].traction.x < peak,
                "{tag}: softens after the peak"
            );
            // the envelope σ = σt_e(κ), no shear
            for q in &u[2..] {
                assert!(
                    close(
                        q.traction.x,
                        p.effective_tensile_strength(q.state.kappa),
                        p.c0()
                    ),
                    "{tag}: off the envelope at step {}",
                    q.record_step
                );
                assert!(q.traction.y.abs() <= 1e-9 * p.c0(), "{tag}: shear");
            }
            // the law-point driver on the same path
            let law = replay(&p, &u);
            assert_matches_law(&tag, &p, &u, &law);
            let last_law = law
                .last()
                .unwrap_or_else(|| panic!("{tag}: empty law path"));
            let rec = &fe.steps.last().unwrap_or_else(|| panic!("empty")).record;
            assert!(
                close(rec.dissipated_j, last_law.dissipated * fe.area, w_ref),
                "{tag}: FE dissipation {} vs law point {}",
                rec.dissipated_j,
                last_law.dissipated
            );
            // work to separation = GfI × area (capped: the integral of σt_e) within 0.1 %
            let last = u.last().unwrap_or_else(|| panic!("empty"));
            assert!(
                last.traction.x <= 1e-5 * peak,
                "{tag}: not separated, σ = {}",
                last.traction.x
            );
            if !name.starts_with("capped") {
                // GfI plus the energy of the rounded end of the tension law (≈ 3e-7 GfI, docs/cohesive_law.md)
                let rounded = p.gf_i() + p.tension_rounding_energy();
                assert!(rel(w_ref, rounded) < 1e-9, "{tag}: {w_ref} vs {rounded}");
            }
            let area = fe.area;
            assert!((area - 1.0).abs() < 1e-12, "{tag}: area {area}");
            for (what, v) in [
                ("dissipated", rec.dissipated_j),
                ("external work", rec.external_work_j),
            ] {
                assert!(
                    rel(v, w_ref * area) < 1e-3,
                    "{tag}: {what} {v} J vs {} J",
                    w_ref * area
                );
            }
            assert!(
                rec.stored_j < 1e-5 * w_ref,
                "{tag}: stored {}",
                rec.stored_j
            );
            // independent of the number of interface elements
            match &reference {
                None => reference = Some(u.clone()),
                Some(r) => {
                    assert_eq!(r.len(), u.len(), "{tag}");
                    for (a, b) in u.iter().zip(r) {
                        assert!(
                            close(a.traction.x, b.traction.x, p.c0())
                                && close(a.jump.x, b.jump.x, u_peak)
                                && close(a.state.kappa, b.state.kappa, u_peak),
                            "{tag}: differs from 1 element at step {}",
                            a.record_step
                        );
                    }
                }
            }
            println!(
                "{tag}: peak {:.6e} Pa, D {:.6} J, W {:.6} J (ref {w_ref:.6}), {} steps",
                pk.traction.x,
                rec.dissipated_j,
                rec.external_work_j,
                u.len() - 1
            );
        }
    }
}

/// Unloading from u* in the softening branch to σ = 0, into contact, and reloading past u*.
fn cycle(name: &str, spec: &CohesiveSpec, meshes: &[czfem::mesh::Mesh]) {
    let p = params(spec);
    let beta = spec.plastic_fraction;
    let (peak, u_peak) = mode_i_peak(&p);
    let end = tension_end(&p);
    let u_star = u_peak + 0.3 * end;
    let mut load: Vec<f64> = vec![u_peak];
    load.extend(linspace(u_peak, u_star, 200));
    // κ* from the law-point driver on the same openings, for the σ = 0 target β κ*
    let rows: Vec<PathTarget> = load
        .iter()
        .map(|&u| PathTarget::new(Control::Jump(u), Control::Jump(0.0), 1))
        .collect();
    let pts = run_law_path(&p, &rows).unwrap_or_else(|e| panic!("{e}"));
    let star = pts.last().unwrap_or_else(|| panic!("empty"));
    let (s_star, k_star) = (star.traction.x, star.state.kappa);
    let u_zero = beta * k_star;
    let u_contact = u_zero - 0.5 * peak / p.kn();
    let mut targets = load.clone();
    let t_star = targets.len() - 1;
    targets.extend(linspace(u_star, u_zero, 20));
    let t_zero = targets.len() - 1;
    targets.extend(linspace(u_zero, u_contact, 10));
    let t_contact = targets.len() - 1;
    targets.extend(linspace(u_contact, u_star, 40));
    let t_back = targets.len() - 1;
    targets.extend(linspace(u_star, u_star + 0.05 * end, 40));
    let loading = Loading::Opening { targets };
    for mesh in meshes {
        let fe = run_fe(&case_text(spec, &loading), mesh);
        let tag = format!(
            "{name}, beta = {beta}, {} interface elements",
            fe.interfaces()
        );
        let at = target_steps(&fe, &loading);
        let (i_star, i_zero, i_contact, i_back) =
            (at[t_star], at[t_zero], at[t_contact], at[t_back]);
        let u = fe.uniform();
        assert_matches_law(&tag, &p, &u, &replay(&p, &u));
        assert!(close(u[i_star].traction.x, s_star, p.c0()), "{tag}: σ*");
        // unloading and contact: elastic, κ frozen, linear towards the plastic offset β κ*
        assert!(close(u[i_star].state.kappa, k_star, k_star), "{tag}: κ*");
        let k_fe = u[i_star].state.kappa;
        let slope = (1.0 - u[i_star].state.d) * p.kn();
        for q in &u[i_star + 1..=i_contact] {
            assert_eq!(q.regime, Regime::Elastic, "{tag}: step {}", q.record_step);
            assert_eq!(q.state.kappa, k_fe, "{tag}: κ changed while unloading");
            let expect = if q.jump.x >= u_zero {
                slope * (q.jump.x - u_zero)
            } else {
                p.kn() * (q.jump.x - u_zero)
            };
            assert!(
                close(q.traction.x, expect, p.c0()),
                "{tag}: step {}: σ {} vs {expect}",
                q.record_step,
                q.traction.x
            );
        }
        let z = &u[i_zero];
        assert!(z.traction.x.abs() <= 1e-6 * p.c0(), "{tag}: σ at β κ*");
        assert!(close(z.state.u_pn, beta * k_star, k_star), "{tag}: u_pn");
        assert!(
            u[i_contact].traction.x < 0.0,
            "{tag}: contact carries compression"
        );
        // reloading: elastic up to u*, no regained strength, back on the envelope beyond
        for q in &u[i_contact + 1..=i_back] {
            assert_eq!(
                q.regime,
                Regime::Elastic,
                "{tag}: reloading step {}",
                q.record_step
            );
            assert!(
                q.traction.x <= s_star * (1.0 + REL),
                "{tag}: regained strength"
            );
        }
        assert!(
            close(u[i_back].traction.x, s_star, p.c0()),
            "{tag}: back at σ*"
        );
        for q in &u[i_back + 1..] {
            assert!(q.regime != Regime::Elastic, "{tag}: no yield beyond u*");
            assert!(q.traction.x < s_star, "{tag}");
            assert!(
                close(
                    q.traction.x,
                    p.effective_tensile_strength(q.state.kappa),
                    p.c0()
                ),
                "{tag}: off the envelope"
            );
        }
        println!(
            "{tag}: σ* {s_star:.6e} Pa at u* {u_star:.4e} m, σ = {:.2e} Pa at β κ* = {u_zero:.4e} m",
            z.traction.x
        );
    }
}

#[test]
fn mode_i_unload_reload_returns_to_the_envelope() {
    let meshes: Vec<_> = SIZES.iter().map(|&h| single_interface(h)).collect();
    for (name, spec) in all_sets() {
        cycle(&name, &spec, &meshes);
    }
    for beta in [0.0, 1.0] {
        let spec = CohesiveSpec {
            plastic_fraction: beta,
            ..sr1(czfem::law::softening::Softening::Bilinear)
        };
        cycle("SR1/bilinear", &spec, &meshes);
    }
}
