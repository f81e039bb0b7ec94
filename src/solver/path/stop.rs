//! Stop rules: a completed run (`[stop]`, targets) and a stalled one.

use super::*;

/// Window of the stall stop rule (`Runner::stalled`).
pub const STALL_STEPS: usize = 50;

impl<'m, 'o> Runner<'m, 'o> {
    /// Why the run is complete after the last step, if it is.
    pub(super) fn stop_reason(&self) -> Option<String> {
        let rec = self.records.last()?;
        if self.schedule.done() {
            return Some("last control target reached".into());
        }
        if self.mode == Mode::Load {
            let t = self
                .target_lambda
                .or(if self.has_cohesive { None } else { Some(1.0) });
            if let Some(t) = t {
                if (self.state.lambda - t).abs() <= 1e-12 * t.abs().max(1.0) {
                    return Some(format!("target load factor {t} reached"));
                }
            }
        }
        if let Some(f) = self.stop.load_fraction {
            if self.peak_step < rec.step && self.peak_load > 0.0 && rec.load_n < f * self.peak_load
            {
                return Some(format!("load fell below {:.0} % of the peak", 100.0 * f));
            }
        }
        if let Some(l) = self.stop.monitor_limit {
            if rec.monitor_m.abs() >= l {
                return Some(format!("monitor reached {l:e} m"));
            }
        }
        if let Some(l) = self.stop.displacement_limit {
            if rec.platen_disp_m.abs() >= l {
                return Some(format!("platen displacement reached {l:e} m"));
            }
        }
        if let (Some(f), Some(axis)) = (self.stop.crack_span, loading_axis(self.model)) {
            let cracked: Vec<bool> = (0..self.committed.len())
                .map(|i| interface_cracked(self.model, i, &self.committed[i]))
                .collect();
            if let Some(c) = main_crack(&self.model.mesh, &cracked, axis) {
                if c.span_fraction() >= f {
                    return Some(format!(
                        "the main crack spans {:.0} % of the specimen along {} (limit {:.0} %)",
                        100.0 * c.span_fraction(),
                        c.axis,
                        100.0 * f
                    ));
                }
            }
        }
        None
    }

    /// The path has stalled when the last [`STALL_STEPS`] steps changed neither the load, nor the platen
    /// displacement, nor the monitor, nor the dissipated energy by more than 1e-9 (relative to the peak load
    /// and the largest magnitudes seen): steps shrinking geometrically without getting anywhere.
    pub(super) fn stalled(&self) -> Option<String> {
        let n = self.records.len();
        if n <= STALL_STEPS {
            return None;
        }
        let window = &self.records[n - STALL_STEPS - 1..];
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
            self.records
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
            let last = &self.records[n - 1];
            Some(format!(
                "stalled: the last {STALL_STEPS} steps changed neither load, displacement, monitor nor \
                 dissipation by 1e-9 (step {}, load {:.6e} N, last increment {:.3e})",
                last.step, last.load_n, last.step_size
            ))
        } else {
            None
        }
    }
}
