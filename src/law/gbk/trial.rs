//! Elastic rule at a frozen state (trial, unloading, stored energy) (docs/cohesive_law.md, "Equations in brief").

use nalgebra::Vector2;

use super::params::GbkParams;
use super::{GbkState, TrialBranch};

/// The elastic rule evaluated at one jump.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Trial {
    /// Traction (σ, τ) (Pa).
    pub t: Vector2<f64>,
    /// Normal tangent k_nn (Pa/m): (1 − D) k_n on the secant branch, else k_n.
    pub k_nn: f64,
    /// Fracture opening u_f (m).
    pub u_f: f64,
    /// Gap relative to the plastic offset, g = u_n − u_pn (m).
    pub g: f64,
    /// Which branch of the rule `g` lies on.
    pub branch: TrialBranch,
}

pub(crate) fn elastic_rule(p: &GbkParams, q: &GbkState, u: &Vector2<f64>) -> Trial {
    let g = u.x - q.u_pn;
    let tau = p.ks * (u.y - q.u_ps);
    if g < 0.0 {
        // contact; a kink of the normal slope at g = 0 only where a secant branch lies above it
        let branch = if q.d > 0.0 && q.u_fc > 0.0 {
            TrialBranch::Contact
        } else {
            TrialBranch::Stiff
        };
        return Trial {
            t: Vector2::new(p.kn * g, tau),
            k_nn: p.kn,
            u_f: 0.0,
            g,
            branch,
        };
    }
    let dg = q.d * g;
    if dg < q.u_fc {
        // secant branch towards the plastic offset
        Trial {
            t: Vector2::new((1.0 - q.d) * p.kn * g, tau),
            k_nn: (1.0 - q.d) * p.kn,
            u_f: dg,
            g,
            branch: TrialBranch::Secant,
        }
    } else {
        // beyond the last inelastic gap g_c = u_fc / D: stiff again
        Trial {
            t: Vector2::new(p.kn * (g - q.u_fc), tau),
            k_nn: p.kn,
            u_f: q.u_fc,
            g,
            branch: TrialBranch::Stiff,
        }
    }
}

/// ψ(u; q) (J/m²): integral of the elastic rule from g = 0, u_s = u_ps.
pub(crate) fn stored_energy(p: &GbkParams, q: &GbkState, u: &Vector2<f64>) -> f64 {
    let g = u.x - q.u_pn;
    let es = u.y - q.u_ps;
    let shear = 0.5 * p.ks * es * es;
    let normal = if g < 0.0 {
        0.5 * p.kn * g * g
    } else if q.d * g <= q.u_fc {
        0.5 * (1.0 - q.d) * p.kn * g * g
    } else {
        // secant part up to g_c = u_fc/D, stiff branch beyond: ½ k_n (g − u_fc)² + ½ k_n u_fc (g_c − u_fc)
        let e = g - q.u_fc;
        0.5 * p.kn * (e * e + q.u_fc * q.u_fc * (1.0 - q.d) / q.d)
    };
    normal + shear
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::spec::CohesiveSpec;

    #[test]
    fn energy_is_the_integral_of_the_rule() {
        let p = GbkParams::new(&CohesiveSpec::sr1(), 1e13, 4e12).unwrap();
        let states = [
            GbkState::default(),
            GbkState {
                u_pn: 2e-6,
                u_ps: -1e-6,
                u_fc: 3e-6,
                d: 0.6,
                ..Default::default()
            },
            GbkState {
                u_pn: 0.0,
                u_ps: 0.0,
                u_fc: 4e-6,
                d: 1.0,
                ..Default::default()
            },
            GbkState {
                u_pn: 1e-6,
                u_ps: 0.0,
                u_fc: 0.0,
                d: 0.0,
                ..Default::default()
            },
        ];
        for q in states {
            // integrate t·du along a straight path from (u_pn, u_ps) to u with many trapezoids
            let target = Vector2::new(q.u_pn + 9e-6, q.u_ps + 2e-6);
            for end in [
                target,
                Vector2::new(q.u_pn - 3e-6, q.u_ps - 1e-6),
                Vector2::new(q.u_pn + 4e-6, q.u_ps),
            ] {
                let start = Vector2::new(q.u_pn, q.u_ps);
                let n = 20000;
                let mut w = 0.0;
                let mut prev = elastic_rule(&p, &q, &start).t;
                for i in 1..=n {
                    let u = start + (end - start) * (i as f64 / n as f64);
                    let t = elastic_rule(&p, &q, &u).t;
                    w += 0.5 * (t + prev).dot(&((end - start) / n as f64));
                    prev = t;
                }
                let psi = stored_energy(&p, &q, &end);
                assert!(
                    (psi - w).abs() < 1e-6 * psi.abs().max(1e-12),
                    "{q:?} {end:?}: {psi} vs {w}"
                );
            }
        }
    }

    #[test]
    fn branches_and_tangent() {
        let p = GbkParams::new(&CohesiveSpec::sr1(), 1e13, 4e12).unwrap();
        let q = GbkState {
            u_pn: 1e-6,
            u_fc: 2e-6,
            d: 0.5,
            ..Default::default()
        };
        // contact
        let c = elastic_rule(&p, &q, &Vector2::new(0.0, 0.0));
        assert_eq!((c.t.x, c.k_nn, c.u_f), (-1e7, 1e13, 0.0));
        assert_eq!(c.branch, TrialBranch::Contact);
        // secant from g = 0 up to g_c = 4e-6, stiff beyond; continuous at g_c
        let o = elastic_rule(&p, &q, &Vector2::new(1e-6, 0.0));
        assert_eq!(
            (o.t.x, o.k_nn, o.branch),
            (0.0, 0.5e13, TrialBranch::Secant)
        );
        let s = elastic_rule(&p, &q, &Vector2::new(1e-6 + 3e-6, 0.0));
        assert!((s.t.x - 0.5e13 * 3e-6).abs() < 1e-6 && s.k_nn == 0.5e13);
        assert_eq!(s.branch, TrialBranch::Secant);
        let a = elastic_rule(&p, &q, &Vector2::new(1e-6 + 4e-6 * (1.0 - 1e-12), 0.0));
        let b = elastic_rule(&p, &q, &Vector2::new(1e-6 + 4e-6 * (1.0 + 1e-12), 0.0));
        assert!((a.t.x - b.t.x).abs() < 1e-2 && b.k_nn == 1e13);
        assert_eq!(
            (a.branch, b.branch),
            (TrialBranch::Secant, TrialBranch::Stiff)
        );
        // an undamaged point has one slope, k_n, closed or open: one branch
        let fresh = GbkState::default();
        for g in [-1e-7, 1e-7] {
            let u = elastic_rule(&p, &fresh, &Vector2::new(g, 0.0));
            assert_eq!((u.k_nn, u.branch), (1e13, TrialBranch::Stiff));
        }
    }
}
