//! Committing a converged step: the committed history, its record, the observer, the outcome.

use super::*;

impl<'m, 'o> Runner<'m, 'o> {
    /// Makes `trial` the committed state.
    /// `rescue_target`: the prescribed increment if `trial` is a rescue step.
    pub(super) fn commit(
        &mut self,
        trial: State,
        start: &State,
        dw: f64,
        rescue_target: Option<f64>,
    ) {
        let model = self.model;
        if self.ctl.rescue {
            // before the committed states change: they are the trial's reference
            for (i, ((c, p), du)) in self
                .committed
                .iter()
                .zip(&trial.points)
                .zip(&mut self.last_inelastic)
                .enumerate()
            {
                for k in 0..2 {
                    du[k] =
                        model.laws[i].inelastic_increment(&c[k], p[k].jump, p[k].response.traction);
                }
            }
        }
        for (i, (c, p)) in self.committed.iter_mut().zip(&trial.points).enumerate() {
            *c = [p[0].response.state, p[1].response.state];
            self.interface_dissipation[i] += model.frames[i].weight(model.thickness)
                * (p[0].response.dissipation + p[1].response.dissipation);
        }
        self.ledger.dissipated += trial.energies.dissipation;
        self.ledger.external_work += dw;
        self.ledger.u.copy_from_slice(&self.system.u_full);
        self.ledger.f.copy_from_slice(&self.system.f_full);
        let da: Vec<f64> = trial.a.iter().zip(&start.a).map(|(a, b)| a - b).collect();
        self.last_increment = Some((da, trial.lambda - start.lambda, trial.energies.dissipation));
        self.state = trial;
        let force_norm = self.f_ref_norm * self.state.lambda.abs();
        self.peak_force_norm = self.peak_force_norm.max(force_norm);
        if self.ctl.rescue {
            self.track_progress(rescue_target);
        }
    }

    /// The load of the last converged step (N), 0 before the first.
    pub(super) fn last_load(&self) -> f64 {
        self.records.last().map_or(0.0, |r| r.load_n)
    }

    /// The record of the committed state.
    pub(super) fn record(&self, step: usize, iterations: usize, step_size: f64) -> StepRecord {
        let model = self.model;
        let state = &self.state;
        let load_n = match self.load_platen {
            Some(p) => state.lambda * model.platens[p].force.abs(),
            None => state.lambda * self.f_ref_norm,
        };
        let platen_disp_m = self
            .platen_master
            .map_or(0.0, |m| self.load_sign * state.a[m as usize]);
        let monitor_m = self
            .monitor
            .map_or(0.0, |m| model.monitors[m].value(&self.system.u_full));
        let stored = stored(state);
        let (ct, cs, soft) = crack_counts(model, &self.committed);
        let w = self.ledger.external_work;
        let d = self.ledger.dissipated;
        StepRecord {
            step,
            lambda: state.lambda,
            load_n,
            control_mode: self.mode.name(),
            platen_disp_m,
            monitor_m,
            dissipated_j: d,
            external_work_j: w,
            stored_j: stored,
            iterations,
            step_size,
            cracked_interfaces: ct + cs,
            softening_interfaces: soft,
            cracked_tension: ct,
            cracked_shear: cs,
            energy_imbalance_rel: relative_imbalance(
                w,
                stored,
                d + self.ledger.relaxation,
                self.ledger.largest_energy,
            ),
            relaxation_j: self.ledger.relaxation,
        }
    }

    /// Hands a converged step to the observer and keeps the running peak and first cracks.
    pub(super) fn emit(&mut self, rec: StepRecord, is_peak: bool) -> Result<(), PathError> {
        let model = self.model;
        let step = rec.step;
        if is_peak {
            self.peak_load = rec.load_n;
            self.peak_step = step;
            self.counts_at_peak = (
                rec.cracked_tension,
                rec.cracked_shear,
                rec.softening_interfaces,
            );
        }
        let n_if = self.committed.len();
        if self.first_softening.is_none() && rec.softening_interfaces > 0 {
            let ids: Vec<usize> = (0..n_if)
                .filter(|&i| self.committed[i][0].kappa > 0.0 || self.committed[i][1].kappa > 0.0)
                .collect();
            self.first_softening = Some(FirstCrack {
                step,
                load_n: rec.load_n,
                position_m: centroid_of(model, &ids),
                interfaces: ids.len(),
            });
        }
        if self.first_full_crack.is_none() && rec.cracked_interfaces > 0 {
            let ids: Vec<usize> = (0..n_if)
                .filter(|&i| interface_mode(model, i, &self.committed[i]).abs() == 2.0)
                .collect();
            self.first_full_positions = ids.iter().map(|&i| interface_midpoint(model, i)).collect();
            self.first_full_crack = Some(FirstCrack {
                step,
                load_n: rec.load_n,
                position_m: centroid_of(model, &ids),
                interfaces: ids.len(),
            });
        }
        self.observer.step(&StepView {
            model,
            record: &rec,
            u_full: &self.system.u_full,
            f_full: &self.system.f_full,
            state: &self.state,
            interface_dissipation: &self.interface_dissipation,
            system: &self.system,
            is_peak,
        })?;
        self.ledger.largest_energy = self
            .ledger
            .largest_energy
            .max(rec.external_work_j.abs())
            .max(rec.stored_j + rec.dissipated_j + rec.relaxation_j);
        self.records.push(rec);
        Ok(())
    }

    pub(super) fn outcome(self, status: String, completed: bool) -> PathOutcome {
        PathOutcome {
            records: self.records,
            status,
            completed,
            peak_step: self.peak_step,
            newton_iterations: self.newton_iterations,
            first_softening: self.first_softening,
            first_full_crack: self.first_full_crack,
            first_full_crack_positions: self.first_full_positions,
            counts_at_peak: self.counts_at_peak,
            cutbacks: self.cutbacks,
            accuracy_rejections: self.accuracy_rejections,
            loose_steps: self.loose_steps,
            held_points: self.held_points,
            held_steps: self.held_steps,
            rescue_steps: self.rescue_steps,
            relaxation_steps: self.relaxation_steps,
            accuracy_unresolved_steps: self.accuracy_unresolved,
            mode_switches: self.mode_switches,
            initial_platen_rate: self.platen_rate,
            initial_monitor_rate: self.monitor_rate,
        }
    }
}
