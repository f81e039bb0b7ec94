//! Strength surface, softening of the strengths and dilatancy of the GBK law (docs/cohesive_law.md, "Equations in brief").
//!
//! `F(σ, τ, κ) = sqrt(τ² + a²) − (c − μσ)`, `σt_e = min(σt, c/μ)`, `a = c − μσt_e` (exactly 0 with the cap).

use super::params::GbkParams;

/// Width of the dilatancy ramp of an open crack's flow, as a fraction of σt0 (see `Flow::OpenRamp`).
pub const OPEN_RAMP: f64 = 0.05;
/// Shift of the open-crack dilatancy ramp below σ = 0, as a fraction of its width (see `Flow::OpenRamp`).
pub const OPEN_RAMP_SHIFT: f64 = 1e-12;

/// Fraction of the tensile softening curve, at its end, rounded to a quadratic (see `GbkParams::tension`).
pub const TENSION_END_ROUNDING: f64 = 1e-3;

pub(crate) use super::strength::Strength;

/// Flow rule used by a return.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Flow {
    /// γ = 1 for σ ≥ 0, the dilatant γ(σ, κ) for σ < 0.
    Dilatant,
    /// Tensile side of an open crack: `γ = clamp((σ + σ_s)/σ_ramp, 0, 1)`, `σ_ramp = OPEN_RAMP · σt0`,
    /// `σ_s = OPEN_RAMP_SHIFT · σ_ramp`: the dilatancy of the associated flow fades as σ → 0, so shearing an
    /// open crack lowers σ at most to −σ_s (5e-14 σt0: round-off) and never into compression. The flow is
    /// continuous (no corner at σ = 0, whose zero normal stiffness stalls Newton's method on a mesh) and keeps
    /// a normal component at σ = 0, so a pure opening still returns to the shrinking apex.
    OpenRamp,
    /// γ ≡ 0: pure slip, no dilatancy (compressive side of a crack whose faces were apart).
    Slip,
}

/// Dilatancy factor γ with its partial derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Gamma {
    pub g: f64,
    pub ds: f64,
    pub dk: f64,
}

impl GbkParams {
    /// σt(κ) (Pa), with the end of the curve rounded (see `TENSION_END_ROUNDING`).
    pub fn tensile_strength(&self, kappa: f64) -> f64 {
        self.tension(kappa).0
    }

    /// σt(κ) and its right-sided slope. The last `TENSION_END_ROUNDING` fraction of a softening curve
    /// with a finite end is replaced by the quadratic that leaves it with the same value and slope and
    /// reaches 0 with zero slope (it ends that fraction later): the shear strength of an open crack at σ = 0,
    /// `τ0 ∝ √σt_e`, then decays with a finite slope instead of an infinite one, which would give the σ = 0
    /// corner return a local snap-back (a traction jump of order kPa that stalls Newton's method on a
    /// mesh). The fracture energy changes by `|σt′| δ²/6` (< 1e-6 GfI).
    /// κ (m) where the (rounded) tensile strength reaches 0; ∞ for exponential softening.
    pub fn tension_end(&self) -> f64 {
        self.softening.end(self.sigma_t0, self.gf_i) * (1.0 + TENSION_END_ROUNDING)
    }

    /// κ (m) where the tensile curve's slope changes (its own kinks and the rounded end), increasing.
    pub fn tension_kinks(&self) -> Vec<f64> {
        let end = self.softening.end(self.sigma_t0, self.gf_i);
        let mut k: Vec<f64> = self
            .softening
            .kinks(self.sigma_t0, self.gf_i)
            .into_iter()
            .filter(|k| k.is_finite() && *k < end)
            .collect();
        if end.is_finite() {
            k.push(end * (1.0 - TENSION_END_ROUNDING));
            k.push(self.tension_end());
        }
        k
    }

    /// Energy (J/m²) the end rounding adds to the area GfI under σt(κ): `|σt′| δ²/6`.
    pub fn tension_rounding_energy(&self) -> f64 {
        let end = self.softening.end(self.sigma_t0, self.gf_i);
        if !end.is_finite() {
            return 0.0;
        }
        let delta = TENSION_END_ROUNDING * end;
        -self.softening.slope(self.sigma_t0, self.gf_i, end - delta) * delta * delta / 6.0
    }

