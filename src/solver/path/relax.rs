//! Relaxation steps (`control.relaxation`): where Newton's method fails at a step, damped steps that
//! hold the control and move the structure to the next equilibrium (`solver::newton::StepKind::Relaxed`).

use super::outcome::StopReason;
use super::plan::Plan;
use super::{norm, Mode, NewtonFailure, Runner};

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

/// With `control.relaxation_kick_growth` > 1: the kick of a relaxation that directly follows another one
/// grows by that factor only while the other's damping work stayed at most this share of the energy its
/// cracks dissipated (else it shrinks by the factor, never below the mode's cut-back size). Past the peak
/// of a block disc the ordinary step after each relaxation can fail however small it is, and the path then
/// advances only by the kicks; a kick held at the cut-back size (4e-7 m of lateral expansion) would take
/// hundreds of such cycles, while a kick that is too large is absorbed by the damping.
pub const RELAX_KICK_DAMPING_SHARE: f64 = 0.1;

/// What a finished relaxation did: its kick (in the held mode's unit), and the damping work and the
/// dissipation (J) from its start to its end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RelaxCycle {
    pub kick: f64,
    pub damping: f64,
    pub dissipated: f64,
}

/// The kick of a relaxation: the mode's cut-back size `base`, or, when it directly follows the relaxation
/// `previous` and `growth` > 1, that one's kick × `growth` if its damping work stayed within
/// [`RELAX_KICK_DAMPING_SHARE`] of its dissipation, else ÷ `growth`; never below `base`.
pub fn relaxation_kick(base: f64, previous: Option<&RelaxCycle>, growth: f64) -> f64 {
    match previous {
        Some(c) if growth > 1.0 => {
            let kick = if c.damping <= RELAX_KICK_DAMPING_SHARE * c.dissipated {
                c.kick * growth
            } else {
                c.kick / growth
            };
            kick.max(base)
        }
        _ => base,
    }
}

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
#[derive(Clone, Debug, PartialEq)]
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
    /// The damping work booked (J) where it started.
    pub(super) origin_damping: f64,
    /// Its kick, set by its first step; whether it directly follows another relaxation.
    pub(super) kick: f64,
    pub(super) follows: bool,
}

/// The relaxations of a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Relaxations {
    /// The relaxation in progress, if the structure is being relaxed.
    pub(super) current: Option<Relaxing>,
    /// Relaxations in a row that ended where they started ([`RELAX_MAX_IN_A_ROW`]).
    pub(super) in_a_row: usize,
    /// Every relaxation step (and jump taken as one), in order.
    pub(super) steps: Vec<usize>,
    /// The last relaxation, while no ordinary step has converged since it ended.
    pub(super) last: Option<RelaxCycle>,
}

/// The control a relaxation holds: the failing mode's quantity when it is a displacement (the platen or
/// the monitor), else the fallback's (dissipation cannot be held, load control would let the structure
/// fail completely).
pub(super) fn relax_mode(mode: Mode, fallback: Mode) -> Mode {
    match mode {
        Mode::Displacement | Mode::Indirect => mode,
        Mode::Load | Mode::Dissipation => fallback,
    }
}

/// Work (J) of the damping force over a relaxation step from unknowns `start` to `end`, by the trapezoid
/// rule between the damping force `previous` left by the previous relaxation step (empty before the
/// first: zero) and `force`, this step's.
pub(super) fn damping_work(previous: &[f64], force: &[f64], start: &[f64], end: &[f64]) -> f64 {
    (0..start.len())
        .map(|e| {
            let before = previous.get(e).copied().unwrap_or(0.0);
            0.5 * (before + force[e]) * (end[e] - start[e])
        })
        .sum()
}

impl Runner<'_, '_> {
    fn relax_mode(&self) -> Mode {
        relax_mode(self.switching.mode, self.controls.fallback())
    }

