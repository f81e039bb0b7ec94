//! A converged attempt: its energy balance, the energy accuracy control's verdict, and the commit with what
//! follows it (the relaxation's progress, the next step size, the stop rules, `auto` switching).

use super::accuracy::{allowed, Accuracy, Verdict};
use super::ledger::stored;
use super::outcome::{Outcome, StopReason};
use super::plan::Plan;
use super::sizes::growth;
use super::step_loop::Flow;
use super::stop::stalled;
use super::{Converged, Mode, PathError, Runner, State, StepControl};
use crate::law::gbk::Regime;

/// A converged attempt and its energy balance (J).
pub(super) struct Attempt {
    plan: Plan,
    start: State,
    trial: State,
    converged: Converged,
    /// Damping force at the converged state (N per equation; empty for an implicit step).
    damping_force: Vec<f64>,
    /// External work, stored and dissipated energy of the step.
    dw: f64,
    dd: f64,
    /// `ΔW − ΔS − ΔD` and what the accuracy control allows of it.
    error: f64,
    allowed: f64,
}

impl Runner<'_, '_> {
    /// The energy balance of a converged attempt.
    pub(super) fn balance(
        &self,
        plan: Plan,
        start: State,
        trial: State,
        converged: Converged,
        damping_force: Vec<f64>,
    ) -> Attempt {
        let dw = self
            .ledger
            .work_increment(&self.system.u_full, &self.system.f_full);
        let ds = stored(&trial) - stored(&self.state);
        let dd = trial.energies.dissipation;
        let allowed = allowed(
            self.ctl.energy_tolerance,
            dd,
            self.ledger.dissipated,
            self.ledger.external_work,
            dw,
        );
        Attempt {
            plan,
            start,
            trial,
            converged,
            damping_force,
            dw,
            dd,
            error: dw - ds - dd,
            allowed,
        }
    }

    /// A converged attempt: judged by the energy accuracy control, then committed or retried.
    pub(super) fn converged(
        &mut self,
        step: usize,
        attempt: Attempt,
        accuracy: &mut Accuracy,
    ) -> Result<Flow, PathError> {
        let (plan, error, allowed) = (attempt.plan, attempt.error, attempt.allowed);
        let relaxing = plan.gamma.is_some();
        let jumps = self.ctl.relaxation && !relaxing;
        // The increment the accuracy control shrinks: a relaxation step's pseudo-time step is 1/γ (its
        // retries raise γ), so that an imbalance that stays while it shrinks fiftyfold is an unresolved
        // jump, as for an ordinary step, and not a reason to stop.
        let increment = plan.gamma.map_or(plan.size, |g| 1.0 / g);
        let verdict = accuracy.judge(plan.mode, increment, error, allowed, jumps);
        match verdict {
            Verdict::Accept => {}
            Verdict::Jump => self.observer.message(&format!(
                "step {step}: {} control, increment {:.3e}: the energy imbalance {error:.3e} J \
                 does not shrink with the increment; the equilibrium jumps at the held control \
                 (a snap), taken as a relaxation step",
                plan.mode.name(),
                plan.size
            )),
            Verdict::Retry { factor } => {
                self.counters.accuracy_rejections += 1;
                if let Some(r) = &mut self.relax.current {
                    // a smaller relaxation step: more damping
                    r.gamma /= factor;
                } else {
                    self.observer.message(&format!(
                        "step {step}: {} control, increment {:.3e} converged but its energy imbalance \
                         {error:.3e} J exceeds {allowed:.3e} J; retrying × {factor:.2}",
                        plan.mode.name(),
                        plan.size
                    ));
                    self.sizes.cut_below(plan.mode, plan.size, factor);
                }
                return Ok(Flow::Retry);
            }
            Verdict::Unresolved { first } => {
                // An imbalance that stayed while the increment shrank fiftyfold is no error of the step
                // size: the equilibrium jumps at the held control. Committed, as the accuracy control
                // cannot remove it, but never silently.
                self.observer.message(&format!(
                    "step {step}: {} control: the energy imbalance {error:.3e} J (allowed {allowed:.3e} J) \
                     did not shrink while the increment fell fiftyfold or more, from {first:.3e} to {:.3e}: an equilibrium \
                     jump at the held control, committed and listed in `accuracy_unresolved_steps`",
                    plan.mode.name(),
                    plan.size
                ));
                self.counters.accuracy_unresolved.push(step);
            }
            Verdict::Reject => {
                // never commit a step the accuracy control rejected
                return Ok(Flow::Done(Outcome::Stopped(StopReason::AccuracyRejected {
                    step,
                    mode: plan.mode,
                    size: plan.size,
                    error,
                    allowed,
                    retries: accuracy.retries,
                    lambda: self.state.lambda,
                    load: self.last_load(),
                })));
            }
        }
        *accuracy = Accuracy::default();
        self.commit_attempt(step, attempt, verdict == Verdict::Jump)
    }

