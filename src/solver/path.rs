//! Path following: steps, automatic switching of the constraint, step-size adaptation, cut-back with full
//! roll-back of history, stop rules and the energy ledger.
//!
//! Committed history changes only after a converged step; a failed or rejected step leaves it bit-identical
//! (the trial state is a separate copy). The energy ledger per step: external work by the trapezoid rule over
//! node DOFs, `ΔW = ½ (f_n + f_{n+1})·(u_{n+1} − u_n)` with the (equilibrated) internal forces, stored energy
//! (bulk + interfaces) and dissipated energy `Σ w ΔD` of the law. The implicit law update integrates the
//! dissipation to first order in the step, so a converged step whose own imbalance `ΔW − ΔS − ΔD` exceeds
//! `energy_tolerance · max(ΔD, D/50)` is rejected and retried smaller: accuracy is part of convergence.
//!
//! `auto` mode: load control while every point is elastic; indirect displacement control on the case's monitor
//! (else displacement control of the load platen) from the first inelastic step, or when load steps fail
//! (a limit point); dissipation control once a step dissipates more than a threshold; back to displacement-type
//! control when dissipation stalls or its constraint turns singular (everything softened).

use super::control::{Constraint, Mode};
use super::newton::{norm, Converged, NewtonFailure, NewtonSettings, Relaxation, State, System};
use super::singular::{diagnose, Diagnosis};
use crate::case::{ControlMode, ControlSpec, StopSpec};
use crate::cracks::{
    centroid_of, crack_counts, interface_cracked, interface_midpoint, interface_mode, loading_axis,
    main_crack,
};
use crate::law::gbk::{gbk_elastic, gbk_yield, GbkState, Regime};
use crate::model::{DofSlot, InterfaceLaw, Model};
use nalgebra::Vector2;
use rayon::prelude::*;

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
    /// Interfaces with both points cracked (tensile strength exhausted, see [`crate::cracks`]).
    pub cracked_interfaces: usize,
    /// Interfaces with at least one point softened (κ > 0).
    pub softening_interfaces: usize,
    /// Cracked interfaces classified as tension (κ_n ≥ κ_s) and shear failures.
    pub cracked_tension: usize,
    pub cracked_shear: usize,
    /// `(W − stored − dissipated − relaxation) / max(W, stored + dissipated + relaxation)`.
    pub energy_imbalance_rel: f64,
    /// Energy absorbed by the damping of relaxation steps, cumulative (J; [`RELAX_AFTER_ATTEMPTS`]).
    pub relaxation_j: f64,
}

impl StepRecord {
    /// Whether this step is a relaxation step (`control_mode = "relaxation"`: damped, not an equilibrium,
    /// except the last of a relaxation).
    pub fn is_relaxation(&self) -> bool {
        self.control_mode == "relaxation"
    }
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
    /// Mean position of the interfaces concerned (m).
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
    /// Positions (m) of the first cracked interfaces.
    pub first_full_crack_positions: Vec<[f64; 2]>,
    /// Counts at the peak step: (cracked tension, cracked shear, softening).
    pub counts_at_peak: (usize, usize, usize),
    /// Failed step attempts that were cut back.
    pub cutbacks: usize,
    /// Converged steps rejected by the energy-accuracy test and retried smaller.
    pub accuracy_rejections: usize,
    /// Steps accepted on the secondary (loose) tolerance.
    pub loose_steps: usize,
    /// Point-steps held elastic by Newton's method (a point alternating between loading and unloading),
    /// summed over the steps, and the number of steps with any.
    pub held_points: usize,
    pub held_steps: usize,
    /// Steps taken as rescue steps ([`RESCUE_AFTER_ATTEMPTS`]).
    pub rescue_steps: Vec<usize>,
    /// Relaxation steps ([`RELAX_AFTER_ATTEMPTS`]).
    pub relaxation_steps: Vec<usize>,
    /// Steps committed although the energy accuracy control rejected them: equilibrium jumps whose
    /// imbalance did not shrink with the increment ([`JUMP_UNRESOLVED_RATIO`]).
    pub accuracy_unresolved_steps: Vec<usize>,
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

/// Prescribed increments per mode, adapted independently (λ, m, m, J).
#[derive(Clone, Copy, Debug)]
struct Sizes {
    load: f64,
    monitor: f64,
    platen: f64,
    dissipation: f64,
}

impl Sizes {
    fn get(&self, mode: Mode) -> f64 {
        match mode {
            Mode::Load => self.load,
            Mode::Indirect => self.monitor,
            Mode::Displacement => self.platen,
            Mode::Dissipation => self.dissipation,
        }
    }

    /// Cuts the size of `mode` to `factor` × the increment `attempted` (when a control target clamped the
    /// attempt below the size, cutting the size alone would retry the very same increment).
    fn cut_below(&mut self, mode: Mode, attempted: f64, factor: f64) {
        let size = self.get(mode);
        if attempted < size {
            self.scale(mode, attempted / size);
        }
        self.scale(mode, factor);
    }

