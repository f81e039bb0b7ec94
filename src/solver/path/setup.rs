//! Setting up a run: checks of the control, the initial equilibrium, the tangent response to the
//! reference load (first yield, rates, conditioning) and the first step sizes.

use super::first_yield::first_yield;
use super::ledger::Ledger;
use super::plan::{Controls, Schedule};
use super::record::{Counters, Milestones};
use super::relax::Relaxations;
use super::sizes::Sizes;
use super::switching::{default_dissipation_threshold, Switching};
use super::{
    diagnose, dot, norm, Constraint, ControlMode, ControlSpec, Mode, NewtonSettings, Observer,
    PathError, PathSettings, Runner, State, StepKind, System,
};
use crate::law::gbk::GbkState;
use crate::model::{DofSlot, InterfaceLaw, Model};

/// The control quantities of `model` under `ctl` and the mode of the first step; errors for a control
/// the model cannot carry.
fn controls(
    model: &Model,
    ctl: &ControlSpec,
    f_ref_norm: f64,
) -> Result<(Controls, Mode), PathError> {
    let load_platen = model.load_platen;
    let platen_master = load_platen.and_then(|p| model.platens[p].master);
    let monitor = match &ctl.monitor {
        Some(name) => Some(
            model
                .monitor(name)
                .ok_or_else(|| PathError::Config(format!("no monitor `{name}`")))?,
        ),
        None => None,
    };
    let monitor_c = monitor.map(|m| model.monitors[m].equation_vector(&model.dofs));
    let master_c = platen_master.map(|m| {
        let mut c = vec![0.0; model.dofs.n_eq];
        c[m as usize] = 1.0;
        c
    });
    let mode = match ctl.mode {
            ControlMode::Auto | ControlMode::Load => Mode::Load,
            ControlMode::Displacement => Mode::Displacement,
            ControlMode::Indirect => Mode::Indirect,
            ControlMode::Dissipation => {
                return Err(PathError::Config(
                    "dissipation control cannot start from an elastic state (its constraint is singular there); \
                     use mode = \"auto\", which switches to it once the structure dissipates"
                        .into(),
                ))
            }
        };
    if mode == Mode::Displacement && master_c.is_none() {
        return Err(PathError::Config(
            "displacement control needs a loaded, non-fixed platen (control.platen)".into(),
        ));
    }
    if mode == Mode::Indirect && monitor_c.is_none() {
        return Err(PathError::Config(
            "indirect control needs control.monitor".into(),
        ));
    }
    let load_sign = load_platen.map_or(1.0, |p| model.platens[p].force.signum());
    let controls = Controls {
        monitor,
        monitor_c,
        load_platen,
        platen_master,
        master_c,
        monitor_sign: 1.0,
        master_sign: 1.0,
        load_sign,
        f_ref_norm,
    };
    Ok((controls, mode))
}

impl<'m, 'o> Runner<'m, 'o> {
    pub(super) fn new(
        model: &'m Model,
        settings: &'m PathSettings,
        observer: &'o mut dyn Observer,
    ) -> Result<Self, PathError> {
        let ctl = &settings.control;
        let f_ref_norm = norm(&model.reference_load);
        if f_ref_norm == 0.0 {
            return Err(PathError::Config(
                "the reference load is zero: give a platen a `force` or add a load with scale = \"lambda\"".into(),
            ));
        }
        if f_ref_norm < f64::MIN_POSITIVE {
            return Err(PathError::Config(format!(
                "the reference load |f̂| = {f_ref_norm:e} N is too small to compute with (below {:e}): give \
                 the platen `force` or the load a magnitude well inside the range of doubles, such as 1 N",
                f64::MIN_POSITIVE
            )));
        }
        let (controls, mode) = controls(model, ctl, f_ref_norm)?;
        let mut system = System::new(model)?;
        system.release_held = ctl.release_held;
        system.release_restarts = ctl.restart_after_release;
        let switching = Switching {
            mode,
            auto: ctl.mode == ControlMode::Auto,
            fallback: controls.fallback(),
            threshold: ctl
                .dissipation_threshold
                .or_else(|| default_dissipation_threshold(model))
                .unwrap_or(f64::INFINITY),
            holdoff: 0,
            switches: Vec::new(),
        };
        Ok(Runner {
            model,
            ctl,
            stop: &settings.stop,
            system,
            observer,
            committed: vec![[GbkState::default(); 2]; model.mesh.interfaces.len()],
            state: State::zero(model),
            ledger: Ledger::default(),
            interface_dissipation: vec![0.0; model.mesh.interfaces.len()],
            records: Vec::new(),
            switching,
            sizes: Sizes::default(),
            schedule: Schedule {
                targets: ctl.targets.clone().unwrap_or_default(),
                next: 0,
            },
            controls,
            lambda_yield: f64::INFINITY,
            target_lambda: ctl.target_load_factor,
            has_cohesive: model.laws.iter().any(|l| matches!(l, InterfaceLaw::Gbk(_))),
            last_increment: None,
            milestones: Milestones::default(),
            counters: Counters::default(),
            relax: Relaxations::default(),
            diagnosis: None,
            platen_rate: None,
            monitor_rate: None,
        })
    }

