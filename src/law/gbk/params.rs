//! Validated parameters of the GBK law, with the constants the update needs.

use crate::law::guard::guard;
use crate::law::softening::Softening;
use crate::law::spec::{CohesiveSpec, LawKind, OpenShear, DEFAULT_YIELD_TOLERANCE};
use crate::law::LawError;

use super::strength::Strength;

/// The raw inputs, kept so that [`GbkParams::scaled`] can rebuild and re-validate.
#[derive(Clone, Debug, PartialEq)]
struct Inputs {
    sigma_t0: f64,
    c0: f64,
    phi_deg: f64,
    gf_i: f64,
    gf_ii: f64,
    softening: Softening,
    beta: f64,
    sigma_dil: Option<f64>,
    sigma_b: Option<f64>,
    u_dil: Option<f64>,
    open_shear: OpenShear,
    tol_rel: f64,
}

/// Parameters of one GBK interface point (SI units), validated, with precomputed constants.
///
/// Built by [`GbkParams::new`] from a [`CohesiveSpec`] and the resolved stiffnesses; read through the
/// accessor methods (the fields stay private so an instance is always valid).
#[derive(Clone, Debug, PartialEq)]
pub struct GbkParams {
    inputs: Inputs,
    pub(crate) kn: f64,
    pub(crate) ks: f64,
    pub(crate) sigma_t0: f64,
    pub(crate) c0: f64,
    pub(crate) mu: f64,
    pub(crate) gf_i: f64,
    pub(crate) gf_ii: f64,
    pub(crate) softening: Softening,
    pub(crate) beta: f64,
    pub(crate) sigma_dil: f64,
    pub(crate) sigma_b: f64,
    pub(crate) u_dil: f64,
    pub(crate) open_shear: OpenShear,
    /// Absolute yield tolerance tol_F (Pa) = tol_rel · c0.
    pub(crate) tol_f: f64,
    /// True when `c(κ) ≤ μ σt(κ)` (the tension cap, `a = 0`) can occur before the end of both laws.
    pub(crate) cap_possible: bool,
    /// κ where the cohesion law ends (m; ∞ for exponential).
    pub(crate) end_c: f64,
    /// The strengths of the intact point, `strength(0)`: what every elastic check of an undamaged point
    /// needs (most points of a run), computed once.
    pub(crate) strength0: Strength,
}

fn require(name: &'static str, value: f64, ok: bool, requirement: &str) -> Result<(), LawError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(LawError::InvalidParameter {
            name,
            value,
            requirement: requirement.to_string(),
        })
    }
}

impl GbkParams {
    /// Validate `spec` (law "gbk") and the stiffnesses `kn`, `ks` (Pa/m), including the local snap-back guard.
    pub fn new(spec: &CohesiveSpec, kn: f64, ks: f64) -> Result<Self, LawError> {
        if spec.law != LawKind::Gbk {
            return Err(LawError::NotGbk(spec.law.name()));
        }
        spec.validate()?;
        let inputs = Inputs {
            sigma_t0: spec.sigma_t0,
            c0: spec.c0,
            phi_deg: spec.phi_deg,
            gf_i: spec.gf_i,
            gf_ii: spec.gf_ii,
            softening: spec.softening,
            beta: spec.plastic_fraction,
            sigma_dil: spec.sigma_dil,
            sigma_b: spec.sigma_b,
            u_dil: spec.u_dil,
            open_shear: spec.open_shear,
            tol_rel: spec.yield_tolerance.unwrap_or(DEFAULT_YIELD_TOLERANCE),
        };
        Self::build(inputs, kn, ks)
    }

    /// The same interface with `σt0` and `c0` multiplied by `strength_factor` (> 0; heterogeneity), energies
    /// and stiffnesses unchanged, re-validated (the snap-back guard scales with the factor squared).
    /// Defaulted `sigma_dil`, `sigma_b`, `u_dil` follow the new `c0`; values given in the spec are kept.
    pub fn scaled(&self, strength_factor: f64) -> Result<Self, LawError> {
        require(
            "strength_factor",
            strength_factor,
            strength_factor > 0.0,
            "the strength scaling factor must be a finite number > 0",
        )?;
        let mut inputs = self.inputs.clone();
        inputs.sigma_t0 *= strength_factor;
        inputs.c0 *= strength_factor;
        Self::build(inputs, self.kn, self.ks)
    }

