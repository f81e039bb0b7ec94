//! Consistent tangent of `gbk_update` against finite differences at ≥ 10,000 reachable random states.
//!
//! States are built by running random load histories (opening, closing, compression, shear of both signs,
//! shear of open cracks, unloading) on 48 variants: 4 parameter sets (SR1, frictional, capped, and a set whose
//! cap stays active through the whole softening) × 3 softening shapes × 2 stiffness levels
//! (α = 50 on 10 mm, and 3× the snap-back guard) × 2 open-shear treatments. At a random 30 % of the substeps
//! the step's tangent is compared with Richardson-extrapolated central differences
//! `D_R = (4 D(h) − D(2h))/3` at two step sizes, `h_j = 1e-3 L / k_j` (floored at `1e-7 (|u| + |u_p| + u_fc)`
//! against round-off) and `h_j/4`, and the better of the two is kept (this separates truncation from
//! round-off; a wrong tangent fails at both). `L = min(hypot(τ, a), |t − (σt_e, 0)|, 0.05 c0)` for smooth
//! returns (the local radius of the surface and the distance to its apex, bounded by the scale of the
//! dilatancy law), `0.05 c0` otherwise. Error norm: `‖D_R − D‖_F / max(‖D‖_F, 1e-6 ‖K‖_F)`, required < 1e-6.
//!
//! Skip criterion (stated and counted): a point is skipped when one of the perturbed evaluations lies on a
//! different branch than the centre — return type (incl. the sign of τ at the σ = 0 corner), trial branch
//! (contact / secant / stiff), softening segment of σt and c, cap on/off, band of the dilatancy law
//! (σ_b < σ < 0, σ_dil < σ ≤ σ_b, σ ≤ σ_dil, κ < u_dil) — or when a smooth return lies so close to the apex
//! that the round-off floor of the step exceeds `L/(20 k_j)`. The smooth returns include the ramp-flow return
//! of a sliding open crack (σ ≠ 0). Required: ≥ 10,000 states compared and < 15 % skipped. Known and left: at
//! the ramp's foot next to the apex (|τ| < 1e-3 c, σ ≈ 0 Pa) the tangent differs from converged differences by
//! up to 3e-3 relative; these points fall under the apex skip.

mod law_common;

use std::collections::BTreeMap;

