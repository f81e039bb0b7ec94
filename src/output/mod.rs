//! Output writers: VTU/PVD, CSV, figures, summary.
