//! The energy ledger of the committed path.

use super::State;

/// The energy ledger of the committed path, and the node-DOF displacements and internal forces of the
/// committed state (m, N) that the next step's work starts from.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Ledger {
    pub(super) external_work: f64,
    pub(super) dissipated: f64,
    /// Work of the damping forces of relaxation steps (J).
    pub(super) relaxation: f64,
    /// The largest energy of the committed path so far, `max |W|, S + D` (J): the scale below which the
    /// relative imbalance is not measured (see [`relative_imbalance`]).
    pub(super) largest_energy: f64,
    pub(super) u: Vec<f64>,
    pub(super) f: Vec<f64>,
}

impl Ledger {
    /// External work (J) of the step from the committed state to node-DOF displacements `u` and internal
    /// forces `f` (trapezoid rule). Summed sequentially: a parallel float sum's order (and last digit)
    /// depends on thread scheduling, and runs must be bit-reproducible.
    pub(super) fn work_increment(&self, u: &[f64], f: &[f64]) -> f64 {
        self.f
            .iter()
            .zip(f)
            .zip(self.u.iter().zip(u))
            .map(|((f0, f1), (u0, u1))| 0.5 * (f0 + f1) * (u1 - u0))
            .sum()
    }
}

/// The ledger's relative imbalance `(W − S − D) / max(|W|, S + D, E_max/1000)`, with `E_max` the largest
/// energy the committed path has had. The floor keeps the measure scale-free when a path returns to zero
/// energy (a load cycle back to its origin): its round-off is then measured against the energy the path
/// carried, not against zero (which gave 1.0). On a path whose energy never falls below a thousandth of
/// its largest value the floor does not act.
pub(super) fn relative_imbalance(
    work: f64,
    stored: f64,
    dissipated: f64,
    largest_energy: f64,
) -> f64 {
    (work - stored - dissipated)
        / work
            .abs()
            .max(stored + dissipated)
            .max(1e-3 * largest_energy)
            .max(f64::MIN_POSITIVE)
}

pub(super) fn stored(state: &State) -> f64 {
    state.energies.bulk + state.energies.interfaces
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_work_of_a_step_is_the_trapezoid_rule_over_node_dofs() {
        let ledger = Ledger {
            u: vec![0.0, 1.0],
            f: vec![2.0, 0.0],
            ..Ledger::default()
        };
        // ½ (2 + 4)(0.5 − 0) + ½ (0 − 2)(3 − 1)
        let w = ledger.work_increment(&[0.5, 3.0], &[4.0, -2.0]);
        assert!((w - (1.5 - 2.0)).abs() < 1e-15, "{w}");
    }

    #[test]
    fn the_relative_imbalance_of_a_path_back_at_zero_is_measured_against_its_largest_energy() {
        // a monotonic path: the floor does not act
        let r = relative_imbalance(2.0, 1.0, 0.99, 2.0);
        assert!((r - (2.0 - 1.0 - 0.99) / 2.0).abs() < 1e-15, "{r}");
        // back at the origin with round-off left: against 1e-3 of the 2 J it carried, not against zero
        let r = relative_imbalance(1.4e-17, 0.0, 0.0, 2.0);
        assert!(r > 0.0 && r < 1e-13, "{r}");
        // a path that never had energy: no division by zero
        assert_eq!(relative_imbalance(0.0, 0.0, 0.0, 0.0), 0.0);
    }
}
