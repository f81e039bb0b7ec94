//! Relaxation steps (`control.relaxation`): damped steps to the next equilibrium where Newton fails.

use super::*;

/// With `control.relaxation`: failed attempts at one step after which the structure is relaxed instead.
/// Where Newton's method cannot converge under any control mode however small the increment — a
/// bifurcation of the process zone, dozens of points switching between loading and unloading — there is
/// no equilibrium near the committed one that the iteration can find: the structure snaps. A relaxation
/// holds the control quantity (the failing mode's platen or monitor displacement, else the fallback's),
/// advanced once by that mode's increment as cut back by the failures, and takes backward-Euler steps of
/// the damped equilibrium `f_ext − f_int(a) = γ C (a − a_n)` (`newton::Relaxation`; `C` the elastic tangent, stiffness-proportional
/// damping): the damping makes the iteration matrix `K_T + γ C` positive definite, so each step converges,
/// and the structure moves to the next equilibrium at the held control value, as a closed-loop test snaps
/// through. `γ` starts at [`RELAX_GAMMA_START`] and is multiplied by [`RELAX_GAMMA_EASE`] after a converged
/// step and by [`RELAX_GAMMA_STIFFEN`] after a failed one. The relaxation ends when the damping force
/// `γ C (a − a_n)` — the out-of-balance force of the state — falls below the loose tolerance: an
/// equilibrium again. The work of the damping force is energy the snap releases beyond what the cracks
/// dissipate, booked in the ledger (`relaxation_J` in path.csv, `relaxation_dissipated_J` in summary.json);
/// the relaxation steps are `control_mode = relaxation` in path.csv and listed in summary.json
/// (`relaxation_steps`).
pub const RELAX_AFTER_ATTEMPTS: usize = 6;
/// The damping `γ` of the first relaxation step.
pub const RELAX_GAMMA_START: f64 = 1e-2;
/// Factor on `γ` after a relaxation step that converged within `control.optimal_iterations` (less damping:
/// longer pseudo-time steps; a slower one keeps `γ`), and after a failed one.
pub const RELAX_GAMMA_EASE: f64 = 0.5;
pub const RELAX_GAMMA_STIFFEN: f64 = 4.0;
/// Largest damping: a relaxation step that fails at it stops the run.
pub const RELAX_GAMMA_MAX: f64 = 1e6;
/// Relaxations in a row that end where they started (load factor and dissipation unchanged to 1e-9) after
/// which the run stops: the committed state is an equilibrium from which no step converges.
pub const RELAX_MAX_IN_A_ROW: usize = 3;

/// Most relaxation steps of one relaxation; beyond, the run stops (no equilibrium found at that control).
pub const RELAX_MAX_STEPS: usize = 2000;
/// The progress rule of a relaxation: it stops the run when this many relaxation steps in a row have not
/// brought the out-of-balance force (the damping force `γ C (a − a_n)` relative to the load, the measure
/// that ends the relaxation at the loose tolerance) below the smallest value it had reached before. A
/// relaxation on its way to an equilibrium keeps lowering it; one wandering between damped states does not.
pub const RELAX_STALL_STEPS: usize = 200;

/// The out-of-balance record of one relaxation ([`RELAX_STALL_STEPS`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RelaxProgress {
    /// Smallest relative out-of-balance force so far, and the relaxation step that reached it.
    pub best: f64,
    pub best_step: usize,
    /// Relaxation steps observed.
    pub steps: usize,
}

impl Default for RelaxProgress {
    fn default() -> Self {
        RelaxProgress {
            best: f64::INFINITY,
            best_step: 0,
            steps: 0,
        }
    }
}

impl RelaxProgress {
    /// Records the out-of-balance `out` of the next relaxation step; returns whether the relaxation has
    /// stalled ([`RELAX_STALL_STEPS`] steps without a new smallest value).
    pub fn observe(&mut self, out: f64) -> bool {
        self.steps += 1;
        if out < self.best {
            self.best = out;
            self.best_step = self.steps;
        }
        self.steps - self.best_step >= RELAX_STALL_STEPS
    }
}

