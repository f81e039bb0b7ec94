//! The `[materials.NAME.cohesive]` table of the TOML case file.
//!
//! ```toml
//! [materials.sandstone.cohesive]
//! law = "gbk"                 # "gbk" (default) | "elastic"
//! stiffness = { alpha = 50 }  # default; or { eta = 0.01 } or { kn = 2.5e14, ks = 1.0e14 } (Pa/m)
//! sigma_t0 = 2.0e6            # Pa
//! c0 = 6.0e6                  # Pa
//! phi_deg = 35.0              # degrees, in (0, 70)
//! GfI = 20.0                  # J/m²
//! GfII = 200.0                # J/m²
//! softening = "bilinear"      # "linear" | "bilinear" (default) | "exponential"
//! plastic_fraction = 0.5      # β in [0, 1]
//! # optional, defaults: sigma_dil = -c0, sigma_b = -0.05 c0, u_dil = end of the c law
//! open_shear = "slide"        # "slide" (default) | "dilatant": shear of an open crack, see docs/cohesive_law.md
//! ```

use serde::{Deserialize, Serialize};

use super::guard;
use super::softening::Softening;
use super::LawError;

/// Which cohesive law an interface uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LawKind {
    /// The mixed-mode GBK law (docs/cohesive_law.md).
    #[default]
    Gbk,
    /// Linear elastic interface `t = diag(kn, ks) u` (no failure; strengths are ignored except by `eta`).
    Elastic,
}

impl LawKind {
    /// Case-file name.
    pub fn name(self) -> &'static str {
        match self {
            LawKind::Gbk => "gbk",
            LawKind::Elastic => "elastic",
        }
    }
}

/// Treatment of shear of an open crack (docs/cohesive_law.md, "Shear of an open crack").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum OpenShear {
    /// [ours, default] While the committed crack is open no dilatant compression can build: on the tensile
    /// side the flow's dilatancy ramps to 0 as σ → 0 (`Flow::OpenRamp`), with the `σ = 0` corner return at
    /// `τ0(κ)` as fallback; a trial closing in the step slides without dilatancy.
    #[default]
    Slide,
    /// Plain full-K return with the dilatant flow for all trial states (Cervenka's reading): shearing an
    /// open crack at fixed opening can drive σ into compression.
    Dilatant,
}

/// How the elastic interface stiffness is defined (docs/cohesive_law.md, "Parameters").
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(try_from = "RawStiffness", into = "RawStiffness")]
pub enum StiffnessSpec {
    /// `kn = α E/h`, `ks = α G/h` with h the interface's own length (m).
    Alpha {
        /// Dimensionless α (> 0).
        alpha: f64,
    },
    /// From the fracture energies: elastic energy at peak = η·Gf, `kn = σt0²/(2ηGfI)`, `ks = c0²/(2ηGfII)`.
    Eta {
        /// Dimensionless η (> 0).
        eta: f64,
    },
    /// Given directly (Pa/m).
    Explicit {
        /// Normal stiffness (Pa/m).
        kn: f64,
        /// Shear stiffness (Pa/m).
        ks: f64,
    },
}

impl Default for StiffnessSpec {
    fn default() -> Self {
        StiffnessSpec::Alpha { alpha: 50.0 }
    }
}

/// Serde image of the `stiffness` table: exactly one of `alpha`, `eta`, or the pair `kn`, `ks`.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawStiffness {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    alpha: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    eta: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    kn: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    ks: Option<f64>,
}

impl TryFrom<RawStiffness> for StiffnessSpec {
    type Error = String;
    fn try_from(r: RawStiffness) -> Result<Self, String> {
        match (r.alpha, r.eta, r.kn, r.ks) {
            (Some(alpha), None, None, None) => Ok(StiffnessSpec::Alpha { alpha }),
            (None, Some(eta), None, None) => Ok(StiffnessSpec::Eta { eta }),
            (None, None, Some(kn), Some(ks)) => Ok(StiffnessSpec::Explicit { kn, ks }),
            (None, None, Some(_), None) | (None, None, None, Some(_)) => {
                Err("stiffness: `kn` and `ks` must be given together (Pa/m)".to_string())
            }
            _ => Err(
                "stiffness: give exactly one of { alpha = … }, { eta = … } or { kn = …, ks = … }"
                    .to_string(),
            ),
        }
    }
}

