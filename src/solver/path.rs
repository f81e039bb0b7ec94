//! Path following: steps, automatic switching of the constraint, step-size adaptation, cut-back with full
//! roll-back of history, stop rules and the energy ledger.
//!
//! Committed history changes only after a converged step; a failed step leaves it bit-identical (the trial
//! state is a separate copy). The energy ledger per step: external work by the trapezoid rule over node
//! DOFs, `ΔW = ½ (f_n + f_{n+1})·(u_{n+1} − u_n)` with the (equilibrated) internal forces, stored energy
//! (bulk + interfaces) and dissipated energy `Σ w ΔD` of the law.

use super::control::{Constraint, Mode};
use super::newton::{NewtonFailure, NewtonSettings, State, System};
use crate::case::{ControlMode, ControlSpec, StopSpec};
use crate::law::gbk::{gbk_tension_damage, GbkParams, GbkState, Regime};
use crate::model::{InterfaceLaw, Model};

/// One converged step (a row of `path.csv`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StepRecord {
    pub step: usize,
    pub lambda: f64,
    /// Force of the load platen along its reference force (N); λ·|f̂| when no platen is loaded.
    pub load_n: f64,
    pub control_mode: &'static str,
    /// Load platen displacement along its reference force (m), positive when it moves the way it pushes.
    pub platen_disp_m: f64,
    /// Value of the control monitor (m), 0 without one.
    pub monitor_m: f64,
    pub dissipated_j: f64,
    pub external_work_j: f64,
    pub stored_j: f64,
    pub iterations: usize,
    /// Prescribed increment of this step in the mode's unit (λ, m or J).
    pub step_size: f64,
    /// Interfaces with both points cracked (tensile strength exhausted, see [`point_cracked`]).
    pub cracked_interfaces: usize,
    /// Interfaces with at least one point softened (κ > 0).
    pub softening_interfaces: usize,
    /// Fully cracked interfaces classified as tension (κ_n ≥ κ_s) and shear failures.
    pub cracked_tension: usize,
    pub cracked_shear: usize,
    /// `(W − stored − dissipated) / max(W, stored + dissipated)`.
    pub energy_imbalance_rel: f64,
}

/// What the solver hands to the output after every converged step.
pub struct StepView<'a> {
    pub model: &'a Model,
    pub record: &'a StepRecord,
    /// Node-DOF displacements (m).
    pub u_full: &'a [f64],
    /// Node-DOF internal forces (N).
    pub f_full: &'a [f64],
    pub state: &'a State,
    /// Cumulative dissipation of every interface (J).
    pub interface_dissipation: &'a [f64],
    pub system: &'a System<'a>,
    /// Whether this step is the running peak.
    pub is_peak: bool,
}

/// Receives converged steps (writes outputs, draws progress).
pub trait Observer {
    /// Called after every converged step, including step 0 (the initial state).
    fn step(&mut self, view: &StepView<'_>) -> std::io::Result<()>;
    /// A short progress message (mode switches, cut-backs).
    fn message(&mut self, _text: &str) {}
}

/// Settings of a run, from `[control]` and `[stop]`.
#[derive(Clone, Debug)]
pub struct PathSettings {
    pub control: ControlSpec,
    pub stop: StopSpec,
}

/// Where cracking started.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FirstCrack {
    pub step: usize,
    pub load_n: f64,
    /// Mean position of the first softening interfaces (m).
    pub position_m: [f64; 2],
    pub interfaces: usize,
}