    fn scale(&mut self, mode: Mode, factor: f64) {
        match mode {
            Mode::Load => self.load *= factor,
            Mode::Indirect => self.monitor *= factor,
            Mode::Displacement => self.platen *= factor,
            Mode::Dissipation => self.dissipation *= factor,
        }
    }
}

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

/// With `control.relaxation`: failed attempts at one step after which the structure is relaxed instead.
/// Where Newton's method cannot converge under any control mode however small the increment — a
/// bifurcation of the process zone, dozens of points switching between loading and unloading — there is
/// no equilibrium near the committed one that the iteration can find: the structure snaps. A relaxation
/// holds the control quantity (the failing mode's platen or monitor displacement, else the fallback's),
/// advanced once by that mode's increment as cut back by the failures, and takes backward-Euler steps of
/// the damped equilibrium `f_ext − f_int(a) = γ C (a − a_n)` (`newton::Relaxation`; `C` the elastic tangent, stiffness-proportional
/// damping): the damping makes the iteration matrix `K_T + γ C` positive definite, so each step converges,
/// and the structure moves to the next equilibrium at the held control value, as a closed-loop test snaps
/// through. `γ` starts at [`RELAX_GAMMA_START`] and is multiplied by [`RELAX_GAMMA_EASE`] after a converged
/// step and by [`RELAX_GAMMA_STIFFEN`] after a failed one. The relaxation ends when the damping force
/// `γ C (a − a_n)` — the out-of-balance force of the state — falls below the loose tolerance: an
/// equilibrium again. The work of the damping force is energy the snap releases beyond what the cracks
/// dissipate, booked in the ledger (`relaxation_J` in path.csv, `relaxation_dissipated_J` in summary.json);
/// the relaxation steps are `control_mode = relaxation` in path.csv and listed in summary.json
/// (`relaxation_steps`).
pub const RELAX_AFTER_ATTEMPTS: usize = 6;
/// The damping `γ` of the first relaxation step.
pub const RELAX_GAMMA_START: f64 = 1e-2;
/// Factor on `γ` after a relaxation step that converged within `control.optimal_iterations` (less damping:
/// longer pseudo-time steps; a slower one keeps `γ`), and after a failed one.
pub const RELAX_GAMMA_EASE: f64 = 0.5;
pub const RELAX_GAMMA_STIFFEN: f64 = 4.0;
/// Largest damping: a relaxation step that fails at it stops the run.
pub const RELAX_GAMMA_MAX: f64 = 1e6;
/// Relaxations in a row that end where they started (load factor and dissipation unchanged to 1e-9) after
/// which the run stops: the committed state is an equilibrium from which no step converges.
pub const RELAX_MAX_IN_A_ROW: usize = 3;
/// With `control.relaxation`: a converged step whose energy imbalance did not halve while its increment
/// shrank to this fraction of the previous attempt's is a **jump**: Newton converged on an equilibrium a
/// finite distance from the committed one at (almost) the same control value, where the trapezoid rule
/// for the external work cannot be exact however small the increment. The structure snapped; the step is
/// taken as a relaxation step (one that lands on an equilibrium at once), and its imbalance, when positive
/// (work in excess of what was stored and dissipated), booked as the energy the snap released
/// (`relaxation_J`), as relaxation steps book their damping.
pub const JUMP_INCREMENT_RATIO: f64 = 0.2;
/// A step still rejected by the energy accuracy control after its retries is committed only if its
/// imbalance did not shrink (stayed above half its first value) while the increment fell below this
/// fraction of its first attempt: an equilibrium jump no smaller step removes, listed in
/// `PathOutcome::accuracy_unresolved_steps`. Any other such step stops the run.
pub const JUMP_UNRESOLVED_RATIO: f64 = 2e-2;
/// Most relaxation steps of one relaxation; beyond, the run stops (no equilibrium found at that control).
pub const RELAX_MAX_STEPS: usize = 2000;
/// The progress rule of a relaxation: it stops the run when this many relaxation steps in a row have not
/// brought the out-of-balance force (the damping force `γ C (a − a_n)` relative to the load, the measure
/// that ends the relaxation at the loose tolerance) below the smallest value it had reached before. A
/// relaxation on its way to an equilibrium keeps lowering it; one wandering between damped states does not.
pub const RELAX_STALL_STEPS: usize = 200;

/// The out-of-balance record of one relaxation ([`RELAX_STALL_STEPS`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RelaxProgress {
    /// Smallest relative out-of-balance force so far, and the relaxation step that reached it.
    pub best: f64,
    pub best_step: usize,
    /// Relaxation steps observed.
    pub steps: usize,
}

impl Default for RelaxProgress {
    fn default() -> Self {
        RelaxProgress {
            best: f64::INFINITY,
            best_step: 0,
            steps: 0,
        }
    }
}

impl RelaxProgress {
    /// Records the out-of-balance `out` of the next relaxation step; returns whether the relaxation has
    /// stalled ([`RELAX_STALL_STEPS`] steps without a new smallest value).
    pub fn observe(&mut self, out: f64) -> bool {
        self.steps += 1;
        if out < self.best {
            self.best = out;
            self.best_step = self.steps;
        }
        self.steps - self.best_step >= RELAX_STALL_STEPS
    }
}

/// Default `control.dissipation_threshold`, as a fraction of the Mode-I fracture energy `GfI L t` (J) of the
/// median cohesive interface ([`default_dissipation_threshold`]).
pub const DISSIPATION_THRESHOLD_FRACTION: f64 = 1e-3;

