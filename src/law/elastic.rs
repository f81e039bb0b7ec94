//! Isotropic linear elasticity of the bulk (the blocks between interfaces).
//!
//! Stresses and moduli in Pa, strains dimensionless, Voigt order `(xx, yy, xy)` with engineering shear strain
//! `γ_xy = 2 ε_xy`.

use nalgebra::Matrix3;
use serde::Serialize;

/// Two-dimensional idealisation of the third direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Analysis {
    /// `ε_zz = 0`; `σ_zz = ν (σ_xx + σ_yy)`.
    #[default]
    PlaneStrain,
    /// `σ_zz = 0`.
    PlaneStress,
}

/// Isotropic elastic constants.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Elastic {
    /// Young's modulus E (Pa).
    pub young: f64,
    /// Poisson's ratio ν (−).
    pub poisson: f64,
}

impl Elastic {
    /// Shear modulus `G = E / (2 (1 + ν))` (Pa).
    pub fn shear_modulus(&self) -> f64 {
        self.young / (2.0 * (1.0 + self.poisson))
    }

    /// The 3×3 constitutive matrix `D` with `σ = D ε` in Voigt order `(xx, yy, xy)`.
    pub fn matrix(&self, analysis: Analysis) -> Matrix3<f64> {
        let (e, nu) = (self.young, self.poisson);
        match analysis {
            Analysis::PlaneStress => {
                let c = e / (1.0 - nu * nu);
                Matrix3::new(
                    c,
                    c * nu,
                    0.0,
                    c * nu,
                    c,
                    0.0,
                    0.0,
                    0.0,
                    c * (1.0 - nu) / 2.0,
                )
            }
            Analysis::PlaneStrain => {
                let c = e / ((1.0 + nu) * (1.0 - 2.0 * nu));
                Matrix3::new(
                    c * (1.0 - nu),
                    c * nu,
                    0.0,
                    c * nu,
                    c * (1.0 - nu),
                    0.0,
                    0.0,
                    0.0,
                    c * (1.0 - 2.0 * nu) / 2.0,
                )
            }
        }
    }

    /// The modulus relating uniaxial in-plane stress to strain along the load: `E` in plane stress,
    /// `E / (1 − ν²)` in plane strain (lateral faces free, `ε_zz = 0`).
    pub fn uniaxial_modulus(&self, analysis: Analysis) -> f64 {
        match analysis {
            Analysis::PlaneStress => self.young,
            Analysis::PlaneStrain => self.young / (1.0 - self.poisson * self.poisson),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn plane_stress_uniaxial_gives_e_and_lateral_contraction() {
        let m = Elastic {
            young: 5e9,
            poisson: 0.25,
        };
        let d = m.matrix(Analysis::PlaneStress);
        // strain state of uniaxial stress σ in x: ε = (σ/E, −νσ/E, 0)
        let s = 1e6;
        let eps = Vector3::new(s / m.young, -m.poisson * s / m.young, 0.0);
        let sig = d * eps;
        assert!((sig[0] - s).abs() < 1e-6 * s);
        assert!(sig[1].abs() < 1e-6 * s);
    }

    #[test]
    fn plane_strain_uniaxial_modulus() {
        let m = Elastic {
            young: 5e9,
            poisson: 0.25,
        };
        let d = m.matrix(Analysis::PlaneStrain);
        let e1 = m.uniaxial_modulus(Analysis::PlaneStrain);
        let s = 1e6;
        // plane strain, σ_yy = 0: ε_yy = −ν/(1−ν) ε_xx
        let exx = s / e1;
        let eyy = -m.poisson / (1.0 - m.poisson) * exx;
        let sig = d * Vector3::new(exx, eyy, 0.0);
        assert!((sig[0] - s).abs() < 1e-6 * s, "{}", sig[0]);
        assert!(sig[1].abs() < 1e-6 * s);
        assert!((d[(2, 2)] - m.shear_modulus()).abs() < 1e-6 * m.shear_modulus());
    }
}
