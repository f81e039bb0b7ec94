//! Automatic switching of the control mode (`mode = "auto"`).

use super::*;

/// Default `control.dissipation_threshold`, as a fraction of the Mode-I fracture energy `GfI L t` (J) of the
/// median cohesive interface ([`default_dissipation_threshold`]).
pub const DISSIPATION_THRESHOLD_FRACTION: f64 = 1e-3;

/// The default dissipation per step (J) that switches `auto` mode to dissipation control and back:
/// [`DISSIPATION_THRESHOLD_FRACTION`] of what it takes to crack the median cohesive interface in Mode I,
/// `GfI L t`. It is set by the interfaces, not by the loading: a threshold relative to the external work
/// (the former default, 1e-4 W) is far too high in compression, where W is mostly stored elastic energy,
/// and kept a uniaxial compression test in indirect control, which stalls at the peak. `None` without
/// cohesive interfaces.
pub fn default_dissipation_threshold(model: &Model) -> Option<f64> {
    let mut energies: Vec<f64> = model
        .laws
        .iter()
        .zip(&model.frames)
        .filter_map(|(law, frame)| match law {
            InterfaceLaw::Gbk(p) => Some(p.gf_i * frame.length * model.thickness),
            _ => None,
        })
        .collect();
    if energies.is_empty() {
        return None;
    }
    let mid = energies.len() / 2;
    let (_, median, _) = energies.select_nth_unstable_by(mid, f64::total_cmp);
    Some(DISSIPATION_THRESHOLD_FRACTION * *median)
}

impl<'m, 'o> Runner<'m, 'o> {
    pub(super) fn fallback(&self) -> Mode {
        if self.monitor_c.is_some() {
            Mode::Indirect
        } else if self.master_c.is_some() {
            Mode::Displacement
        } else {
            Mode::Load
        }
    }

    /// Auto mode after a converged step.
    pub(super) fn switch_after_success(&mut self, step_dissipation: f64, inelastic: bool) {
        let step = self.records.len() - 1;
        let next = match self.mode {
            Mode::Load if inelastic => Some(self.fallback()).filter(|m| *m != Mode::Load),
            Mode::Indirect | Mode::Displacement
                if self.dissipation_holdoff == 0
                    && step_dissipation > self.dissipation_threshold =>
            {
                self.sizes.dissipation = step_dissipation;
                Some(Mode::Dissipation)
            }
            Mode::Dissipation if self.sizes.dissipation < self.dissipation_threshold => {
                Some(self.fallback())
            }
            _ => None,
        };
        if let Some(next) = next {
            self.switch_to(next, step, "");
        }
    }

    /// Auto mode after a failed attempt: the mode to switch to, if any.
    pub(super) fn switch_after_failure(
        &mut self,
        failure: &NewtonFailure,
        failures: usize,
    ) -> Option<Mode> {
        let singular = matches!(failure, NewtonFailure::SingularConstraint(_));
        let next = match self.mode {
            Mode::Load if failures >= 2 => Some(self.fallback()),
            Mode::Dissipation if singular || failures >= 2 => {
                self.dissipation_holdoff = 10;
                Some(self.fallback())
            }
            Mode::Indirect | Mode::Displacement
                if failures >= 3 && self.last_increment.as_ref().is_some_and(|l| l.2 > 0.0) =>
            {
                self.sizes.dissipation = self.last_increment.as_ref().map_or(0.0, |l| l.2);
                Some(Mode::Dissipation)
            }
            _ => None,
        };
        next.filter(|m| *m != self.mode)
    }

    /// Changes the control mode; displacement-type sizes restart from the last step's increment.
    pub(super) fn switch_to(&mut self, next: Mode, step: usize, why: &str) {
        let n = self.records.len();
        if n >= 2 {
            let (a, b) = (&self.records[n - 1], &self.records[n - 2]);
            match next {
                Mode::Indirect if self.mode != Mode::Load => {
                    let d = (a.monitor_m - b.monitor_m).abs();
                    if d > 0.0 {
                        self.sizes.monitor = d;
                    }
                }
                Mode::Displacement if self.mode != Mode::Load => {
                    let d = (a.platen_disp_m - b.platen_disp_m).abs();
                    if d > 0.0 {
                        self.sizes.platen = d;
                    }
                }
                _ => {}
            }
        }
        let sep = if why.is_empty() { "" } else { " " };
        self.observer.message(&format!(
            "step {step}: {} → {} control{sep}{why}",
            self.mode.name(),
            next.name()
        ));
        self.mode_switches
            .push((step, self.mode.name(), next.name()));
        self.mode = next;
    }
}
