//! `summary.json`: the run's key numbers (docs/outputs.md; units in the names).
//!
//! Written at the start with `status = "running"` and rewritten at the end, atomically, so a crashed run never
//! leaves a summary that looks complete.

use crate::cracks::{DiscCracks, MainCrack};
use crate::output::atomic::write_atomic;
use crate::solver::path::FirstCrack;
use crate::solver::stats::SolverStats;
use serde::Serialize;
use std::path::Path;

/// Contents of `summary.json`.
#[allow(non_snake_case)]
#[derive(Clone, Debug, Default, Serialize)]
pub struct Summary {
    pub case: String,
    pub czfem_version: String,
    /// `"running"`, `"completed"` or `"stopped: <reason>"`.
    pub status: String,
    pub triangles: usize,
    pub interfaces: usize,
    pub nodes: usize,
    pub dofs: usize,
    pub steps: usize,
    pub newton_iterations: usize,
    /// The solver's counters and times (`solver::stats`), as fields of this object.
    #[serde(flatten)]
    pub solver: SolverStats,
    pub cutbacks: usize,
    /// Converged steps rejected by the energy-accuracy test and retried smaller.
    pub accuracy_rejections: usize,
    /// Steps accepted on the secondary Newton tolerance (`control.loose_tolerance`).
    pub loosely_converged_steps: usize,
    /// Steps in which Newton's method held points elastic (they alternated between loading and unloading),
    /// and those point-steps summed (`solver::newton::HOLD_AFTER_FLIPS`).
    pub held_elastic_steps: usize,
    pub held_elastic_points: usize,
    /// Relaxation steps (`control.relaxation`; damped steps at a held control value, not equilibria), in
    /// order, and the energy their damping absorbed (J): dissipated in the snaps they pass.
    pub relaxation_steps: Vec<usize>,
    /// Steps the energy-accuracy control rejected but that were committed because their imbalance did not
    /// shrink with the increment (a jump between equilibria at the held control; docs/solver.md).
    pub accuracy_unresolved_steps: Vec<usize>,
    pub relaxation_dissipated_J: f64,
    /// Largest load of the path (N, for the case's thickness).
    pub peak_load_N: f64,
    pub peak_step: usize,
    pub dissipated_J: f64,
    pub external_work_J: f64,
    pub stored_J: f64,
    /// Final relative energy imbalance `(W − stored − dissipated − relaxation)/W`.
    pub energy_imbalance_rel: f64,
    /// Largest |imbalance| over all steps.
    pub energy_imbalance_max_rel: f64,
    pub wall_s: f64,
    pub peak_memory_bytes: Option<u64>,
    /// `k_n h / E` range of the interfaces (the α of `stiffness = { alpha }`, docs/cohesive_law.md).
    pub interface_alpha_min: Option<f64>,
    pub interface_alpha_max: Option<f64>,
    /// `1/(1 + √3/α)` at the range ends: the predicted stiffness fraction of an all-edge mesh.
    pub predicted_stiffness_fraction_min: Option<f64>,
    pub predicted_stiffness_fraction_max: Option<f64>,
    /// Initial slope of load vs platen displacement (N/m).
    pub initial_stiffness_N_per_m: Option<f64>,
    /// Initial stiffness relative to the same mesh without interfaces (continuum) under the same loading.
    pub stiffness_ratio_to_continuum: Option<f64>,
    /// Brazilian: `E × stiffness_ratio_to_continuum`; UCS: initial axial stress / axial strain.
    pub effective_modulus_Pa: Option<f64>,
    pub brazilian_strength_Pa: Option<f64>,
    pub ucs_Pa: Option<f64>,
    /// Fully cracked interfaces at the peak and at the end, by failure mode.
    pub cracked_tension_at_peak: usize,
    pub cracked_shear_at_peak: usize,
    pub softening_at_peak: usize,
    /// Softening interfaces (κ > 0) at the peak whose inelastic jump is opening-dominated (Σκ_n ≥ Σκ_s)
    /// and slip-dominated: `cracks::softening_split` of the peak step's modes.
    pub softening_tension_at_peak: usize,
    pub softening_shear_at_peak: usize,
    pub cracked_tension_final: usize,
    pub cracked_shear_final: usize,
    pub softening_final: usize,
    /// The main crack at the end: the connected set of fully cracked interfaces reaching furthest along
    /// the loading platen's axis, with its extent and the specimen's (`cracks::main_crack`).
    pub main_crack_final: Option<MainCrack>,
    /// `[report] test = "brazilian"`: where the disc cracked (`cracks::disc_cracks`, at the end).
    pub disc_cracks: Option<DiscCracks>,
    pub first_softening: Option<FirstCrack>,
    pub first_full_crack: Option<FirstCrack>,
    /// Automatic mode switches `(step, from, to)`.
    pub mode_switches: Vec<(usize, String, String)>,
    pub warnings: Vec<String>,
}

impl Summary {
    /// Writes the summary as pretty JSON (temporary file, then rename).
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        write_atomic(path, |w| w.write_all(text.as_bytes())).map_err(std::io::Error::other)
    }
}

/// Peak resident memory of this process (bytes), from `/proc/self/status` where available.
pub fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