    /// Newton's tolerances for a step under `mode`.
    pub(super) fn newton_settings(&self, mode: Mode) -> NewtonSettings {
        let force = self
            .milestones
            .peak_force_norm
            .max(self.controls.f_ref_norm * self.state.lambda.abs());
        NewtonSettings {
            tolerance: self.ctl.tolerance,
            force_floor: self.ctl.force_floor * force,
            max_iterations: self.ctl.max_iterations,
            loose_tolerance: self.ctl.loose_tolerance.max(self.ctl.tolerance),
            // Only under the path-following constraints: under load or displacement control a held point
            // could carry the structure past its limit point (tests/path_following.rs shows it on the bar).
            hold_flipping_points: matches!(mode, Mode::Indirect | Mode::Dissipation),
            capture: false,
            chord_contraction: self.ctl.chord_contraction,
        }
    }

    /// Initial equilibrium (constant loads, prescribed values), the elastic predictor and the first sizes.
    pub(super) fn initial(&mut self) -> Result<(), PathError> {
        let model = self.model;
        let nonzero_fixed = model
            .dofs
            .slots
            .iter()
            .any(|s| matches!(s, DofSlot::Fixed(v) if *v != 0.0));
        let constant = model.constant_load.iter().any(|v| *v != 0.0);
        if nonzero_fixed || constant {
            let start = self.state.clone();
            let settings = NewtonSettings {
                force_floor: 1e-9 * self.controls.f_ref_norm,
                ..self.newton_settings(Mode::Load)
            };
            let mut trial = self.state.clone();
            self.system.iterate(
                &self.committed,
                &start,
                &mut trial,
                &Constraint::Load { target: 0.0 },
                &settings,
                StepKind::Implicit,
            )?;
            self.state = trial;
            for (c, p) in self.committed.iter_mut().zip(&self.state.points) {
                *c = [p[0].response.state, p[1].response.state];
            }
            // work of the initial loading, applied proportionally from zero (exact when it is elastic)
            self.ledger.external_work = 0.5
                * self
                    .system
                    .f_full
                    .iter()
                    .zip(&self.system.u_full)
                    .map(|(f, u)| f * u)
                    .sum::<f64>();
            self.ledger.dissipated = self.state.energies.dissipation;
        }
        // Tangent response to the reference load (an extra factorisation, once).
        let mut probe = self.state.clone();
        let d_f =
            self.system
                .reference_response(&self.committed, &mut probe, StepKind::Implicit)?;
        self.system.capture_damping();
        let diagnosis = diagnose(&mut self.system)?;
        if std::env::var_os("CZFEM_DEBUG_CONDITION").is_some() {
            eprintln!(
                "condition {:.3e}: {}",
                diagnosis.condition, diagnosis.description
            );
        }
        if diagnosis.refused() {
            return Err(PathError::Config(format!(
                "{}. No solution of this system can be trusted: fix the model before running it",
                diagnosis.description
            )));
        }
        self.diagnosis = diagnosis.suspect().then_some(diagnosis);
        self.system
            .evaluate(&self.committed, &mut self.state, false)?;
        self.ledger.u = self.system.u_full.clone();
        self.ledger.f = self.system.f_full.clone();
        self.lambda_yield = first_yield(model, &self.committed, &self.system.u_full, &d_f);
        self.monitor_rate = self.controls.monitor_c.as_ref().map(|c| dot(c, &d_f));
        self.platen_rate = self.controls.platen_master.map(|m| d_f[m as usize]);
        self.controls.monitor_sign =
            self.monitor_rate
                .map_or(1.0, |r| if r < 0.0 { -1.0 } else { 1.0 });
        self.controls.master_sign = self
            .platen_rate
            .map_or(1.0, |r| if r < 0.0 { -1.0 } else { 1.0 });
        self.first_sizes()?;
        let rec = self.record(0, 0, 0.0);
        self.emit(rec, false)?;
        Ok(())
    }

    /// The first step sizes: `control.initial_increment` or `load_steps`, else 0.9 of the first yield in
    /// load control, and 2 % of the platen or monitor displacement at it for the displacement-type modes.
    fn first_sizes(&mut self) -> Result<(), PathError> {
        let ctl = self.ctl;
        let elastic_target = self.target_lambda.unwrap_or(1.0);
        let lambda_scale = if self.lambda_yield.is_finite() {
            self.lambda_yield
        } else {
            elastic_target
        };
        self.sizes.load = match (ctl.initial_increment, ctl.load_steps) {
            (Some(v), _) if matches!(ctl.mode, ControlMode::Load | ControlMode::Auto) => v,
            (_, Some(n)) => elastic_target / n as f64,
            _ if self.has_cohesive && self.lambda_yield.is_finite() => 0.9 * self.lambda_yield,
            _ => elastic_target,
        };
        self.sizes.monitor = 0.02 * lambda_scale * self.monitor_rate.unwrap_or(0.0).abs();
        self.sizes.platen = 0.02 * lambda_scale * self.platen_rate.unwrap_or(0.0).abs();
        if let Some(v) = ctl.initial_increment {
            match ctl.mode {
                ControlMode::Indirect => self.sizes.monitor = v.abs(),
                ControlMode::Displacement => self.sizes.platen = v.abs(),
                _ => {}
            }
        }
        let mode = self.switching.mode;
        if self.sizes.get(mode) == 0.0 || !self.sizes.get(mode).is_finite() {
            return Err(PathError::Config(format!(
                "cannot choose a first {} increment (the controlled quantity does not respond to the load); \
                 set control.initial_increment",
                mode.name()
            )));
        }
        Ok(())
    }
}