    /// Commits a converged, accepted attempt and decides what comes next: the relaxation's progress, the
    /// next step size, the stop rules and `auto` switching.
    fn commit_attempt(
        &mut self,
        step: usize,
        attempt: Attempt,
        jump: bool,
    ) -> Result<Flow, PathError> {
        let Attempt {
            plan,
            start,
            trial,
            converged,
            damping_force,
            dw,
            dd,
            error,
            allowed,
        } = attempt;
        let relaxing = plan.gamma.is_some();
        let inelastic = dd > 0.0
            || trial
                .points
                .iter()
                .flatten()
                .any(|p| p.response.regime != Regime::Elastic);
        self.schedule.next = plan.schedule_next;
        let damping_work = if relaxing {
            self.damping_work(&damping_force, &start.a, &trial.a)
        } else {
            0.0
        };
        self.commit(trial, &start, dw);
        self.ledger.external_work += damping_work;
        self.ledger.relaxation += damping_work;
        if jump {
            // Both ends are equilibria, so dw estimates the loads' work along the snap; what neither the
            // cracks dissipated nor the structure stored was released by it.
            self.ledger.relaxation += error;
            self.relax.steps.push(step);
        }
        let iterations = converged.iterations;
        let relaxed = relaxing && self.relax_done(damping_force, step, iterations);
        self.counters.count(&converged);
        if !relaxing {
            self.relax.in_a_row = 0;
            self.relax.last = None;
        }
        let mut rec = self.record(step, iterations, plan.size);
        // (`control.relaxed_equilibria`: the end of a relaxation is an equilibrium to the relaxation's
        // tolerance, as a loosely converged step is)
        let equilibrium = !relaxing || (relaxed && self.ctl.relaxed_equilibria);
        if relaxing || jump {
            rec.control_mode = if relaxing && equilibrium {
                StepControl::Relaxed
            } else {
                StepControl::Relaxation
            };
        }
        let is_peak = rec.load_n > self.milestones.peak_load && equilibrium && !jump;
        self.emit(rec, is_peak)?;
        if relaxing && !relaxed {
            return Ok(self
                .relaxation_stuck(step)
                .map_or(Flow::Next, |r| Flow::Done(Outcome::Stopped(r))));
        }
        if !relaxing {
            // the iterations that cost a factorisation: chord corrections are a solve each
            let factorised = iterations - converged.chords;
            let factor = growth(factorised, self.ctl.optimal_iterations, error, allowed);
            if plan.mode == Mode::Load && self.switching.auto && self.lambda_yield.is_finite() {
                // approach the first yield in small load steps
                self.sizes.load = (self.sizes.load * factor).min(0.05 * self.lambda_yield);
            } else {
                self.sizes.scale(plan.mode, factor);
            }
        }
        if let Some(rule) = self.stop_rule() {
            self.observer.message(&rule.to_string());
            return Ok(Flow::Done(Outcome::Completed(rule)));
        }
        if relaxing {
            return Ok(Flow::Next);
        }
        if let Some(reason) = stalled(&self.records) {
            return Ok(Flow::Done(Outcome::Stopped(reason)));
        }
        if self.switching.auto {
            self.switch_after_success(dd, inelastic);
        }
        self.switching.holdoff = self.switching.holdoff.saturating_sub(1);
        Ok(Flow::Next)
    }
}
