//! The strengths of the GBK surface at one softening state (docs/cohesive_law.md, "Equations in brief"):
//! plain data, shared by the parameters (which keep the intact point's) and the surface.

/// Strengths at one κ with their right-sided κ-derivatives (per m).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Strength {
    /// Cohesion c (Pa) and dc/dκ.
    pub c: f64,
    pub dc: f64,
    /// Effective tensile strength σt_e = min(σt, c/μ) (Pa) and its slope.
    pub ste: f64,
    pub dste: f64,
    /// Hyperbola parameter a = c − μσt_e ≥ 0 (Pa) and its slope; both exactly 0 when the cap acts.
    pub a: f64,
    pub da: f64,
    /// μ = tan φ.
    pub mu: f64,
}

impl Strength {
    /// Shear strength at σ = 0: `τ0 = sqrt(c² − a²) = sqrt(μσt_e (c + a))` (Pa), in the second form, which
    /// does not cancel when σt_e ≪ c.
    pub fn tau0(&self) -> f64 {
        (self.mu * self.ste * (self.c + self.a)).max(0.0).sqrt()
    }
    /// dτ0/dκ = μ(σt_e c′ + σt_e′ a)/τ0 (right-sided; 0 where τ0 = 0).
    pub fn dtau0(&self) -> f64 {
        let t0 = self.tau0();
        if t0 > 0.0 {
            self.mu * (self.ste * self.dc + self.dste * self.a) / t0
        } else {
            0.0
        }
    }
}
