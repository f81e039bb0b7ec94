//! Closed forms of a single GBK interface (docs/cohesive_law.md, "Closed forms").
//!
//! These evaluate the strength envelope directly (strength functions and the flow rule), never the update,
//! so that law-point and FE-level tests can compare against them independently. Units: Pa, m, J/m².

use nalgebra::Vector2;

use crate::law::gbk::GbkParams;

/// Mode-I peak: `(σ_peak, u_n at peak)`: `σ_peak = σt_e(0) = min(σt0, c0/μ)` (the cap gives `c0/μ`),
/// reached elastically at `u_n = σ_peak/k_n`.
pub fn mode_i_peak(p: &GbkParams) -> (f64, f64) {
    let s = p.effective_tensile_strength(0.0);
    (s, s / p.kn())
}

/// Mode-I work to full separation `∫ σt_e(κ) dκ` (J/m²); equals GfI when the cap never acts.
pub fn mode_i_work(p: &GbkParams) -> f64 {
    let end = tensile_end(p);
    integrate(
        |k| p.effective_tensile_strength(k),
        &breakpoints(p, end),
        400,
    )
}

/// κ (m) beyond which σt_e is negligible (exactly 0 for finite laws; 60 GfI/σt0 for the exponential).
fn tensile_end(p: &GbkParams) -> f64 {
    let e = p.tension_end();
    if e.is_finite() {
        e
    } else {
        60.0 * p.gf_i() / p.sigma_t0()
    }
}

/// Shear peak at held normal stress `σ_N ≤ σt_e(0)` (Pa): `sqrt((c0 − μσ_N)² − a0²)`.
pub fn held_normal_peak(p: &GbkParams, sigma_n: f64) -> f64 {
    held_normal_envelope(p, sigma_n, 0.0)
}

/// Residual shear at held `σ_N < 0`: `μ|σ_N|` (Pa).
pub fn held_normal_residual(p: &GbkParams, sigma_n: f64) -> f64 {
    p.mu() * (-sigma_n).max(0.0)
}

/// Shear strength `τ(κ)` on the envelope at held `σ_N` (Pa): `F(σ_N, τ, κ) = 0`, 0 where no shear is carried.
pub fn held_normal_envelope(p: &GbkParams, sigma_n: f64, kappa: f64) -> f64 {
    let c = p.cohesion(kappa);
    let ste = p.effective_tensile_strength(kappa);
    let a = c - p.mu() * ste;
    let r = c - p.mu() * sigma_n;
    // r − a = μ(σt_e − σ_N), written without cancellation
    let gap = p.mu() * (ste - sigma_n);
    if gap <= 0.0 {
        0.0
    } else {
        (gap * (r + a)).sqrt()
    }
}

/// Interface traction under a uniaxial stress `load` (Pa, > 0 tension) whose direction makes the angle θ (rad)
/// with the interface normal: `(p cos²θ, p sinθ cosθ)`.
pub fn inclined_traction(load: f64, theta: f64) -> Vector2<f64> {
    let (s, c) = theta.sin_cos();
    Vector2::new(load * c * c, load * s * c)
}

/// Peak uniaxial stress (Pa, signed) of an interface inclined at θ ∈ [0, π/2) from
/// `F(p cos²θ, p sinθ cosθ, 0) = 0`: the first root of the requested sign. In compression a peak exists only
/// for θ > φ; `None` otherwise.
pub fn inclined_peak(p: &GbkParams, theta: f64, tension: bool) -> Option<f64> {
    let (s, c) = theta.sin_cos();
    let mu = p.mu();
    let c0 = p.cohesion(0.0);
    let a0 = c0 - mu * p.effective_tensile_strength(0.0);
    // (p s c)² + a0² = (c0 − μ p c²)²  ⇔  A p² + B p + C = 0
    let qa = c * c * (s * s - mu * mu * c * c);
    let qb = 2.0 * c0 * mu * c * c;
    let qc = a0 * a0 - c0 * c0;
    let mut roots = [f64::NAN; 2];
    if qa.abs() <= 1e-14 * (qb.abs() / c0.max(1.0)) {
        if qb != 0.0 {
            roots[0] = -qc / qb;
        }
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            return None;
        }
        let q = -0.5 * (qb + qb.signum() * disc.sqrt());
        roots = [q / qa, if q != 0.0 { qc / q } else { f64::NAN }];
    }
    roots
        .iter()
        .copied()
        .filter(|r| r.is_finite() && (if tension { *r > 0.0 } else { *r < 0.0 }))
        .filter(|r| c0 - mu * r * c * c >= 0.0)
        .min_by(|x, y| x.abs().total_cmp(&y.abs()))
}

