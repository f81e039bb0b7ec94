//! Energy accuracy of a converged step: jumps and unresolved imbalances.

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
