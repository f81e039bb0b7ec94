//! Stop rules: when a run is complete (`[stop]`, the last control target, the target load factor), and
//! when it has stalled.

use super::outcome::{StopReason, StopRule};
use super::{Mode, Runner, StepRecord};
use crate::cracks::{interface_cracked, loading_axis, main_crack};

/// Window of the stall stop rule ([`stalled`]).
pub const STALL_STEPS: usize = 50;

impl Runner<'_, '_> {
    /// Why the run is complete after the last step, if it is.
    pub(super) fn stop_rule(&self) -> Option<StopRule> {
        let rec = self.records.last()?;
        if self.schedule.done() {
            return Some(StopRule::LastTarget);
        }
        if self.switching.mode == Mode::Load {
            let t = self
                .target_lambda
                .or(if self.has_cohesive { None } else { Some(1.0) });
            if let Some(t) = t {
                if (self.state.lambda - t).abs() <= 1e-12 * t.abs().max(1.0) {
                    return Some(StopRule::TargetLoadFactor(t));
                }
            }
        }
        let m = &self.milestones;
        if let Some(f) = self.stop.load_fraction {
            if m.peak_step < rec.step && m.peak_load > 0.0 && rec.load_n < f * m.peak_load {
                return Some(StopRule::LoadFraction(f));
            }
        }
        if let Some(l) = self.stop.monitor_limit {
            if rec.monitor_m.abs() >= l {
                return Some(StopRule::MonitorLimit(l));
            }
        }
        if let Some(l) = self.stop.displacement_limit {
            if rec.platen_disp_m.abs() >= l {
                return Some(StopRule::DisplacementLimit(l));
            }
        }
        if let (Some(f), Some(axis)) = (self.stop.crack_span, loading_axis(self.model)) {
            let cracked: Vec<bool> = (0..self.committed.len())
                .map(|i| interface_cracked(self.model, i, &self.committed[i]))
                .collect();
            if let Some(c) = main_crack(&self.model.mesh, &cracked, axis) {
                if c.span_fraction() >= f {
                    return Some(StopRule::CrackSpan {
                        span: c.span_fraction(),
                        axis: c.axis,
                        limit: f,
                    });
                }
            }
        }
        None
    }
}

/// The path has stalled when the last [`STALL_STEPS`] steps of `records` changed neither the load, nor the
/// platen displacement, nor the monitor, nor the dissipated energy by more than 1e-9 (relative to the
/// largest magnitudes of the path): steps shrinking geometrically without getting anywhere.
pub(super) fn stalled(records: &[StepRecord]) -> Option<StopReason> {
    let n = records.len();
    if n <= STALL_STEPS {
        return None;
    }
    let window = &records[n - STALL_STEPS - 1..];
    let spread = |f: &dyn Fn(&StepRecord) -> f64| {
        let (lo, hi) = window
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        hi - lo
    };
    let scale = |f: &dyn Fn(&StepRecord) -> f64| {
        records
            .iter()
            .map(|r| f(r).abs())
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE)
    };
    let quiet = |f: &dyn Fn(&StepRecord) -> f64| spread(f) <= 1e-9 * scale(f);
    if quiet(&|r| r.load_n)
        && quiet(&|r| r.platen_disp_m)
        && quiet(&|r| r.monitor_m)
        && quiet(&|r| r.dissipated_j)
    {
        let last = &records[n - 1];
        Some(StopReason::Stalled {
            window: STALL_STEPS,
            step: last.step,
            load: last.load_n,
            increment: last.step_size,
        })
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::path::StepControl;

    fn record(step: usize, load_n: f64, dissipated_j: f64) -> StepRecord {
        StepRecord {
            step,
            lambda: load_n,
            load_n,
            control_mode: StepControl::Mode(Mode::Indirect),
            platen_disp_m: 0.0,
            monitor_m: 1e-6 * step as f64,
            dissipated_j,
            external_work_j: 0.0,
            stored_j: 0.0,
            iterations: 3,
            step_size: 1e-6,
            cracked_interfaces: 0,
            softening_interfaces: 0,
            cracked_tension: 0,
            cracked_shear: 0,
            energy_imbalance_rel: 0.0,
            relaxation_j: 0.0,
        }
    }

    #[test]
    fn a_path_stalls_only_when_a_whole_window_changes_nothing() {
        // a path that moves: never stalled
        let moving: Vec<StepRecord> = (0..200).map(|i| record(i, i as f64, 0.0)).collect();
        assert_eq!(stalled(&moving), None);
        // then 50 steps frozen (changes of 1e-12 of the scale): stalled, at the last step
        let mut frozen = moving.clone();
        for i in 200..250 {
            let mut r = record(i, 199.0 + 1e-10 * (i - 200) as f64, 0.0);
            r.monitor_m = 199e-6;
            frozen.push(r);
        }
        assert_eq!(
            stalled(&frozen),
            Some(StopReason::Stalled {
                window: STALL_STEPS,
                step: 249,
                load: 199.0 + 1e-10 * 49.0,
                increment: 1e-6
            })
        );
        // one quantity still moving (the dissipation) keeps it going
        let mut dissipating = frozen.clone();
        for (k, r) in dissipating[150..].iter_mut().enumerate() {
            r.dissipated_j = 1e-3 * k as f64;
        }
        assert_eq!(stalled(&dissipating), None);
        // a window shorter than STALL_STEPS + 1 records is never judged
        assert_eq!(stalled(&frozen[200..]), None);
    }
}