/// The default dissipation per step (J) that switches `auto` mode to dissipation control and back:
/// [`DISSIPATION_THRESHOLD_FRACTION`] of what it takes to crack the median cohesive interface in Mode I,
/// `GfI L t`. It is set by the interfaces, not by the loading: a threshold relative to the external work
/// (the former default, 1e-4 W) is far too high in compression, where W is mostly stored elastic energy,
/// and kept a uniaxial compression test in indirect control, which stalls at the peak. `None` without
/// cohesive interfaces.
pub fn default_dissipation_threshold(model: &Model) -> Option<f64> {
    let mut energies: Vec<f64> = model
        .laws
        .iter()
        .zip(&model.frames)
        .filter_map(|(law, frame)| match law {
            InterfaceLaw::Gbk(p) => Some(p.gf_i * frame.length * model.thickness),
            _ => None,
        })
        .collect();
    if energies.is_empty() {
        return None;
    }
    let mid = energies.len() / 2;
    let (_, median, _) = energies.select_nth_unstable_by(mid, f64::total_cmp);
    Some(DISSIPATION_THRESHOLD_FRACTION * *median)
}

/// Window of the stall stop rule (`Runner::stalled`).
pub const STALL_STEPS: usize = 50;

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
            if gap.abs() <= 1e-12 * t.abs().max(now.abs()).max(f64::MIN_POSITIVE) {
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

    fn done(&self) -> bool {
        !self.targets.is_empty() && self.next >= self.targets.len()
    }
}

/// The energy ledger of the committed path.
struct Ledger {
    external_work: f64,
    dissipated: f64,
    /// Work of the damping forces of relaxation steps (J).
    relaxation: f64,
    /// The largest energy of the committed path so far, `max |W|, S + D` (J): the scale below which the
    /// relative imbalance is not measured (see [`relative_imbalance`]).
    largest_energy: f64,
    u: Vec<f64>,
    f: Vec<f64>,
}

impl Ledger {
    /// External work of the step from the committed state to the one in `system` (trapezoid rule).
    /// Summed sequentially: a parallel float sum's order (and last digit) depends on thread scheduling, and
    /// runs must be bit-reproducible.
    fn work_increment(&self, system: &System) -> f64 {
        self.f
            .iter()
            .zip(&system.f_full)
            .zip(self.u.iter().zip(&system.u_full))
            .map(|((f0, f1), (u0, u1))| 0.5 * (f0 + f1) * (u1 - u0))
            .sum()
    }
}

/// What one step attempt prescribes.
struct Plan {
    mode: Mode,
    /// Signed prescribed increment in the mode's unit.
    target: f64,
    /// Its magnitude (reported as `step_size`).
    size: f64,
    schedule_next: usize,
}

/// The path-following run: committed history, step sizes and the mode logic.
struct Runner<'m, 'o> {
    model: &'m Model,
    ctl: &'m ControlSpec,
    stop: &'m StopSpec,
    system: System<'m>,
    observer: &'o mut dyn Observer,
    committed: Vec<[GbkState; 2]>,
    state: State,
    ledger: Ledger,
    interface_dissipation: Vec<f64>,
    records: Vec<StepRecord>,
    mode: Mode,
    auto: bool,
    sizes: Sizes,
    schedule: Schedule,
    monitor: Option<usize>,
    monitor_c: Option<Vec<f64>>,
    master_c: Option<Vec<f64>>,
    platen_master: Option<u32>,
    load_platen: Option<usize>,
    /// Signs of the monitor and platen increments under increasing load.
    monitor_sign: f64,
    master_sign: f64,
    load_sign: f64,
    f_ref_norm: f64,
    lambda_yield: f64,
    target_lambda: Option<f64>,
    has_cohesive: bool,
    /// Dissipation per step (J) of `auto` switching: `control.dissipation_threshold`, else
    /// [`default_dissipation_threshold`]; infinite without cohesive interfaces (nothing dissipates).
    dissipation_threshold: f64,
    /// Steps before auto mode may enter dissipation control again after leaving it on a failure.
    dissipation_holdoff: usize,
    /// Increment (Δa, Δλ, ΔD) of the last converged step: the secant predictor of dissipation control.
    last_increment: Option<(Vec<f64>, f64, f64)>,
    peak_load: f64,
    peak_step: usize,
    peak_force_norm: f64,
    newton_iterations: usize,
    cutbacks: usize,
    accuracy_rejections: usize,
    loose_steps: usize,
    held_points: usize,
    held_steps: usize,
    first_softening: Option<FirstCrack>,
    first_full_crack: Option<FirstCrack>,
    first_full_positions: Vec<[f64; 2]>,
    counts_at_peak: (usize, usize, usize),
    mode_switches: Vec<(usize, &'static str, &'static str)>,
    platen_rate: Option<f64>,
    monitor_rate: Option<f64>,
    /// Inelastic increment (m) of every point in the last committed step.
    last_inelastic: Vec<[Vector2<f64>; 2]>,
    /// What a rescue step extrapolates: the point increments and the fallback-mode increment of the last
    /// inelastic step that made progress (increment > 1e-9 of the controlled value), or of the last rescue.
    rescue_basis: Option<(Vec<[Vector2<f64>; 2]>, f64)>,
    /// Converged steps since the last one that made progress.
    steps_without_progress: usize,
    /// The next attempt is a rescue step ([`RESCUE_AFTER_ATTEMPTS`], [`RESCUE_AFTER_CREEP`]).
    rescue_next: bool,
    /// Steps still to be taken as rescue steps without an implicit attempt first ([`RESCUE_STREAK`]).
    rescue_holdoff: usize,
    /// Length of the next rescue streak ([`RESCUE_STREAK`]).
    rescue_streak: usize,
    /// Scale of the next rescue step relative to its basis (cut by the accuracy control).
    rescue_scale: f64,
    rescue_steps: Vec<usize>,
    /// The relaxation in progress, if the structure is being relaxed.
    relax: Option<Relaxing>,
    /// Relaxations in a row that ended where they started ([`RELAX_MAX_IN_A_ROW`]).
    relaxations_in_a_row: usize,
    relaxation_steps: Vec<usize>,
    /// The conditioning of the initial tangent, kept when it is poor enough to explain a failure
    /// ([`crate::solver::singular::CONDITION_WARNED`]).
    diagnosis: Option<Diagnosis>,
    /// [`PathOutcome::accuracy_unresolved_steps`].
    accuracy_unresolved: Vec<usize>,
}