    fn build(i: Inputs, kn: f64, ks: f64) -> Result<Self, LawError> {
        require(
            "sigma_t0",
            i.sigma_t0,
            i.sigma_t0 > 0.0,
            "must be a finite number > 0 Pa",
        )?;
        require("c0", i.c0, i.c0 > 0.0, "must be a finite number > 0 Pa")?;
        require(
            "phi_deg",
            i.phi_deg,
            i.phi_deg > 0.0 && i.phi_deg < 70.0,
            "must lie in (0°, 70°)",
        )?;
        require(
            "GfI",
            i.gf_i,
            i.gf_i > 0.0,
            "must be a finite number > 0 J/m²",
        )?;
        require(
            "GfII",
            i.gf_ii,
            i.gf_ii > 0.0,
            "must be a finite number > 0 J/m²",
        )?;
        require(
            "plastic_fraction",
            i.beta,
            (0.0..=1.0).contains(&i.beta),
            "β must lie in [0, 1]",
        )?;
        require(
            "kn",
            kn,
            kn > 0.0 && kn < 1e30,
            "must be a finite stiffness in (0, 1e30) Pa/m",
        )?;
        require(
            "ks",
            ks,
            ks > 0.0 && ks < 1e30,
            "must be a finite stiffness in (0, 1e30) Pa/m",
        )?;
        let mu = i.phi_deg.to_radians().tan();
        let sigma_dil = i.sigma_dil.unwrap_or(-i.c0);
        let sigma_b = i.sigma_b.unwrap_or(-0.05 * i.c0);
        let end_c = i.softening.end(i.c0, i.gf_ii);
        let u_dil = i.u_dil.unwrap_or(if end_c.is_finite() {
            end_c
        } else {
            5.0 * i.gf_ii / i.c0
        });
        require(
            "sigma_dil",
            sigma_dil,
            sigma_dil < 0.0,
            "must be a compressive stress < 0 Pa",
        )?;
        require(
            "sigma_b",
            sigma_b,
            sigma_b < 0.0,
            "must be a compressive stress < 0 Pa",
        )?;
        require("u_dil", u_dil, u_dil > 0.0, "must be a finite length > 0 m")?;
        require(
            "yield_tolerance",
            i.tol_rel,
            i.tol_rel > 0.0 && i.tol_rel <= 1e-4,
            "must lie in (0, 1e-4]",
        )?;
        let g = guard(i.sigma_t0, i.c0, mu, i.gf_i, i.gf_ii, i.softening);
        let s = i.softening.steepest_slope_factor();
        if kn < g.kn_min {
            let (f0, gf, extra) = if g.kn_from_cap {
                (
                    i.c0 / mu,
                    i.gf_ii / mu,
                    "; governed by the tension cap c/tan(phi)",
                )
            } else {
                (i.sigma_t0, i.gf_i, "")
            };
            return Err(LawError::SnapBack {
                name: "kn",
                value: kn,
                required: g.kn_min,
                s,
                softening: i.softening.name(),
                f0,
                g: gf,
                extra,
            });
        }
        if ks < g.ks_min {
            return Err(LawError::SnapBack {
                name: "ks",
                value: ks,
                required: g.ks_min,
                s,
                softening: i.softening.name(),
                f0: i.c0,
                g: i.gf_ii,
                extra: "",
            });
        }
        let mut p = GbkParams {
            kn,
            ks,
            sigma_t0: i.sigma_t0,
            c0: i.c0,
            mu,
            gf_i: i.gf_i,
            gf_ii: i.gf_ii,
            softening: i.softening,
            beta: i.beta,
            sigma_dil,
            sigma_b,
            u_dil,
            open_shear: i.open_shear,
            tol_f: i.tol_rel * i.c0,
            cap_possible: g.cap_possible,
            end_c,
            inputs: i,
            strength0: Strength::default(),
        };
        p.strength0 = p.strength_of(0.0);
        Ok(p)
    }