    /// The plan of the next relaxation step with damping `gamma`. The first step advances the control by
    /// the mode's increment as cut back by the failures (a structure relaxed from an equilibrium stays
    /// there, however unstable; a large advance would be absorbed by the damping), or by a grown kick
    /// ([`relaxation_kick`]); the next ones hold it.
    /// The reported step size is the damping γ.
    pub(super) fn relaxation_plan(&mut self, step: usize, gamma: f64) -> Plan {
        let mode = self.relax_mode();
        if mode != self.switching.mode {
            self.switch_to(mode, step, "to relax the structure");
        }
        let plan = if let Some(relax) = self.relax.current.as_mut().filter(|r| r.steps == 0) {
            let previous = self.relax.last.as_ref().filter(|_| relax.follows);
            relax.kick = relaxation_kick(
                self.sizes.get(mode),
                previous,
                self.ctl.relaxation_kick_growth,
            );
            let kick = relax.kick;
            self.plan_for(mode, kick)
        } else {
            Plan {
                mode,
                target: 0.0,
                size: 0.0,
                schedule_next: self.schedule.next,
                gamma: None,
            }
        };
        Plan {
            size: gamma,
            gamma: Some(gamma),
            ..plan
        }
    }

    /// Work (J) of the damping force `force` over the relaxation step from `start` to `end`.
    pub(super) fn damping_work(&self, force: &[f64], start: &[f64], end: &[f64]) -> f64 {
        let previous = self
            .relax
            .current
            .as_ref()
            .map_or(&[][..], |r| &r.force[..]);
        damping_work(previous, force, start, end)
    }

    /// After a committed relaxation step with damping force `force`: whether the structure is in
    /// equilibrium again (the out-of-balance force below the loose tolerance), which ends the relaxation;
    /// else the damping is eased ([`RELAX_GAMMA_EASE`]) for the next step if this one took at most
    /// `optimal_iterations`.
    pub(super) fn relax_done(&mut self, force: Vec<f64>, step: usize, iterations: usize) -> bool {
        self.relax.steps.push(step);
        let Some(relax) = &mut self.relax.current else {
            return false;
        };
        relax.steps += 1;
        let (steps, (lambda, dissipated)) = (relax.steps, relax.origin);

        let settings = self.newton_settings(self.switching.mode);
        let scale = (self.state.lambda.abs() * self.controls.f_ref_norm).max(settings.force_floor);
        let out = norm(&force) / scale.max(f64::MIN_POSITIVE);
        if out <= self.ctl.relaxation_end() {
            let moved = (self.state.lambda - lambda).abs() > 1e-9 * lambda.abs()
                || self.ledger.dissipated - dissipated > 1e-9 * dissipated.abs();
            self.relax.in_a_row = if moved { 0 } else { self.relax.in_a_row + 1 };
            self.observer.message(&format!(
                "step {step}: relaxed to equilibrium after {steps} relaxation steps (out-of-balance {out:.2e})"
            ));
            self.relax.last = self.relax.current.take().map(|r| RelaxCycle {
                kick: r.kick,
                damping: self.ledger.relaxation - r.origin_damping,
                dissipated: self.ledger.dissipated - r.origin.1,
            });
            // the relaxation's increment is no predictor for the next step
            self.last_increment = None;
            true
        } else {
            let eased = iterations <= self.ctl.optimal_iterations;
            if let Some(relax) = &mut self.relax.current {
                relax.progress.observe(out);
                if eased {
                    relax.gamma *= RELAX_GAMMA_EASE;
                }
                relax.force = force;
            }
            false
        }
    }

    /// After a committed relaxation step that did not end the relaxation at step `step`: why the run
    /// stops, if the relaxation stalled ([`RELAX_STALL_STEPS`]) or ran too long ([`RELAX_MAX_STEPS`]).
    pub(super) fn relaxation_stuck(&self, step: usize) -> Option<StopReason> {
        let relax = self.relax.current.as_ref()?;
        let p = relax.progress;
        if p.steps - p.best_step >= RELAX_STALL_STEPS {
            return Some(StopReason::RelaxationStalled {
                window: RELAX_STALL_STEPS,
                from: step + 1 - p.steps,
                best: p.best,
                best_step: p.best_step,
                load: self.last_load(),
                relaxation_end: self.ctl.relaxation_end(),
            });
        }
        (relax.steps >= RELAX_MAX_STEPS).then(|| StopReason::RelaxationTooLong {
            steps: RELAX_MAX_STEPS,
            from: step + 1 - RELAX_MAX_STEPS,
            load: self.last_load(),
        })
    }

