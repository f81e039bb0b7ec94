//! Linear (constant-strain) triangle, CST.
//!
//! Nodes counter-clockwise; element DOFs `[u1x, u1y, u2x, u2y, u3x, u3y]` (m). Stresses in Pa, forces in N for the
//! given out-of-plane thickness (m). Allocation-free.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Element DOF vector of a triangle.
pub type TriVector = SVector<f64, 6>;
/// Element matrix of a triangle.
pub type TriMatrix = SMatrix<f64, 6, 6>;
/// Strain–displacement operator.
pub type TriB = SMatrix<f64, 3, 6>;

/// Signed area (m²): positive for counter-clockwise nodes.
pub fn signed_area(x: &[[f64; 2]; 3]) -> f64 {
    0.5 * ((x[1][0] - x[0][0]) * (x[2][1] - x[0][1]) - (x[2][0] - x[0][0]) * (x[1][1] - x[0][1]))
}

/// The constant strain–displacement matrix `B` (1/m) with `ε = B u`, Voigt `(xx, yy, γxy)`, and the area.
pub fn b_matrix(x: &[[f64; 2]; 3]) -> (TriB, f64) {
    let area = signed_area(x);
    let inv = 1.0 / (2.0 * area);
    let mut b = TriB::zeros();
    for i in 0..3 {
        let j = (i + 1) % 3;
        let k = (i + 2) % 3;
        let bi = (x[j][1] - x[k][1]) * inv; // ∂N_i/∂x
        let ci = (x[k][0] - x[j][0]) * inv; // ∂N_i/∂y
        b[(0, 2 * i)] = bi;
        b[(1, 2 * i + 1)] = ci;
        b[(2, 2 * i)] = ci;
        b[(2, 2 * i + 1)] = bi;
    }
    (b, area)
}

/// Stiffness matrix `K = Bᵀ D B A t` (N/m).
pub fn stiffness(x: &[[f64; 2]; 3], d: &Matrix3<f64>, thickness: f64) -> TriMatrix {
    let (b, area) = b_matrix(x);
    b.transpose() * d * b * (area * thickness)
}

/// Strain `(ε_xx, ε_yy, γ_xy)` of the element displacements `u`.
pub fn strain(x: &[[f64; 2]; 3], u: &TriVector) -> Vector3<f64> {
    b_matrix(x).0 * u
}

/// Stress `(σ_xx, σ_yy, σ_xy)` (Pa).
pub fn stress(x: &[[f64; 2]; 3], d: &Matrix3<f64>, u: &TriVector) -> Vector3<f64> {
    d * strain(x, u)
}

/// Internal force `f = Bᵀ σ A t` (N).
pub fn internal_force(
    x: &[[f64; 2]; 3],
    d: &Matrix3<f64>,
    thickness: f64,
    u: &TriVector,
) -> TriVector {
    let (b, area) = b_matrix(x);
    b.transpose() * (d * (b * u)) * (area * thickness)
}

/// Strain energy `½ εᵀ D ε A t` (J).
pub fn strain_energy(x: &[[f64; 2]; 3], d: &Matrix3<f64>, thickness: f64, u: &TriVector) -> f64 {
    let (b, area) = b_matrix(x);
    let eps = b * u;
    0.5 * eps.dot(&(d * eps)) * area * thickness
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::elastic::{Analysis, Elastic};

    const X: [[f64; 2]; 3] = [[0.0, 0.0], [2.0, 0.5], [0.3, 1.7]];

    fn disp(f: impl Fn(f64, f64) -> [f64; 2]) -> TriVector {
        let mut u = TriVector::zeros();
        for i in 0..3 {
            let v = f(X[i][0], X[i][1]);
            u[2 * i] = v[0];
            u[2 * i + 1] = v[1];
        }
        u
    }

    #[test]
    fn area_and_orientation() {
        assert!(signed_area(&X) > 0.0);
        let rev = [X[0], X[2], X[1]];
        assert!((signed_area(&rev) + signed_area(&X)).abs() < 1e-15);
    }

    #[test]
    fn linear_field_gives_its_exact_strain() {
        let u = disp(|x, y| [1e-3 * x + 2e-3 * y, -4e-4 * x + 5e-4 * y]);
        let e = strain(&X, &u);
        assert!((e[0] - 1e-3).abs() < 1e-15);
        assert!((e[1] - 5e-4).abs() < 1e-15);
        assert!((e[2] - (2e-3 - 4e-4)).abs() < 1e-15);
    }

    #[test]
    fn rigid_motions_are_force_free_and_stiffness_symmetric() {
        let d = Elastic {
            young: 5e9,
            poisson: 0.25,
        }
        .matrix(Analysis::PlaneStrain);
        let k = stiffness(&X, &d, 0.1);
        assert!((k - k.transpose()).norm() < 1e-9 * k.norm());
        for u in [
            disp(|_, _| [1.0, 0.0]),
            disp(|_, _| [0.0, 1.0]),
            disp(|x, y| [-y, x]),
        ] {
            assert!((k * u).norm() < 1e-9 * k.norm());
        }
    }

    #[test]
    fn internal_force_and_energy_are_consistent_with_stiffness() {
        let d = Elastic {
            young: 5e9,
            poisson: 0.3,
        }
        .matrix(Analysis::PlaneStress);
        let u = disp(|x, y| [1e-4 * x * 0.3 + 2e-5, 3e-5 * y - 1e-5 * x]);
        let k = stiffness(&X, &d, 0.025);
        let f = internal_force(&X, &d, 0.025, &u);
        assert!((f - k * u).norm() < 1e-12 * f.norm());
        let w = strain_energy(&X, &d, 0.025, &u);
        assert!((w - 0.5 * u.dot(&(k * u))).abs() < 1e-12 * w.abs());
    }
}
