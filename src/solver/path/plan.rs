//! What a step attempt prescribes: the control quantities of the case (platen, monitor), the increment
//! of the next attempt and the schedule of cyclic targets.

use super::{Constraint, Mode, Runner, StepKind};
use crate::model::Model;

/// The quantities the constraints prescribe, fixed at set-up.
pub(super) struct Controls {
    /// The monitor of indirect control (index in `model.monitors`) and its functional `c` on the equations.
    pub(super) monitor: Option<usize>,
    pub(super) monitor_c: Option<Vec<f64>>,
    /// The loaded platen (index in `model.platens`), its master equation and `c = e_master`.
    pub(super) load_platen: Option<usize>,
    pub(super) platen_master: Option<u32>,
    pub(super) master_c: Option<Vec<f64>>,
    /// Signs of the monitor and platen increments under increasing load, and of the platen's force.
    pub(super) monitor_sign: f64,
    pub(super) master_sign: f64,
    pub(super) load_sign: f64,
    /// `|f̂|` (N).
    pub(super) f_ref_norm: f64,
}

impl Controls {
    /// The displacement-type mode of the case: indirect with a monitor, else displacement with a loaded
    /// platen, else load.
    pub(super) fn fallback(&self) -> Mode {
        if self.monitor_c.is_some() {
            Mode::Indirect
        } else if self.master_c.is_some() {
            Mode::Displacement
        } else {
            Mode::Load
        }
    }

    /// The constraint of `plan`.
    pub(super) fn constraint(&self, plan: &Plan) -> Constraint<'_> {
        match plan.mode {
            Mode::Load => Constraint::Load {
                target: plan.target,
            },
            Mode::Displacement => Constraint::Linear {
                c: self.master_c.as_deref().unwrap_or(&[]),
                target: plan.target,
            },
            Mode::Indirect => Constraint::Linear {
                c: self.monitor_c.as_deref().unwrap_or(&[]),
                target: plan.target,
            },
            Mode::Dissipation => Constraint::Dissipation {
                target: plan.target,
            },
        }
    }

    /// The force of the load platen along its reference force at load factor `lambda` (N); `λ |f̂|`
    /// without a loaded platen.
    pub(super) fn load(&self, model: &Model, lambda: f64) -> f64 {
        match self.load_platen {
            Some(p) => lambda * model.platens[p].force.abs(),
            None => lambda * self.f_ref_norm,
        }
    }
}

/// Targets of the controlled quantity visited in order (cyclic loading).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Schedule {
    pub(super) targets: Vec<f64>,
    pub(super) next: usize,
}

impl Schedule {
    /// The signed increment of a displacement-type step: towards the next scheduled target (landing on it),
    /// or `size` in the loading direction `sign` without a schedule. Also returns the index of the next
    /// target once this step has converged.
    pub(super) fn increment(&self, now: f64, size: f64, sign: f64) -> (f64, usize) {
        let mut next = self.next;
        while let Some(&t) = self.targets.get(next) {
            let gap = t - now;
            if gap.abs() <= 1e-12 * t.abs().max(now.abs()).max(f64::MIN_POSITIVE) {
                next += 1;
                continue;
            }
            if gap.abs() <= size {
                return (gap, next + 1);
            }
            return (size * gap.signum(), next);
        }
        if self.targets.is_empty() {
            (sign * size, next)
        } else {
            (0.0, next)
        }
    }

    pub(super) fn done(&self) -> bool {
        !self.targets.is_empty() && self.next >= self.targets.len()
    }
}

/// What one step attempt prescribes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Plan {
    pub(super) mode: Mode,
    /// Signed prescribed increment in the mode's unit.
    pub(super) target: f64,
    /// Its magnitude (reported as `step_size`; the damping γ for a relaxation step).
    pub(super) size: f64,
    pub(super) schedule_next: usize,
    /// The damping γ of a relaxation step, `None` for an implicit step.
    pub(super) gamma: Option<f64>,
}

impl Plan {
    /// The kind of step Newton's method solves for this plan, from the unknowns `origin` at its start.
    pub(super) fn kind<'a>(&self, origin: &'a [f64]) -> StepKind<'a> {
        match self.gamma {
            Some(gamma) => StepKind::Relaxed { gamma, origin },
            None => StepKind::Implicit,
        }
    }
}