    pub(crate) fn tension(&self, kappa: f64) -> (f64, f64) {
        let s = self.softening;
        let (f0, g) = (self.sigma_t0, self.gf_i);
        let end = s.end(f0, g);
        let delta = TENSION_END_ROUNDING * end;
        let k1 = end - delta;
        if !end.is_finite() || kappa < k1 {
            return (s.value(f0, g, kappa), s.slope(f0, g, kappa));
        }
        let x = kappa - k1;
        if x >= 2.0 * delta {
            return (0.0, 0.0);
        }
        let (v1, s1) = (s.value(f0, g, k1), s.slope(f0, g, k1));
        let a = -s1 / (4.0 * delta);
        ((v1 + s1 * x + a * x * x).max(0.0), s1 + 2.0 * a * x)
    }

    /// c(κ) (Pa).
    pub fn cohesion(&self, kappa: f64) -> f64 {
        self.softening.value(self.c0, self.gf_ii, kappa)
    }

    /// σt_e(κ) = min(σt, c/μ) (Pa): the apex of the surface.
    pub fn effective_tensile_strength(&self, kappa: f64) -> f64 {
        self.strength(kappa).ste
    }

    /// τ0(κ): shear strength at σ = 0 (Pa).
    pub fn shear_strength_at_zero(&self, kappa: f64) -> f64 {
        self.strength(kappa).tau0()
    }

    /// Dilatancy factor γ(σ, κ) of the flow `m = (γμ, τ/R)` (docs/cohesive_law.md, "Equations in brief"); 1 for σ ≥ 0.
    pub fn dilatancy_factor(&self, sigma: f64, kappa: f64) -> f64 {
        self.gamma(sigma, kappa, Flow::Dilatant).g
    }

    /// The strengths at `κ` (Pa) with their slopes; at `κ = +0` the precomputed ones of the intact point.
    pub(crate) fn strength(&self, kappa: f64) -> Strength {
        if kappa.to_bits() == 0 {
            return self.strength0;
        }
        self.strength_of(kappa)
    }

    /// [`Self::strength`] computed from the softening laws.
    pub(crate) fn strength_of(&self, kappa: f64) -> Strength {
        let s = self.softening;
        let c = s.value(self.c0, self.gf_ii, kappa);
        let dc = s.slope(self.c0, self.gf_ii, kappa);
        let (st, dst) = self.tension(kappa);
        if c <= self.mu * st {
            Strength {
                c,
                dc,
                ste: c / self.mu,
                dste: dc / self.mu,
                a: 0.0,
                da: 0.0,
                mu: self.mu,
            }
        } else {
            Strength {
                c,
                dc,
                ste: st,
                dste: dst,
                a: c - self.mu * st,
                da: dc - self.mu * dst,
                mu: self.mu,
            }
        }
    }

    /// γ(σ, κ) of the given flow rule.
    pub(crate) fn gamma(&self, sigma: f64, kappa: f64, flow: Flow) -> Gamma {
        let constant = |g| Gamma {
            g,
            ds: 0.0,
            dk: 0.0,
        };
        match flow {
            Flow::OpenRamp => {
                let ramp = OPEN_RAMP * self.sigma_t0;
                let shift = OPEN_RAMP_SHIFT * ramp;
                let x = sigma + shift;
                return if x <= 0.0 {
                    constant(0.0)
                } else if x >= ramp {
                    constant(1.0)
                } else {
                    Gamma {
                        g: x / ramp,
                        ds: 1.0 / ramp,
                        dk: 0.0,
                    }
                };
            }
            Flow::Slip => return constant(0.0),
            Flow::Dilatant if sigma >= 0.0 => return constant(1.0),
            Flow::Dilatant => {}
        }
        let r1 = sigma / self.sigma_dil;
        let (a, da) = if r1 < 1.0 {
            (1.0 - r1, -1.0 / self.sigma_dil)
        } else {
            (0.0, 0.0)
        };
        let r2 = sigma / self.sigma_b;
        let (mm, dmm) = if r2 < 1.0 {
            (r2, 1.0 / self.sigma_b)
        } else {
            (1.0, 0.0)
        };
        let (psi, dpsi) = if kappa < self.u_dil {
            (1.0 - kappa / self.u_dil, -1.0 / self.u_dil)
        } else {
            (0.0, 0.0)
        };
        let b = 1.0 - (1.0 - psi) * mm;
        let db_ds = -(1.0 - psi) * dmm;
        let db_dk = dpsi * mm;
        Gamma {
            g: a * b,
            ds: da * b + a * db_ds,
            dk: a * db_dk,
        }
    }
}

