//! Four-node zero-thickness interface element with the 2-point Newton–Cotes (nodal) rule.
//!
//! Nodes `(a1, a2 | b1, b2)`, element DOFs `[a1x, a1y, a2x, a2y, b1x, b1y, b2x, b2y]` (m). Integration point `k`
//! sits at the node pair `(a_k, b_k)` with weight `L t / 2` (m²), so its jump `u_b_k − u_a_k` depends on that
//! pair only. Local frame: `n` from side A to side B (the edge `a1 → a2` rotated by −90°), `s` = `n`
//! rotated by −90°; local jump `(u_n, u_s) = R (u_b − u_a)` with `R = [nᵀ; sᵀ]`. Tractions in Pa, tangents in
//! Pa/m, forces in N. Allocation-free; geometry is the reference configuration (small displacements).

use nalgebra::{Matrix2, SMatrix, SVector, Vector2};

/// Element DOF vector of an interface.
pub type IfaceVector = SVector<f64, 8>;
/// Element matrix of an interface.
pub type IfaceMatrix = SMatrix<f64, 8, 8>;

/// Reference geometry of one interface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InterfaceFrame {
    /// Unit normal from A into B.
    pub normal: [f64; 2],
    /// Unit tangent `s` (normal rotated by −90°).
    pub tangent: [f64; 2],
    /// Length of the interface (m).
    pub length: f64,
}

impl InterfaceFrame {
    /// The frame of the edge from `a1` to `a2` (counter-clockwise around triangle A).
    pub fn new(a1: [f64; 2], a2: [f64; 2]) -> Self {
        let (dx, dy) = (a2[0] - a1[0], a2[1] - a1[1]);
        let length = dx.hypot(dy);
        let (ex, ey) = (dx / length, dy / length);
        let normal = [ey, -ex];
        let tangent = [normal[1], -normal[0]];
        InterfaceFrame {
            normal,
            tangent,
            length,
        }
    }

    /// Rotation `R = [nᵀ; sᵀ]` from global to local components.
    pub fn rotation(&self) -> Matrix2<f64> {
        Matrix2::new(
            self.normal[0],
            self.normal[1],
            self.tangent[0],
            self.tangent[1],
        )
    }

    /// Integration weight of each of the two points, `L t / 2` (m²).
    pub fn weight(&self, thickness: f64) -> f64 {
        0.5 * self.length * thickness
    }

    /// Local jumps `(u_n, u_s)` (m) at the two integration points.
    pub fn jumps(&self, u: &IfaceVector) -> [Vector2<f64>; 2] {
        let r = self.rotation();
        [0, 1].map(|k| {
            let d = Vector2::new(u[4 + 2 * k] - u[2 * k], u[5 + 2 * k] - u[2 * k + 1]);
            r * d
        })
    }

    /// Global-frame point stiffness `Rᵀ D R` (Pa/m) for a local tangent `D = ∂t/∂u`.
    pub fn global_tangent(&self, d: &Matrix2<f64>) -> Matrix2<f64> {
        let r = self.rotation();
        r.transpose() * d * r
    }

    /// Internal force (N) from the local tractions at the two points.
    pub fn internal_force(&self, thickness: f64, tractions: &[Vector2<f64>; 2]) -> IfaceVector {
        let r = self.rotation();
        let w = self.weight(thickness);
        let mut f = IfaceVector::zeros();
        for (k, t) in tractions.iter().enumerate() {
            let g = r.transpose() * t * w;
            f[2 * k] -= g[0];
            f[2 * k + 1] -= g[1];
            f[4 + 2 * k] += g[0];
            f[5 + 2 * k] += g[1];
        }
        f
    }

    /// Dense element stiffness (N/m) from the local tangents at the two points. The solver scatters the
    /// 2×2 blocks of [`Self::global_tangent`] directly; this form serves tests and small problems.
    pub fn stiffness(&self, thickness: f64, tangents: &[Matrix2<f64>; 2]) -> IfaceMatrix {
        let w = self.weight(thickness);
        let mut k = IfaceMatrix::zeros();
        for (p, d) in tangents.iter().enumerate() {
            let g = self.global_tangent(d) * w;
            let (a, b) = (2 * p, 4 + 2 * p);
            for i in 0..2 {
                for j in 0..2 {
                    k[(a + i, a + j)] += g[(i, j)];
                    k[(b + i, b + j)] += g[(i, j)];
                    k[(a + i, b + j)] -= g[(i, j)];
                    k[(b + i, a + j)] -= g[(i, j)];
                }
            }
        }
        k
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> InterfaceFrame {
        InterfaceFrame::new([0.2, 0.1], [1.1, 0.7])
    }

    #[test]
    fn frame_is_right_handed_and_normal_points_right_of_edge() {
        // For the edge along +x the normal is −y... rotated by −90°: (1,0) → (0,−1); s = (−1, 0).
        let f = InterfaceFrame::new([0.0, 0.0], [2.0, 0.0]);
        assert_eq!(f.normal, [0.0, -1.0]);
        assert_eq!(f.tangent, [-1.0, 0.0]);
        assert_eq!(f.length, 2.0);
        let g = frame();
        let cross = g.tangent[0] * g.normal[1] - g.tangent[1] * g.normal[0];
        assert!((cross - 1.0).abs() < 1e-14);
    }

    #[test]
    fn jumps_of_a_separating_motion() {
        let f = frame();
        let (n, s) = (f.normal, f.tangent);
        // side B moves by 1e-4 n + 2e-5 s, side A fixed
        let mut u = IfaceVector::zeros();
        for k in 0..2 {
            u[4 + 2 * k] = 1e-4 * n[0] + 2e-5 * s[0];
            u[5 + 2 * k] = 1e-4 * n[1] + 2e-5 * s[1];
        }
        for j in f.jumps(&u) {
            assert!((j[0] - 1e-4).abs() < 1e-18 && (j[1] - 2e-5).abs() < 1e-18);
        }
    }

    #[test]
    fn stiffness_matches_force_derivative_and_rigid_motion_is_free() {
        let f = frame();
        let d = [
            Matrix2::new(3e12, 1e11, -2e11, 1e12),
            Matrix2::new(2e12, 0.0, 5e10, 7e11),
        ];
        let k = f.stiffness(0.05, &d);
        let u = IfaceVector::from_fn(|i, _| 1e-6 * (i as f64 + 1.0).sin());
        let j = f.jumps(&u);
        let t = [d[0] * j[0], d[1] * j[1]];
        let fi = f.internal_force(0.05, &t);
        assert!((fi - k * u).norm() < 1e-10 * fi.norm());
        let mut rigid = IfaceVector::zeros();
        for i in 0..4 {
            rigid[2 * i] = 0.3;
            rigid[2 * i + 1] = -0.2;
        }
        assert!((k * rigid).norm() < 1e-3);
    }
}