impl Runner<'_, '_> {
    /// The prescribed increment of the next attempt: a relaxation step while relaxing, else a step of the
    /// current mode at its size.
    pub(super) fn plan(&mut self, step: usize) -> Plan {
        if let Some(gamma) = self.relax.current.as_ref().map(|r| r.gamma) {
            return self.relaxation_plan(step, gamma);
        }
        let mode = self.switching.mode;
        self.plan_for(mode, self.sizes.get(mode))
    }

    /// The prescribed increment of an attempt under `mode` with step size `size`.
    pub(super) fn plan_for(&self, mode: Mode, mut size: f64) -> Plan {
        let c = &self.controls;
        let mut schedule_next = self.schedule.next;
        let target = match mode {
            Mode::Load => {
                if let Some(t) = self.target_lambda {
                    if (self.state.lambda + size - t) * size.signum() > 0.0 {
                        size = t - self.state.lambda;
                    }
                }
                size
            }
            Mode::Displacement => {
                let now = self
                    .records
                    .last()
                    .map_or(0.0, |r| r.platen_disp_m * c.load_sign);
                let (d, next) = self.schedule.increment(now, size, c.master_sign);
                schedule_next = next;
                d
            }
            Mode::Indirect => {
                let now = self.records.last().map_or(0.0, |r| r.monitor_m);
                let (d, next) = self.schedule.increment(now, size, c.monitor_sign);
                schedule_next = next;
                d
            }
            Mode::Dissipation => size,
        };
        Plan {
            mode,
            target,
            size: target.abs(),
            schedule_next,
            gamma: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_schedule_lands_on_its_targets_in_order_and_then_is_done() {
        let mut s = Schedule {
            targets: vec![1e-3, 0.0],
            next: 0,
        };
        // towards the first target in steps of the size, landing on it
        assert_eq!(s.increment(0.0, 4e-4, 1.0), (4e-4, 0));
        let (d, next) = s.increment(8e-4, 4e-4, 1.0);
        assert!((d - 2e-4).abs() < 1e-18 && next == 1, "{d} {next}");
        // standing on the first target (to round-off): it is passed, heading back to the second one
        assert_eq!(s.increment(1e-3 * (1.0 + 1e-14), 4e-4, 1.0), (-4e-4, 1));
        s.next = next;
        assert!(!s.done());
        s.next = 2;
        assert!(s.done());
        // past the last target: no increment
        assert_eq!(s.increment(0.0, 4e-4, 1.0), (0.0, 2));
        // without a schedule: the size in the loading direction, never done
        let free = Schedule {
            targets: Vec::new(),
            next: 0,
        };
        assert_eq!(free.increment(5.0, 2.0, -1.0), (-2.0, 0));
        assert!(!free.done());
    }

    #[test]
    fn the_fallback_prefers_the_monitor_then_the_platen() {
        let mut c = Controls {
            monitor: Some(0),
            monitor_c: Some(vec![1.0]),
            load_platen: None,
            platen_master: Some(0),
            master_c: Some(vec![1.0]),
            monitor_sign: 1.0,
            master_sign: 1.0,
            load_sign: 1.0,
            f_ref_norm: 1.0,
        };
        assert_eq!(c.fallback(), Mode::Indirect);
        c.monitor_c = None;
        assert_eq!(c.fallback(), Mode::Displacement);
        c.master_c = None;
        assert_eq!(c.fallback(), Mode::Load);
        let plan = Plan {
            mode: Mode::Load,
            target: 0.5,
            size: 0.5,
            schedule_next: 0,
            gamma: None,
        };
        assert!(matches!(c.constraint(&plan), Constraint::Load { target } if target == 0.5));
        assert_eq!(plan.kind(&[]), StepKind::Implicit);
        let relaxed = Plan {
            gamma: Some(0.01),
            ..plan
        };
        assert_eq!(
            relaxed.kind(&[1.0]),
            StepKind::Relaxed {
                gamma: 0.01,
                origin: &[1.0]
            }
        );
    }
}
