//! FE-level shear on meshes/single_interface.geo with 1, 2 and 4 interface elements: shear at three held
//! normal stresses (peak, envelope, residual μ|σ_N|, dilatancy, work against the semi-analytic integral) and
//! proportional jump paths at 15°, 45° and 75° from the normal (peak on F = 0). SR1, a strongly frictional set
//! and a capped set, each with the three softening shapes; every step also against the law-point driver.

mod verification_common;

use czfem::analytical::single_interface::{
    held_normal_envelope, held_normal_peak, held_normal_residual, inclined_peak, inclined_traction,
    mode_ii_work,
};
use czfem::law::gbk::{gbk_yield, GbkParams, Regime};
use czfem::law::path::{run_law_path, Control, PathTarget};
use nalgebra::Vector2;
use verification_common::*;

/// Slips (m) of a shear path at held `sn`: the elastic limit, then along the envelope, the last slip found
/// with the law-point driver so that κ ends at [`cohesion_end`] (just short of the end of the cohesion law,
/// the residual); and that κ.
fn slip_targets(p: &GbkParams, sn: f64) -> (Vec<f64>, f64) {
    let tp = held_normal_peak(p, sn);
    let end = cohesion_end(p);
    let mut t = vec![tp / p.ks()];
    let grid = softening_grid(
        |k| held_normal_envelope(p, sn, k),
        0.999 * end,
        8e-6 * p.gf_ii(),
    );
    for &k in &grid {
        t.push(mode_ii_work(p, sn, k).u_s);
    }
    let kappa_after = |extra: f64| {
        let rows: Vec<PathTarget> = t
            .iter()
            .chain(std::iter::once(&extra))
            .map(|&u| PathTarget::new(Control::Traction(sn), Control::Jump(u), 1))
            .collect();
        let pts = run_law_path(p, &rows).unwrap_or_else(|e| panic!("{e}"));
        pts.last().map_or(0.0, |q| q.state.kappa)
    };
    let last = t.last().copied().unwrap_or(0.0);
    let (mut lo, mut hi) = (last, last + 0.01 * end);
    assert!(kappa_after(hi) > end, "bracket");
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if kappa_after(mid) > end {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let k_end = kappa_after(lo);
    t.push(lo);
    (t, k_end)
}

#[test]
fn shear_at_held_normal_stress_for_1_2_4_elements() {
    let meshes: Vec<_> = SIZES.iter().map(|&h| single_interface(h)).collect();
    for (name, spec) in all_sets() {
        let p = params(&spec);
        for sn in [-0.25 * p.c0(), -0.75 * p.c0(), -2.0 * p.c0()] {
            let (targets, k_end) = slip_targets(&p, sn);
            let tp = held_normal_peak(&p, sn);
            let res = held_normal_residual(&p, sn);
            let loading = Loading::HeldNormal {
                sigma_n: sn,
                targets,
            };
            let mut reference: Option<Vec<Uniform>> = None;
            for mesh in &meshes {
                let fe = run_stepped(&case_text(&spec, &loading), mesh, &loading);
                let tag = format!(
                    "{name}, sigma_N = {sn:e} Pa, {} interface elements",
                    fe.interfaces()
                );
                let at = target_steps(&fe, &loading);
                assert_eq!(at[0], 1, "{tag}");
                let u = fe.uniform();
                // the normal stress is held at every step
                for q in &u {
                    assert!(
                        close(q.traction.x, sn, p.c0()),
                        "{tag}: σ = {}",
                        q.traction.x
                    );
                }
                // the peak
                let pk = u[1];
                assert_eq!(pk.regime, Regime::Elastic, "{tag}");
                assert!(
                    close(pk.traction.y.abs(), tp, p.c0()),
                    "{tag}: peak {} vs {tp}",
                    pk.traction.y
                );
                assert!(
                    gbk_yield(&p, pk.traction, 0.0).abs() <= 1e-9 * p.c0(),
                    "{tag}: F at the peak"
                );
                let tmax = u.iter().map(|q| q.traction.y.abs()).fold(0.0, f64::max);
                assert!(tmax <= tp * (1.0 + REL), "{tag}: overshoot {tmax}");
                assert!(
                    u[2].regime != Regime::Elastic,
                    "{tag}: softens after the peak"
                );
                // the envelope τ(κ) at held σ_N
                for q in &u[2..] {
                    let env = held_normal_envelope(&p, sn, q.state.kappa);
                    assert!(
                        close(q.traction.y.abs(), env, p.c0()),
                        "{tag}: step {}: τ {} vs envelope {env}",
                        q.record_step,
                        q.traction.y
                    );
                }
                // the residual μ|σ_N|
                let last = *u.last().unwrap_or_else(|| panic!("empty"));
                assert!(
                    close(last.state.kappa, k_end, k_end),
                    "{tag}: κ {} vs {k_end}",
                    last.state.kappa
                );
                assert!(
                    close(last.traction.y.abs(), res, p.c0()),
                    "{tag}: residual {} vs {res}",
                    last.traction.y
                );
                // the law-point driver, on the FE's jumps and independently at held σ_N on its slips
                assert_matches_law(&tag, &p, &u, &replay(&p, &u));
                let rows: Vec<PathTarget> = u[1..]
                    .iter()
                    .map(|q| PathTarget::new(Control::Traction(sn), Control::Jump(q.jump.y), 1))
                    .collect();
                let held = run_law_path(&p, &rows).unwrap_or_else(|e| panic!("{tag}: {e}"));
                for (q, l) in u[1..].iter().zip(&held[1..]) {
                    assert!(
                        close(q.jump.x, l.jump.x, p.c0() / p.kn() + k_end)
                            && close(q.traction.y, l.traction.y, p.c0()),
                        "{tag}: step {}: FE ({:e}, {:e}) vs held-stress law point ({:e}, {:e})",
                        q.record_step,
                        q.jump.x,
                        q.traction.y,
                        l.jump.x,
                        l.traction.y
                    );
                }
                // work against the semi-analytic integral of the envelope (the FE ledger starts after the
                // normal stress is applied: add its elastic energy σ_N²/(2 k_n))
                let w = mode_ii_work(&p, sn, last.state.kappa);
                let rec = &fe.steps.last().unwrap_or_else(|| panic!("empty")).record;
                let w_fe = rec.external_work_j / fe.area + 0.5 * sn * sn / p.kn();
                assert!(
                    rel(w_fe, w.work) < 5e-3,
                    "{tag}: work {w_fe} vs {} J/m²",
                    w.work
                );
                assert!(
                    rel(rec.dissipated_j / fe.area, w.dissipated) < 5e-3,
                    "{tag}: dissipated {} vs {} J/m²",
                    rec.dissipated_j / fe.area,
                    w.dissipated
                );
                let dil = w.u_n - sn / p.kn();
                if dil > 1e-3 * k_end {
                    assert!(
                        rel(last.state.u_pn, dil) < 5e-3,
                        "{tag}: dilatancy {} vs {dil}",
                        last.state.u_pn
                    );
                }
                match &reference {
                    None => reference = Some(u.clone()),
                    Some(r) => {
                        assert_eq!(r.len(), u.len(), "{tag}: step count");
                        for (a, b) in u.iter().zip(r) {
                            assert!(
                                close(a.traction.y, b.traction.y, p.c0())
                                    && close(a.jump.x, b.jump.x, p.c0() / p.kn() + k_end),
                                "{tag}: differs from 1 element at step {}",
                                a.record_step
                            );
                        }
                    }
                }
                println!(
                    "{tag}: peak {:.6e} (ref {tp:.6e}), end {:.6e} (residual {res:.6e}) Pa, W {w_fe:.4} \
                     (ref {:.4}) J/m², {} steps",
                    pk.traction.y.abs(),
                    last.traction.y.abs(),
                    w.work,
                    u.len() - 1
                );
            }
        }
    }
}

#[test]
fn proportional_jump_paths_for_1_2_4_elements() {
    let meshes: Vec<_> = SIZES.iter().map(|&h| single_interface(h)).collect();
    for (name, spec) in all_sets() {
        let p = params(&spec);
        let s = p.softening();
        let ends = s
            .end(p.sigma_t0(), p.gf_i())
            .min(s.end(p.c0(), p.gf_ii()))
            .min(8.0 * p.gf_i() / p.sigma_t0());
        for deg in [15.0, 45.0, 75.0] {
            let th = f64::to_radians(deg);
            // the elastic trial t = a (k_n cos θ, k_s sin θ) meets F = 0 where a traction ray at θ_t does
            let th_t = (p.ks() * th.sin()).atan2(p.kn() * th.cos());
            let p_peak = inclined_peak(&p, th_t, true).unwrap_or_else(|| panic!("{name}: no peak"));
            let t_peak = inclined_traction(p_peak, th_t);
            let a_peak = t_peak.x / (p.kn() * th.cos());
            let mut targets = vec![a_peak];
            // κ ≤ a − a_peak stays below half the earliest end of the laws: the point never fully softens
            targets.extend(linspace(a_peak, a_peak + 0.5 * ends, 300));
            let loading = Loading::Proportional { theta: th, targets };
            let mut reference: Option<Vec<Uniform>> = None;
            for mesh in &meshes {
                let fe = run_stepped(&case_text(&spec, &loading), mesh, &loading);
                let tag = format!(
                    "{name}, theta = {deg}°, {} interface elements",
                    fe.interfaces()
                );
                let at = target_steps(&fe, &loading);
                assert_eq!(at[0], 1, "{tag}");
                let u = fe.uniform();
                let pk = u[1];
                assert_eq!(pk.regime, Regime::Elastic, "{tag}");
                assert!(
                    close(pk.traction.x, t_peak.x, p.c0())
                        && close(pk.traction.y.abs(), t_peak.y, p.c0()),
                    "{tag}: peak {:?} vs {t_peak:?}",
                    pk.traction
                );
                assert!(
                    gbk_yield(&p, pk.traction, 0.0).abs() <= 1e-9 * p.c0(),
                    "{tag}: F at the peak"
                );
                // the jump is proportional: u_s / u_n = tan θ
                for q in &u[1..] {
                    assert!(
                        close(q.jump.y.abs(), q.jump.x * th.tan(), q.jump.x),
                        "{tag}: jump {:?} not at {deg}°",
                        q.jump
                    );
                }
                // the platen force t·d (the work-conjugate load) peaks at the elastic limit
                let f_peak = fe.steps[1].record.load_n;
                let d = Vector2::new(th.cos(), th.sin());
                let t_d = pk.traction.x * d.x + pk.traction.y.abs() * d.y;
                assert!(close(f_peak, t_d * fe.area, p.c0()), "{tag}: platen force");
                assert!(
                    u[2].regime != Regime::Elastic,
                    "{tag}: softens after the peak"
                );
                for q in &u[2..] {
                    assert!(
                        gbk_yield(&p, q.traction, q.state.kappa).abs() <= 1e-9 * p.c0(),
                        "{tag}: off the surface at step {}",
                        q.record_step
                    );
                }
                assert_matches_law(&tag, &p, &u, &replay(&p, &u));
                let rec = &fe.steps.last().unwrap_or_else(|| panic!("empty")).record;
                assert!(
                    rec.energy_imbalance_rel.abs() < 1e-2,
                    "{tag}: energy imbalance {}",
                    rec.energy_imbalance_rel
                );
                match &reference {
                    None => reference = Some(u.clone()),
                    Some(r) => {
                        assert_eq!(r.len(), u.len(), "{tag}: step count");
                        for (a, b) in u.iter().zip(r) {
                            assert!(
                                close(a.traction.x, b.traction.x, p.c0())
                                    && close(a.traction.y.abs(), b.traction.y.abs(), p.c0()),
                                "{tag}: differs from 1 element at step {}",
                                a.record_step
                            );
                        }
                    }
                }
                println!(
                    "{tag}: peak (σ, τ) = ({:.6e}, {:.6e}) Pa, ref ({:.6e}, {:.6e})",
                    pk.traction.x,
                    pk.traction.y.abs(),
                    t_peak.x,
                    t_peak.y
                );
            }
        }
    }
}