/// Shear at held normal stress integrated along the closed-form envelope, up to κ = `kappa_end`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeIIWork {
    /// κ at the end (m).
    pub kappa: f64,
    /// Normal jump at the end (m): `σ_N/k_n + ∫ m̂_n dκ`.
    pub u_n: f64,
    /// Shear jump at the end (m): `τ(κ)/k_s + ∫ m̂_s dκ`.
    pub u_s: f64,
    /// Shear traction at the end (Pa).
    pub tau: f64,
    /// Work done on the point `∫ t·du` (J/m²), normal loading to σ_N at zero slip first.
    pub work: f64,
    /// Dissipated energy `∫ (σ_N m̂_n + τ m̂_s) dκ` (J/m²).
    pub dissipated: f64,
    /// Stored energy at the end `σ_N²/(2k_n) + τ²/(2k_s)` (J/m²).
    pub stored: f64,
}

/// Mode-II work at held `σ_N < 0` (Pa) by independent quadrature of the envelope `τ(κ)` and the flow direction
/// `m̂ = (γ(σ_N, κ) μ, τ/R)/|·|`, `R = c − μσ_N` (the dilatancy is plastic because the crack stays closed).
pub fn mode_ii_work(p: &GbkParams, sigma_n: f64, kappa_end: f64) -> ModeIIWork {
    let dir = |k: f64| {
        let tau = held_normal_envelope(p, sigma_n, k);
        let r = p.cohesion(k) - p.mu() * sigma_n;
        let gmu = p.dilatancy_factor(sigma_n, k) * p.mu();
        let q = if r > 0.0 { tau / r } else { 1.0 };
        let n = gmu.hypot(q);
        (tau, gmu / n, q / n)
    };
    let pts = breakpoints(p, kappa_end);
    let un = integrate(|k| dir(k).1, &pts, 400);
    let us = integrate(|k| dir(k).2, &pts, 400);
    let dissipated = integrate(
        |k| {
            let (tau, mn, ms) = dir(k);
            sigma_n * mn + tau * ms
        },
        &pts,
        400,
    );
    let tau = dir(kappa_end).0;
    let stored = 0.5 * sigma_n * sigma_n / p.kn() + 0.5 * tau * tau / p.ks();
    ModeIIWork {
        kappa: kappa_end,
        u_n: sigma_n / p.kn() + un,
        u_s: tau / p.ks() + us,
        tau,
        work: stored + dissipated,
        dissipated,
        stored,
    }
}

