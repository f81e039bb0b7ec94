//! The secant (Broyden) update of the tangent of the points that switched piece of the law, and the frozen
//! secants ([`super::newton::System`]'s `evaluate_against` documents why). Point by point, in parallel: each
//! point's tangent depends on that point alone, so the result does not depend on the thread count.

use crate::assembly::PointResult;
use nalgebra::Matrix2;
use rayon::prelude::*;

/// Gives every point of `points` whose regime or trial branch differs from `previous` (the previous
/// iterate's results) the secant tangent through both, `D ← D + ((Δt − D Δu) Δuᵀ)/|Δu|²`, and every other
/// point its `frozen` tangent if it has one.
pub fn apply(
    points: &mut [[PointResult; 2]],
    previous: Option<&[[PointResult; 2]]>,
    frozen: &[[Option<Matrix2<f64>>; 2]],
) {
    points
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, now)| apply_one(i, now, previous, frozen));
}

/// [`apply`] to the two points of interface `i`.
pub fn apply_one(
    i: usize,
    now: &mut [PointResult; 2],
    previous: Option<&[[PointResult; 2]]>,
    frozen: &[[Option<Matrix2<f64>>; 2]],
) {
    for (k, p) in now.iter_mut().enumerate() {
        match previous.map(|prev| &prev[i][k]) {
            Some(q) if !p.response.same_piece(&q.response) => {
                let du = p.jump - q.jump;
                let n2 = du.norm_squared();
                if n2 > 0.0 {
                    let dt = p.response.traction - q.response.traction;
                    let d = p.response.tangent;
                    p.response.tangent = d + (dt - d * du) * du.transpose() / n2;
                }
            }
            _ => {
                if let Some(d) = frozen[i][k] {
                    p.response.tangent = d;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::gbk::{Regime, TrialBranch};
    use nalgebra::Vector2;

    fn point(
        regime: Regime,
        jump: [f64; 2],
        traction: [f64; 2],
        tangent: Matrix2<f64>,
    ) -> PointResult {
        let mut p = PointResult::default();
        p.response.regime = regime;
        p.response.branch = TrialBranch::Stiff;
        p.jump = Vector2::new(jump[0], jump[1]);
        p.response.traction = Vector2::new(traction[0], traction[1]);
        p.response.tangent = tangent;
        p
    }

    #[test]
    fn a_switched_point_gets_the_secant_through_both_iterates_and_a_frozen_one_its_secant() {
        let k = Matrix2::new(10.0, 1.0, 0.0, 5.0);
        let before = point(Regime::Elastic, [1.0, 0.0], [10.0, 0.0], k);
        let after = point(
            Regime::Tension,
            [2.0, 1.0],
            [12.0, 4.0],
            Matrix2::new(-1.0, 0.0, 0.0, 2.0),
        );
        let same = point(Regime::Elastic, [0.5, 0.0], [5.0, 0.0], k);
        let mut points = vec![[after, same], [same, same]];
        let previous = vec![[before, same], [same, same]];
        let fixed = Matrix2::new(7.0, 0.0, 0.0, 7.0);
        let frozen = vec![[None, None], [None, Some(fixed)]];
        apply(&mut points, Some(&previous), &frozen);
        // the secant maps the step of the jump onto the step of the traction
        let du = after.jump - before.jump;
        let dt = after.response.traction - before.response.traction;
        assert!((points[0][0].response.tangent * du - dt).norm() <= 1e-12 * dt.norm());
        assert_eq!(points[0][1].response.tangent, k);
        assert_eq!(points[1][1].response.tangent, fixed);
        // no previous iterate: only the frozen tangents
        let mut again = vec![[after, same], [same, same]];
        apply(&mut again, None, &frozen);
        assert_eq!(again[0][0].response.tangent, after.response.tangent);
        assert_eq!(again[1][1].response.tangent, fixed);
    }
}