/// A relaxation in progress ([`RELAX_AFTER_ATTEMPTS`]).
struct Relaxing {
    /// The damping `γ` of the next relaxation step.
    gamma: f64,
    /// Damping force (N per equation) at the committed state: the out-of-balance the last relaxation
    /// step left; empty before the first.
    force: Vec<f64>,
    /// Relaxation steps committed so far.
    steps: usize,
    /// Load factor and dissipated energy (J) where the relaxation started.
    origin: (f64, f64),
    /// Its out-of-balance record ([`RELAX_STALL_STEPS`]).
    progress: RelaxProgress,
}

/// Runs the path-following analysis of `model`.
pub fn run_path(
    model: &Model,
    settings: &PathSettings,
    observer: &mut dyn Observer,
) -> Result<PathOutcome, PathError> {
    let mut runner = Runner::new(model, settings, observer)?;
    runner.initial()?;
    let (status, completed) = runner.run()?;
    Ok(runner.outcome(status, completed))
}

impl<'m, 'o> Runner<'m, 'o> {
    fn new(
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
        let mut system = System::new(model)?;
        system.release_held = ctl.release_held;
        Ok(Runner {
            model,
            ctl,
            stop: &settings.stop,
            system,
            observer,
            committed: vec![[GbkState::default(); 2]; model.mesh.interfaces.len()],
            state: State::zero(model),
            ledger: Ledger {
                external_work: 0.0,
                dissipated: 0.0,
                relaxation: 0.0,
                largest_energy: 0.0,
                u: Vec::new(),
                f: Vec::new(),
            },
            interface_dissipation: vec![0.0; model.mesh.interfaces.len()],
            records: Vec::new(),
            mode,
            auto: ctl.mode == ControlMode::Auto,
            sizes: Sizes {
                load: 0.0,
                monitor: 0.0,
                platen: 0.0,
                dissipation: 0.0,
            },
            schedule: Schedule {
                targets: ctl.targets.clone().unwrap_or_default(),
                next: 0,
            },
            monitor,
            monitor_c,
            master_c,
            platen_master,
            load_platen,
            monitor_sign: 1.0,
            master_sign: 1.0,
            load_sign: load_platen.map_or(1.0, |p| model.platens[p].force.signum()),
            f_ref_norm,
            lambda_yield: f64::INFINITY,
            target_lambda: ctl.target_load_factor,
            has_cohesive: model.laws.iter().any(|l| matches!(l, InterfaceLaw::Gbk(_))),
            dissipation_threshold: ctl
                .dissipation_threshold
                .or_else(|| default_dissipation_threshold(model))
                .unwrap_or(f64::INFINITY),
            dissipation_holdoff: 0,
            last_increment: None,
            peak_load: 0.0,
            peak_step: 0,
            peak_force_norm: 0.0,
            newton_iterations: 0,
            cutbacks: 0,
            accuracy_rejections: 0,
            loose_steps: 0,
            held_points: 0,
            held_steps: 0,
            first_softening: None,
            first_full_crack: None,
            first_full_positions: Vec::new(),
            counts_at_peak: (0, 0, 0),
            mode_switches: Vec::new(),
            platen_rate: None,
            monitor_rate: None,
            rescue_next: false,
            rescue_scale: 1.0,
            rescue_holdoff: 0,
            rescue_streak: RESCUE_STREAK,
            rescue_steps: Vec::new(),
            relax: None,
            relaxations_in_a_row: 0,
            relaxation_steps: Vec::new(),
            diagnosis: None,
            accuracy_unresolved: Vec::new(),
            rescue_basis: None,
            steps_without_progress: 0,
            last_inelastic: vec![[Vector2::zeros(); 2]; model.mesh.interfaces.len()],
        })
    }

