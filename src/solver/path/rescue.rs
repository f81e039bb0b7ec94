//! Rescue steps (IMPL-EX, `control.rescue`).

use super::*;

/// With `control.rescue`: failed attempts at one step after which the next attempt is a rescue step, one
/// IMPL-EX step (Oliver, Huespe & Cante 2008) under indirect (else displacement) control with the increment
/// of the last step that made progress, every point carrying that step's inelastic increment again
/// (elastic-rule tangent, so the step is almost a linear solve); the implicit update at the converged jumps
/// then commits the states. It moves the path past a state where Newton's method cannot converge (many
/// points switching between loading and unloading at a bifurcation); the next step is implicit again and
/// restores equilibrium with the implicit tractions. Its first-order error shows in the energy ledger
/// ([`RESCUE_ENERGY_FACTOR`], [`RESCUE_MAX_IMBALANCE`]); the steps are listed in `summary.json`
/// (`rescue_steps`).
pub const RESCUE_AFTER_ATTEMPTS: usize = 8;
/// Converged steps without progress (fallback-mode increment ≤ 1e-9 of its value) after which the next
/// attempt is a rescue step.
pub const RESCUE_AFTER_CREEP: usize = 10;
/// Largest relative energy imbalance `(W − S − D)/max(W, S + D)` a rescue step may leave; beyond it the run
/// stops (the results so far written) rather than go on with an inaccurate path.
pub const RESCUE_MAX_IMBALANCE: f64 = 1e-2;
/// When the implicit attempt right after a rescue step fails too, this many steps are rescue steps without
/// an implicit attempt first (each failed attempt costs up to `max_iterations` factorisations). The streak
/// doubles each time the implicit attempt after it fails again, up to [`RESCUE_STREAK_MAX`], and starts
/// again from this value after a converged implicit step.
pub const RESCUE_STREAK: usize = 5;
/// Longest rescue streak ([`RESCUE_STREAK`]).
pub const RESCUE_STREAK_MAX: usize = 80;
/// A rescue step is retried smaller (its increment and its prescribed point increments scaled alike) when
/// its energy imbalance exceeds this multiple of the accuracy control's allowance.
pub const RESCUE_ENERGY_FACTOR: f64 = 2.5;

impl<'m, 'o> Runner<'m, 'o> {
    /// The plan of a rescue step: indirect control (else displacement control) with the increment of that
    /// quantity of the last step that made progress; its point increments are prescribed (IMPL-EX). `None`
    /// when there is nothing to extrapolate (no inelastic step has made progress yet).
    pub(super) fn rescue_plan(&self) -> Option<Plan> {
        if !self.ctl.rescue || self.ctl.relaxation {
            return None;
        }
        let mode = self.fallback();
        let target = self.rescue_basis.as_ref()?.1 * self.rescue_scale;
        (mode != Mode::Load && target != 0.0).then_some(Plan {
            mode,
            target,
            size: target.abs(),
            schedule_next: self.schedule.next,
        })
    }

    /// After a committed step: whether it made progress along the fallback mode's quantity (a creeping
    /// run takes steps of 1e-40 m), and the basis of the next rescue step — this step's point increments if
    /// it is a rescue step (never a stale basis) or an inelastic step that made progress.
    pub(super) fn track_progress(&mut self, rescue_target: Option<f64>) {
        let mode = self.fallback();
        let increment = self.previous_increment(mode);
        let a = &self.state.a;
        let value = match mode {
            Mode::Indirect => self.monitor_c.as_deref().map_or(0.0, |c| dot(c, a)),
            Mode::Displacement => self.platen_master.map_or(0.0, |m| a[m as usize]),
            _ => 0.0,
        };
        let progressing = increment.abs() > 1e-9 * value.abs();
        let basis_increment = match rescue_target {
            Some(target) => Some(target),
            None if progressing && self.state.energies.dissipation > 0.0 => Some(increment),
            None => None,
        };
        if progressing || rescue_target.is_some() {
            self.steps_without_progress = 0;
        } else {
            self.steps_without_progress += 1;
        }
        if let Some(inc) = basis_increment {
            match &mut self.rescue_basis {
                Some((du, basis)) => {
                    du.copy_from_slice(&self.last_inelastic);
                    *basis = inc;
                }
                None => self.rescue_basis = Some((self.last_inelastic.clone(), inc)),
            }
        }
    }
}
