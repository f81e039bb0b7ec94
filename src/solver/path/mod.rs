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

mod accuracy;
mod first_yield;
mod ledger;
mod plan;
mod predictor;
mod record;
mod relax;
mod rescue;
mod setup;
mod sizes;
mod step_loop;
mod stop;
mod switching;

use first_yield::first_yield;
use ledger::{relative_imbalance, stored, Ledger};
use plan::{Plan, Schedule};
use relax::Relaxing;
use sizes::Sizes;

pub use accuracy::{JUMP_INCREMENT_RATIO, JUMP_UNRESOLVED_RATIO};
pub use relax::*;
pub use rescue::*;
pub use stop::STALL_STEPS;
pub use switching::{default_dissipation_threshold, DISSIPATION_THRESHOLD_FRACTION};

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

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
