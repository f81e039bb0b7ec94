//! Output writers: VTU/PVD, CSV, figures, summary.

pub mod plot;
