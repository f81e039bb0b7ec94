//! The step loop: one attempt after another, each planned, iterated by Newton's method and then either
//! committed (after the energy accuracy control) or cut back; the policies it consults live in the
//! sibling files.

use super::accuracy::{allowed, Accuracy, Verdict};
use super::ledger::stored;
use super::outcome::{Outcome, StopReason};
use super::plan::Plan;
use super::sizes::growth;
use super::stop::stalled;
use super::{Converged, Mode, NewtonFailure, PathError, Runner, State, StepControl};
use crate::law::gbk::Regime;

/// What the loop does after an attempt.
enum Flow {
    /// The step was committed: on to the next one.
    Next,
    /// The step is attempted again (smaller, under another mode, or relaxed).
    Retry,
    /// The run ends.
    Done(Outcome),
}

/// Attempts and failures at the current step (reset by a committed step).
#[derive(Default)]
struct Tally {
    attempts: usize,
    /// Failed attempts cut back.
    cuts: usize,
    /// Failed attempts under the current mode.
    failures_in_mode: usize,
}

/// A converged attempt and its energy balance (J).
struct Attempt {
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
    /// The main loop; returns how the run ended.
    pub(super) fn run(&mut self) -> Result<Outcome, PathError> {
        let mut tally = Tally::default();
        let mut accuracy = Accuracy::default();
        loop {
            let step = self.records.len();
            tally.attempts += 1;
            if let Some(reason) = self.out_of_attempts(step, tally.attempts) {
                return Ok(Outcome::Stopped(reason));
            }
            let plan = self.plan(step);
            let start = self.state.clone();
            let lu_fallback = self.system.lu.lu_fallback();
            let mut trial = self.predictor(&plan);
            let mut settings = self.newton_settings(plan.mode);
            if plan.gamma.is_some() {
                // a relaxation step is no equilibrium: its damped balance needs no more accuracy than the
                // out-of-balance that ends the relaxation
                settings.tolerance = (self.ctl.tolerance * settings.loose_tolerance).sqrt();
            }
            settings.capture = self.observer.linear_system_step() == Some(step);
            let kind = plan.kind(&start.a);
            let constraint = self.controls.constraint(&plan);
            let result = self.system.iterate(
                &self.committed,
                &start,
                &mut trial,
                &constraint,
                &settings,
                kind,
            );
            let damping_force = self.system.damping_force(kind, &trial.a);
            if let Some(system) = self.system.captured.take() {
                self.observer.linear_system(step, &system)?;
            }
            let flow = match result {
                Ok(converged) => {
                    let attempt = self.balance(plan, start, trial, converged, damping_force);
                    let flow = self.converged(step, attempt, &mut accuracy)?;
                    if matches!(flow, Flow::Retry) && plan.gamma.is_none() {
                        // roll back the solver's history too
                        self.system.lu.set_lu_fallback(lu_fallback);
                    }
                    flow
                }
                Err(failure) => {
                    // roll back the solver's history too
                    self.system.lu.set_lu_fallback(lu_fallback);
                    accuracy.retries = 0;
                    self.failed(step, &plan, &failure, &mut tally)
                }
            };
            match flow {
                Flow::Next => tally = Tally::default(),
                Flow::Retry => {}
                Flow::Done(end) => return Ok(end),
            }
        }
    }

    /// Why the run stops before attempt `attempts` at step `step`, if it does: too many attempts at one
    /// step, or the step limit.
    fn out_of_attempts(&self, step: usize, attempts: usize) -> Option<StopReason> {
        if attempts > 4 * (self.ctl.max_cutbacks + 1) + 12 {
            return Some(StopReason::NoControlMode {
                step,
                attempts: attempts - 1,
                lambda: self.state.lambda,
                load: self.last_load(),
                diagnosis: self.diagnosis.as_ref().map(|d| d.description.clone()),
            });
        }
        (step > self.stop.max_steps).then_some(StopReason::StepLimit(self.stop.max_steps))
    }