/// `√(x² + y²)`: the plain formula where `x² + y²` is a normal number (within an ulp or two of libm's
/// `hypot`, at a fraction of its cost: the return mapping evaluates it at every iteration of every point),
/// `hypot`'s scaled evaluation where the squares would overflow or underflow.
#[inline]
pub(crate) fn hypot(x: f64, y: f64) -> f64 {
    let s = x * x + y * y;
    if s.is_finite() && s >= f64::MIN_POSITIVE {
        s.sqrt()
    } else {
        x.hypot(y)
    }
}

/// `F(t, κ)` with the strengths already evaluated (Pa).
///
/// Evaluated as `τ²/(R + a) + μ(σ − σt_e)` with `R = hypot(τ, a)`: identical to `R − (c − μσ)` but free of the
/// cancellation of `R − c` near the apex when `σt_e ≪ c`.
pub(crate) fn yield_value(sigma: f64, tau: f64, s: &Strength) -> f64 {
    let r = hypot(tau, s.a);
    let lift = if r + s.a > 0.0 {
        tau * tau / (r + s.a)
    } else {
        0.0
    };
    lift + s.mu * (sigma - s.ste)
}

/// σ on the surface at shear magnitude `w`: `σt_e − w²/(μ(R + a))` (= `(c − R)/μ` without cancellation).
pub(crate) fn surface_sigma(w: f64, s: &Strength) -> f64 {
    let r = hypot(w, s.a);
    if r + s.a > 0.0 {
        s.ste - w * w / (s.mu * (r + s.a))
    } else {
        s.ste
    }
}

#[cfg(test)]
mod tests {
    use crate::law::gbk::GbkParams;

    #[test]
    fn hypot_agrees_with_libm_and_does_not_overflow() {
        // within two ulps over twenty decades of scale and every ratio of the two
        let mut x = 1.0e-9f64;
        while x < 1.0e11 {
            for r in [0.0, 1e-12, 1e-3, 0.3, 1.0, 7.0, 1e5] {
                let (h, l) = (super::hypot(x, r * x), x.hypot(r * x));
                assert!((h - l).abs() <= 2.0 * f64::EPSILON * l, "{x} {r}: {h} {l}");
                assert_eq!(super::hypot(-x, r * x), h);
            }
            x *= 3.7;
        }
        // where the squares overflow or underflow: libm's scaled evaluation
        assert_eq!(super::hypot(1e200, 1e200), 1e200f64.hypot(1e200));
        assert_eq!(super::hypot(3e-200, 4e-200), 3e-200f64.hypot(4e-200));
        assert_eq!(super::hypot(0.0, 0.0), 0.0);
        assert!(super::hypot(f64::NAN, 1.0).is_nan());
        assert_eq!(super::hypot(f64::INFINITY, 1.0), f64::INFINITY);
    }
    use crate::law::softening::Softening;
    use crate::law::spec::CohesiveSpec;

    fn params(edit: impl Fn(&mut CohesiveSpec)) -> GbkParams {
        let mut s = CohesiveSpec::sr1();
        edit(&mut s);
        GbkParams::new(&s, 1e14, 1e14).unwrap()
    }