    /// Normal stiffness k_n (Pa/m).
    pub fn kn(&self) -> f64 {
        self.kn
    }
    /// Shear stiffness k_s (Pa/m).
    pub fn ks(&self) -> f64 {
        self.ks
    }
    /// Initial tensile strength σt0 (Pa).
    pub fn sigma_t0(&self) -> f64 {
        self.sigma_t0
    }
    /// Initial cohesion c0 (Pa).
    pub fn c0(&self) -> f64 {
        self.c0
    }
    /// Friction coefficient μ = tan φ.
    pub fn mu(&self) -> f64 {
        self.mu
    }
    /// Friction angle φ (degrees).
    pub fn phi_deg(&self) -> f64 {
        self.inputs.phi_deg
    }
    /// Mode-I fracture energy (J/m²).
    pub fn gf_i(&self) -> f64 {
        self.gf_i
    }
    /// Mode-II fracture energy (J/m²).
    pub fn gf_ii(&self) -> f64 {
        self.gf_ii
    }
    /// Softening shape.
    pub fn softening(&self) -> Softening {
        self.softening
    }
    /// Plastic fraction β.
    pub fn beta(&self) -> f64 {
        self.beta
    }
    /// σ_dil (Pa, < 0).
    pub fn sigma_dil(&self) -> f64 {
        self.sigma_dil
    }
    /// σ_b (Pa, < 0).
    pub fn sigma_b(&self) -> f64 {
        self.sigma_b
    }
    /// u_dil (m).
    pub fn u_dil(&self) -> f64 {
        self.u_dil
    }
    /// Treatment of shear of an open crack.
    pub fn open_shear(&self) -> OpenShear {
        self.open_shear
    }
    /// Absolute yield tolerance tol_F (Pa).
    pub fn tol_f(&self) -> f64 {
        self.tol_f
    }
    /// Whether the tension cap `c ≤ μσt` (sharp apex, `a = 0`) can act before the end of both laws.
    pub fn cap_possible(&self) -> bool {
        self.cap_possible
    }
    /// Copy with a different plastic fraction β, re-validated.
    pub fn with_plastic_fraction(&self, beta: f64) -> Result<Self, LawError> {
        let mut i = self.inputs.clone();
        i.beta = beta;
        Self::build(i, self.kn, self.ks)
    }
    /// Copy with a different open-crack shear treatment.
    pub fn with_open_shear(&self, open_shear: OpenShear) -> Self {
        let mut p = self.clone();
        p.open_shear = open_shear;
        p.inputs.open_shear = open_shear;
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::spec::minimum_stiffness;

    #[test]
    fn sr1_builds_and_guard_refuses_soft_interfaces() {
        let spec = CohesiveSpec::sr1();
        let p = GbkParams::new(&spec, 2.5e14, 1.0e14).unwrap();
        assert!((p.mu() - 35f64.to_radians().tan()).abs() < 1e-15);
        assert_eq!(p.sigma_dil(), -6e6);
        assert_eq!(p.sigma_b(), -0.3e6);
        assert!((p.u_dil() - 3.6 * 200.0 / 6e6).abs() < 1e-18);
        assert!(!p.cap_possible());
        let (kn_min, ks_min) = minimum_stiffness(&spec);
        assert!((kn_min - 1.15 * 5.0 / 3.0 * 4e12 / 40.0).abs() < 1.0);
        assert!((ks_min - 1.15 * 5.0 / 3.0 * 36e12 / 400.0).abs() < 1.0);
        let err = GbkParams::new(&spec, 0.99 * kn_min, 1e14)
            .unwrap_err()
            .to_string();
        assert!(err.contains("`kn`") && err.contains("snap-back"), "{err}");
        let err = GbkParams::new(&spec, 1e14, 0.99 * ks_min)
            .unwrap_err()
            .to_string();
        assert!(err.contains("`ks`") && err.contains("snap-back"), "{err}");
        assert!(GbkParams::new(&spec, kn_min * 1.0001, ks_min * 1.0001).is_ok());
        let err = GbkParams::new(&spec, f64::NAN, 1e14)
            .unwrap_err()
            .to_string();
        assert!(err.contains("`kn`"), "{err}");
    }

    #[test]
    fn cap_tightens_the_normal_guard() {
        let mut spec = CohesiveSpec::sr1();
        spec.c0 = 1.0e6; // c0 < μσt0
        spec.gf_ii = 5.0;
        let p_min = minimum_stiffness(&spec).0;
        let mu = spec.mu();
        assert!((p_min - 1.15 * 5.0 / 3.0 * 1e12 / (2.0 * mu * 5.0)).abs() < 1.0);
        let err = GbkParams::new(&spec, 0.99 * p_min, 1e14)
            .unwrap_err()
            .to_string();
        assert!(err.contains("tension cap"), "{err}");
    }

    #[test]
    fn scaling_revalidates() {
        let spec = CohesiveSpec::sr1();
        let kn_min = minimum_stiffness(&spec).0;
        let p = GbkParams::new(&spec, 1.2 * kn_min, 1e14).unwrap();
        let q = p.scaled(0.5).unwrap();
        assert_eq!(q.sigma_t0(), 1e6);
        assert_eq!(q.c0(), 3e6);
        assert_eq!(q.sigma_dil(), -3e6);
        assert!((q.u_dil() - 3.6 * 200.0 / 3e6).abs() < 1e-18);
        // strength ×1.2 needs kn ×1.44 > 1.2 kn_min: refused
        assert!(p.scaled(1.2).unwrap_err().to_string().contains("snap-back"));
        assert!(p
            .scaled(0.0)
            .unwrap_err()
            .to_string()
            .contains("strength_factor"));
        let mut spec2 = spec.clone();
        spec2.sigma_dil = Some(-2e6);
        let p2 = GbkParams::new(&spec2, 1e14, 1e14)
            .unwrap()
            .scaled(0.5)
            .unwrap();
        assert_eq!(p2.sigma_dil(), -2e6);
    }

    #[test]
    fn elastic_law_has_no_gbk_params() {
        let mut spec = CohesiveSpec::sr1();
        spec.law = LawKind::Elastic;
        assert!(matches!(
            GbkParams::new(&spec, 1e14, 1e14),
            Err(LawError::NotGbk(_))
        ));
    }
}