    /// The energy balance of a converged attempt.
    fn balance(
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
    fn converged(
        &mut self,
        step: usize,
        attempt: Attempt,
        accuracy: &mut Accuracy,
    ) -> Result<Flow, PathError> {
        let (plan, error, allowed) = (attempt.plan, attempt.error, attempt.allowed);
        let relaxing = plan.gamma.is_some();
        let jumps = self.ctl.relaxation && !relaxing;
        let verdict = accuracy.judge(plan.mode, plan.size, error, allowed, jumps);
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
        }
        let mut rec = self.record(step, iterations, plan.size);
        if relaxing || jump {
            rec.control_mode = StepControl::Relaxation;
        }
        let is_peak = rec.load_n > self.milestones.peak_load && !relaxing && !jump;
        self.emit(rec, is_peak)?;
        if relaxing && !relaxed {
            return Ok(self
                .relaxation_stuck(step)
                .map_or(Flow::Next, |r| Flow::Done(Outcome::Stopped(r))));
        }
        if !relaxing {
            let factor = growth(iterations, self.ctl.optimal_iterations, error, allowed);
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

    /// A failed attempt: more damping for a relaxation step; else relax the structure, switch the mode or
    /// cut the step, or stop after too many cut-backs.
    fn failed(
        &mut self,
        step: usize,
        plan: &Plan,
        failure: &NewtonFailure,
        tally: &mut Tally,
    ) -> Flow {
        self.counters.cutbacks += 1;
        tally.cuts += 1;
        tally.failures_in_mode += 1;
        if self.relax.current.is_some() {
            return self
                .relaxation_failed(step, failure)
                .map_or(Flow::Retry, |r| Flow::Done(Outcome::Stopped(r)));
        }
        self.observer.message(&format!(
            "step {step}: {} control, increment {:.3e} failed ({failure}); cutting",
            plan.mode.name(),
            plan.size
        ));
        match self.start_relaxation(step, tally.attempts, failure) {
            Ok(true) => {
                tally.attempts = 0;
                return Flow::Retry;
            }
            Ok(false) => {}
            Err(reason) => return Flow::Done(Outcome::Stopped(reason)),
        }
        if self.switching.auto {
            let singular = matches!(failure, NewtonFailure::SingularConstraint(_));
            let last_dissipation = self.last_increment.as_ref().map(|l| l.2);
            let next = self.switching.after_failure(
                singular,
                tally.failures_in_mode,
                last_dissipation,
                &mut self.sizes,
            );
            if let Some(next) = next {
                self.switch_to(next, step, "after failures");
                tally.failures_in_mode = 0;
                tally.cuts = tally.cuts.min(self.ctl.max_cutbacks / 2);
                return Flow::Retry;
            }
        }
        if tally.cuts > self.ctl.max_cutbacks {
            return Flow::Done(Outcome::Stopped(self.cut_back_limit(step, plan, failure)));
        }
        self.sizes.cut_below(plan.mode, plan.size, 0.5);
        Flow::Retry
    }

    /// The stop after `control.max_cutbacks` cut-backs, with a hint at the likely cause.
    fn cut_back_limit(&self, step: usize, plan: &Plan, failure: &NewtonFailure) -> StopReason {
        let hint = if let Some(d) = &self.diagnosis {
            format!(
                "; {} (this, not a limit point, is the likely cause)",
                d.description
            )
        } else if plan.mode == Mode::Load {
            "; load control cannot pass a limit point: use mode = \"auto\" or \"indirect\"".into()
        } else if plan.mode == Mode::Displacement {
            "; displacement control cannot pass a snap-back: use mode = \"auto\" or \"indirect\""
                .into()
        } else {
            String::new()
        };
        StopReason::CutBacks {
            step,
            max_cutbacks: self.ctl.max_cutbacks,
            mode: plan.mode,
            lambda: self.state.lambda,
            load: self.last_load(),
            failure: failure.to_string(),
            hint,
        }
    }
}
