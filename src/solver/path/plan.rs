//! The prescribed increment of a step attempt, and the schedule of cyclic targets.

use super::*;

/// Targets of the controlled quantity visited in order (cyclic loading).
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
pub(super) struct Plan {
    pub(super) mode: Mode,
    /// Signed prescribed increment in the mode's unit.
    pub(super) target: f64,
    /// Its magnitude (reported as `step_size`).
    pub(super) size: f64,
    pub(super) schedule_next: usize,
}

impl<'m, 'o> Runner<'m, 'o> {
    /// The prescribed increment of the next attempt.
    pub(super) fn plan(&self) -> Plan {
        self.plan_for(self.mode, self.sizes.get(self.mode))
    }

    /// The prescribed increment of an attempt under `mode` with step size `size`.
    pub(super) fn plan_for(&self, mode: Mode, mut size: f64) -> Plan {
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
                    .map_or(0.0, |r| r.platen_disp_m * self.load_sign);
                let (d, next) = self.schedule.increment(now, size, self.master_sign);
                schedule_next = next;
                d
            }
            Mode::Indirect => {
                let now = self.records.last().map_or(0.0, |r| r.monitor_m);
                let (d, next) = self.schedule.increment(now, size, self.monitor_sign);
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
        }
    }
}
