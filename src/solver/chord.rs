//! When a Newton correction may reuse the last factorisation (a chord correction) instead of factorising
//! the tangent of the current iterate.
//!
//! Near convergence the tangent changes little from one iterate to the next, and a correction with the
//! previous factorisation contracts the residual almost as well as a full one for the price of one
//! triangular solve. The rule: reuse while every correction of the step contracts the merit
//! `rel + |g|/scale(g)` by at least `contraction` with a full (undamped) step; a correction that does not
//! (a chord one included) sends the next one back to a fresh factorisation. The first correction of an
//! attempt always factorises (its matrix would be that of another state, or of another kind of step).
//! Only the matrix changes: the residual, the constraint and the convergence test are those of full
//! Newton, so a converged state satisfies the same tolerances.

/// The chord rule of one step's iterations ([`crate::solver::newton::System::iterate`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chord {
    /// Largest merit ratio (new/old) of a correction that lets the next one reuse the factorisation;
    /// 0 turns reuse off.
    contraction: f64,
    /// Whether the next correction reuses the last factorisation.
    reuse_next: bool,
}

impl Chord {
    /// The rule at the start of an attempt (the first correction factorises).
    pub fn new(contraction: f64) -> Self {
        Chord {
            contraction,
            reuse_next: false,
        }
    }

    /// Whether the next correction reuses the last factorisation.
    pub fn reuse(&self) -> bool {
        self.reuse_next
    }

    /// Records an accepted correction: the merit before (`before`) and after it (`after`), and whether the
    /// full correction was taken (`full`: no backtracking, no held point newly held).
    pub fn record(&mut self, before: f64, after: f64, full: bool) {
        self.reuse_next = self.contraction > 0.0
            && full
            && before > 0.0
            && after.is_finite()
            && after <= self.contraction * before;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reuse_follows_the_contraction_of_the_last_full_correction() {
        let mut c = Chord::new(0.25);
        assert!(!c.reuse(), "the first correction factorises");
        c.record(1e-3, 1e-4, true);
        assert!(c.reuse(), "contracted by 10 with a full step");
        c.record(1e-4, 5e-5, true);
        assert!(!c.reuse(), "contracted by 2 only: factorise again");
        c.record(1e-4, 1e-6, false);
        assert!(!c.reuse(), "a damped correction: factorise again");
        c.record(1e-4, f64::NAN, true);
        assert!(!c.reuse());
        c.record(0.0, 0.0, true);
        assert!(!c.reuse(), "nothing to contract");
    }

    #[test]
    fn a_zero_contraction_turns_reuse_off() {
        let mut c = Chord::new(0.0);
        c.record(1.0, 0.0, true);
        assert!(!c.reuse());
    }
}
