//! The step loop: one attempt after another, each planned, iterated by Newton's method and then handed
//! to `converged.rs` (energy accuracy, commit, next size, stop rules, switching) or `failed.rs`
//! (relaxation, switching, cut-back); the policies they consult live in the sibling files.

use super::accuracy::Accuracy;
use super::outcome::{Outcome, StopReason};
use super::{PathError, Runner};

/// What the loop does after an attempt.
pub(super) enum Flow {
    /// The step was committed: on to the next one.
    Next,
    /// The step is attempted again (smaller, under another mode, or relaxed).
    Retry,
    /// The run ends.
    Done(Outcome),
}

/// Attempts and failures at the current step (reset by a committed step).
#[derive(Default)]
pub(super) struct Tally {
    pub(super) attempts: usize,
    /// Failed attempts cut back.
    pub(super) cuts: usize,
    /// Failed attempts under the current mode.
    pub(super) failures_in_mode: usize,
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
                if let Some(end) = self.ctl.relaxation_tolerance {
                    // nor less than the out-of-balance that ends the relaxation
                    settings.tolerance = settings.tolerance.min(end);
                    settings.loose_tolerance = settings.loose_tolerance.min(end);
                }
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
}
