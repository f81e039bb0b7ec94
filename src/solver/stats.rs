//! The linear-algebra counters and times of a run, read off the solver at once (summary.json carries them).

use super::newton::System;
use serde::Serialize;

/// Counters and cumulative times of [`System`] over a run, failed attempts included.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SolverStats {
    /// Stored entries of the tangent's pattern.
    pub nonzeros: usize,
    /// Numeric factorisations of the iteration matrix.
    pub factorisations: usize,
    /// Newton corrections solved with the last factorisation instead of a new one (`solver::chord`).
    pub chord_solves: usize,
    /// Tangents the multifrontal LU refused (a weak pivot inside a supernode) and faer's LU factorised
    /// (`linsolve::frontal`).
    pub lu_fallbacks: usize,
    /// Iterative refinement steps on multifrontal LU solutions (a backward error above 1e-14).
    pub lu_refinements: usize,
    /// Point-steps in which a fully damaged point kept its secant tangent after flipping between pieces
    /// of its law (`solver::newton::FREEZE_SECANT_AFTER_FLIPS`).
    pub frozen_secant_points: usize,
    /// Held points released because they overshot their strength surface at convergence
    /// (`control.release_held`, `solver::held`).
    pub held_released_points: usize,
    /// Share of the multifrontal elimination work (flops) that partial refactorisation kept from the
    /// previous factorisation (`linsolve::partial`; 0 when the blocks are not kept or no LU was made).
    pub factor_work_kept: f64,
    /// Time in law updates and assembly, and in factorisations and solves (s).
    pub assembly_s: f64,
    pub factorisation_s: f64,
}

impl System<'_> {
    /// The solver's counters and times so far.
    pub fn stats(&self) -> SolverStats {
        SolverStats {
            nonzeros: self.assembler.nnz(),
            factorisations: self.factorisations,
            chord_solves: self.chord_solves,
            lu_fallbacks: self.lu.frontal_refusals(),
            lu_refinements: self.lu.refinements(),
            factor_work_kept: self.lu.frontal_kept_share().unwrap_or(0.0),
            frozen_secant_points: self.frozen_secants,
            held_released_points: self.points_released,
            assembly_s: self.time_assembly,
            factorisation_s: self.time_factor,
        }
    }
}