impl From<StiffnessSpec> for RawStiffness {
    fn from(s: StiffnessSpec) -> Self {
        match s {
            StiffnessSpec::Alpha { alpha } => RawStiffness {
                alpha: Some(alpha),
                ..Default::default()
            },
            StiffnessSpec::Eta { eta } => RawStiffness {
                eta: Some(eta),
                ..Default::default()
            },
            StiffnessSpec::Explicit { kn, ks } => RawStiffness {
                kn: Some(kn),
                ks: Some(ks),
                ..Default::default()
            },
        }
    }
}

fn positive(name: &'static str, value: f64, unit: &str) -> Result<(), LawError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(LawError::InvalidParameter {
            name,
            value,
            requirement: if value == 0.0 {
                format!("must be a finite number > 0 {unit} (missing from the table?)")
            } else {
                format!("must be a finite number > 0 {unit}")
            },
        })
    }
}

impl StiffnessSpec {
    /// Normal and shear stiffness `(kn, ks)` (Pa/m) of one interface.
    ///
    /// `young` E (Pa) and `shear_modulus` G (Pa) of the adjacent bulk material and `length` h (m) of the
    /// interface are used by `alpha` only; `eta` uses the strengths and energies of `spec`.
    pub fn resolve(
        &self,
        spec: &CohesiveSpec,
        young: f64,
        shear_modulus: f64,
        length: f64,
    ) -> Result<(f64, f64), LawError> {
        let (kn, ks) = match *self {
            StiffnessSpec::Alpha { alpha } => {
                positive("alpha", alpha, "(dimensionless)")?;
                positive("young (bulk E)", young, "Pa")?;
                positive("shear_modulus (bulk G)", shear_modulus, "Pa")?;
                positive("interface length h", length, "m")?;
                (alpha * young / length, alpha * shear_modulus / length)
            }
            StiffnessSpec::Eta { eta } => {
                positive("eta", eta, "(dimensionless)")?;
                positive("sigma_t0", spec.sigma_t0, "Pa")?;
                positive("c0", spec.c0, "Pa")?;
                positive("GfI", spec.gf_i, "J/m²")?;
                positive("GfII", spec.gf_ii, "J/m²")?;
                (
                    spec.sigma_t0 * spec.sigma_t0 / (2.0 * eta * spec.gf_i),
                    spec.c0 * spec.c0 / (2.0 * eta * spec.gf_ii),
                )
            }
            StiffnessSpec::Explicit { kn, ks } => (kn, ks),
        };
        positive("kn", kn, "Pa/m")?;
        positive("ks", ks, "Pa/m")?;
        Ok((kn, ks))
    }
}

/// Predicted fraction of artificial compliance of an all-edge interface mesh with stiffness factor α:
/// `1 − 1/(1 + √3/α)` (3.4 % at α = 50; docs/cohesive_law.md, "Parameters").
pub fn predicted_artificial_compliance(alpha: f64) -> f64 {
    1.0 - 1.0 / (1.0 + 3f64.sqrt() / alpha)
}

fn default_plastic_fraction() -> f64 {
    0.5
}

/// Default relative yield tolerance `tol_F / c0`.
pub const DEFAULT_YIELD_TOLERANCE: f64 = 1e-10;

/// The cohesive table of one material (all values SI).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CohesiveSpec {
    /// Law kind (default "gbk").
    #[serde(default)]
    pub law: LawKind,
    /// Stiffness definition (default `{ alpha = 50 }`).
    #[serde(default)]
    pub stiffness: StiffnessSpec,
    /// Tensile strength σt0 (Pa). Required by `law = "gbk"`; an elastic interface may omit it.
    #[serde(default)]
    pub sigma_t0: f64,
    /// Cohesion c0 (Pa). Required by `law = "gbk"`; an elastic interface may omit it.
    #[serde(default)]
    pub c0: f64,
    /// Friction angle φ (degrees), constant. Required by `law = "gbk"`; an elastic interface may omit it.
    #[serde(default)]
    pub phi_deg: f64,
    /// Mode-I fracture energy (J/m²): area under σt(κ). Required by `law = "gbk"`.
    #[serde(rename = "GfI", default)]
    pub gf_i: f64,
    /// Mode-II fracture energy (J/m²): area under c(κ). Required by `law = "gbk"`.
    #[serde(rename = "GfII", default)]
    pub gf_ii: f64,
    /// Softening shape of both curves (default bilinear).
    #[serde(default)]
    pub softening: Softening,
    /// β ∈ [0, 1]: share of the normal inelastic opening that is plastic (default 0.5).
    #[serde(default = "default_plastic_fraction")]
    pub plastic_fraction: f64,
    /// σ_dil < 0 (Pa): compression that suppresses dilatancy (default −c0).
    #[serde(default)]
    pub sigma_dil: Option<f64>,
    /// σ_b < 0 (Pa): compression beyond which dilatancy decays with κ (default −0.05 c0).
    #[serde(default)]
    pub sigma_b: Option<f64>,
    /// u_dil > 0 (m): κ over which dilatancy decays (default: end of the c law, 5 GfII/c0 for exponential).
    #[serde(default)]
    pub u_dil: Option<f64>,
    /// Shear of an open crack (default "slide").
    #[serde(default)]
    pub open_shear: OpenShear,
    /// Relative yield tolerance `tol_F/c0` (default 1e-10).
    #[serde(default)]
    pub yield_tolerance: Option<f64>,
}

