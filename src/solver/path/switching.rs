//! The control mode and its automatic switching (`mode = "auto"`): load control while elastic, the
//! fallback (indirect, else displacement control) once inelastic or when load steps fail, dissipation
//! control while steps dissipate more than a threshold.

use super::sizes::Sizes;
use super::{Mode, Runner};
use crate::model::{InterfaceLaw, Model};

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

/// The control mode of the next step and the rules of `auto` mode.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Switching {
    pub(super) mode: Mode,
    /// `mode = "auto"`: the rules below apply.
    pub(super) auto: bool,
    /// The displacement-type mode of the case: indirect with a monitor, else displacement with a loaded
    /// platen, else load.
    pub(super) fallback: Mode,
    /// Dissipation per step (J) of `auto` switching: `control.dissipation_threshold`, else
    /// [`default_dissipation_threshold`]; infinite without cohesive interfaces (nothing dissipates).
    pub(super) threshold: f64,
    /// Steps before auto mode may enter dissipation control again after leaving it on a failure.
    pub(super) holdoff: usize,
    /// (step, from, to) of every switch.
    pub(super) switches: Vec<(usize, &'static str, &'static str)>,
}

impl Switching {
    /// Auto mode after a converged step that dissipated `step_dissipation` (J), `inelastic` if any point
    /// left the elastic regime: the mode to switch to, if any. Entering dissipation control sets its size
    /// to this step's dissipation.
    pub(super) fn after_success(
        &self,
        step_dissipation: f64,
        inelastic: bool,
        sizes: &mut Sizes,
    ) -> Option<Mode> {
        match self.mode {
            Mode::Load if inelastic => Some(self.fallback).filter(|m| *m != Mode::Load),
            Mode::Indirect | Mode::Displacement
                if self.holdoff == 0 && step_dissipation > self.threshold =>
            {
                sizes.dissipation = step_dissipation;
                Some(Mode::Dissipation)
            }
            Mode::Dissipation if sizes.dissipation < self.threshold => Some(self.fallback),
            _ => None,
        }
    }

    /// Auto mode after `failures` failed attempts in the current mode, the last with a singular
    /// constraint if `singular`; `last_dissipation` (J) is the last converged step's: the mode to switch
    /// to, if any. Leaving dissipation control holds it off for 10 steps; entering it sets its size to
    /// the last step's dissipation.
    pub(super) fn after_failure(
        &mut self,
        singular: bool,
        failures: usize,
        last_dissipation: Option<f64>,
        sizes: &mut Sizes,
    ) -> Option<Mode> {
        let next = match self.mode {
            Mode::Load if failures >= 2 => Some(self.fallback),
            Mode::Dissipation if singular || failures >= 2 => {
                self.holdoff = 10;
                Some(self.fallback)
            }
            Mode::Indirect | Mode::Displacement
                if failures >= 3 && last_dissipation.is_some_and(|d| d > 0.0) =>
            {
                sizes.dissipation = last_dissipation.unwrap_or(0.0);
                Some(Mode::Dissipation)
            }
            _ => None,
        };
        next.filter(|m| *m != self.mode)
    }
}

impl Runner<'_, '_> {
    /// Auto mode after a converged step ([`Switching::after_success`]).
    pub(super) fn switch_after_success(&mut self, step_dissipation: f64, inelastic: bool) {
        let step = self.records.len() - 1;
        let next = self
            .switching
            .after_success(step_dissipation, inelastic, &mut self.sizes);
        if let Some(next) = next {
            self.switch_to(next, step, "");
        }
    }

    /// Changes the control mode; displacement-type sizes restart from the last step's increment.
    pub(super) fn switch_to(&mut self, next: Mode, step: usize, why: &str) {
        let mode = self.switching.mode;
        let n = self.records.len();
        if n >= 2 {
            let (a, b) = (&self.records[n - 1], &self.records[n - 2]);
            match next {
                Mode::Indirect if mode != Mode::Load => {
                    let d = (a.monitor_m - b.monitor_m).abs();
                    if d > 0.0 {
                        self.sizes.monitor = d;
                    }
                }
                Mode::Displacement if mode != Mode::Load => {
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
            mode.name(),
            next.name()
        ));
        self.switching
            .switches
            .push((step, mode.name(), next.name()));
        self.switching.mode = next;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn auto(mode: Mode) -> Switching {
        Switching {
            mode,
            auto: true,
            fallback: Mode::Indirect,
            threshold: 1e-6,
            holdoff: 0,
            switches: Vec::new(),
        }
    }

    #[test]
    fn auto_mode_leaves_load_control_at_the_first_inelastic_step() {
        let mut sizes = Sizes::default();
        assert_eq!(auto(Mode::Load).after_success(0.0, false, &mut sizes), None);
        assert_eq!(
            auto(Mode::Load).after_success(0.0, true, &mut sizes),
            Some(Mode::Indirect)
        );
        // without a displacement-type mode it stays in load control
        let only_load = Switching {
            fallback: Mode::Load,
            ..auto(Mode::Load)
        };
        assert_eq!(only_load.after_success(0.0, true, &mut sizes), None);
    }

    #[test]
    fn dissipation_control_takes_over_above_the_threshold_and_hands_back_below() {
        let mut sizes = Sizes::default();
        assert_eq!(
            auto(Mode::Indirect).after_success(1e-7, true, &mut sizes),
            None
        );
        assert_eq!(
            auto(Mode::Indirect).after_success(3e-6, true, &mut sizes),
            Some(Mode::Dissipation)
        );
        assert_eq!(sizes.dissipation, 3e-6);
        // held off after a failure in dissipation control
        let held = Switching {
            holdoff: 4,
            ..auto(Mode::Displacement)
        };
        assert_eq!(held.after_success(3e-6, true, &mut sizes), None);
        // back once its own size falls below the threshold
        assert_eq!(
            auto(Mode::Dissipation).after_success(0.0, true, &mut sizes),
            None
        );
        sizes.dissipation = 5e-7;
        assert_eq!(
            auto(Mode::Dissipation).after_success(0.0, true, &mut sizes),
            Some(Mode::Indirect)
        );
    }

    #[test]
    fn failures_switch_to_the_mode_that_can_pass_them() {
        let mut sizes = Sizes::default();
        // load control at a limit point: the fallback after two failures
        let mut s = auto(Mode::Load);
        assert_eq!(s.after_failure(false, 1, None, &mut sizes), None);
        assert_eq!(
            s.after_failure(false, 2, None, &mut sizes),
            Some(Mode::Indirect)
        );
        // a singular dissipation constraint: the fallback at once, dissipation held off
        let mut s = auto(Mode::Dissipation);
        assert_eq!(
            s.after_failure(true, 1, Some(1e-6), &mut sizes),
            Some(Mode::Indirect)
        );
        assert_eq!(s.holdoff, 10);
        // indirect control failing three times after a dissipating step: dissipation control at its size
        let mut s = auto(Mode::Indirect);
        assert_eq!(s.after_failure(false, 3, Some(0.0), &mut sizes), None);
        assert_eq!(
            s.after_failure(false, 3, Some(2e-6), &mut sizes),
            Some(Mode::Dissipation)
        );
        assert_eq!(sizes.dissipation, 2e-6);
        // never a switch to the mode it is in
        let mut s = Switching {
            fallback: Mode::Load,
            ..auto(Mode::Load)
        };
        assert_eq!(s.after_failure(false, 5, None, &mut sizes), None);
    }
}
