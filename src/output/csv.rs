//! `path.csv`: one row per converged step (columns in docs/outputs.md), written atomically.
//!
//! Columns: `step, lambda, load_N, control_mode, platen_disp_m, monitor_m, dissipated_J, external_work_J,
//! stored_J, iterations, step_size, cracked_interfaces, softening_interfaces, cracked_tension, cracked_shear,
//! energy_imbalance_rel, relaxation_J`. Units in the names; `step_size` is in the unit of its control mode
//! (λ, m or J; the damping γ for `control_mode = relaxation`, a step that is not an equilibrium).
//! `relaxation_J`: cumulative energy absorbed by the damping of relaxation steps.

use crate::output::atomic::write_atomic;
use crate::solver::path::StepRecord;
use std::path::Path;

/// The header row of `path.csv`.
pub const PATH_HEADER: &str = "step,lambda,load_N,control_mode,platen_disp_m,monitor_m,dissipated_J,external_work_J,\
stored_J,iterations,step_size,cracked_interfaces,softening_interfaces,cracked_tension,cracked_shear,energy_imbalance_rel,relaxation_J";

/// Writes all records to `path` (temporary file, then rename).
pub fn write_path_csv(path: &Path, records: &[StepRecord]) -> std::io::Result<()> {
    write_atomic(path, |w| {
        writeln!(w, "{PATH_HEADER}")?;
        for r in records {
            writeln!(
                w,
                "{},{:.17e},{:.17e},{},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{},{:.6e},{},{},{},{},{:.6e},{:.17e}",
                r.step,
                r.lambda,
                r.load_n,
                r.control_mode,
                r.platen_disp_m,
                r.monitor_m,
                r.dissipated_j,
                r.external_work_j,
                r.stored_j,
                r.iterations,
                r.step_size,
                r.cracked_interfaces,
                r.softening_interfaces,
                r.cracked_tension,
                r.cracked_shear,
                r.energy_imbalance_rel,
                r.relaxation_j
            )?;
        }
        Ok(())
    })
    .map_err(std::io::Error::other)
}