impl CohesiveSpec {
    /// Reference parameter set SR1 (weak sandstone; stiffness α = 50; docs/verification.md).
    pub fn sr1() -> Self {
        CohesiveSpec {
            law: LawKind::Gbk,
            stiffness: StiffnessSpec::default(),
            sigma_t0: 2.0e6,
            c0: 6.0e6,
            phi_deg: 35.0,
            gf_i: 20.0,
            gf_ii: 200.0,
            softening: Softening::Bilinear,
            plastic_fraction: 0.5,
            sigma_dil: None,
            sigma_b: None,
            u_dil: None,
            open_shear: OpenShear::Slide,
            yield_tolerance: None,
        }
    }

    /// μ = tan φ.
    pub fn mu(&self) -> f64 {
        self.phi_deg.to_radians().tan()
    }

    /// Check every parameter; returns warnings (cap active, large artificial compliance) or the first error.
    pub fn validate(&self) -> Result<Vec<String>, LawError> {
        let mut warnings = Vec::new();
        match self.stiffness {
            StiffnessSpec::Alpha { alpha } => {
                positive("alpha", alpha, "(dimensionless)")?;
                if alpha < 10.0 {
                    warnings.push(format!(
                        "stiffness alpha = {alpha}: an all-edge interface mesh adds about {:.1} % artificial compliance",
                        100.0 * predicted_artificial_compliance(alpha)
                    ));
                }
            }
            StiffnessSpec::Eta { eta } => positive("eta", eta, "(dimensionless)")?,
            StiffnessSpec::Explicit { kn, ks } => {
                positive("kn", kn, "Pa/m")?;
                positive("ks", ks, "Pa/m")?;
            }
        }
        if self.law == LawKind::Elastic {
            if let StiffnessSpec::Eta { .. } = self.stiffness {
                self.stiffness.resolve(self, 1.0, 1.0, 1.0)?;
            }
            return Ok(warnings);
        }
        positive("sigma_t0", self.sigma_t0, "Pa")?;
        positive("c0", self.c0, "Pa")?;
        if !(self.phi_deg.is_finite() && self.phi_deg > 0.0 && self.phi_deg < 70.0) {
            return Err(LawError::InvalidParameter {
                name: "phi_deg",
                value: self.phi_deg,
                requirement: "the friction angle must lie in (0°, 70°)".to_string(),
            });
        }
        positive("GfI", self.gf_i, "J/m²")?;
        positive("GfII", self.gf_ii, "J/m²")?;
        let beta = self.plastic_fraction;
        if !(beta.is_finite() && (0.0..=1.0).contains(&beta)) {
            return Err(LawError::InvalidParameter {
                name: "plastic_fraction",
                value: beta,
                requirement: "β must lie in [0, 1] (0: secant damage, 1: pure plasticity)"
                    .to_string(),
            });
        }
        for (name, v) in [("sigma_dil", self.sigma_dil), ("sigma_b", self.sigma_b)] {
            if let Some(v) = v {
                if !(v.is_finite() && v < 0.0) {
                    return Err(LawError::InvalidParameter {
                        name,
                        value: v,
                        requirement: "must be a finite compressive stress < 0 Pa".to_string(),
                    });
                }
            }
        }
        if let Some(u) = self.u_dil {
            positive("u_dil", u, "m")?;
        }
        if let Some(t) = self.yield_tolerance {
            if !(t.is_finite() && t > 0.0 && t <= 1e-4) {
                return Err(LawError::InvalidParameter {
                    name: "yield_tolerance",
                    value: t,
                    requirement: "the relative yield tolerance tol_F/c0 must lie in (0, 1e-4]"
                        .to_string(),
                });
            }
        }
        if let StiffnessSpec::Eta { .. } = self.stiffness {
            let (kn, ks) = self.stiffness.resolve(self, 1.0, 1.0, 1.0)?;
            let (kn_min, ks_min) = minimum_stiffness(self);
            if kn < kn_min || ks < ks_min {
                let (name, k, kmin) = if kn < kn_min {
                    ("kn", kn, kn_min)
                } else {
                    ("ks", ks, ks_min)
                };
                return Err(LawError::InvalidParameter {
                    name: "eta",
                    value: match self.stiffness {
                        StiffnessSpec::Eta { eta } => eta,
                        _ => f64::NAN,
                    },
                    requirement: format!(
                        "gives {name} = {k:e} Pa/m below the local snap-back guard {kmin:e} Pa/m; \
                         use a smaller eta (at most {:.4})",
                        match self.stiffness {
                            StiffnessSpec::Eta { eta } => eta * (k / kmin),
                            _ => f64::NAN,
                        }
                    ),
                });
            }
        }
        let mu = self.mu();
        if self.c0 < mu * self.sigma_t0 {
            warnings.push(format!(
                "tension cap active from the start: c0/tan(phi) = {:e} Pa < sigma_t0 = {:e} Pa, so the \
                 Mode-I strength is c0/tan(phi) and the cap shapes the tensile response",
                self.c0 / mu,
                self.sigma_t0
            ));
        } else if self.gf_ii / self.c0 < self.gf_i / self.sigma_t0 {
            warnings.push(format!(
                "GfII/c0 = {:e} m < GfI/sigma_t0 = {:e} m: cohesion softens faster than tension, the tension \
                 cap c/tan(phi) becomes active during softening and shapes the tensile response",
                self.gf_ii / self.c0,
                self.gf_i / self.sigma_t0
            ));
        }
        Ok(warnings)
    }
}

