//! Committing a converged step: the committed history, its record for `path.csv`, the running peak and
//! first cracks, the observer, and the outcome of the run.

use super::ledger::{relative_imbalance, stored};
use super::{
    Converged, FirstCrack, Outcome, PathError, PathOutcome, Runner, State, StepControl, StepRecord,
    StepView,
};
use crate::cracks::{centroid_of, crack_counts, interface_midpoint, interface_mode};

/// Counts of the run, reported in summary.json.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Counters {
    pub(super) newton_iterations: usize,
    /// Failed step attempts that were cut back.
    pub(super) cutbacks: usize,
    /// Converged steps rejected by the energy-accuracy test and retried smaller.
    pub(super) accuracy_rejections: usize,
    /// Steps accepted on the loose tolerance.
    pub(super) loose_steps: usize,
    /// Point-steps held elastic, and steps with any.
    pub(super) held_points: usize,
    pub(super) held_steps: usize,
    /// [`PathOutcome::accuracy_unresolved_steps`].
    pub(super) accuracy_unresolved: Vec<usize>,
}

impl Counters {
    /// Counts a committed step's iterations, loose acceptance and held points.
    pub(super) fn count(&mut self, c: &Converged) {
        self.newton_iterations += c.iterations;
        if c.loose {
            self.loose_steps += 1;
        }
        if c.held > 0 {
            self.held_points += c.held;
            self.held_steps += 1;
        }
    }
}

/// The running peak and the first cracks.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Milestones {
    pub(super) peak_load: f64,
    pub(super) peak_step: usize,
    /// Largest `λ |f̂|` of the committed path (N): the scale of the force floor.
    pub(super) peak_force_norm: f64,
    /// (cracked tension, cracked shear, softening) at the peak.
    pub(super) counts_at_peak: (usize, usize, usize),
    pub(super) first_softening: Option<FirstCrack>,
    pub(super) first_full_crack: Option<FirstCrack>,
    pub(super) first_full_positions: Vec<[f64; 2]>,
}

impl Runner<'_, '_> {
    /// Makes `trial` the committed state; `dw` is the external work of the step (J).
    pub(super) fn commit(&mut self, trial: State, start: &State, dw: f64) {
        let model = self.model;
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
        let force_norm = self.controls.f_ref_norm * self.state.lambda.abs();
        self.milestones.peak_force_norm = self.milestones.peak_force_norm.max(force_norm);
    }

    /// The load of the last converged step (N), 0 before the first.
    pub(super) fn last_load(&self) -> f64 {
        self.records.last().map_or(0.0, |r| r.load_n)
    }

    /// The record of the committed state.
    pub(super) fn record(&self, step: usize, iterations: usize, step_size: f64) -> StepRecord {
        let model = self.model;
        let state = &self.state;
        let c = &self.controls;
        let load_n = c.load(model, state.lambda);
        let platen_disp_m = c
            .platen_master
            .map_or(0.0, |m| c.load_sign * state.a[m as usize]);
        let monitor_m = c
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
            control_mode: StepControl::Mode(self.switching.mode),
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
        let m = &mut self.milestones;
        if is_peak {
            m.peak_load = rec.load_n;
            m.peak_step = step;
            m.counts_at_peak = (
                rec.cracked_tension,
                rec.cracked_shear,
                rec.softening_interfaces,
            );
        }
        let n_if = self.committed.len();
        if m.first_softening.is_none() && rec.softening_interfaces > 0 {
            let ids: Vec<usize> = (0..n_if)
                .filter(|&i| self.committed[i][0].kappa > 0.0 || self.committed[i][1].kappa > 0.0)
                .collect();
            m.first_softening = Some(FirstCrack {
                step,
                load_n: rec.load_n,
                position_m: centroid_of(model, &ids),
                interfaces: ids.len(),
            });
        }
        if m.first_full_crack.is_none() && rec.cracked_interfaces > 0 {
            let ids: Vec<usize> = (0..n_if)
                .filter(|&i| interface_mode(model, i, &self.committed[i]).abs() == 2.0)
                .collect();
            m.first_full_positions = ids.iter().map(|&i| interface_midpoint(model, i)).collect();
            m.first_full_crack = Some(FirstCrack {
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

    pub(super) fn outcome(self, end: Outcome) -> PathOutcome {
        let (m, c) = (self.milestones, self.counters);
        PathOutcome {
            records: self.records,
            end,
            peak_step: m.peak_step,
            newton_iterations: c.newton_iterations,
            first_softening: m.first_softening,
            first_full_crack: m.first_full_crack,
            first_full_crack_positions: m.first_full_positions,
            counts_at_peak: m.counts_at_peak,
            cutbacks: c.cutbacks,
            accuracy_rejections: c.accuracy_rejections,
            loose_steps: c.loose_steps,
            held_points: c.held_points,
            held_steps: c.held_steps,
            relaxation_steps: self.relax.steps,
            accuracy_unresolved_steps: c.accuracy_unresolved,
            mode_switches: self.switching.switches,
            initial_platen_rate: self.platen_rate,
            initial_monitor_rate: self.monitor_rate,
        }
    }
}
