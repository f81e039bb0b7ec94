//! The starting guess of a step attempt: the secant extrapolation of the last converged increment.

use super::plan::Plan;
use super::{dot, Mode, Runner, State};

/// The secant predictor: `state` moved by `s` times the last increment `(da, dl)`, `s = target/previous`
/// clamped to [0, 2] (`previous` the last increment of the quantity the plan prescribes).
pub(super) fn secant(state: &State, da: &[f64], dl: f64, previous: f64, target: f64) -> State {
    let mut trial = state.clone();
    let s = (target / previous).clamp(0.0, 2.0);
    for (a, d) in trial.a.iter_mut().zip(da) {
        *a += s * d;
    }
    trial.lambda += s * dl;
    trial
}

impl Runner<'_, '_> {
    /// The starting guess of an attempt. Once the structure softens, the secant extrapolation of the last
    /// increment scaled to the prescribed one: it starts the iterations with the softening points already on
    /// their branch (a tangent predictor from the committed state sees them elastic and overshoots).
    /// Under load control, before anything dissipated, or for a relaxation step: the committed state.
    pub(super) fn predictor(&self, plan: &Plan) -> State {
        let Some((da, dl, dd)) = &self.last_increment else {
            return self.state.clone();
        };
        if plan.gamma.is_some() || plan.mode == Mode::Load {
            return self.state.clone();
        }
        let previous = self.previous_increment(plan.mode);
        if *dd <= 0.0 || previous == 0.0 {
            return self.state.clone();
        }
        secant(&self.state, da, *dl, previous, plan.target)
    }

    /// The last converged step's increment of the quantity `mode` prescribes (0 before the first step).
    fn previous_increment(&self, mode: Mode) -> f64 {
        let Some((da, dl, dd)) = &self.last_increment else {
            return 0.0;
        };
        let c = &self.controls;
        match mode {
            Mode::Load => *dl,
            Mode::Dissipation => *dd,
            Mode::Indirect => c.monitor_c.as_deref().map_or(0.0, |c| dot(c, da)),
            Mode::Displacement => c.platen_master.map_or(0.0, |m| da[m as usize]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assembly::Energies;

    #[test]
    fn the_secant_predictor_scales_the_last_increment_to_the_prescribed_one() {
        let state = State {
            a: vec![1.0, 2.0],
            lambda: 0.5,
            points: Vec::new(),
            energies: Energies::default(),
        };
        // half the last increment
        let close = |t: &State, a: [f64; 2], lambda: f64| {
            (t.a[0] - a[0]).abs() < 1e-15
                && (t.a[1] - a[1]).abs() < 1e-15
                && (t.lambda - lambda).abs() < 1e-15
        };
        let t = secant(&state, &[0.2, -0.4], 0.1, 2e-6, 1e-6);
        assert!(close(&t, [1.1, 1.8], 0.55), "{t:?}");
        // at most twice, never backwards
        let t = secant(&state, &[0.2, -0.4], 0.1, 1e-6, 5e-6);
        assert!(close(&t, [1.4, 1.2], 0.7), "{t:?}");
        let t = secant(&state, &[0.2, -0.4], 0.1, 1e-6, -1e-6);
        assert_eq!((t.a, t.lambda), (state.a.clone(), state.lambda));
    }
}
