//! Output writers: VTU/PVD, CSV, figures, summary.

pub mod atomic;
pub mod csv;
pub mod manifest;
pub mod plot;
pub mod pvd;
pub mod report;
pub mod run_writer;
pub mod summary;
pub mod tangent;
pub mod vtu;