/// Sorted points in [0, end] where the integrands may have kinks.
fn breakpoints(p: &GbkParams, end: f64) -> Vec<f64> {
    let s = p.softening();
    let mut v = vec![0.0, end];
    v.extend(p.tension_kinks());
    v.extend(s.kinks(p.c0(), p.gf_ii()));
    v.push(p.u_dil());
    // where the tension cap switches (c = μσt): sign changes on a fine scan, refined by bisection
    let g = |k: f64| p.cohesion(k) - p.mu() * p.tensile_strength(k);
    let n = 2000;
    for i in 0..n {
        let (x0, x1) = (end * i as f64 / n as f64, end * (i + 1) as f64 / n as f64);
        if (g(x0) > 0.0) != (g(x1) > 0.0) {
            let (mut lo, mut hi) = (x0, x1);
            for _ in 0..80 {
                let m = 0.5 * (lo + hi);
                if (g(m) > 0.0) == (g(lo) > 0.0) {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            v.push(0.5 * (lo + hi));
        }
    }
    v.retain(|x| x.is_finite() && *x >= 0.0 && *x <= end);
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// Composite 5-point Gauss–Legendre over consecutive breakpoints, `panels` panels each.
fn integrate(f: impl Fn(f64) -> f64, pts: &[f64], panels: usize) -> f64 {
    const X: [f64; 5] = [
        -0.906_179_845_938_664,
        -0.538_469_310_105_683,
        0.0,
        0.538_469_310_105_683,
        0.906_179_845_938_664,
    ];
    const W: [f64; 5] = [
        0.236_926_885_056_189,
        0.478_628_670_499_366,
        0.568_888_888_888_889,
        0.478_628_670_499_366,
        0.236_926_885_056_189,
    ];
    let mut total = 0.0;
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let h = (b - a) / panels as f64;
        for i in 0..panels {
            let m = a + (i as f64 + 0.5) * h;
            let mut s = 0.0;
            for j in 0..5 {
                s += W[j] * f(m + 0.5 * h * X[j]);
            }
            total += 0.5 * h * s;
        }
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::gbk::gbk_yield;
    use crate::law::softening::Softening;
    use crate::law::spec::CohesiveSpec;

    fn params(edit: impl Fn(&mut CohesiveSpec)) -> GbkParams {
        let mut s = CohesiveSpec::sr1();
        edit(&mut s);
        GbkParams::new(&s, 1e14, 1e14).unwrap()
    }

    #[test]
    fn mode_i() {
        for sh in Softening::ALL {
            let p = params(|s| s.softening = sh);
            assert_eq!(mode_i_peak(&p).0, 2e6);
            // GfI plus the energy of the rounded end of the tension law (0 for the exponential)
            let expected = 20.0 + p.tension_rounding_energy();
            assert!(
                (mode_i_work(&p) - expected).abs() < 1e-9 * 20.0,
                "{sh:?}: {} vs {expected}",
                mode_i_work(&p)
            );
        }
        let p = params(|s| s.c0 = 1e6);
        assert!((mode_i_peak(&p).0 - 1e6 / p.mu()).abs() < 1e-6);
        assert!(mode_i_work(&p) < 20.0);
    }

    #[test]
    fn peaks_are_on_the_surface() {
        let p = params(|_| {});
        for sn in [-1e6, -5e6, -2e7] {
            let t = held_normal_peak(&p, sn);
            assert!(gbk_yield(&p, Vector2::new(sn, t), 0.0).abs() < 1e-9 * p.c0());
            assert!((held_normal_residual(&p, sn) - p.mu() * sn.abs()).abs() < 1e-9);
            assert!((held_normal_envelope(&p, sn, 1.0) - p.mu() * sn.abs()).abs() < 1e-6);
        }
        for deg in [0.0, 10.0, 30.0, 34.0, 36.0, 45.0, 60.0, 80.0] {
            let th = f64::to_radians(deg);
            let pt = inclined_peak(&p, th, true).unwrap();
            assert!(
                gbk_yield(&p, inclined_traction(pt, th), 0.0).abs() < 1e-9 * p.c0(),
                "{deg}"
            );
            let pc = inclined_peak(&p, th, false);
            assert_eq!(pc.is_some(), deg > 35.0, "{deg}: {pc:?}");
            if let Some(pc) = pc {
                assert!(
                    gbk_yield(&p, inclined_traction(pc, th), 0.0).abs() < 1e-9 * p.c0(),
                    "{deg}"
                );
                // below the peak the point is inside
                assert!(gbk_yield(&p, inclined_traction(0.99 * pc, th), 0.0) < 0.0);
            }
        }
        assert!((inclined_peak(&p, 0.0, true).unwrap() - 2e6).abs() < 1e-6);
    }

    #[test]
    fn mode_ii_work_is_consistent() {
        let p = params(|s| s.softening = Softening::Linear);
        let sn = -2e6;
        let end = 2.0 * 200.0 / 6e6;
        let w = mode_ii_work(&p, sn, 3.0 * end);
        assert!((w.tau - p.mu() * 2e6).abs() < 1e-6);
        // dissipation exceeds the frictional part alone and stays below friction + cohesive energy bound
        assert!(w.dissipated > 0.0 && w.work > w.dissipated);
        assert!(w.u_s > 3.0 * end * 0.5);
    }
}
