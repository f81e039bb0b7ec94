//! Output writers: VTU/PVD, CSV, figures, summary.

pub mod atomic;
pub mod plot;
pub mod pvd;
pub mod vtu;
