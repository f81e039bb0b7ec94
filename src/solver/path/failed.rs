//! A failed attempt: more damping for a relaxation step; else relax the structure, switch the mode, cut
//! the step, or stop after too many cut-backs.

use super::outcome::{Outcome, StopReason};
use super::plan::Plan;
use super::step_loop::{Flow, Tally};
use super::{Mode, NewtonFailure, Runner};

impl Runner<'_, '_> {
    /// A failed attempt: more damping for a relaxation step; else relax the structure, switch the mode or
    /// cut the step, or stop after too many cut-backs.
    pub(super) fn failed(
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