    fn newton_settings(&self, mode: Mode) -> NewtonSettings {
        let force = self
            .peak_force_norm
            .max(self.f_ref_norm * self.state.lambda.abs());
        NewtonSettings {
            tolerance: self.ctl.tolerance,
            force_floor: self.ctl.force_floor * force,
            max_iterations: self.ctl.max_iterations,
            loose_tolerance: self.ctl.loose_tolerance.max(self.ctl.tolerance),
            // Only under the path-following constraints: under load or displacement control a held point
            // could carry the structure past its limit point (tests/path_following.rs shows it on the bar).
            hold_flipping_points: matches!(mode, Mode::Indirect | Mode::Dissipation),
        }
    }

    /// Initial equilibrium (constant loads, prescribed values), the elastic predictor and the first sizes.
    fn initial(&mut self) -> Result<(), PathError> {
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
                force_floor: 1e-9 * self.f_ref_norm,
                ..self.newton_settings(Mode::Load)
            };
            let mut trial = self.state.clone();
            self.system.iterate(
                &self.committed,
                &start,
                &mut trial,
                &Constraint::Load { target: 0.0 },
                &settings,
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
        let d_f = self
            .system
            .reference_response(&self.committed, &mut probe)?;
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
        self.monitor_rate = self.monitor_c.as_ref().map(|c| dot(c, &d_f));
        self.platen_rate = self.platen_master.map(|m| d_f[m as usize]);
        self.monitor_sign = self
            .monitor_rate
            .map_or(1.0, |r| if r < 0.0 { -1.0 } else { 1.0 });
        self.master_sign = self
            .platen_rate
            .map_or(1.0, |r| if r < 0.0 { -1.0 } else { 1.0 });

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
        if self.sizes.get(self.mode) == 0.0 || !self.sizes.get(self.mode).is_finite() {
            return Err(PathError::Config(format!(
                "cannot choose a first {} increment (the controlled quantity does not respond to the load); \
                 set control.initial_increment",
                self.mode.name()
            )));
        }
        let rec = self.record(0, 0, 0.0);
        self.emit(rec, false)?;
        Ok(())
    }

    /// The prescribed increment of the next attempt.
    fn plan(&self) -> Plan {
        self.plan_for(self.mode, self.sizes.get(self.mode))
    }

    /// The prescribed increment of an attempt under `mode` with step size `size`.
    fn plan_for(&self, mode: Mode, mut size: f64) -> Plan {
        let mut schedule_next = self.schedule.next;
        let target = match mode {
            Mode::Load => {
                if let Some(t) = self.target_lambda {
                    if (self.state.lambda + size - t) * size.signum() > 0.0 {
                        size = t - self.state.lambda;
                    }
                }
                size
            }
            Mode::Displacement => {
                let now = self
                    .records
                    .last()
                    .map_or(0.0, |r| r.platen_disp_m * self.load_sign);
                let (d, next) = self.schedule.increment(now, size, self.master_sign);
                schedule_next = next;
                d
            }
            Mode::Indirect => {
                let now = self.records.last().map_or(0.0, |r| r.monitor_m);
                let (d, next) = self.schedule.increment(now, size, self.monitor_sign);
                schedule_next = next;
                d
            }
            Mode::Dissipation => size,
        };
        Plan {
            mode,
            target,
            size: target.abs(),
            schedule_next,
        }
    }