/// A relaxation in progress ([`RELAX_AFTER_ATTEMPTS`]).
pub(super) struct Relaxing {
    /// The damping `γ` of the next relaxation step.
    pub(super) gamma: f64,
    /// Damping force (N per equation) at the committed state: the out-of-balance the last relaxation
    /// step left; empty before the first.
    pub(super) force: Vec<f64>,
    /// Relaxation steps committed so far.
    pub(super) steps: usize,
    /// Load factor and dissipated energy (J) where the relaxation started.
    pub(super) origin: (f64, f64),
    /// Its out-of-balance record ([`RELAX_STALL_STEPS`]).
    pub(super) progress: RelaxProgress,
}

impl<'m, 'o> Runner<'m, 'o> {
    /// Work (J) of the damping force over the relaxation step from unknowns `start` to `end`,
    /// by the trapezoid rule between the damping force left by the previous relaxation step and
    /// `force`, this step's.
    pub(super) fn damping_work(&self, force: &[f64], start: &[f64], end: &[f64]) -> f64 {
        let previous = self.relax.as_ref().map_or(&[][..], |r| &r.force[..]);
        (0..start.len())
            .map(|e| {
                let before = previous.get(e).copied().unwrap_or(0.0);
                0.5 * (before + force[e]) * (end[e] - start[e])
            })
            .sum()
    }

    /// After a committed relaxation step with damping force `force`: whether the structure is in
    /// equilibrium again (the out-of-balance force below the loose tolerance), which ends the relaxation;
    /// else the damping is eased ([`RELAX_GAMMA_EASE`]) for the next step if this one took at most
    /// `optimal_iterations`.
    pub(super) fn relax_done(&mut self, force: Vec<f64>, step: usize, iterations: usize) -> bool {
        self.relaxation_steps.push(step);
        let Some(relax) = &mut self.relax else {
            return false;
        };
        relax.steps += 1;
        let (steps, (lambda, dissipated)) = (relax.steps, relax.origin);

        let settings = self.newton_settings(self.mode);
        let scale = (self.state.lambda.abs() * self.f_ref_norm).max(settings.force_floor);
        let out = norm(&force) / scale.max(f64::MIN_POSITIVE);
        if out <= self.ctl.loose_tolerance {
            let moved = (self.state.lambda - lambda).abs() > 1e-9 * lambda.abs()
                || self.ledger.dissipated - dissipated > 1e-9 * dissipated.abs();
            self.relaxations_in_a_row = if moved {
                0
            } else {
                self.relaxations_in_a_row + 1
            };
            self.observer.message(&format!(
                "step {step}: relaxed to equilibrium after {steps} relaxation steps (out-of-balance {out:.2e})"
            ));
            self.relax = None;
            // the relaxation's increment is no predictor for the next step
            self.last_increment = None;
            true
        } else {
            let eased = iterations <= self.ctl.optimal_iterations;
            if let Some(relax) = &mut self.relax {
                relax.progress.observe(out);
                if eased {
                    relax.gamma *= RELAX_GAMMA_EASE;
                }
                relax.force = force;
            }
            false
        }
    }

    /// The control a relaxation holds: the failing mode's quantity when it is a displacement (the platen or
    /// the monitor), else the fallback's (dissipation cannot be held, load control would let the structure
    /// fail completely).
    pub(super) fn relax_mode(&self) -> Mode {
        match self.mode {
            Mode::Displacement | Mode::Indirect => self.mode,
            Mode::Load | Mode::Dissipation => self.fallback(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_relaxation_that_keeps_lowering_its_out_of_balance_never_stalls() {
        let mut p = RelaxProgress::default();
        // slowly, with setbacks: a new smallest value every 150 steps
        for i in 0..3000 {
            let out = 1.0 / (1 + i / 150) as f64 + if i % 2 == 0 { 0.0 } else { 0.5 };
            assert!(!p.observe(out), "stalled at relaxation step {}", p.steps);
        }
    }

    #[test]
    fn a_relaxation_wandering_above_its_best_stalls_after_the_window() {
        let mut p = RelaxProgress::default();
        let sequence = (0..10).map(|i| 1.0 - 0.05 * i as f64); // best 0.55 at step 10
        for out in sequence {
            assert!(!p.observe(out));
        }
        let mut stalled_at = None;
        for i in 0..1000 {
            let out = 0.6 + 0.3 * ((i as f64) * 0.37).sin().abs(); // never below 0.55
            if p.observe(out) {
                stalled_at = Some(p.steps);
                break;
            }
        }
        assert_eq!(stalled_at, Some(10 + RELAX_STALL_STEPS));
        assert_eq!((p.best, p.best_step), (1.0 - 0.05 * 9.0, 10));
    }
}
