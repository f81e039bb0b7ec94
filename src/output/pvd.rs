//! PVD collection (ParaView time series): `result.pvd` lists `steps/step_NNNNN.vtu` with a time value each.
//!
//! The file is rewritten atomically every time a step is added, so it is always complete and lists only
//! steps whose VTU has been written (write the VTU first, then [`PvdWriter::add`]).

use super::atomic::{write_atomic, OutputError};
use std::path::{Path, PathBuf};

/// File name of step `step` relative to the output directory: `steps/step_NNNNN.vtu` (5 digits, more if
/// needed).
pub fn step_file_name(step: usize) -> String {
    format!("steps/step_{step:05}.vtu")
}

/// A PVD collection being built step by step.
#[derive(Clone, Debug)]
pub struct PvdWriter {
    path: PathBuf,
    entries: Vec<(f64, String)>,
}

impl PvdWriter {
    /// A collection to be written at `path` (e.g. `OUT/result.pvd`); nothing is written until [`Self::add`].
    pub fn new(path: &Path) -> Self {
        PvdWriter {
            path: path.to_path_buf(),
            entries: Vec::new(),
        }
    }

    /// The collection file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// `(time, file)` of every step added so far.
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }

    /// Adds a dataset `file` (relative to the PVD's directory, `/`-separated) at time value `time` and
    /// rewrites the collection. `time` is whatever the series is indexed by (load factor, step, s).
    pub fn add(&mut self, time: f64, file: &str) -> Result<(), OutputError> {
        if !time.is_finite() {
            return Err(OutputError::Invalid {
                path: self.path.clone(),
                message: format!("time value {time} of {file} is not finite"),
            });
        }
        self.entries.push((time, file.to_string()));
        self.write()
    }

    /// Writes the collection as it stands.
    pub fn write(&self) -> Result<(), OutputError> {
        write_atomic(&self.path, |w| {
            writeln!(w, "<?xml version=\"1.0\"?>")?;
            writeln!(
                w,
                "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">"
            )?;
            writeln!(w, "  <Collection>")?;
            for (t, f) in &self.entries {
                writeln!(
                    w,
                    "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{}\"/>",
                    escape(f)
                )?;
            }
            writeln!(w, "  </Collection>")?;
            writeln!(w, "</VTKFile>")
        })
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_names() {
        assert_eq!(step_file_name(7), "steps/step_00007.vtu");
        assert_eq!(step_file_name(123456), "steps/step_123456.vtu");
    }

    #[test]
    fn rewritten_on_every_add() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("result.pvd");
        let mut pvd = PvdWriter::new(&path);
        assert!(!path.exists());
        pvd.add(0.0, &step_file_name(0)).unwrap();
        let one = std::fs::read_to_string(&path).unwrap();
        assert_eq!(one.matches("<DataSet").count(), 1);
        pvd.add(0.25, &step_file_name(1)).unwrap();
        let two = std::fs::read_to_string(&path).unwrap();
        assert_eq!(two.matches("<DataSet").count(), 2);
        assert!(
            two.contains("timestep=\"2.5e-1\" group=\"\" part=\"0\" file=\"steps/step_00001.vtu\"")
        );
        assert!(two.trim_end().ends_with("</VTKFile>"));
        assert!(pvd.add(f64::NAN, "x.vtu").is_err());
        assert_eq!(pvd.entries().len(), 2);
    }
}
