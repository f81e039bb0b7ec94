//! Release of held points that overshoot (`control.release_held`).
//!
//! Near a peak, [`crate::solver::newton`] holds elastic a point that flips between loading and unloading
//! ([`crate::solver::newton::HOLD_AFTER_FLIPS`]), so that the residual becomes smooth. A held point may end
//! outside its strength surface; by default a step whose held points overshoot by more than
//! [`crate::solver::newton::HELD_OVERSHOOT`] σt0 fails and is cut back. On block structures in compression
//! that failure is the common one (measured on the coarse block UCS, d = 8 mm: 305 of 373 failed attempts)
//! and cutting the step does not remove it: the point's choice is no matter of step size. With
//! `release_held`, such a point is released instead — returned to its law and never held again in that
//! step — and the iteration goes on from the converged state with the held choice undone only where it was
//! wrong. The converged state of the step is then an equilibrium in which every point obeys its law (held
//! points within the same overshoot limit as before): nothing is regularised and the ledger is unchanged.

/// Releases the held points (`held[i][k]`) whose overshoot, as a fraction of their σt0 (`ratio(i, k)`),
/// exceeds `limit`: clears `held` and sets `released` for them. Returns how many were released.
pub fn release_overshooting(
    held: &mut [[bool; 2]],
    released: &mut [[bool; 2]],
    ratio: impl Fn(usize, usize) -> f64,
    limit: f64,
) -> usize {
    let mut count = 0;
    for (i, (h, r)) in held.iter_mut().zip(released.iter_mut()).enumerate() {
        for k in 0..2 {
            if h[k] && ratio(i, k) > limit {
                h[k] = false;
                r[k] = true;
                count += 1;
            }
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_held_points_beyond_the_limit_are_released() {
        // point 0/0 held, overshoot 0.05 > 0.03: released; 0/1 held, 0.01: stays held; 1/0 not held,
        // 0.5: untouched; 1/1 held exactly at the limit: stays held
        let mut held = vec![[true, true], [false, true]];
        let mut released = vec![[false; 2]; 2];
        let ratio = |i: usize, k: usize| [[0.05, 0.01], [0.5, 0.03]][i][k];
        assert_eq!(
            release_overshooting(&mut held, &mut released, ratio, 0.03),
            1
        );
        assert_eq!(held, vec![[false, true], [false, true]]);
        assert_eq!(released, vec![[true, false], [false, false]]);
        // a second call finds nothing more to release, and keeps the earlier release marked
        assert_eq!(
            release_overshooting(&mut held, &mut released, ratio, 0.03),
            0
        );
        assert_eq!(released, vec![[true, false], [false, false]]);
    }
}
