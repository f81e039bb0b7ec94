//! Step sizes: the prescribed increment of every control mode, adapted and cut back independently.

use super::Mode;

/// Prescribed increments per mode, adapted independently (λ, m, m, J).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Sizes {
    pub(super) load: f64,
    pub(super) monitor: f64,
    pub(super) platen: f64,
    pub(super) dissipation: f64,
}

impl Sizes {
    pub(super) fn get(&self, mode: Mode) -> f64 {
        match mode {
            Mode::Load => self.load,
            Mode::Indirect => self.monitor,
            Mode::Displacement => self.platen,
            Mode::Dissipation => self.dissipation,
        }
    }

    /// Cuts the size of `mode` to `factor` × the increment `attempted` (when a control target clamped the
    /// attempt below the size, cutting the size alone would retry the very same increment).
    pub(super) fn cut_below(&mut self, mode: Mode, attempted: f64, factor: f64) {
        let size = self.get(mode);
        if attempted < size {
            self.scale(mode, attempted / size);
        }
        self.scale(mode, factor);
    }

    pub(super) fn scale(&mut self, mode: Mode, factor: f64) {
        match mode {
            Mode::Load => self.load *= factor,
            Mode::Indirect => self.monitor *= factor,
            Mode::Displacement => self.platen *= factor,
            Mode::Dissipation => self.dissipation *= factor,
        }
    }
}

/// The factor on the size of the next step after a converged one: the iteration rule (halving for every 4
/// iterations above `optimal`, doubling at most, a quarter at least), and no faster growth than the energy
/// accuracy allows (`0.8 √(allowed/|error|)`, not below one half).
pub(super) fn growth(iterations: usize, optimal: usize, error: f64, allowed: f64) -> f64 {
    let mut factor = 0.5f64
        .powf((iterations as f64 - optimal as f64) / 4.0)
        .clamp(0.25, 2.0);
    if error.abs() > 0.0 && allowed > 0.0 {
        factor = factor.min((0.8 * (allowed / error.abs()).sqrt()).max(0.5));
    }
    factor
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clamped_attempt_is_cut_from_what_was_attempted() {
        let mut s = Sizes {
            load: 0.1,
            monitor: 1e-6,
            platen: 2e-6,
            dissipation: 1e-3,
        };
        // a control target clamped the attempt to 4e-7 < 1e-6: the cut acts on 4e-7
        s.cut_below(Mode::Indirect, 4e-7, 0.5);
        assert!((s.monitor - 2e-7).abs() < 1e-22, "{}", s.monitor);
        // an unclamped attempt: the size itself is halved; the other modes keep theirs
        s.cut_below(Mode::Displacement, 2e-6, 0.5);
        assert_eq!((s.platen, s.load, s.dissipation), (1e-6, 0.1, 1e-3));
        assert_eq!(s.get(Mode::Dissipation), 1e-3);
        s.scale(Mode::Load, 3.0);
        assert!((s.get(Mode::Load) - 0.3).abs() < 1e-15);
    }

    #[test]
    fn steps_grow_when_newton_is_fast_and_shrink_when_slow_or_inaccurate() {
        // at the optimal count: unchanged; 4 fewer: doubled; 4 more: halved; far off: clamped
        assert_eq!(growth(5, 5, 0.0, 1.0), 1.0);
        assert_eq!(growth(1, 5, 0.0, 1.0), 2.0);
        assert_eq!(growth(9, 5, 0.0, 1.0), 0.5);
        assert_eq!(growth(25, 5, 0.0, 1.0), 0.25);
        assert_eq!(growth(0, 25, 0.0, 1.0), 2.0);
        // an imbalance at the allowance caps the growth at 0.8, a larger one at one half
        assert!((growth(1, 5, 1.0, 1.0) - 0.8).abs() < 1e-15);
        assert_eq!(growth(1, 5, -100.0, 1.0), 0.5);
        // a slow step is not cut further by the accuracy cap
        assert_eq!(growth(25, 5, 100.0, 1.0), 0.25);
    }
}