    /// After a failed relaxation step: more damping ([`RELAX_GAMMA_STIFFEN`]), or the run stops beyond
    /// [`RELAX_GAMMA_MAX`].
    pub(super) fn relaxation_failed(
        &mut self,
        step: usize,
        failure: &NewtonFailure,
    ) -> Option<StopReason> {
        let relax = self.relax.current.as_mut()?;
        relax.gamma *= RELAX_GAMMA_STIFFEN;
        let gamma = relax.gamma;
        self.observer.message(&format!(
            "step {step}: relaxation step failed ({failure}); damping raised to {gamma:.3e}"
        ));
        (gamma > RELAX_GAMMA_MAX).then(|| StopReason::RelaxationFailed {
            max_gamma: RELAX_GAMMA_MAX,
            step,
            lambda: self.state.lambda,
            load: self.last_load(),
            failure: failure.to_string(),
        })
    }

    /// After `attempts` failed attempts at step `step`: whether to relax the structure now
    /// ([`RELAX_AFTER_ATTEMPTS`], once right after a relaxation), `Ok(true)` if a relaxation starts, or
    /// why the run stops ([`RELAX_MAX_IN_A_ROW`]).
    pub(super) fn start_relaxation(
        &mut self,
        step: usize,
        attempts: usize,
        failure: &NewtonFailure,
    ) -> Result<bool, StopReason> {
        let after_relaxation = self.relax.steps.last() == Some(&(step - 1));
        let relax_after = if after_relaxation {
            1
        } else {
            RELAX_AFTER_ATTEMPTS
        };
        if !self.ctl.relaxation || attempts < relax_after || self.relax_mode() == Mode::Load {
            return Ok(false);
        }
        if self.relax.in_a_row >= RELAX_MAX_IN_A_ROW {
            return Err(StopReason::RelaxationsInARow {
                count: RELAX_MAX_IN_A_ROW,
                step,
                lambda: self.state.lambda,
                load: self.last_load(),
                failure: failure.to_string(),
            });
        }
        self.observer.message(&format!(
            "step {step}: relaxing the structure at the held {} value",
            self.relax_mode().name()
        ));
        self.relax.current = Some(Relaxing {
            gamma: RELAX_GAMMA_START,
            force: Vec::new(),
            steps: 0,
            origin: (self.state.lambda, self.ledger.dissipated),
            progress: RelaxProgress::default(),
            origin_damping: self.ledger.relaxation,
            kick: 0.0,
            follows: after_relaxation,
        });
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_relaxation_holds_a_displacement_and_never_the_load_or_the_dissipation() {
        assert_eq!(relax_mode(Mode::Indirect, Mode::Indirect), Mode::Indirect);
        assert_eq!(
            relax_mode(Mode::Displacement, Mode::Indirect),
            Mode::Displacement
        );
        assert_eq!(
            relax_mode(Mode::Dissipation, Mode::Indirect),
            Mode::Indirect
        );
        assert_eq!(
            relax_mode(Mode::Load, Mode::Displacement),
            Mode::Displacement
        );
        assert_eq!(relax_mode(Mode::Load, Mode::Load), Mode::Load);
    }

    #[test]
    fn a_kick_grows_through_cheap_cycles_and_shrinks_after_a_costly_one() {
        let cycle = |kick, damping| RelaxCycle {
            kick,
            damping,
            dissipated: 1.0,
        };
        // off, or no relaxation before: the cut-back size
        assert_eq!(relaxation_kick(4e-7, Some(&cycle(1e-6, 0.0)), 1.0), 4e-7);
        assert_eq!(relaxation_kick(4e-7, None, 2.0), 4e-7);
        // damping within the share of the dissipation: twice the last kick
        let k = relaxation_kick(4e-7, Some(&cycle(1e-6, RELAX_KICK_DAMPING_SHARE)), 2.0);
        assert!((k - 2e-6).abs() < 1e-21, "{k}");
        // beyond it: halved, never below the cut-back size
        let k = relaxation_kick(4e-7, Some(&cycle(1e-6, 0.11)), 2.0);
        assert!((k - 5e-7).abs() < 1e-21, "{k}");
        assert_eq!(relaxation_kick(4e-7, Some(&cycle(6e-7, 0.5)), 2.0), 4e-7);
    }

    #[test]
    fn the_damping_work_is_the_trapezoid_rule_between_the_two_forces() {
        // first step: from zero force to 2 N over 0.5 m, and -1 N over -1 m
        let w = damping_work(&[], &[2.0, -1.0], &[0.0, 1.0], &[0.5, 0.0]);
        assert!((w - 1.0).abs() < 1e-15, "{w}");
        // next step: the previous force enters
        let w = damping_work(&[2.0], &[4.0], &[0.5], &[1.0]);
        assert!((w - 1.5).abs() < 1e-15, "{w}");
    }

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