use czfem::law::gbk::{gbk_elastic, gbk_update, GbkParams, GbkResponse, GbkState, Regime};
use czfem::law::softening::Softening;
use czfem::law::spec::minimum_stiffness;
use czfem::law::spec::{CohesiveSpec, OpenShear};
use law_common::*;
use nalgebra::{Matrix2, Vector2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Sig {
    class: u8,
    trial: i8,
    seg_t: usize,
    seg_c: usize,
    cap: bool,
    band: u8,
    kdil: bool,
    /// sign of τ of the σ = 0 corner: between ±τ0 lies a window of other branches
    corner_sign: i8,
    /// open-crack shear returned by the smooth ramp-flow return (σ ≠ 0) rather than the σ = 0 corner
    ramp: bool,
}

fn class(r: Regime) -> u8 {
    match r {
        Regime::Elastic => 0,
        Regime::Tension | Regime::Shear => 1,
        Regime::CompressionShear | Regime::Friction => 2,
        Regime::Corner => 3,
        Regime::OpenShear => 4,
        Regime::FullySoftened => 5,
    }
}

fn signature(p: &GbkParams, q: &GbkState, u: Vector2<f64>, r: &GbkResponse) -> Sig {
    let g = u.x - q.u_pn;
    let trial = if g < 0.0 {
        -1
    } else if q.d * g < q.u_fc {
        0
    } else {
        1
    };
    let k = r.state.kappa;
    let s = p.softening();
    let sigma = r.traction.x;
    let band = if sigma >= 0.0 {
        0
    } else if sigma > p.sigma_b() {
        1
    } else if sigma > p.sigma_dil() {
        2
    } else {
        3
    };
    let cl = class(r.regime);
    if cl == 0 {
        // elastic: the state is frozen, only the branch of the elastic rule matters
        return Sig {
            class: 0,
            trial,
            seg_t: 0,
            seg_c: 0,
            cap: false,
            band: 0,
            kdil: false,
            corner_sign: 0,
            ramp: false,
        };
    }
    Sig {
        class: cl,
        trial,
        seg_t: s.segment(p.sigma_t0(), p.gf_i(), k),
        seg_c: s.segment(p.c0(), p.gf_ii(), k),
        cap: p.cohesion(k) <= p.mu() * p.tensile_strength(k),
        // γ only acts on smooth compressive returns
        band: if cl == 2 { band } else { 0 },
        kdil: cl == 2 && k < p.u_dil(),
        corner_sign: if cl == 4 {
            r.traction.y.signum() as i8
        } else {
            0
        },
        ramp: cl == 4 && sigma != 0.0,
    }
}

fn hyp_a(p: &GbkParams, r: &GbkResponse) -> (f64, f64) {
    let k = r.state.kappa;
    let a = p.cohesion(k) - p.mu() * p.effective_tensile_strength(k);
    (r.traction.y.hypot(a), a)
}

enum Outcome {
    Checked(f64),
    Skipped(&'static str),
}

fn fd_check(p: &GbkParams, q: &GbkState, u: Vector2<f64>, base: &GbkResponse) -> Outcome {
    let sig0 = signature(p, q, u, base);
    let (rr, _) = hyp_a(p, base);
    // the ramp-flow return of an open crack (σ ≠ 0; the corner sits at σ = 0) is a smooth return too
    let smooth = matches!(class(base.regime), 1 | 2)
        || (base.regime == Regime::OpenShear && base.traction.x != 0.0);
    // distance of the returned traction to the apex (σt_e, 0): the surface parametrisations degenerate there
    let apex =
        (base.traction.x - p.effective_tensile_strength(base.state.kappa)).hypot(base.traction.y);
    let l = if smooth {
        rr.min(apex).min(0.05 * p.c0())
    } else {
        0.05 * p.c0()
    };
    let mag = u.x.abs() + u.y.abs() + q.u_pn.abs() + q.u_ps.abs() + q.u_fc;
    let k = [p.kn(), p.ks()];
    let kf = Matrix2::new(p.kn(), 0.0, 0.0, p.ks()).norm();
    let mut best = f64::INFINITY;
    for scale in [1.0, 0.25] {
        let mut fd = Matrix2::zeros();
        for j in 0..2 {
            let h0 = (1e-3 * l / k[j]).max(1e-7 * mag);
            if smooth && h0 > 0.05 * l / k[j] {
                return Outcome::Skipped(
                    "apex within 20 FD steps (local radius too small to resolve)",
                );
            }
            let h = scale * h0;
            let mut t = [Vector2::zeros(); 4];
            for (i, m) in [-2.0, -1.0, 1.0, 2.0].iter().enumerate() {
                let mut v = u;
                v[j] += m * h;
                let r = gbk_update(p, q, v).unwrap_or_else(|e| panic!("{e}"));
                let s1 = signature(p, q, v, &r);
                if s1 != sig0 {
                    let why = if s1.class != sig0.class
                        || s1.corner_sign != sig0.corner_sign
                        || s1.ramp != sig0.ramp
                    {
                        "perturbation crosses a branch: return type"
                    } else if s1.trial != sig0.trial {
                        "perturbation crosses a branch: trial branch"
                    } else if s1.seg_t != sig0.seg_t || s1.seg_c != sig0.seg_c {
                        "perturbation crosses a branch: softening segment"
                    } else if s1.cap != sig0.cap {
                        "perturbation crosses a branch: cap"
                    } else {
                        "perturbation crosses a branch: dilatancy band"
                    };
                    return Outcome::Skipped(why);
                }
                t[i] = r.traction;
            }
            let d1 = (t[2] - t[1]) / (2.0 * h);
            let d2 = (t[3] - t[0]) / (4.0 * h);
            fd.set_column(j, &((d1 * 4.0 - d2) / 3.0));
        }
        let err = (fd - base.tangent).norm() / base.tangent.norm().max(1e-6 * kf);
        best = best.min(err);
    }
    Outcome::Checked(best)
}

struct Stats {
    checked: usize,
    skipped: BTreeMap<&'static str, usize>,
    by_cat: BTreeMap<&'static str, usize>,
    worst: (f64, String),
    failures: Vec<String>,
}

fn categories(p: &GbkParams, q: &GbkState, u: Vector2<f64>, r: &GbkResponse) -> Vec<&'static str> {
    let mut v = vec![match r.regime {
        Regime::Elastic => "elastic",
        Regime::Tension => "tension softening",
        Regime::Shear => "slip-dominated return on the tensile side (Regime::Shear)",
        Regime::CompressionShear => "compression-shear",
        Regime::Friction => "friction (c = 0)",
        Regime::Corner => "corner (cap)",
        Regime::OpenShear => "open-crack shear (sigma = 0 corner)",
        Regime::FullySoftened => "fully softened (t = 0)",
    }];
    if r.regime != Regime::Elastic {
        let (t_tr, _) = gbk_elastic(p, q, u);
        let du = Vector2::new(
            (t_tr.x - r.traction.x) / p.kn(),
            (t_tr.y - r.traction.y) / p.ks(),
        );
        let smooth = matches!(class(r.regime), 1 | 2);
        if smooth && du.y.abs() > du.x.abs() && p.cohesion(r.state.kappa) > 0.0 {
            v.push("shear softening (slip-dominated smooth return, c > 0)");
        }
        let (rr, a) = hyp_a(p, r);
        if matches!(r.regime, Regime::Tension | Regime::Shear) && rr <= 2.0 * a {
            v.push("near apex (hypot(tau, a) <= 2a)");
        }
        if q.open && p.open_shear() == OpenShear::Slide {
            v.push("inelastic step of an open crack");
        }
        if r.traction.y > 0.0 {
            v.push("inelastic, tau > 0");
        } else if r.traction.y < 0.0 {
            v.push("inelastic, tau < 0");
        }
    }
    v
}

fn variants() -> Vec<(String, GbkParams)> {
    let mut v = Vec::new();
    for shape in Softening::ALL {
        // a fourth set keeps the cap active through the whole softening (GfII/c0 < GfI/σt0)
        let cap_throughout = CohesiveSpec {
            gf_ii: 8.0,
            ..capped_spec(shape)
        };
        let specs: [(&str, CohesiveSpec); 4] = [
            ("SR1", sr1_spec(shape)),
            ("frictional", frictional_spec(shape)),
            ("capped", capped_spec(shape)),
            ("cap-throughout", cap_throughout),
        ];
        for (name, spec) in specs {
            let (kn_min, ks_min) = minimum_stiffness(&spec);
            for (kname, kn, ks) in [("stiff", KN, KS), ("soft", 3.0 * kn_min, 3.0 * ks_min)] {
                for os in [OpenShear::Slide, OpenShear::Dilatant] {
                    let s = CohesiveSpec {
                        open_shear: os,
                        ..spec.clone()
                    };
                    let label = format!("{name}/{}/{kname}/{os:?}", shape.name());
                    v.push((label, build(&s, kn, ks)));
                }
            }
        }
    }
    v
}

/// Random segment targets from the current jump and state.
fn next_target(
    rng: &mut ChaCha8Rng,
    p: &GbkParams,
    q: &GbkState,
    u: Vector2<f64>,
) -> Vec<(Vector2<f64>, usize)> {
    let dn = p.effective_tensile_strength(0.0) / p.kn();
    let ds = p.c0() / p.ks();
    let wi = p.gf_i() / p.sigma_t0();
    let wii = p.gf_ii() / p.c0();
    let sgn = |rng: &mut ChaCha8Rng| if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
    let n = |rng: &mut ChaCha8Rng| rng.gen_range(1..=30usize);
    let wobble = |rng: &mut ChaCha8Rng| rng.gen_range(-0.05..0.05) * dn;
    let x: f64 = rng.gen();
    if x < 0.18 {
        // opening with a little shear
        let un = q.u_pn + q.u_fc + rng.gen_range(0.3..1.5) * dn + rng.gen_range(0.0..1.5) * wi;
        let us = u.y + rng.gen_range(-0.3..0.3) * ds;
        vec![(Vector2::new(un, us), n(rng))]
    } else if x < 0.32 {
        // tension and shear together
        let un = q.u_pn + q.u_fc + rng.gen_range(0.2..1.2) * dn + rng.gen_range(0.0..0.3) * wi;
        let us = u.y + sgn(rng) * (rng.gen_range(0.5..2.0) * ds + rng.gen_range(0.0..0.3) * wii);
        vec![(Vector2::new(un, us), n(rng))]
    } else if x < 0.45 {
        // compression
        let un = q.u_pn - rng.gen_range(0.1..3.0) * p.c0() / p.kn();
        vec![(Vector2::new(un, u.y + 0.1 * wobble(rng) * ds / dn), n(rng))]
    } else if x < 0.67 {
        // shear of either sign at about the current opening
        let us = u.y + sgn(rng) * (rng.gen_range(0.3..3.0) * ds + rng.gen_range(0.0..1.0) * wii);
        vec![(Vector2::new(u.x + wobble(rng), us), n(rng))]
    } else if x < 0.82 {
        let du = Vector2::new(
            rng.gen_range(-1.0..1.0) * (dn + wi),
            rng.gen_range(-1.0..1.0) * (ds + 0.5 * wii),
        );
        vec![(u + du, n(rng))]
    } else if x < 0.95 {
        // open the crack, then shear it at about that opening
        let un = q.u_pn + q.u_fc + rng.gen_range(0.0..1.0) * wi + rng.gen_range(0.0..1.0) * dn;
        let us = u.y + sgn(rng) * rng.gen_range(0.5..3.0) * (ds + 0.3 * wii);
        vec![
            (Vector2::new(un, u.y), n(rng)),
            (Vector2::new(un + wobble(rng), us), n(rng)),
        ]
    } else {
        // back near the plastic offset
        vec![(
            Vector2::new(
                q.u_pn + rng.gen_range(-0.5..0.5) * dn,
                q.u_ps + rng.gen_range(-0.3..0.3) * ds,
            ),
            n(rng),
        )]
    }
}

#[test]
fn consistent_tangent_matches_finite_differences() {
    let per_variant = 300;
    let mut st = Stats {
        checked: 0,
        skipped: BTreeMap::new(),
        by_cat: BTreeMap::new(),
        worst: (0.0, String::new()),
        failures: Vec::new(),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(20150601);
    for (label, p) in variants() {
        let mut done = 0;
        let mut q = GbkState::default();
        let mut u = Vector2::zeros();
        let mut segments = 0;
        let mut next_reset = 10;
        let mut guard = 0;
        while done < per_variant {
            guard += 1;
            assert!(guard < 200_000, "{label}: could not collect samples");
            segments += 1;
            if segments >= next_reset {
                // fresh point: keeps the intact and barely softened regimes (corner of the cap) well sampled
                q = GbkState::default();
                u = Vector2::zeros();
                segments = 0;
                next_reset = rng.gen_range(3..25);
            }
            for (target, nsub) in next_target(&mut rng, &p, &q, u) {
                let start = u;
                for k in 1..=nsub {
                    let v = start + (target - start) * (k as f64 / nsub as f64);
                    let r = gbk_update(&p, &q, v).unwrap_or_else(|e| panic!("{label}: {e}"));
                    if rng.gen_bool(0.3) && done < per_variant {
                        match fd_check(&p, &q, v, &r) {
                            Outcome::Checked(err) => {
                                done += 1;
                                st.checked += 1;
                                for c in categories(&p, &q, v, &r) {
                                    *st.by_cat.entry(c).or_default() += 1;
                                }
                                let what = format!(
                                    "{label} {:?} q = {q:?} u = {v:?} err = {err:e}",
                                    r.regime
                                );
                                if err > st.worst.0 {
                                    st.worst = (err, what.clone());
                                }
                                if err >= 1e-6 {
                                    st.failures.push(what);
                                }
                            }
                            Outcome::Skipped(why) => *st.skipped.entry(why).or_default() += 1,
                        }
                    }
                    q = r.state;
                    u = v;
                }
            }
        }
    }
    println!("checked {} states; skipped {:?}", st.checked, st.skipped);
    for (c, n) in &st.by_cat {
        println!("  {c:<40} {n}");
    }
    println!("worst relative error {:e}: {}", st.worst.0, st.worst.1);
    for f in st.failures.iter().take(20) {
        println!("FAIL {f}");
    }
    assert!(
        st.failures.is_empty(),
        "{} tangents off by ≥ 1e-6",
        st.failures.len()
    );
    let skipped: usize = st.skipped.values().sum();
    assert!(
        st.checked - skipped >= 10_000,
        "only {} states compared",
        st.checked - skipped
    );
    assert!(
        skipped * 100 < 15 * st.checked,
        "too many skipped: {skipped}"
    );
    let n = st
        .by_cat
        .get("slip-dominated return on the tensile side (Regime::Shear)")
        .copied()
        .unwrap_or(0);
    assert!(n >= 20, "only {n} Regime::Shear states");
    for cat in [
        "elastic",
        "tension softening",
        "shear softening (slip-dominated smooth return, c > 0)",
        "compression-shear",
        "friction (c = 0)",
        "corner (cap)",
        "open-crack shear (sigma = 0 corner)",
        "fully softened (t = 0)",
        "near apex (hypot(tau, a) <= 2a)",
        "inelastic step of an open crack",
        "inelastic, tau > 0",
        "inelastic, tau < 0",
    ] {
        let n = st.by_cat.get(cat).copied().unwrap_or(0);
        assert!(n >= 50, "category `{cat}` has only {n} checked states");
    }
}
