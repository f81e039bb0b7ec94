//! The step loop.

use super::*;

impl<'m, 'o> Runner<'m, 'o> {
    /// The main loop; returns the status line and whether the run completed.
    // The one exception to the 150-line rule: its policies (step size, energy accuracy, switching,
    // relaxation, stop rules) are still braided through this loop and are to be split into small policy
    // types of their own.
    #[allow(clippy::too_many_lines)]
    pub(super) fn run(&mut self) -> Result<(String, bool), PathError> {
        let mut step_cuts = 0;
        let mut failures_in_mode = 0;
        let mut accuracy_retries = 0;
        // (mode, increment, |imbalance| in J) of the step's last rejection by the energy accuracy
        let mut last_rejection: Option<(Mode, f64, f64)> = None;
        // (increment, |imbalance| in J) of the step's first rejection by the energy accuracy
        let mut first_rejection: Option<(f64, f64)> = None;
        let mut attempts = 0;
        loop {
            let step = self.records.len();
            attempts += 1;
            if attempts > 4 * (self.ctl.max_cutbacks + 1) + 12 {
                let last_load = self.last_load();
                let why = self
                    .diagnosis
                    .as_ref()
                    .map_or(String::new(), |d| format!("; {}", d.description));
                return Ok((
                    format!(
                        "stopped: step {step} could not be completed by any control mode after {} attempts \
                         (λ = {:.6e}, load {:.6e} N){why}",
                        attempts - 1,
                        self.state.lambda,
                        last_load
                    ),
                    false,
                ));
            }
            if step > self.stop.max_steps {
                return Ok((
                    format!("stopped: step limit of {} reached", self.stop.max_steps),
                    false,
                ));
            }
            let relaxing = self.relax.as_ref().map(|r| r.gamma);
            let rescue = relaxing.is_none()
                && (std::mem::take(&mut self.rescue_next) || self.rescue_holdoff > 0);
            let rescue_plan = rescue.then(|| self.rescue_plan()).flatten();
            let plan = match (relaxing, rescue_plan) {
                (Some(gamma), _) => {
                    let mode = self.relax_mode();
                    if mode != self.mode {
                        self.switch_to(mode, step, "to relax the structure");
                    }
                    // The first step advances the control by the mode's increment as cut back by the
                    // failures (a structure relaxed from an equilibrium stays there, however unstable;
                    // a large advance would be absorbed by the damping); the next ones hold it. The
                    // reported step size is the damping γ.
                    let plan = if self.relax.as_ref().is_some_and(|r| r.steps == 0) {
                        self.plan_for(mode, self.sizes.get(mode))
                    } else {
                        Plan {
                            mode,
                            target: 0.0,
                            size: 0.0,
                            schedule_next: self.schedule.next,
                        }
                    };
                    Plan {
                        size: gamma,
                        ..plan
                    }
                }
                (None, Some(plan)) => {
                    if plan.mode != self.mode {
                        self.switch_to(plan.mode, step, "for a rescue step");
                    }
                    self.observer.message(&format!(
                        "step {step}: rescue step (IMPL-EX) under {} control, increment {:.3e}",
                        plan.mode.name(),
                        plan.size
                    ));
                    plan
                }
                (None, None) => self.plan(),
            };
            let start = self.state.clone();
            let lu_fallback = self.system.lu.lu_fallback();
            let mut trial = match relaxing {
                Some(_) => self.state.clone(),
                None => self.predictor(&plan),
            };
            let constraint = match plan.mode {
                Mode::Load => Constraint::Load {
                    target: plan.target,
                },
                Mode::Displacement => Constraint::Linear {
                    c: self.master_c.as_deref().unwrap_or(&[]),
                    target: plan.target,
                },
                Mode::Indirect => Constraint::Linear {
                    c: self.monitor_c.as_deref().unwrap_or(&[]),
                    target: plan.target,
                },
                Mode::Dissipation => Constraint::Dissipation {
                    target: plan.target,
                },
            };
            let mut settings = self.newton_settings(plan.mode);
            if relaxing.is_some() {
                // a relaxation step is no equilibrium: its damped balance needs no more accuracy than the
                // out-of-balance that ends the relaxation
                settings.tolerance = (self.ctl.tolerance * settings.loose_tolerance).sqrt();
            }
            self.system.extrapolation = match &self.rescue_basis {
                Some((du, _)) if rescue => {
                    let r = self.rescue_scale;
                    Some(du.iter().map(|p| [p[0] * r, p[1] * r]).collect())
                }
                _ => None,
            };
            if rescue {
                // the elastic-rule tangent is symmetric positive definite: Cholesky, even after LU took over
                self.system.lu.set_lu_fallback(false);
            }
            self.system.relaxation = relaxing.map(|gamma| Relaxation {
                gamma,
                origin: start.a.clone(),
            });
            let mut result =
                self.system
                    .iterate(&self.committed, &start, &mut trial, &constraint, &settings);
            let damping_force = self.system.damping_force(&trial.a);
            self.system.relaxation = None;
            if rescue {
                self.system.lu.set_lu_fallback(lu_fallback);
            }
            if self.system.extrapolation.take().is_some() && result.is_ok() {
                // the states to commit: the implicit update at the converged jumps
                if let Err(e) = self.system.implicit_update(&self.committed, &mut trial) {
                    result = Err(e);
                }
            }
            match result {
                Ok(Converged {
                    iterations,
                    loose,
                    held,
                }) => {
                    // Energy accuracy of the step.
                    let dw = self.ledger.work_increment(&self.system);
                    let ds = stored(&trial) - stored(&self.state);
                    let dd = trial.energies.dissipation;
                    let error = dw - ds - dd;
                    let allowed = self.ctl.energy_tolerance * dd.max(self.ledger.dissipated / 50.0)
                        + 1e-7 * (self.ledger.external_work.abs() + dw.abs());
                    let inelastic = dd > 0.0
                        || trial
                            .points
                            .iter()
                            .flatten()
                            .any(|p| p.response.regime != Regime::Elastic);
                    // (elastic steps too: the trapezoid rule is inexact across a contact kink)
                    // (a rescue step is first-order by construction: RESCUE_ENERGY_FACTOR × the tolerance)
                    let allowed = if rescue {
                        RESCUE_ENERGY_FACTOR * allowed
                    } else {
                        allowed
                    };
                    let jump = error > allowed
                        && self.ctl.relaxation
                        && relaxing.is_none()
                        && !rescue
                        && last_rejection.is_some_and(|(mode, size, e)| {
                            mode == plan.mode
                                && plan.size <= JUMP_INCREMENT_RATIO * size
                                && error.abs() >= 0.5 * e
                        });
                    if jump {
                        self.observer.message(&format!(
                            "step {step}: {} control, increment {:.3e}: the energy imbalance {error:.3e} J \
                             does not shrink with the increment; the equilibrium jumps at the held control \
                             (a snap), taken as a relaxation step",
                            plan.mode.name(),
                            plan.size
                        ));
                    } else if error.abs() > allowed {
                        last_rejection = Some((plan.mode, plan.size, error.abs()));
                        first_rejection.get_or_insert((plan.size, error.abs()));
                    }
                    if error.abs() > allowed && accuracy_retries < 12 && !jump {
                        accuracy_retries += 1;
                        self.accuracy_rejections += 1;
                        let factor = (0.9 * (allowed / error.abs()).sqrt()).clamp(0.1, 0.7);
                        if let Some(r) = &mut self.relax {
                            // a smaller relaxation step: more damping
                            r.gamma /= factor;
                            continue;
                        }
                        if rescue {
                            self.observer.message(&format!(
                                "step {step}: rescue step's energy imbalance {error:.3e} J exceeds \
                                 {allowed:.3e} J; retrying × {factor:.2}"
                            ));
                            self.rescue_scale *= factor;
                            self.rescue_next = true;
                            continue;
                        }
                        self.observer.message(&format!(
                            "step {step}: {} control, increment {:.3e} converged but its energy imbalance \
                             {error:.3e} J exceeds {allowed:.3e} J; retrying × {factor:.2}",
                            plan.mode.name(),
                            plan.size
                        ));
                        self.sizes.cut_below(plan.mode, plan.size, factor);
                        self.system.lu.set_lu_fallback(lu_fallback);
                        continue;
                    }
                    let unresolved = first_rejection.is_some_and(|(size, e)| {
                        plan.size <= JUMP_UNRESOLVED_RATIO * size && error.abs() >= 0.5 * e
                    });
                    if error.abs() > allowed && !jump && unresolved {
                        // An imbalance that stayed while the increment shrank fiftyfold is no error
                        // of the step size: the equilibrium jumps at the held control. Committed, as the
                        // accuracy control cannot remove it, but never silently.
                        self.observer.message(&format!(
                            "step {step}: {} control: the energy imbalance {error:.3e} J (allowed {allowed:.3e} J) \
                             did not shrink while the increment fell fiftyfold or more, from {:.3e} to {:.3e}: an equilibrium \
                             jump at the held control, committed and listed in `accuracy_unresolved_steps`",
                            plan.mode.name(),
                            first_rejection.map_or(0.0, |f| f.0),
                            plan.size
                        ));
                        self.accuracy_unresolved.push(step);
                    } else if error.abs() > allowed && !jump {
                        // never commit a step the accuracy control rejected
                        return Ok((
                            format!(
                                "stopped: step {step}: the energy accuracy control rejected every attempt: \
                                 the last one ({} control, increment {:.3e}) converged with an energy \
                                 imbalance of {error:.3e} J against the {allowed:.3e} J allowed, after \
                                 {accuracy_retries} smaller retries (λ = {:.6e}, load {:.6e} N)",
                                plan.mode.name(),
                                plan.size,
                                self.state.lambda,
                                self.last_load()
                            ),
                            false,
                        ));
                    }
                    if rescue {
                        let w = self.ledger.external_work + dw;
                        let d = self.ledger.dissipated + dd;
                        let st = stored(&trial);
                        let imbalance = relative_imbalance(w, st, d, self.ledger.largest_energy);
                        if imbalance.abs() > RESCUE_MAX_IMBALANCE {
                            let last_load = self.last_load();
                            return Ok((
                                format!(
                                    "stopped: step {step} did not converge, and its rescue step (IMPL-EX) would \
                                     bring the energy imbalance to {imbalance:.3e} (limit {RESCUE_MAX_IMBALANCE:.0e}) \
                                     at λ = {:.6e} (load {last_load:.6e} N)",
                                    self.state.lambda
                                ),
                                false,
                            ));
                        }
                    }
                    accuracy_retries = 0;
                    attempts = 0;
                    step_cuts = 0;
                    failures_in_mode = 0;
                    self.schedule.next = plan.schedule_next;
                    last_rejection = None;
                    first_rejection = None;
                    let damping_work = match relaxing {
                        Some(_) => self.damping_work(&damping_force, &start.a, &trial.a),
                        None => 0.0,
                    };
                    self.commit(trial, &start, dw, rescue.then_some(plan.target));
                    self.ledger.external_work += damping_work;
                    self.ledger.relaxation += damping_work;
                    if jump {
                        // Both ends are equilibria, so dw estimates the loads' work along the snap; what
                        // neither the cracks dissipated nor the structure stored was released by it.
                        self.ledger.relaxation += error;
                        self.relaxation_steps.push(step);
                    }
                    let relaxed =
                        relaxing.is_some() && self.relax_done(damping_force, step, iterations);
                    self.newton_iterations += iterations;
                    if loose {
                        self.loose_steps += 1;
                    }
                    if held > 0 {
                        self.held_points += held;
                        self.held_steps += 1;
                    }
                    if rescue {
                        self.rescue_holdoff = self.rescue_holdoff.saturating_sub(1);
                        self.rescue_steps.push(step);
                        self.rescue_scale = 1.0;
                        self.sizes
                            .scale(plan.mode, plan.size / self.sizes.get(plan.mode));
                    } else if relaxing.is_none() {
                        self.relaxations_in_a_row = 0;
                        self.rescue_streak = RESCUE_STREAK;
                        if self.steps_without_progress >= RESCUE_AFTER_CREEP
                            && self.rescue_plan().is_some()
                        {
                            self.observer.message(&format!(
                                "step {step}: the last {RESCUE_AFTER_CREEP} steps made no progress"
                            ));
                            self.rescue_next = true;
                        }
                    }
                    let mut rec = self.record(step, iterations, plan.size);
                    if relaxing.is_some() || jump {
                        rec.control_mode = "relaxation";
                    }
                    let is_peak = rec.load_n > self.peak_load && relaxing.is_none() && !jump;
                    let step_dissipation = dd;
                    self.emit(rec, is_peak)?;
                    if relaxing.is_some() {
                        if !relaxed {
                            if let Some(p) = self.relax.as_ref().map(|r| r.progress) {
                                if p.steps - p.best_step >= RELAX_STALL_STEPS {
                                    return Ok((
                                        format!(
                                            "stopped: the relaxation from step {} found no equilibrium: its \
                                             out-of-balance force has not fallen below its smallest value \
                                             ({:.3e} of the load, relaxation step {}) in the last \
                                             {RELAX_STALL_STEPS} relaxation steps (load {:.6e} N; an \
                                             equilibrium ends a relaxation at {:.0e})",
                                            step + 1 - p.steps,
                                            p.best,
                                            p.best_step,
                                            self.last_load(),
                                            self.ctl.loose_tolerance
                                        ),
                                        false,
                                    ));
                                }
                            }
                            if self
                                .relax
                                .as_ref()
                                .is_some_and(|r| r.steps >= RELAX_MAX_STEPS)
                            {
                                return Ok((
                                    format!(
                                        "stopped: {RELAX_MAX_STEPS} relaxation steps from step {} found no \
                                         equilibrium at the held control value (load {:.6e} N)",
                                        step + 1 - RELAX_MAX_STEPS,
                                        self.last_load()
                                    ),
                                    false,
                                ));
                            }
                            continue;
                        }
                        if let Some(reason) = self.stop_reason() {
                            self.observer.message(&reason);
                            return Ok(("completed".into(), true));
                        }
                        continue;
                    }
                    // Next size: iteration rule, and no faster growth than the accuracy allows.
                    let mut factor = 0.5f64
                        .powf((iterations as f64 - self.ctl.optimal_iterations as f64) / 4.0)
                        .clamp(0.25, 2.0);
                    if error.abs() > 0.0 && allowed > 0.0 {
                        factor = factor.min((0.8 * (allowed / error.abs()).sqrt()).max(0.5));
                    }
                    if plan.mode == Mode::Load && self.auto && self.lambda_yield.is_finite() {
                        // approach the first yield in small load steps
                        self.sizes.load = (self.sizes.load * factor).min(0.05 * self.lambda_yield);
                    } else {
                        self.sizes.scale(plan.mode, factor);
                    }
                    if let Some(reason) = self.stop_reason() {
                        self.observer.message(&reason);
                        return Ok(("completed".into(), true));
                    }
                    if let Some(reason) = self.stalled() {
                        return Ok((format!("stopped: {reason}"), false));
                    }
                    // (not after a rescue step: it would leave indirect control for the next rescue)
                    if self.auto && !rescue {
                        self.switch_after_success(step_dissipation, inelastic);
                    }
                    self.dissipation_holdoff = self.dissipation_holdoff.saturating_sub(1);
                }
                Err(failure) => {
                    // roll back the solver's history too
                    self.system.lu.set_lu_fallback(lu_fallback);
                    self.cutbacks += 1;
                    step_cuts += 1;
                    failures_in_mode += 1;
                    accuracy_retries = 0;
                    if let Some(r) = &mut self.relax {
                        r.gamma *= RELAX_GAMMA_STIFFEN;
                        let gamma = r.gamma;
                        self.observer.message(&format!(
                            "step {step}: relaxation step failed ({failure}); damping raised to {gamma:.3e}"
                        ));
                        if gamma > RELAX_GAMMA_MAX {
                            return Ok((
                                format!(
                                    "stopped: step {step}: a relaxation step failed with the largest damping \
                                     ({RELAX_GAMMA_MAX:.0e}) at λ = {:.6e} (load {:.6e} N): {failure}",
                                    self.state.lambda,
                                    self.last_load()
                                ),
                                false,
                            ));
                        }
                        continue;
                    }
                    self.observer.message(&format!(
                        "step {step}: {} control, increment {:.3e} failed ({failure}); cutting",
                        plan.mode.name(),
                        plan.size
                    ));
                    let after_relaxation = self.relaxation_steps.last() == Some(&(step - 1));
                    let relax_after = if after_relaxation {
                        1
                    } else {
                        RELAX_AFTER_ATTEMPTS
                    };
                    if self.ctl.relaxation
                        && attempts >= relax_after
                        && self.relax_mode() != Mode::Load
                    {
                        if self.relaxations_in_a_row >= RELAX_MAX_IN_A_ROW {
                            return Ok((
                                format!(
                                    "stopped: step {step}: {RELAX_MAX_IN_A_ROW} relaxations in a row ended where they \
                                     started (an equilibrium no step beyond converges from) at λ = {:.6e} \
                                     (load {:.6e} N); last failure: {failure}",
                                    self.state.lambda,
                                    self.last_load()
                                ),
                                false,
                            ));
                        }
                        self.observer.message(&format!(
                            "step {step}: relaxing the structure at the held {} value",
                            self.relax_mode().name()
                        ));
                        self.relax = Some(Relaxing {
                            gamma: RELAX_GAMMA_START,
                            force: Vec::new(),
                            steps: 0,
                            origin: (self.state.lambda, self.ledger.dissipated),
                            progress: RelaxProgress::default(),
                        });
                        attempts = 0;
                        continue;
                    }
                    if rescue {
                        let last_load = self.last_load();
                        return Ok((
                            format!(
                                "stopped: step {step} did not converge, nor did its rescue step (IMPL-EX) under \
                                 {} control at λ = {:.6e} (load {:.6e} N): {failure}",
                                plan.mode.name(),
                                self.state.lambda,
                                last_load
                            ),
                            false,
                        ));
                    }
                    // after a rescue step, its successor is rescued at its first failure
                    let after_rescue = self.rescue_steps.last() == Some(&(step - 1));
                    let threshold = if after_rescue {
                        1
                    } else {
                        RESCUE_AFTER_ATTEMPTS
                    };
                    if attempts >= threshold && self.rescue_plan().is_some() {
                        if after_rescue {
                            // Newton fails again right after a rescue: skip its attempts for a while
                            self.rescue_holdoff = self.rescue_streak;
                            self.rescue_streak = (2 * self.rescue_streak).min(RESCUE_STREAK_MAX);
                        }
                        self.rescue_next = true;
                        continue;
                    }
                    if self.auto {
                        if let Some(next) = self.switch_after_failure(&failure, failures_in_mode) {
                            self.switch_to(next, step, "after failures");
                            failures_in_mode = 0;
                            step_cuts = step_cuts.min(self.ctl.max_cutbacks / 2);
                            continue;
                        }
                    }
                    if step_cuts > self.ctl.max_cutbacks {
                        let last_load = self.last_load();
                        let hint = if let Some(d) = &self.diagnosis {
                            format!(
                                "; {} (this, not a limit point, is the likely cause)",
                                d.description
                            )
                        } else if plan.mode == Mode::Load {
                            "; load control cannot pass a limit point: use mode = \"auto\" or \"indirect\"".into()
                        } else if plan.mode == Mode::Displacement {
                            "; displacement control cannot pass a snap-back: use mode = \"auto\" or \"indirect\"".into()
                        } else {
                            String::new()
                        };
                        return Ok((
                            format!(
                                "stopped: step {step} did not converge after {} cut-backs under {} control at \
                                 λ = {:.6e} (load {:.6e} N); last failure: {failure}{hint}",
                                self.ctl.max_cutbacks,
                                plan.mode.name(),
                                self.state.lambda,
                                last_load
                            ),
                            false,
                        ));
                    }
                    self.sizes.cut_below(plan.mode, plan.size, 0.5);
                }
            }
        }
    }
}
