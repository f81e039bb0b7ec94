//! Energy accuracy of a converged step: the allowance, retries, jumps and unresolved imbalances.

use super::Mode;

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

/// Most retries of one step that the energy accuracy control rejects; beyond, the step is committed as an
/// unresolved jump or the run stops.
pub const ACCURACY_RETRIES: usize = 12;

/// The energy accuracy control of one step: its rejections so far (reset by a committed step).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Accuracy {
    /// Retries of this step after a rejection.
    pub(super) retries: usize,
    /// (mode, increment, |imbalance| in J) of the step's last rejection.
    last_rejection: Option<(Mode, f64, f64)>,
    /// (increment, |imbalance| in J) of the step's first rejection.
    first_rejection: Option<(f64, f64)>,
}

/// What the energy accuracy control makes of a converged attempt.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Verdict {
    /// Accurate: commit it.
    Accept,
    /// Too inaccurate: retry with the step scaled by `factor`.
    Retry { factor: f64 },
    /// An equilibrium jump at the held control ([`JUMP_INCREMENT_RATIO`]): commit it as a relaxation step.
    Jump,
    /// Still inaccurate after the retries, but an equilibrium jump no smaller step removes
    /// ([`JUMP_UNRESOLVED_RATIO`]): commit it and list it; `first` is the increment first rejected.
    Unresolved { first: f64 },
    /// Still inaccurate after the retries: stop.
    Reject,
}

/// The imbalance (J) a step may leave: `energy_tolerance · max(ΔD, D/50)` (`dd` the step's dissipation,
/// `dissipated` the path's), plus round-off `1e-7 (|W| + |ΔW|)` (`work` the path's external work, `dw`
/// the step's). Elastic steps too: the trapezoid rule is inexact across a contact kink.
pub(super) fn allowed(tolerance: f64, dd: f64, dissipated: f64, work: f64, dw: f64) -> f64 {
    tolerance * dd.max(dissipated / 50.0) + 1e-7 * (work.abs() + dw.abs())
}