    /// The main loop; returns the status line and whether the run completed.
    // The one exception to the 150-line rule: its policies (step size, energy accuracy, switching,
    // relaxation, stop rules) are still braided through this loop and are to be split into small policy
    // types of their own.
    #[allow(clippy::too_many_lines)]
    fn run(&mut self) -> Result<(String, bool), PathError> {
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
                if let Some(end) = self.ctl.relaxation_tolerance {
                    // nor less than the out-of-balance that ends the relaxation
                    settings.tolerance = settings.tolerance.min(end);
                    settings.loose_tolerance = settings.loose_tolerance.min(end);
                }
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
                    // (`control.relaxed_equilibria`: the end of a relaxation is an equilibrium to the
                    // loose tolerance, as a loosely converged step is)
                    let equilibrium =
                        relaxing.is_none() || (relaxed && self.ctl.relaxed_equilibria);
                    if relaxing.is_some() || jump {
                        rec.control_mode = if relaxing.is_some() && equilibrium {
                            "relaxed"
                        } else {
                            "relaxation"
                        };
                    }
                    let is_peak = rec.load_n > self.peak_load && equilibrium && !jump;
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
                                            self.ctl.relaxation_end()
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

    /// The starting guess of an attempt. Once the structure softens, the secant extrapolation of the last
    /// increment scaled to the prescribed one: it starts the iterations with the softening points already on
    /// their branch (a tangent predictor from the committed state sees them elastic and overshoots).
    fn predictor(&self, plan: &Plan) -> State {
        let mut trial = self.state.clone();
        let Some((da, dl, dd)) = &self.last_increment else {
            return trial;
        };
        if plan.mode == Mode::Load {
            return trial;
        }
        let previous = self.previous_increment(plan.mode);
        if *dd <= 0.0 || previous == 0.0 {
            return trial;
        }
        let s = (plan.target / previous).clamp(0.0, 2.0);
        for (a, d) in trial.a.iter_mut().zip(da) {
            *a += s * d;
        }
        trial.lambda += s * dl;
        trial
    }

    /// The last converged step's increment of the quantity `mode` prescribes (0 before the first step).
    fn previous_increment(&self, mode: Mode) -> f64 {
        let Some((da, dl, dd)) = &self.last_increment else {
            return 0.0;
        };
        match mode {
            Mode::Load => *dl,
            Mode::Dissipation => *dd,
            Mode::Indirect => self.monitor_c.as_deref().map_or(0.0, |c| dot(c, da)),
            Mode::Displacement => self.platen_master.map_or(0.0, |m| da[m as usize]),
        }
    }

    /// The plan of a rescue step: indirect control (else displacement control) with the increment of that
    /// quantity of the last step that made progress; its point increments are prescribed (IMPL-EX). `None`
    /// when there is nothing to extrapolate (no inelastic step has made progress yet).
    fn rescue_plan(&self) -> Option<Plan> {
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

    /// Makes `trial` the committed state.
    /// `rescue_target`: the prescribed increment if `trial` is a rescue step.
    fn commit(&mut self, trial: State, start: &State, dw: f64, rescue_target: Option<f64>) {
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

    /// After a committed step: whether it made progress along the fallback mode's quantity (a creeping
    /// run takes steps of 1e-40 m), and the basis of the next rescue step — this step's point increments if
    /// it is a rescue step (never a stale basis) or an inelastic step that made progress.
    fn track_progress(&mut self, rescue_target: Option<f64>) {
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

    /// Work (J) of the damping force over the relaxation step from unknowns `start` to `end`,
    /// by the trapezoid rule between the damping force left by the previous relaxation step and
    /// `force`, this step's.
    fn damping_work(&self, force: &[f64], start: &[f64], end: &[f64]) -> f64 {
        let previous = self.relax.as_ref().map_or(&[][..], |r| &r.force[..]);
        (0..start.len())
            .map(|e| {
                let before = previous.get(e).copied().unwrap_or(0.0);
                0.5 * (before + force[e]) * (end[e] - start[e])
            })
            .sum()
    }

    /// After a committed relaxation step with damping force `force`: whether the structure is in
    /// equilibrium again (the out-of-balance force below the loose tolerance), which ends the relaxation;
    /// else the damping is eased ([`RELAX_GAMMA_EASE`]) for the next step if this one took at most
    /// `optimal_iterations`.
    fn relax_done(&mut self, force: Vec<f64>, step: usize, iterations: usize) -> bool {
        self.relaxation_steps.push(step);
        let Some(relax) = &mut self.relax else {
            return false;
        };
        relax.steps += 1;
        let (steps, (lambda, dissipated)) = (relax.steps, relax.origin);

        let settings = self.newton_settings(self.mode);
        let scale = (self.state.lambda.abs() * self.f_ref_norm).max(settings.force_floor);
        let out = norm(&force) / scale.max(f64::MIN_POSITIVE);
        if out <= self.ctl.relaxation_end() {
            let moved = (self.state.lambda - lambda).abs() > 1e-9 * lambda.abs()
                || self.ledger.dissipated - dissipated > 1e-9 * dissipated.abs();
            self.relaxations_in_a_row = if moved {
                0
            } else {
                self.relaxations_in_a_row + 1
            };
            self.observer.message(&format!(
                "step {step}: relaxed to equilibrium after {steps} relaxation steps (out-of-balance {out:.2e})"
            ));
            self.relax = None;
            // the relaxation's increment is no predictor for the next step
            self.last_increment = None;
            true
        } else {
            let eased = iterations <= self.ctl.optimal_iterations;
            if let Some(relax) = &mut self.relax {
                relax.progress.observe(out);
                if eased {
                    relax.gamma *= RELAX_GAMMA_EASE;
                }
                relax.force = force;
            }
            false
        }
    }

    /// The control a relaxation holds: the failing mode's quantity when it is a displacement (the platen or
    /// the monitor), else the fallback's (dissipation cannot be held, load control would let the structure
    /// fail completely).
    fn relax_mode(&self) -> Mode {
        match self.mode {
            Mode::Displacement | Mode::Indirect => self.mode,
            Mode::Load | Mode::Dissipation => self.fallback(),
        }
    }

    /// The load of the last converged step (N), 0 before the first.
    fn last_load(&self) -> f64 {
        self.records.last().map_or(0.0, |r| r.load_n)
    }

    /// The record of the committed state.
    fn record(&self, step: usize, iterations: usize, step_size: f64) -> StepRecord {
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
    fn emit(&mut self, rec: StepRecord, is_peak: bool) -> Result<(), PathError> {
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

    /// Why the run is complete after the last step, if it is.
    fn stop_reason(&self) -> Option<String> {
        let rec = self.records.last()?;
        if self.schedule.done() {
            return Some("last control target reached".into());
        }
        if self.mode == Mode::Load {
            let t = self
                .target_lambda
                .or(if self.has_cohesive { None } else { Some(1.0) });
            if let Some(t) = t {
                if (self.state.lambda - t).abs() <= 1e-12 * t.abs().max(1.0) {
                    return Some(format!("target load factor {t} reached"));
                }
            }
        }
        if let Some(f) = self.stop.load_fraction {
            if self.peak_step < rec.step && self.peak_load > 0.0 && rec.load_n < f * self.peak_load
            {
                return Some(format!("load fell below {:.0} % of the peak", 100.0 * f));
            }
        }
        if let Some(l) = self.stop.monitor_limit {
            if rec.monitor_m.abs() >= l {
                return Some(format!("monitor reached {l:e} m"));
            }
        }
        if let Some(l) = self.stop.displacement_limit {
            if rec.platen_disp_m.abs() >= l {
                return Some(format!("platen displacement reached {l:e} m"));
            }
        }
        if let (Some(f), Some(axis)) = (self.stop.crack_span, loading_axis(self.model)) {
            let cracked: Vec<bool> = (0..self.committed.len())
                .map(|i| interface_cracked(self.model, i, &self.committed[i]))
                .collect();
            if let Some(c) = main_crack(&self.model.mesh, &cracked, axis) {
                if c.span_fraction() >= f {
                    return Some(format!(
                        "the main crack spans {:.0} % of the specimen along {} (limit {:.0} %)",
                        100.0 * c.span_fraction(),
                        c.axis,
                        100.0 * f
                    ));
                }
            }
        }
        None
    }

    /// The path has stalled when the last [`STALL_STEPS`] steps changed neither the load, nor the platen
    /// displacement, nor the monitor, nor the dissipated energy by more than 1e-9 (relative to the peak load
    /// and the largest magnitudes seen): steps shrinking geometrically without getting anywhere.
    fn stalled(&self) -> Option<String> {
        let n = self.records.len();
        if n <= STALL_STEPS {
            return None;
        }
        let window = &self.records[n - STALL_STEPS - 1..];
        let spread = |f: &dyn Fn(&StepRecord) -> f64| {
            let (lo, hi) = window
                .iter()
                .map(f)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                });
            hi - lo
        };
        let scale = |f: &dyn Fn(&StepRecord) -> f64| {
            self.records
                .iter()
                .map(|r| f(r).abs())
                .fold(0.0, f64::max)
                .max(f64::MIN_POSITIVE)
        };
        let quiet = |f: &dyn Fn(&StepRecord) -> f64| spread(f) <= 1e-9 * scale(f);
        if quiet(&|r| r.load_n)
            && quiet(&|r| r.platen_disp_m)
            && quiet(&|r| r.monitor_m)
            && quiet(&|r| r.dissipated_j)
        {
            let last = &self.records[n - 1];
            Some(format!(
                "stalled: the last {STALL_STEPS} steps changed neither load, displacement, monitor nor \
                 dissipation by 1e-9 (step {}, load {:.6e} N, last increment {:.3e})",
                last.step, last.load_n, last.step_size
            ))
        } else {
            None
        }
    }

    fn fallback(&self) -> Mode {
        if self.monitor_c.is_some() {
            Mode::Indirect
        } else if self.master_c.is_some() {
            Mode::Displacement
        } else {
            Mode::Load
        }
    }

    /// Auto mode after a converged step.
    fn switch_after_success(&mut self, step_dissipation: f64, inelastic: bool) {
        let step = self.records.len() - 1;
        let next = match self.mode {
            Mode::Load if inelastic => Some(self.fallback()).filter(|m| *m != Mode::Load),
            Mode::Indirect | Mode::Displacement
                if self.dissipation_holdoff == 0
                    && step_dissipation > self.dissipation_threshold =>
            {
                self.sizes.dissipation = step_dissipation;
                Some(Mode::Dissipation)
            }
            Mode::Dissipation if self.sizes.dissipation < self.dissipation_threshold => {
                Some(self.fallback())
            }
            _ => None,
        };
        if let Some(next) = next {
            self.switch_to(next, step, "");
        }
    }

    /// Auto mode after a failed attempt: the mode to switch to, if any.
    fn switch_after_failure(&mut self, failure: &NewtonFailure, failures: usize) -> Option<Mode> {
        let singular = matches!(failure, NewtonFailure::SingularConstraint(_));
        let next = match self.mode {
            Mode::Load if failures >= 2 => Some(self.fallback()),
            Mode::Dissipation if singular || failures >= 2 => {
                self.dissipation_holdoff = 10;
                Some(self.fallback())
            }
            Mode::Indirect | Mode::Displacement
                if failures >= 3 && self.last_increment.as_ref().is_some_and(|l| l.2 > 0.0) =>
            {
                self.sizes.dissipation = self.last_increment.as_ref().map_or(0.0, |l| l.2);
                Some(Mode::Dissipation)
            }
            _ => None,
        };
        next.filter(|m| *m != self.mode)
    }

    /// Changes the control mode; displacement-type sizes restart from the last step's increment.
    fn switch_to(&mut self, next: Mode, step: usize, why: &str) {
        let n = self.records.len();
        if n >= 2 {
            let (a, b) = (&self.records[n - 1], &self.records[n - 2]);
            match next {
                Mode::Indirect if self.mode != Mode::Load => {
                    let d = (a.monitor_m - b.monitor_m).abs();
                    if d > 0.0 {
                        self.sizes.monitor = d;
                    }
                }
                Mode::Displacement if self.mode != Mode::Load => {
                    let d = (a.platen_disp_m - b.platen_disp_m).abs();
                    if d > 0.0 {
                        self.sizes.platen = d;
                    }
                }
                _ => {}
            }
        }
        let sep = if why.is_empty() { "" } else { " " };
        self.observer.message(&format!(
            "step {step}: {} → {} control{sep}{why}",
            self.mode.name(),
            next.name()
        ));
        self.mode_switches
            .push((step, self.mode.name(), next.name()));
        self.mode = next;
    }

    fn outcome(self, status: String, completed: bool) -> PathOutcome {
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

/// The ledger's relative imbalance `(W − S − D) / max(|W|, S + D, E_max/1000)`, with `E_max` the largest
/// energy the committed path has had. The floor keeps the measure scale-free when a path returns to zero
/// energy (a load cycle back to its origin): its round-off is then measured against the energy the path
/// carried, not against zero (which gave 1.0). On a path whose energy never falls below a thousandth of
/// its largest value the floor does not act.
fn relative_imbalance(work: f64, stored: f64, dissipated: f64, largest_energy: f64) -> f64 {
    (work - stored - dissipated)
        / work
            .abs()
            .max(stored + dissipated)
            .max(1e-3 * largest_energy)
            .max(f64::MIN_POSITIVE)
}

fn stored(state: &State) -> f64 {
    state.energies.bulk + state.energies.interfaces
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The smallest load factor at which an interface point reaches its strength along the elastic response
/// `u0 + λ u_f` (∞ without cohesive laws): bisection on the yield function of the elastic trial.
fn first_yield(model: &Model, committed: &[[GbkState; 2]], u0: &[f64], d_f: &[f64]) -> f64 {
    let mut u_f = vec![0.0; 2 * model.nodes()];
    model.dofs.expand(d_f, &mut u_f);
    for (u, s) in u_f.iter_mut().zip(&model.dofs.slots) {
        if matches!(s, DofSlot::Fixed(_)) {
            *u = 0.0; // the response to f̂ is homogeneous
        }
    }
    (0..model.mesh.interfaces.len())
        .into_par_iter()
        .map(|i| {
            let InterfaceLaw::Gbk(p) = &model.laws[i] else {
                return f64::INFINITY;
            };
            let f = &model.mesh.interfaces[i];
            let r = model.frames[i].rotation();
            let jump = |u: &[f64], k: usize| {
                let (a, b) = (f.nodes[k], f.nodes[2 + k]);
                r * Vector2::new(u[2 * b] - u[2 * a], u[2 * b + 1] - u[2 * a + 1])
            };
            let mut best = f64::INFINITY;
            for k in 0..2 {
                let q = &committed[i][k];
                let (j0, jf) = (jump(u0, k), jump(&u_f, k));
                let yields =
                    |lam: f64| gbk_yield(p, gbk_elastic(p, q, j0 + jf * lam).0, q.kappa) > 0.0;
                let tf = gbk_elastic(p, q, jf).0.norm();
                if tf == 0.0 || yields(0.0) {
                    continue;
                }
                // bracket from the scale of the strength, then bisect
                let mut hi = (p.sigma_t0().min(p.c0()) / tf).max(f64::MIN_POSITIVE);
                let mut lo = 0.0;
                let mut n = 0;
                while !yields(hi) && n < 80 {
                    lo = hi;
                    hi *= 2.0;
                    n += 1;
                }
                if n == 80 {
                    continue;
                }
                for _ in 0..50 {
                    let mid = 0.5 * (lo + hi);
                    if yields(mid) {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_relative_imbalance_of_a_path_back_at_zero_is_measured_against_its_largest_energy() {
        // a monotonic path: the floor does not act
        let r = relative_imbalance(2.0, 1.0, 0.99, 2.0);
        assert!((r - (2.0 - 1.0 - 0.99) / 2.0).abs() < 1e-15, "{r}");
        // back at the origin with round-off left: against 1e-3 of the 2 J it carried, not against zero
        let r = relative_imbalance(1.4e-17, 0.0, 0.0, 2.0);
        assert!(r > 0.0 && r < 1e-13, "{r}");
        // a path that never had energy: no division by zero
        assert_eq!(relative_imbalance(0.0, 0.0, 0.0, 0.0), 0.0);
    }

    #[test]
    fn a_relaxation_that_keeps_lowering_its_out_of_balance_never_stalls() {
        let mut p = RelaxProgress::default();
        // slowly, with setbacks: a new smallest value every 150 steps
        for i in 0..3000 {
            let out = 1.0 / (1 + i / 150) as f64 + if i % 2 == 0 { 0.0 } else { 0.5 };
            assert!(!p.observe(out), "stalled at relaxation step {}", p.steps);
        }
    }

    #[test]
    fn a_relaxation_wandering_above_its_best_stalls_after_the_window() {
        let mut p = RelaxProgress::default();
        let sequence = (0..10).map(|i| 1.0 - 0.05 * i as f64); // best 0.55 at step 10
        for out in sequence {
            assert!(!p.observe(out));
        }
        let mut stalled_at = None;
        for i in 0..1000 {
            let out = 0.6 + 0.3 * ((i as f64) * 0.37).sin().abs(); // never below 0.55
            if p.observe(out) {
                stalled_at = Some(p.steps);
                break;
            }
        }
        assert_eq!(stalled_at, Some(10 + RELAX_STALL_STEPS));
        assert_eq!((p.best, p.best_step), (1.0 - 0.05 * 9.0, 10));
    }
}
