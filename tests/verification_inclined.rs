//! FE-level uniaxial loading of an interface whose normal is inclined at θ to the load
//! (meshes/inclined_interface.geo, 1, 2 and 4 interface elements): the peak from `F(p cos²θ, p sinθ cosθ) = 0`
//! in tension, and in compression a peak only for θ > φ. The left block is held, the right block is rigid and
//! pulled (pushed) along x with its y displacement free, so the traction on the interface stays parallel to x.

mod verification_common;

use czfem::analytical::single_interface::{inclined_peak, inclined_traction};
use czfem::law::gbk::{gbk_yield, GbkParams, Regime};
use verification_common::*;

/// Raw x displacement (m) of the rigid block under the uniaxial stress `load` (Pa), while elastic:
/// the jump is `C t` with `C = n nᵀ/k_n + s sᵀ/k_s` and `t = (load cos θ, 0)`.
fn elastic_ux(p: &GbkParams, theta: f64, load: f64) -> f64 {
    let (s, c) = theta.sin_cos();
    load * c * (c * c / p.kn() + s * s / p.ks())
}

#[test]
fn inclined_interface_under_uniaxial_tension_and_compression() {
    for deg in [20.0, 50.0, 70.0] {
        let th = f64::to_radians(deg);
        let meshes: Vec<_> = SIZES.iter().map(|&h| inclined_interface(deg, h)).collect();
        for (name, spec) in all_sets() {
            let p = params(&spec);
            let phi = p.mu().atan();
            let s = p.softening();
            let soft = s
                .end(p.sigma_t0(), p.gf_i())
                .min(s.end(p.c0(), p.gf_ii()))
                .min(5.0 * p.gf_i() / p.sigma_t0());
            for tension in [true, false] {
                let sign = if tension { 1.0 } else { -1.0 };
                let peak = inclined_peak(&p, th, tension);
                assert_eq!(
                    peak.is_some(),
                    tension || th > phi,
                    "{name} θ = {deg}°: a compressive peak exists only for θ > φ"
                );
                // to the peak, then a little beyond; without a peak to 20 c0 of compression
                let targets = match peak {
                    Some(pk) => {
                        let u0 = elastic_ux(&p, th, pk);
                        let mut t = vec![u0];
                        t.extend(linspace(u0, u0 + sign * 0.05 * soft, 40));
                        t
                    }
                    None => linspace(0.0, elastic_ux(&p, th, -20.0 * p.c0()), 20),
                };
                let loading = Loading::Uniaxial { sign, targets };
                let mut first: Option<f64> = None;
                for mesh in &meshes {
                    let fe = run_stepped(&case_text(&spec, &loading), mesh, &loading);
                    let tag = format!(
                        "{name}, θ = {deg}°, {}, {} interface elements",
                        if tension { "tension" } else { "compression" },
                        fe.interfaces()
                    );
                    let u = fe.uniform();
                    // the normal of the laced interface is ±(cos θ, sin θ)
                    let n = fe.model.frames[0].normal;
                    assert!(
                        (n[0].abs() - th.cos()).abs() < 1e-12
                            && (n[1].abs() - th.sin()).abs() < 1e-12,
                        "{tag}: normal {n:?}"
                    );
                    // the uniaxial stress p = F_x / (L cos θ) for the interface length L (thickness 1)
                    let stress = |i: usize| fe.steps[i].block_force[0] / (fe.area * th.cos());
                    for s in &fe.steps {
                        assert!(
                            s.block_force[1].abs() <= 1e-9 * p.c0() * fe.area,
                            "{tag}: lateral force {}",
                            s.block_force[1]
                        );
                    }
                    let Some(pk) = peak else {
                        // no peak: elastic all the way to 20 c0 of compression, nothing dissipated
                        assert!(u.iter().all(|q| q.regime == Regime::Elastic), "{tag}");
                        let last = u.len() - 1;
                        assert!(
                            close(stress(last), -20.0 * p.c0(), p.c0()),
                            "{tag}: {}",
                            stress(last)
                        );
                        assert!(gbk_yield(&p, u[last].traction, 0.0) < 0.0, "{tag}");
                        assert_eq!(fe.steps[last].record.dissipated_j, 0.0, "{tag}");
                        println!("{tag}: no peak, elastic to {:.3e} Pa", stress(last));
                        continue;
                    };
                    let t_pk = inclined_traction(pk, th);
                    assert_eq!(u[1].regime, Regime::Elastic, "{tag}");
                    assert!(
                        close(stress(1), pk, p.c0()),
                        "{tag}: peak {} vs {pk}",
                        stress(1)
                    );
                    assert!(
                        close(u[1].traction.x, t_pk.x, p.c0())
                            && close(u[1].traction.y.abs(), t_pk.y.abs(), p.c0()),
                        "{tag}: traction {:?} vs {t_pk:?}",
                        u[1].traction
                    );
                    assert!(
                        gbk_yield(&p, u[1].traction, 0.0).abs() <= 1e-9 * p.c0(),
                        "{tag}: F at the peak"
                    );
                    // beyond the peak the load falls: the peak is the maximum
                    assert!(u[2].regime != Regime::Elastic, "{tag}: softens");
                    for i in 2..u.len() {
                        assert!(
                            stress(i).abs() <= pk.abs() * (1.0 + REL),
                            "{tag}: step {i} exceeds the peak: {}",
                            stress(i)
                        );
                    }
                    assert_matches_law(&tag, &p, &u, &replay(&p, &u));
                    match first {
                        None => first = Some(stress(1)),
                        Some(f) => assert!(close(stress(1), f, p.c0()), "{tag}: mesh"),
                    }
                    println!("{tag}: peak {:.6e} Pa (closed form {pk:.6e})", stress(1));
                }
            }
        }
    }
}
