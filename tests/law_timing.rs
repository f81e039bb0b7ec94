//! Cost of one `gbk_update` per regime (median ns per call). Ignored by default; measure in release:
//! `cargo test --release --test law_timing -- --ignored --nocapture`.

mod law_common;

use std::hint::black_box;
use std::time::Instant;

use czfem::law::gbk::{gbk_update, GbkParams, GbkState, Regime};
use czfem::law::path::Control::{Jump, Traction};
use czfem::law::softening::Softening;
use law_common::*;
use nalgebra::Vector2;

/// Median over `batches` of the mean time per call of `f` over `reps` calls (ns).
fn median_ns(cases: &[(GbkState, Vector2<f64>)], p: &GbkParams, batches: usize) -> f64 {
    let mut t = Vec::with_capacity(batches);
    for _ in 0..batches {
        let start = Instant::now();
        for (q, u) in cases {
            let r = gbk_update(black_box(p), black_box(q), black_box(*u));
            black_box(&r);
        }
        t.push(start.elapsed().as_secs_f64() * 1e9 / cases.len() as f64);
    }
    t.sort_by(f64::total_cmp);
    t[batches / 2]
}

/// (committed state, next jump) pairs taken from a path, keeping the steps of the wanted regimes.
fn cases_from(
    p: &GbkParams,
    rows: &[(czfem::law::path::Control, czfem::law::path::Control, usize)],
    want: &[Regime],
) -> Vec<(GbkState, Vector2<f64>)> {
    let pts = run(p, rows);
    pts.windows(2)
        .filter(|w| want.contains(&w[1].regime))
        .map(|w| (w[0].state, w[1].jump))
        .collect()
}

#[test]
#[ignore]
fn cost_of_one_update() {
    let p = build(&sr1_spec(Softening::Bilinear), KN, KS);
    let (_, u_peak) = czfem::analytical::single_interface::mode_i_peak(&p);
    let sets = [
        (
            "elastic (loading inside the surface)",
            cases_from(
                &p,
                &[(Jump(0.9 * u_peak), Jump(1e-8), 1000)],
                &[Regime::Elastic],
            ),
        ),
        (
            "Mode-I softening (smooth apex)",
            cases_from(
                &p,
                &[
                    (Jump(u_peak), Jump(0.0), 1),
                    (Jump(u_peak + 2e-5), Jump(0.0), 1000),
                ],
                &[Regime::Tension],
            ),
        ),
        (
            "compression-shear softening",
            cases_from(
                &p,
                &[
                    (Traction(-3e6), Jump(0.0), 10),
                    (Traction(-3e6), Jump(1e-4), 1000),
                ],
                &[Regime::CompressionShear],
            ),
        ),
        (
            "open-crack shear (sigma = 0 corner)",
            cases_from(
                &p,
                &[
                    (Jump(u_peak + 5e-6), Jump(0.0), 200),
                    (Jump(u_peak + 5e-6), Jump(5e-5), 1000),
                ],
                &[Regime::OpenShear],
            ),
        ),
    ];
    let capped = build(&capped_spec(Softening::Bilinear), KN, KS);
    let (_, uc) = czfem::analytical::single_interface::mode_i_peak(&capped);
    let corner = cases_from(
        &capped,
        &[(Jump(uc), Jump(0.0), 1), (Jump(uc + 1e-6), Jump(0.0), 1000)],
        &[Regime::Corner],
    );
    for (name, cases) in sets.iter() {
        assert!(cases.len() > 100, "{name}: {}", cases.len());
        println!(
            "{name:<40} {:>8.0} ns per update ({} cases)",
            median_ns(cases, &p, 201),
            cases.len()
        );
    }
    assert!(corner.len() > 100);
    println!(
        "{:<40} {:>8.0} ns per update ({} cases)",
        "apex corner (cap)",
        median_ns(&corner, &capped, 201),
        corner.len()
    );
}