    #[test]
    fn the_intact_strengths_kept_in_the_parameters_are_the_computed_ones_to_the_bit() {
        for softening in Softening::ALL {
            // with and without the tension cap (c0/μ below σt0), and a scaled (heterogeneous) interface
            for c0 in [6e6, 1e6] {
                let p = params(|s| {
                    s.softening = softening;
                    s.c0 = c0;
                });
                for p in [p.clone(), p.scaled(1.37).unwrap()] {
                    let (kept, computed) = (p.strength(0.0), p.strength_of(0.0));
                    let bits = |s: super::Strength| {
                        [s.c, s.dc, s.ste, s.dste, s.a, s.da, s.mu].map(f64::to_bits)
                    };
                    assert_eq!(bits(kept), bits(computed), "{softening:?}, c0 {c0}");
                    // any other κ, −0 included, is computed
                    for kappa in [-0.0, 1e-300, 1e-7] {
                        assert_eq!(bits(p.strength(kappa)), bits(p.strength_of(kappa)));
                    }
                }
            }
        }
    }

    #[test]
    fn surface_shape() {
        let p = params(|_| {});
        let s = p.strength(0.0);
        assert_eq!(s.ste, 2e6);
        assert!((s.a - (6e6 - p.mu() * 2e6)).abs() < 1e-6);
        // apex on the surface, τ0 on the surface, Mohr–Coulomb asymptote
        assert!(super::yield_value(s.ste, 0.0, &s).abs() < 1e-9);
        assert!(super::yield_value(0.0, s.tau0(), &s).abs() < 1e-9);
        let t0 = (p.mu() * 2e6 * (2.0 * 6e6 - p.mu() * 2e6)).sqrt();
        assert!((s.tau0() - t0).abs() < 1e-6);
        let far = -1e12;
        let tau = ((6e6 - p.mu() * far).powi(2) - s.a * s.a).sqrt();
        assert!(super::yield_value(far, tau, &s).abs() < 1e-3);
    }

    #[test]
    fn cap_and_slopes() {
        let p = params(|s| {
            s.c0 = 1e6;
            s.gf_ii = 100.0;
        });
        let s = p.strength(0.0);
        assert_eq!(s.a, 0.0);
        assert!((s.ste - 1e6 / p.mu()).abs() < 1e-6);
        // right-sided derivatives of the strength functions match forward differences
        let p = params(|s| s.softening = Softening::Exponential);
        for k in [0.0, 3e-6, 2e-5, 1e-4] {
            let h = 1e-12;
            let (a, b) = (p.strength(k), p.strength(k + h));
            assert!(((b.a - a.a) / h - a.da).abs() < 1e-4 * a.da.abs().max(1e6));
            assert!(((b.ste - a.ste) / h - a.dste).abs() < 1e-4 * a.dste.abs().max(1e6));
            assert!(
                ((b.tau0() - a.tau0()) / h - a.dtau0()).abs() < 1e-4 * a.dtau0().abs().max(1e6)
            );
        }
    }

    #[test]
    fn dilatancy_factor() {
        let p = params(|_| {});
        assert_eq!(p.dilatancy_factor(1e6, 0.0), 1.0);
        assert_eq!(p.dilatancy_factor(0.0, 1.0), 1.0);
        // continuous at σ = 0, zero beyond σ_dil, full below σ_b only while κ < u_dil
        assert!((p.dilatancy_factor(-1e-3, 1.0) - 1.0).abs() < 1e-6);
        assert_eq!(p.dilatancy_factor(-7e6, 0.0), 0.0);
        assert!((p.dilatancy_factor(-3e6, 0.0) - 0.5).abs() < 1e-12);
        assert_eq!(p.dilatancy_factor(-3e6, 1.0), 0.0);
        let g = p.gamma(-0.1e6, 0.5 * p.u_dil(), super::Flow::Dilatant);
        let h = 1.0;
        let gs = p.gamma(-0.1e6 + h, 0.5 * p.u_dil(), super::Flow::Dilatant);
        assert!(((gs.g - g.g) / h - g.ds).abs() < 1e-9);
        let gk = p.gamma(-0.1e6, 0.5 * p.u_dil() + 1e-12, super::Flow::Dilatant);
        assert!(((gk.g - g.g) / 1e-12 - g.dk).abs() < 1e-3 * g.dk.abs());
    }
}