/// Smallest stiffnesses `(kn_min, ks_min)` (Pa/m) allowed by the local snap-back guard (docs/cohesive_law.md, "Return algorithm"):
/// `kn ≥ 1.15 s σt0²/(2GfI)`, `ks ≥ 1.15 s c0²/(2GfII)`; when the tension cap can act (`c0 < μσt0` or
/// `GfII/c0 < GfI/σt0`) the effective tensile strength `c/μ` softens with slope up to `s c0²/(2μGfII)`, so
/// `kn` must also exceed 1.15 times that (ours).
pub fn minimum_stiffness(spec: &CohesiveSpec) -> (f64, f64) {
    let g = guard::guard(
        spec.sigma_t0,
        spec.c0,
        spec.mu(),
        spec.gf_i,
        spec.gf_ii,
        spec.softening,
    );
    (g.kn_min, g.ks_min)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<CohesiveSpec, toml::de::Error> {
        toml::from_str(s)
    }

    const BASE: &str = "sigma_t0 = 2e6\nc0 = 6e6\nphi_deg = 35\nGfI = 20\nGfII = 200\n";

    #[test]
    fn defaults_and_sr1() {
        let s = parse(BASE).unwrap();
        assert_eq!(s, CohesiveSpec::sr1());
        assert_eq!(s.validate().unwrap(), Vec::<String>::new());
        let round: CohesiveSpec = toml::from_str(&toml::to_string(&s).unwrap()).unwrap();
        assert_eq!(round, s);
    }

    #[test]
    fn stiffness_forms() {
        let a = parse(&format!("{BASE}stiffness = {{ alpha = 20 }}")).unwrap();
        assert_eq!(a.stiffness, StiffnessSpec::Alpha { alpha: 20.0 });
        let (kn, ks) = a.stiffness.resolve(&a, 5e9, 2e9, 1e-3).unwrap();
        assert!((kn - 20.0 * 5e9 / 1e-3).abs() < 1.0 && (ks - 20.0 * 2e9 / 1e-3).abs() < 1.0);
        let e = parse(&format!("{BASE}stiffness = {{ eta = 0.01 }}")).unwrap();
        let (kn, ks) = e.stiffness.resolve(&e, 0.0, 0.0, 0.0).unwrap();
        assert!((kn - 4e12 / 0.4).abs() < 1.0 && (ks - 36e12 / 4.0).abs() < 1.0);
        let x = parse(&format!("{BASE}stiffness = {{ kn = 1e13, ks = 4e12 }}")).unwrap();
        assert_eq!(
            x.stiffness.resolve(&x, 0.0, 0.0, 0.0).unwrap(),
            (1e13, 4e12)
        );
        for bad in [
            "{ kn = 1e13 }",
            "{ alpha = 1, eta = 0.1 }",
            "{ beta = 3 }",
            "{}",
        ] {
            let err = parse(&format!("{BASE}stiffness = {bad}"))
                .unwrap_err()
                .to_string();
            assert!(err.contains("stiffness"), "{bad}: {err}");
        }
        let err = a
            .stiffness
            .resolve(&a, 5e9, 2e9, 0.0)
            .unwrap_err()
            .to_string();
        assert!(err.contains("interface length"), "{err}");
    }

    #[test]
    fn unknown_key_is_refused() {
        let err = parse(&format!("{BASE}cohesion = 3"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("cohesion"), "{err}");
    }

    #[test]
    fn validation_names_the_parameter() {
        type Edit = Box<dyn Fn(&mut CohesiveSpec)>;
        let cases: Vec<(&str, Edit)> = vec![
            ("sigma_t0", Box::new(|s| s.sigma_t0 = -1.0)),
            ("sigma_t0", Box::new(|s| s.sigma_t0 = 0.0)),
            ("c0", Box::new(|s| s.c0 = 0.0)),
            ("c0", Box::new(|s| s.c0 = f64::NAN)),
            ("phi_deg", Box::new(|s| s.phi_deg = 0.0)),
            ("phi_deg", Box::new(|s| s.phi_deg = 70.0)),
            ("phi_deg", Box::new(|s| s.phi_deg = -10.0)),
            ("GfI", Box::new(|s| s.gf_i = 0.0)),
            ("GfII", Box::new(|s| s.gf_ii = -5.0)),
            ("plastic_fraction", Box::new(|s| s.plastic_fraction = 1.5)),
            ("plastic_fraction", Box::new(|s| s.plastic_fraction = -0.1)),
            ("sigma_dil", Box::new(|s| s.sigma_dil = Some(1e6))),
            ("sigma_b", Box::new(|s| s.sigma_b = Some(0.0))),
            ("u_dil", Box::new(|s| s.u_dil = Some(0.0))),
            (
                "alpha",
                Box::new(|s| s.stiffness = StiffnessSpec::Alpha { alpha: 0.0 }),
            ),
            (
                "eta",
                Box::new(|s| s.stiffness = StiffnessSpec::Eta { eta: -1.0 }),
            ),
            (
                "eta",
                Box::new(|s| s.stiffness = StiffnessSpec::Eta { eta: 0.9 }),
            ),
            (
                "ks",
                Box::new(|s| s.stiffness = StiffnessSpec::Explicit { kn: 1e13, ks: -1.0 }),
            ),
            (
                "yield_tolerance",
                Box::new(|s| s.yield_tolerance = Some(0.1)),
            ),
        ];
        for (name, edit) in cases {
            let mut s = CohesiveSpec::sr1();
            edit(&mut s);
            let err = s.validate().unwrap_err().to_string();
            assert!(err.contains(&format!("`{name}`")), "{name}: {err}");
        }
    }

    #[test]
    fn warnings() {
        let mut s = CohesiveSpec::sr1();
        s.c0 = 1.0e6; // c0/μ = 1.43 MPa < σt0
        let w = s.validate().unwrap();
        assert!(
            w.len() == 1 && w[0].contains("cap active from the start"),
            "{w:?}"
        );
        let mut s = CohesiveSpec::sr1();
        s.gf_ii = 30.0; // GfII/c0 = 5e-6 < GfI/σt0 = 1e-5
        let w = s.validate().unwrap();
        assert!(w.len() == 1 && w[0].contains("becomes active"), "{w:?}");
        let mut s = CohesiveSpec::sr1();
        s.stiffness = StiffnessSpec::Alpha { alpha: 5.0 };
        assert!(s.validate().unwrap()[0].contains("compliance"));
        assert!((predicted_artificial_compliance(50.0) - 0.0335).abs() < 1e-3);
    }

    #[test]
    fn elastic_law_ignores_strengths() {
        let mut s = CohesiveSpec::sr1();
        s.law = LawKind::Elastic;
        s.sigma_t0 = 0.0;
        assert!(s.validate().is_ok());
        let s: CohesiveSpec = parse(&format!("law = \"elastic\"\n{BASE}")).unwrap();
        assert_eq!(s.law, LawKind::Elastic);
    }
}
