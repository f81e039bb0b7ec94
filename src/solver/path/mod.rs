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
use super::newton::{
    norm, Converged, LinearSystem, NewtonFailure, NewtonSettings, State, StepKind, System,
};
use super::singular::{diagnose, Diagnosis};
use crate::case::{ControlMode, ControlSpec, StopSpec};
use crate::law::gbk::GbkState;
use crate::model::Model;

mod accuracy;
mod converged;
mod failed;
mod first_yield;
mod ledger;
mod outcome;
mod plan;
mod predictor;
mod record;
mod relax;
mod setup;
mod sizes;
mod step_loop;
mod stop;
mod switching;

use ledger::Ledger;
use plan::{Controls, Schedule};
use record::{Counters, Milestones};
use relax::Relaxations;
use sizes::Sizes;
use switching::Switching;

pub use accuracy::{JUMP_INCREMENT_RATIO, JUMP_UNRESOLVED_RATIO};
pub use outcome::{Outcome, StopReason, StopRule};
pub use relax::{
    relaxation_kick, RelaxCycle, RelaxProgress, RELAX_AFTER_ATTEMPTS, RELAX_GAMMA_EASE,
    RELAX_GAMMA_MAX, RELAX_GAMMA_START, RELAX_GAMMA_STIFFEN, RELAX_KICK_DAMPING_SHARE,
    RELAX_MAX_IN_A_ROW, RELAX_MAX_STEPS, RELAX_STALL_STEPS,
};
pub use stop::STALL_STEPS;
pub use switching::{default_dissipation_threshold, DISSIPATION_THRESHOLD_FRACTION};

/// One converged step (a row of `path.csv`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StepRecord {
    pub step: usize,
    pub lambda: f64,
    /// Force of the load platen along its reference force (N); λ·|f̂| when no platen is loaded.
    pub load_n: f64,
    /// The control of the step: a mode, or a relaxation step (`control_mode` in `path.csv`).
    pub control_mode: StepControl,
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
        self.control_mode == StepControl::Relaxation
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
    /// The step whose first linear system this observer wants ([`Observer::linear_system`]), if any.
    fn linear_system_step(&self) -> Option<usize> {
        None
    }
    /// Receives the linear system of the first Newton iteration of the first attempt at the step
    /// [`Observer::linear_system_step`] named (`K_T` at the predictor, `[f̂ | r]`, `[d_f | d_r]`).
    fn linear_system(&mut self, _step: usize, _system: &LinearSystem) -> std::io::Result<()> {
        Ok(())
    }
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
    /// How the run ended; its text (`"completed"` or `"stopped: <reason>"`) is the status of summary.json.
    pub end: Outcome,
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

impl PathOutcome {
    /// Whether the run completed (a stop rule or the last target), rather than stopped.
    pub fn completed(&self) -> bool {
        self.end.completed()
    }

    /// The status line of summary.json and the report: `"completed"` or `"stopped: <reason>"`.
    pub fn status(&self) -> String {
        self.end.to_string()
    }
}

/// The control of a converged step, written as `control_mode` in `path.csv`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepControl {
    /// An equilibrium step under the constraint of `Mode`.
    Mode(Mode),
    /// A relaxation step ([`RELAX_AFTER_ATTEMPTS`]) or a jump taken as one ([`JUMP_INCREMENT_RATIO`]).
    Relaxation,
    /// The last step of a relaxation, counted as an equilibrium (`control.relaxed_equilibria`).
    Relaxed,
}

impl StepControl {
    /// The text of `path.csv`: the mode's name, or `relaxation`.
    pub fn name(self) -> &'static str {
        match self {
            StepControl::Mode(m) => m.name(),
            StepControl::Relaxation => "relaxation",
            StepControl::Relaxed => "relaxed",
        }
    }
}

impl std::fmt::Display for StepControl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// Compares with the text of `path.csv` (`"load"`, …, `"relaxation"`).
impl PartialEq<&str> for StepControl {
    fn eq(&self, other: &&str) -> bool {
        self.name() == *other
    }
}

impl serde::Serialize for StepControl {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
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

/// The path-following run: the committed history and the policies that drive it.
struct Runner<'m, 'o> {
    model: &'m Model,
    ctl: &'m ControlSpec,
    stop: &'m StopSpec,
    system: System<'m>,
    observer: &'o mut dyn Observer,
    committed: Vec<[GbkState; 2]>,
    state: State,
    ledger: Ledger,
    /// Cumulative dissipation of every interface (J).
    interface_dissipation: Vec<f64>,
    records: Vec<StepRecord>,
    /// The control mode and `auto` switching ([`switching`]).
    switching: Switching,
    /// Step sizes per mode ([`sizes`]).
    sizes: Sizes,
    schedule: Schedule,
    /// What the constraints prescribe: platen, monitor, their vectors and signs ([`plan`]).
    controls: Controls,
    /// Load factor of the first yield along the elastic response ([`first_yield`]).
    lambda_yield: f64,
    target_lambda: Option<f64>,
    has_cohesive: bool,
    /// Increment (Δa, Δλ, ΔD) of the last converged step: the secant predictor of dissipation control.
    last_increment: Option<(Vec<f64>, f64, f64)>,
    /// Peak and first cracks ([`record`]).
    milestones: Milestones,
    counters: Counters,
    /// Relaxation steps ([`relax`]).
    relax: Relaxations,
    /// The conditioning of the initial tangent, kept when it is poor enough to explain a failure
    /// ([`crate::solver::singular::CONDITION_WARNED`]).
    diagnosis: Option<Diagnosis>,
    /// Initial tangent rates: platen displacement and monitor per unit λ (m).
    platen_rate: Option<f64>,
    monitor_rate: Option<f64>,
}

/// Runs the path-following analysis of `model`.
pub fn run_path(
    model: &Model,
    settings: &PathSettings,
    observer: &mut dyn Observer,
) -> Result<PathOutcome, PathError> {
    let mut runner = Runner::new(model, settings, observer)?;
    runner.initial()?;
    let end = runner.run()?;
    Ok(runner.outcome(end))
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