/// Result of a run.
#[derive(Clone, Debug)]
pub struct PathOutcome {
    pub records: Vec<StepRecord>,
    /// `"completed"` or `"stopped: <reason>"`.
    pub status: String,
    pub completed: bool,
    pub peak_step: usize,
    pub newton_iterations: usize,
    pub first_softening: Option<FirstCrack>,
    pub first_full_crack: Option<FirstCrack>,
    /// Positions (m) of the first fully cracked interfaces.
    pub first_full_crack_positions: Vec<[f64; 2]>,
    /// Counts at the peak step: (cracked tension, cracked shear, softening).
    pub counts_at_peak: (usize, usize, usize),
    pub cutbacks: usize,
    pub mode_switches: Vec<(usize, &'static str, &'static str)>,
    /// Load platen displacement per unit λ of the initial tangent (m), along the platen direction.
    pub initial_platen_rate: Option<f64>,
    /// Control monitor per unit λ of the initial tangent (m).
    pub initial_monitor_rate: Option<f64>,
}

/// Errors that end a run before it starts (setup); failures during the run end it cleanly instead.
#[derive(Debug, thiserror::Error)]
pub enum PathError {
    #[error("cannot set up the solver: {0}")]
    Setup(#[from] NewtonFailure),
    #[error("{0}")]
    Config(String),
    #[error("writing results failed: {0}")]
    Output(#[from] std::io::Error),
}

/// A point is cracked once its (effective) tensile strength is exhausted: the interface can no longer carry
/// tension, a macro-crack in the rock-mechanics sense (its cohesion may remain in compression-shear).
pub fn point_cracked(p: &GbkParams, q: &GbkState) -> bool {
    gbk_tension_damage(p, q) >= 1.0 - 1e-9
}

/// Crack counts of a set of point states.
fn crack_counts(model: &Model, committed: &[[GbkState; 2]]) -> (usize, usize, usize) {
    let (mut tension, mut shear, mut softening) = (0, 0, 0);
    for (i, q) in committed.iter().enumerate() {
        let InterfaceLaw::Gbk(p) = &model.laws[i] else {
            continue;
        };
        if q[0].kappa > 0.0 || q[1].kappa > 0.0 {
            softening += 1;
        }
        if point_cracked(p, &q[0]) && point_cracked(p, &q[1]) {
            if q[0].kappa_n + q[1].kappa_n >= q[0].kappa_s + q[1].kappa_s {
                tension += 1;
            } else {
                shear += 1;
            }
        }
    }
    (tension, shear, softening)
}

/// Mean tensile softening `1 − σt_e(κ)/σt_e(0)` of an interface, in [0, 1].
pub fn interface_damage(model: &Model, i: usize, q: &[GbkState; 2]) -> f64 {
    match &model.laws[i] {
        InterfaceLaw::Gbk(p) => 0.5 * (gbk_tension_damage(p, &q[0]) + gbk_tension_damage(p, &q[1])),
        InterfaceLaw::Elastic { .. } => 0.0,
    }
}

/// Mode code of an interface: 0 intact, ±1 softening, ±2 cracked (see [`point_cracked`]); positive = tension-dominated
/// (κ_n ≥ κ_s), negative = shear-dominated.
pub fn interface_mode(model: &Model, i: usize, q: &[GbkState; 2]) -> f64 {
    let InterfaceLaw::Gbk(p) = &model.laws[i] else {
        return 0.0;
    };
    let sign = if q[0].kappa_n + q[1].kappa_n >= q[0].kappa_s + q[1].kappa_s {
        1.0
    } else {
        -1.0
    };
    if point_cracked(p, &q[0]) && point_cracked(p, &q[1]) {
        2.0 * sign
    } else if q[0].kappa > 0.0 || q[1].kappa > 0.0 {
        sign
    } else {
        0.0
    }
}

fn centroid_of(model: &Model, ids: &[usize]) -> [f64; 2] {
    let mut c = [0.0; 2];
    for &i in ids {
        let n = model.mesh.interfaces[i].nodes;
        for k in 0..2 {
            c[k] += 0.5 * (model.mesh.coords[n[0]][k] + model.mesh.coords[n[1]][k]);
        }
    }
    c.map(|v| v / ids.len().max(1) as f64)
}

/// Midpoint of interface `i` (m).
pub fn interface_midpoint(model: &Model, i: usize) -> [f64; 2] {
    centroid_of(model, &[i])
}

/// Step sizes per mode, adapted independently.
#[derive(Clone, Copy, Debug)]
struct Sizes {
    load: f64,
    eta: f64,
    tau: f64,
}

/// Runs the path-following analysis of `model`.
pub fn run_path(
    model: &Model,
    settings: &PathSettings,
    observer: &mut dyn Observer,
) -> Result<PathOutcome, PathError> {
    let ctl = &settings.control;
    let stop = &settings.stop;
    let mut system = System::new(model)?;
    let n_if = model.mesh.interfaces.len();
    let mut committed = vec![[GbkState::default(); 2]; n_if];
    let mut state = State::zero(model);
    let has_cohesive = model.laws.iter().any(|l| matches!(l, InterfaceLaw::Gbk(_)));
    let f_ref_norm = model
        .reference_load
        .iter()
        .map(|v| v * v)
        .sum::<f64>()
        .sqrt();
    if f_ref_norm == 0.0 {
        return Err(PathError::Config(
            "the reference load is zero: give a platen a `force` or add a load with scale = \"lambda\"".into(),
        ));
    }
    let load_platen = model.load_platen;
    let load_sign = load_platen.map_or(1.0, |p| model.platens[p].force.signum());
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
    // Which modes are available.
    let mode_requested = ctl.mode;
    if mode_requested == ControlMode::Displacement && master_c.is_none() {
        return Err(PathError::Config(
            "displacement control needs a loaded, non-fixed platen (control.platen)".into(),
        ));
    }
    if mode_requested == ControlMode::Indirect && monitor_c.is_none() {
        return Err(PathError::Config(
            "indirect control needs control.monitor".into(),
        ));
    }

    let newton = |peak_force: f64| NewtonSettings {
        tolerance: ctl.tolerance,
        force_floor: ctl.force_floor * peak_force,
        max_iterations: ctl.max_iterations,
    };

    // Initial equilibrium under constant loads / prescribed values (λ = 0).
    let nonzero_fixed = model
        .dofs
        .slots
        .iter()
        .any(|s| matches!(s, crate::model::DofSlot::Fixed(v) if *v != 0.0));
    let constant = model.constant_load.iter().any(|v| *v != 0.0);
    if nonzero_fixed || constant {
        let start = state.clone();
        let settings0 = NewtonSettings {
            force_floor: f_ref_norm * 1e-9,
            ..newton(f_ref_norm)
        };
        system.iterate(
            &committed,
            &start,
            &mut state,
            &Constraint::Load { target: 0.0 },
            &settings0,
        )?;
        for (c, p) in committed.iter_mut().zip(&state.points) {
            *c = [p[0].response.state, p[1].response.state];
        }
    } else {
        system.evaluate(&committed, &mut state, false)?;
    }

    // Elastic predictor: response to the reference load and the load factor of first yield.
    let mut probe = state.clone();
    let d_f = system.reference_response(&committed, &mut probe)?;
    system.evaluate(&committed, &mut state, false)?;
    let lambda_yield = first_yield(model, &committed, &system, &d_f, &state);
    let monitor_rate = monitor_c.as_ref().map(|c| dot(c, &d_f));
    let platen_rate = platen_master.map(|m| d_f[m as usize]);
    let target = ctl.target_load_factor;
    let elastic_target = target.unwrap_or(1.0);
    let lambda_scale = if lambda_yield.is_finite() {
        lambda_yield
    } else {
        elastic_target
    };
    let first_dlambda = match (ctl.initial_increment, ctl.load_steps) {
        (Some(v), _) if matches!(mode_requested, ControlMode::Load | ControlMode::Auto) => v,
        (_, Some(n)) => elastic_target / n as f64,
        _ if has_cohesive && lambda_yield.is_finite() => 0.9 * lambda_yield,
        _ => elastic_target,
    };
    let mut sizes = Sizes {
        load: first_dlambda,
        eta: 0.02 * lambda_scale * monitor_rate.or(platen_rate).unwrap_or(0.0).abs(),
        tau: 0.0,
    };
    if let (Some(v), ControlMode::Indirect | ControlMode::Displacement) =
        (ctl.initial_increment, mode_requested)
    {
        sizes.eta = v.abs();
    }
    let mut eta_master = 0.02 * lambda_scale * platen_rate.unwrap_or(0.0).abs();
    if let (Some(v), ControlMode::Displacement) = (ctl.initial_increment, mode_requested) {
        eta_master = v.abs();
    }
    let monitor_sign = monitor_rate.map_or(1.0, |r| if r < 0.0 { -1.0 } else { 1.0 });
    let master_sign = platen_rate.map_or(1.0, |r| if r < 0.0 { -1.0 } else { 1.0 });

    let mut mode = match mode_requested {
        ControlMode::Auto | ControlMode::Load => Mode::Load,
        ControlMode::Displacement => Mode::Displacement,
        ControlMode::Indirect => Mode::Indirect,
        ControlMode::Dissipation => Mode::Dissipation,
    };
    let auto = mode_requested == ControlMode::Auto;
    if mode == Mode::Dissipation {
        return Err(PathError::Config(
            "dissipation control cannot start from an elastic state; use mode = \"auto\"".into(),
        ));
    }

    // Ledger and bookkeeping.
    let mut external_work = 0.0;
    let mut dissipated = 0.0;
    let mut interface_dissipation = vec![0.0; n_if];
    let mut u_prev = system.u_full.clone();
    let mut f_prev = system.f_full.clone();
    let mut records = Vec::new();
    let mut peak_load = 0.0f64;
    let mut peak_step = 0;
    let mut peak_force_norm = 0.0f64;
    let mut newton_iterations = 0;
    let mut cutbacks_total = 0;
    let mut first_softening = None;
    let mut first_full_crack = None;
    let mut first_full_positions = Vec::new();
    let mut counts_at_peak = (0, 0, 0);
    let mut mode_switches = Vec::new();
    let mut prev_increment: Option<(Vec<f64>, f64, f64)> = None; // (Δa, Δλ, ΔD) of the last step
    let dissipation_threshold = ctl.dissipation_threshold;
    let mut dissipation_scale = 0.0f64;

    let record = |step: usize,
                  state: &State,
                  system: &System,
                  mode: Mode,
                  iterations: usize,
                  step_size: f64,
                  external_work: f64,
                  dissipated: f64,
                  committed: &[[GbkState; 2]]| {
        let load_n = match load_platen {
            Some(p) => state.lambda * model.platens[p].force.abs(),
            None => state.lambda * f_ref_norm,
        };
        let platen_disp_m = platen_master.map_or(0.0, |m| load_sign * state.a[m as usize]);
        let monitor_m = monitor.map_or(0.0, |m| model.monitors[m].value(&system.u_full));
        let stored = state.energies.bulk + state.energies.interfaces;
        let (ct, cs, soft) = crack_counts(model, committed);
        let denom = external_work
            .abs()
            .max(stored + dissipated)
            .max(f64::MIN_POSITIVE);
        StepRecord {
            step,
            lambda: state.lambda,
            load_n,
            control_mode: mode.name(),
            platen_disp_m,
            monitor_m,
            dissipated_j: dissipated,
            external_work_j: external_work,
            stored_j: stored,
            iterations,
            step_size,
            cracked_interfaces: ct + cs,
            softening_interfaces: soft,
            cracked_tension: ct,
            cracked_shear: cs,
            energy_imbalance_rel: (external_work - stored - dissipated) / denom,
        }
    };

    let rec0 = record(0, &state, &system, mode, 0, 0.0, 0.0, 0.0, &committed);
    observer.step(&StepView {
        model,
        record: &rec0,
        u_full: &system.u_full,
        f_full: &system.f_full,
        state: &state,
        interface_dissipation: &interface_dissipation,
        system: &system,
        is_peak: false,
    })?;
    records.push(rec0);

    let mut schedule = Schedule {
        targets: ctl.targets.clone().unwrap_or_default(),
        next: 0,
    };
    let mut step = 0;
    let mut cutbacks = 0;
    let status: String;
    let mut completed = false;
    let mut failures_in_mode = 0;
    loop {
        if step >= stop.max_steps {
            status = format!("stopped: step limit of {} reached", stop.max_steps);
            break;
        }
        // Build the constraint of this step.
        let mut schedule_next = schedule.next;
        let (constraint, size) = match mode {
            Mode::Load => {
                let mut d = sizes.load;
                if let Some(t) = target {
                    if (state.lambda + d - t) * d.signum() > 0.0 {
                        d = t - state.lambda;
                    }
                }
                (Constraint::Load { target: d }, d)
            }
            Mode::Displacement => match master_c.as_deref() {
                Some(c) => {
                    let now = records.last().map_or(0.0, |r| r.platen_disp_m * load_sign);
                    let (d, next) = schedule.increment(now, eta_master, master_sign);
                    schedule_next = next;
                    (Constraint::Linear { c, target: d }, d.abs())
                }
                None => {
                    status = "stopped: displacement control without a loaded platen".into();
                    break;
                }
            },
            Mode::Indirect => match monitor_c.as_deref() {
                Some(c) => {
                    let now = records.last().map_or(0.0, |r| r.monitor_m);
                    let (d, next) = schedule.increment(now, sizes.eta, monitor_sign);
                    schedule_next = next;
                    (Constraint::Linear { c, target: d }, d.abs())
                }
                None => {
                    status = "stopped: indirect control without a monitor".into();
                    break;
                }
            },
            Mode::Dissipation => (Constraint::Dissipation { target: sizes.tau }, sizes.tau),
        };
        // Predictor.
        let start = state.clone();
        let mut trial = state.clone();
        if mode == Mode::Dissipation {
            if let Some((da, dl, dd)) = &prev_increment {
                if *dd > 0.0 {
                    let s = (size / dd).clamp(0.0, 2.0);
                    for (a, d) in trial.a.iter_mut().zip(da) {
                        *a += s * d;
                    }
                    trial.lambda += s * dl;
                }
            }
        }
        let settings_now = newton(peak_force_norm.max(f_ref_norm * start.lambda.abs()));
        match system.iterate(&committed, &start, &mut trial, &constraint, &settings_now) {
            Ok(iterations) => {
                schedule.next = schedule_next;
                failures_in_mode = 0;
                cutbacks = 0;
                step += 1;
                newton_iterations += iterations;
                // Commit.
                let step_dissipation = trial.energies.dissipation;
                for (i, (c, p)) in committed.iter_mut().zip(&trial.points).enumerate() {
                    *c = [p[0].response.state, p[1].response.state];
                    interface_dissipation[i] += model.frames[i].weight(model.thickness)
                        * (p[0].response.dissipation + p[1].response.dissipation);
                }
                dissipated += step_dissipation;
                let dw: f64 = f_prev
                    .iter()
                    .zip(&system.f_full)
                    .zip(u_prev.iter().zip(&system.u_full))
                    .map(|((f0, f1), (u0, u1))| 0.5 * (f0 + f1) * (u1 - u0))
                    .sum();
                external_work += dw;
                u_prev.copy_from_slice(&system.u_full);
                f_prev.copy_from_slice(&system.f_full);
                let da: Vec<f64> = trial.a.iter().zip(&start.a).map(|(a, b)| a - b).collect();
                prev_increment = Some((da, trial.lambda - start.lambda, step_dissipation));
                state = trial;
                let force_norm = model
                    .reference_load
                    .iter()
                    .map(|v| (v * state.lambda).powi(2))
                    .sum::<f64>()
                    .sqrt();
                peak_force_norm = peak_force_norm.max(force_norm);

                let rec = record(
                    step,
                    &state,
                    &system,
                    mode,
                    iterations,
                    size,
                    external_work,
                    dissipated,
                    &committed,
                );
                let is_peak = rec.load_n > peak_load;
                if is_peak {
                    peak_load = rec.load_n;
                    peak_step = step;
                    counts_at_peak = (
                        rec.cracked_tension,
                        rec.cracked_shear,
                        rec.softening_interfaces,
                    );
                }
                if first_softening.is_none() && rec.softening_interfaces > 0 {
                    let ids: Vec<usize> = (0..n_if)
                        .filter(|&i| committed[i][0].kappa > 0.0 || committed[i][1].kappa > 0.0)
                        .collect();
                    first_softening = Some(FirstCrack {
                        step,
                        load_n: rec.load_n,
                        position_m: centroid_of(model, &ids),
                        interfaces: ids.len(),
                    });
                }
                if first_full_crack.is_none() && rec.cracked_interfaces > 0 {
                    let ids: Vec<usize> = (0..n_if)
                        .filter(|&i| interface_mode(model, i, &committed[i]).abs() == 2.0)
                        .collect();
                    first_full_positions =
                        ids.iter().map(|&i| interface_midpoint(model, i)).collect();
                    first_full_crack = Some(FirstCrack {
                        step,
                        load_n: rec.load_n,
                        position_m: centroid_of(model, &ids),
                        interfaces: ids.len(),
                    });
                }
                observer.step(&StepView {
                    model,
                    record: &rec,
                    u_full: &system.u_full,
                    f_full: &system.f_full,
                    state: &state,
                    interface_dissipation: &interface_dissipation,
                    system: &system,
                    is_peak,
                })?;
                let load_now = rec.load_n;
                let monitor_now = rec.monitor_m;
                let disp_now = rec.platen_disp_m;
                let any_inelastic = rec.softening_interfaces > 0
                    || state
                        .points
                        .iter()
                        .flatten()
                        .any(|p| p.response.regime != Regime::Elastic);
                records.push(rec);

                // Step-size adaptation.
                let factor = 0.5f64
                    .powf((iterations as f64 - ctl.optimal_iterations as f64) / 4.0)
                    .clamp(0.25, 2.0);
                match mode {
                    Mode::Load => sizes.load *= factor,
                    Mode::Displacement => eta_master *= factor,
                    Mode::Indirect => sizes.eta *= factor,
                    Mode::Dissipation => sizes.tau *= factor,
                }

                // Stop rules.
                if !schedule.targets.is_empty() && schedule.next >= schedule.targets.len() {
                    status = "completed".into();
                    completed = true;
                    observer.message("last control target reached");
                    break;
                }
                if let Some(t) = target {
                    if mode == Mode::Load && (state.lambda - t).abs() <= 1e-12 * t.abs().max(1.0) {
                        status = "completed".into();
                        completed = true;
                        break;
                    }
                }
                if !has_cohesive
                    && target.is_none()
                    && mode == Mode::Load
                    && (state.lambda - elastic_target).abs() <= 1e-12
                {
                    status = "completed".into();
                    completed = true;
                    break;
                }
                if let Some(f) = stop.load_fraction {
                    if peak_step < step && peak_load > 0.0 && load_now < f * peak_load {
                        status = "completed".into();
                        completed = true;
                        observer
                            .message(&format!("load fell below {:.0} % of the peak", 100.0 * f));
                        break;
                    }
                }
                if let Some(l) = stop.monitor_limit {
                    if monitor_now.abs() >= l {
                        status = "completed".into();
                        completed = true;
                        observer.message("monitor limit reached");
                        break;
                    }
                }
                if let Some(l) = stop.displacement_limit {
                    if disp_now.abs() >= l {
                        status = "completed".into();
                        completed = true;
                        observer.message("displacement limit reached");
                        break;
                    }
                }

                // Automatic switching.
                if auto {
                    let next = match mode {
                        Mode::Load if any_inelastic && monitor_c.is_some() => Some(Mode::Indirect),
                        Mode::Load if any_inelastic && master_c.is_some() => {
                            Some(Mode::Displacement)
                        }
                        Mode::Indirect | Mode::Displacement => {
                            if dissipation_scale == 0.0 && step_dissipation > 0.0 {
                                dissipation_scale = external_work.abs();
                            }
                            let thr = dissipation_threshold.unwrap_or(1e-4 * dissipation_scale);
                            if step_dissipation > thr && thr > 0.0 {
                                sizes.tau = step_dissipation;
                                Some(Mode::Dissipation)
                            } else {
                                None
                            }
                        }
                        Mode::Dissipation => {
                            let thr = dissipation_threshold.unwrap_or(1e-4 * dissipation_scale);
                            if sizes.tau < thr {
                                Some(fallback_mode(&monitor_c, &master_c))
                            } else {
                                None
                            }
                        }
                        _ => None,
                    };
                    if let Some(next) = next {
                        if next != mode {
                            match next {
                                Mode::Indirect => {
                                    let d_eta =
                                        (monitor_now - records[records.len() - 2].monitor_m).abs();
                                    if d_eta > 0.0 && mode != Mode::Load {
                                        sizes.eta = d_eta;
                                    }
                                }
                                Mode::Displacement => {
                                    let d =
                                        (disp_now - records[records.len() - 2].platen_disp_m).abs();
                                    if d > 0.0 && mode != Mode::Load {
                                        eta_master = d;
                                    }
                                }
                                _ => {}
                            }
                            observer.message(&format!(
                                "step {step}: {} → {} control",
                                mode.name(),
                                next.name()
                            ));
                            mode_switches.push((step, mode.name(), next.name()));
                            mode = next;
                        }
                    }
                }
            }
            Err(failure) => {
                cutbacks += 1;
                cutbacks_total += 1;
                failures_in_mode += 1;
                observer.message(&format!(
                    "step {}: {} control, increment {:.3e} failed ({failure}); cutting",
                    step + 1,
                    mode.name(),
                    size
                ));
                // Auto mode: switch rather than keep cutting.
                if auto && failures_in_mode >= 3 {
                    let next = match mode {
                        Mode::Load => Some(fallback_mode(&monitor_c, &master_c)),
                        Mode::Dissipation => Some(fallback_mode(&monitor_c, &master_c)),
                        Mode::Indirect | Mode::Displacement
                            if prev_increment.as_ref().is_some_and(|p| p.2 > 0.0) =>
                        {
                            sizes.tau = prev_increment.as_ref().map_or(0.0, |p| p.2);
                            Some(Mode::Dissipation)
                        }
                        _ => None,
                    };
                    if let Some(next) = next {
                        if next != mode {
                            observer.message(&format!(
                                "step {}: {} → {} control after failures",
                                step + 1,
                                mode.name(),
                                next.name()
                            ));
                            mode_switches.push((step, mode.name(), next.name()));
                            mode = next;
                            failures_in_mode = 0;
                            cutbacks = cutbacks.min(ctl.max_cutbacks / 2);
                            continue;
                        }
                    }
                }
                if cutbacks > ctl.max_cutbacks {
                    status = format!(
                        "stopped: step {} did not converge after {} cut-backs under {} control at λ = {:.6e} \
                         (load {:.6e} N); last failure: {failure}",
                        step + 1,
                        ctl.max_cutbacks,
                        mode.name(),
                        state.lambda,
                        records.last().map_or(0.0, |r| r.load_n)
                    );
                    break;
                }
                match mode {
                    Mode::Load => sizes.load *= 0.5,
                    Mode::Displacement => eta_master *= 0.5,
                    Mode::Indirect => sizes.eta *= 0.5,
                    Mode::Dissipation => sizes.tau *= 0.5,
                }
            }
        }
    }
    Ok(PathOutcome {
        records,
        status,
        completed,
        peak_step,
        newton_iterations,
        first_softening,
        first_full_crack,
        first_full_crack_positions: first_full_positions,
        counts_at_peak,
        cutbacks: cutbacks_total,
        mode_switches,
        initial_platen_rate: platen_rate,
        initial_monitor_rate: monitor_rate,
    })
}

/// Targets of the controlled quantity visited in order (cyclic loading).
struct Schedule {
    targets: Vec<f64>,
    next: usize,
}

impl Schedule {
    /// The signed increment of a displacement-type step: towards the next scheduled target (landing on it),
    /// or `size` in the loading direction `sign` without a schedule. Also returns the index of the next
    /// target once this step has converged.
    fn increment(&self, now: f64, size: f64, sign: f64) -> (f64, usize) {
        let mut next = self.next;
        while let Some(&t) = self.targets.get(next) {
            let gap = t - now;
            if gap.abs() <= 1e-12 * t.abs().max(size) {
                next += 1;
                continue;
            }
            if gap.abs() <= size {
                return (gap, next + 1);
            }
            return (size * gap.signum(), next);
        }
        if self.targets.is_empty() {
            (sign * size, next)
        } else {
            (0.0, next)
        }
    }
}

fn fallback_mode(monitor: &Option<Vec<f64>>, master: &Option<Vec<f64>>) -> Mode {
    if monitor.is_some() {
        Mode::Indirect
    } else if master.is_some() {
        Mode::Displacement
    } else {
        Mode::Load
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The smallest load factor at which an interface point of the elastic response `λ d_f` reaches its
/// strength (∞ without cohesive laws). Bisection on the law's own elastic/inelastic decision.
fn first_yield(
    model: &Model,
    committed: &[[GbkState; 2]],
    system: &System,
    d_f: &[f64],
    base: &State,
) -> f64 {
    use rayon::prelude::*;
    let mut u_f = vec![0.0; 2 * model.nodes()];
    model.dofs.expand(d_f, &mut u_f);
    // remove the fixed values: the response to f̂ is homogeneous
    for (u, s) in u_f.iter_mut().zip(&model.dofs.slots) {
        if matches!(s, crate::model::DofSlot::Fixed(_)) {
            *u = 0.0;
        }
    }
    let u0 = &system.u_full;
    let _ = base;
    (0..model.mesh.interfaces.len())
        .into_par_iter()
        .map(|i| {
            if !matches!(model.laws[i], InterfaceLaw::Gbk(_)) {
                return f64::INFINITY;
            }
            let f = &model.mesh.interfaces[i];
            let r = model.frames[i].rotation();
            let mut best = f64::INFINITY;
            for k in 0..2 {
                let (a, b) = (f.nodes[k], f.nodes[2 + k]);
                let j0 = r * nalgebra::Vector2::new(
                    u0[2 * b] - u0[2 * a],
                    u0[2 * b + 1] - u0[2 * a + 1],
                );
                let jf = r * nalgebra::Vector2::new(
                    u_f[2 * b] - u_f[2 * a],
                    u_f[2 * b + 1] - u_f[2 * a + 1],
                );
                if jf.norm() == 0.0 {
                    continue;
                }
                let inelastic = |lam: f64| {
                    model.laws[i]
                        .update(&committed[i][k], j0 + jf * lam)
                        .map_or(true, |r| r.regime != Regime::Elastic)
                };
                // bracket
                let mut hi = 1.0;
                let mut n = 0;
                while !inelastic(hi) && n < 200 {
                    hi *= 2.0;
                    n += 1;
                }
                if n == 200 {
                    continue;
                }
                let mut lo = 0.0;
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if inelastic(mid) {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                best = best.min(lo);
            }
            best
        })
        .reduce(|| f64::INFINITY, f64::min)
}
