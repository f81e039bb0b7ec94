//! Step sizes: the prescribed increment of every control mode, adapted and cut back independently.

use super::*;

/// Prescribed increments per mode, adapted independently (λ, m, m, J).
#[derive(Clone, Copy, Debug)]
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