impl Accuracy {
    /// Judges a converged attempt under `mode` of increment `size` with imbalance `error` against
    /// `allowed` (J); `jumps`: whether a jump may be taken as a relaxation step (`control.relaxation`,
    /// and not already relaxing).
    pub(super) fn judge(
        &mut self,
        mode: Mode,
        size: f64,
        error: f64,
        allowed: f64,
        jumps: bool,
    ) -> Verdict {
        let jump = error > allowed
            && jumps
            && self.last_rejection.is_some_and(|(m, s, e)| {
                m == mode && size <= JUMP_INCREMENT_RATIO * s && error.abs() >= 0.5 * e
            });
        if jump {
            return Verdict::Jump;
        }
        if error.abs() <= allowed {
            return Verdict::Accept;
        }
        self.last_rejection = Some((mode, size, error.abs()));
        let (first, first_error) = *self.first_rejection.get_or_insert((size, error.abs()));
        if self.retries < ACCURACY_RETRIES {
            self.retries += 1;
            return Verdict::Retry {
                factor: (0.9 * (allowed / error.abs()).sqrt()).clamp(0.1, 0.7),
            };
        }
        if size <= JUMP_UNRESOLVED_RATIO * first && error.abs() >= 0.5 * first_error {
            Verdict::Unresolved { first }
        } else {
            Verdict::Reject
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_allowance_follows_the_dissipation_with_a_floor_of_the_path() {
        // ΔD dominates; D/50 dominates; round-off only for an elastic step
        assert!((allowed(4e-3, 1.0, 10.0, 0.0, 0.0) - 4e-3).abs() < 1e-18);
        assert!((allowed(4e-3, 0.1, 100.0, 0.0, 0.0) - 8e-3).abs() < 1e-18);
        assert!((allowed(4e-3, 0.0, 0.0, 3.0, -1.0) - 4e-7).abs() < 1e-21);
    }

    #[test]
    fn a_relaxation_step_whose_imbalance_stays_as_gamma_grows_is_unresolved_not_rejected() {
        // the caller judges a relaxation step by its pseudo-time step 1/γ, and a retry divides γ by the
        // factor: the increment shrinks as for an ordinary step
        let mut a = Accuracy::default();
        let mut gamma = 1e-2;
        let verdict = loop {
            match a.judge(Mode::Indirect, 1.0 / gamma, -1.08, 1.0, false) {
                Verdict::Retry { factor } => gamma /= factor,
                v => break v,
            }
        };
        assert_eq!(verdict, Verdict::Unresolved { first: 1e2 });
        // judged by γ itself, which grows, the same imbalance stopped the run
        let mut a = Accuracy::default();
        let mut gamma = 1e-2;
        let verdict = loop {
            match a.judge(Mode::Indirect, gamma, -1.08, 1.0, false) {
                Verdict::Retry { factor } => gamma /= factor,
                v => break v,
            }
        };
        assert_eq!(verdict, Verdict::Reject);
    }

    #[test]
    fn an_inaccurate_step_is_retried_smaller_then_stops_the_run() {
        let mut a = Accuracy::default();
        assert_eq!(
            a.judge(Mode::Indirect, 1.0, 0.5, 1.0, true),
            Verdict::Accept
        );
        // four times the allowance: 0.9 √(1/4) = 0.45
        let Verdict::Retry { factor } = a.judge(Mode::Indirect, 1.0, 4.0, 1.0, false) else {
            panic!("not retried")
        };
        assert!((factor - 0.45).abs() < 1e-15);
        // far beyond: clamped to 0.1; barely beyond: 0.7
        assert_eq!(
            a.judge(Mode::Indirect, 0.45, 1e6, 1.0, false),
            Verdict::Retry { factor: 0.1 }
        );
        assert_eq!(
            a.judge(Mode::Indirect, 0.045, 1.01, 1.0, false),
            Verdict::Retry { factor: 0.7 }
        );
        while a.retries < ACCURACY_RETRIES {
            assert!(matches!(
                a.judge(Mode::Indirect, 0.5, 4.0, 1.0, false),
                Verdict::Retry { .. }
            ));
        }
        // the imbalance shrank with the increment (not unresolved): the run stops
        assert_eq!(
            a.judge(Mode::Indirect, 0.5, 1.5, 1.0, false),
            Verdict::Reject
        );
    }

    #[test]
    fn an_imbalance_that_does_not_shrink_with_the_increment_is_a_jump() {
        // with jumps allowed: the second rejection at a fifth of the increment, the imbalance not halved
        let mut a = Accuracy::default();
        assert!(matches!(
            a.judge(Mode::Indirect, 1.0, 3.0, 1.0, true),
            Verdict::Retry { .. }
        ));
        assert_eq!(a.judge(Mode::Indirect, 0.2, 2.0, 1.0, true), Verdict::Jump);
        // not under another mode, not with a halved imbalance, not for a negative imbalance
        assert!(matches!(
            a.judge(Mode::Dissipation, 0.2, 2.0, 1.0, true),
            Verdict::Retry { .. }
        ));
        let mut b = Accuracy::default();
        b.judge(Mode::Indirect, 1.0, 3.0, 1.0, true);
        assert!(matches!(
            b.judge(Mode::Indirect, 0.2, 1.4, 1.0, true),
            Verdict::Retry { .. }
        ));
        let mut c = Accuracy::default();
        c.judge(Mode::Indirect, 1.0, -3.0, 1.0, true);
        assert!(matches!(
            c.judge(Mode::Indirect, 0.2, -3.0, 1.0, true),
            Verdict::Retry { .. }
        ));
        // without jumps (relaxation off), the retries run out and the step, its imbalance unchanged over
        // a fiftyfold smaller increment, is committed as unresolved
        let mut d = Accuracy::default();
        let mut size = 1.0;
        while let Verdict::Retry { factor } = d.judge(Mode::Indirect, size, 3.0, 1.0, false) {
            size *= factor;
        }
        assert!(size <= JUMP_UNRESOLVED_RATIO);
        assert_eq!(d.retries, ACCURACY_RETRIES);
        assert_eq!(
            d.judge(Mode::Indirect, size, 3.0, 1.0, false),
            Verdict::Unresolved { first: 1.0 }
        );
    }
}
