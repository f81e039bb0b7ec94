//! The starting guess of a step attempt.

use super::*;

impl<'m, 'o> Runner<'m, 'o> {
    /// The starting guess of an attempt. Once the structure softens, the secant extrapolation of the last
    /// increment scaled to the prescribed one: it starts the iterations with the softening points already on
    /// their branch (a tangent predictor from the committed state sees them elastic and overshoots).
    pub(super) fn predictor(&self, plan: &Plan) -> State {
        let mut trial = self.state.clone();
        let Some((da, dl, dd)) = &self.last_increment else {
            return trial;
        };
        if plan.mode == Mode::Load {
            return trial;
        }
        let previous = self.previous_increment(plan.mode);
        if *dd <= 0.0 || previous == 0.0 {
            return trial;
        }
        let s = (plan.target / previous).clamp(0.0, 2.0);
        for (a, d) in trial.a.iter_mut().zip(da) {
            *a += s * d;
        }
        trial.lambda += s * dl;
        trial
    }

    /// The last converged step's increment of the quantity `mode` prescribes (0 before the first step).
    pub(super) fn previous_increment(&self, mode: Mode) -> f64 {
        let Some((da, dl, dd)) = &self.last_increment else {
            return 0.0;
        };
        match mode {
            Mode::Load => *dl,
            Mode::Dissipation => *dd,
            Mode::Indirect => self.monitor_c.as_deref().map_or(0.0, |c| dot(c, da)),
            Mode::Displacement => self.platen_master.map_or(0.0, |m| da[m as usize]),
        }
    }
}
