//! PVD collection (ParaView time series): `result.pvd` lists `steps/step_NNNNN.vtu` with a time value each.
//!
//! [`PvdWriter::add`] records a step, [`PvdWriter::write`] writes the collection atomically, so it is always
//! complete and lists only steps whose VTU has been written (write the VTU first, then add it). A run writes
//! it at [`Checkpoints`] and at the end, not after every step: rewriting it per step costs O(N²) (a
//! 1000-step run with a VTU per step wrote gigabytes of PVD).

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

    /// Adds a dataset `file` (relative to the PVD's directory, `/`-separated) at time value `time`, kept in
    /// the order of `time`; the collection is written by [`Self::write`]. `time` is whatever the series is
    /// indexed by (load factor, step, s).
    pub fn add(&mut self, time: f64, file: &str) -> Result<(), OutputError> {
        if !time.is_finite() {
            return Err(OutputError::Invalid {
                path: self.path.clone(),
                message: format!("time value {time} of {file} is not finite"),
            });
        }
        let at = self.entries.partition_point(|(t, _)| *t <= time);
        self.entries.insert(at, (time, file.to_string()));
        Ok(())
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

/// When a file that grows with the run (the PVD, `path.csv`) is rewritten: at the first `first` counts one
/// by one, then whenever the count has grown by a quarter since the last write. The total written is
/// therefore O(N) for N items, and a crash loses at most a fifth of the list (the run's other files stay).
#[derive(Clone, Copy, Debug)]
pub struct Checkpoints {
    first: usize,
    next: usize,
}

impl Checkpoints {
    /// Checkpoints at `first`, `2 first`, … until the quarter rule takes over.
    pub fn new(first: usize) -> Self {
        let first = first.max(1);
        Checkpoints { first, next: first }
    }

    /// Whether the file is due for a rewrite at `count` items (and if so, the next checkpoint is set).
    pub fn due(&mut self, count: usize) -> bool {
        if count < self.next {
            return false;
        }
        self.next = count + self.first.max(count / 4);
        true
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
    fn checkpoints_are_linear_in_total_work() {
        let mut c = Checkpoints::new(10);
        let due: Vec<usize> = (1..=200).filter(|&n| c.due(n)).collect();
        assert_eq!(due, [10, 20, 30, 40, 50, 62, 77, 96, 120, 150, 187]);
        let mut c = Checkpoints::new(1);
        let n = 100_000;
        let written: usize = (1..=n).filter(|&k| c.due(k)).sum();
        assert!(written < 6 * n, "{written} items written for {n}");
    }

    #[test]
    fn written_on_demand_in_time_order() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("result.pvd");
        let mut pvd = PvdWriter::new(&path);
        pvd.add(0.0, &step_file_name(0)).unwrap();
        assert!(!path.exists());
        pvd.write().unwrap();
        let one = std::fs::read_to_string(&path).unwrap();
        assert_eq!(one.matches("<DataSet").count(), 1);
        pvd.add(0.25, &step_file_name(1)).unwrap();
        pvd.write().unwrap();
        let two = std::fs::read_to_string(&path).unwrap();
        assert_eq!(two.matches("<DataSet").count(), 2);
        assert!(
            two.contains("timestep=\"2.5e-1\" group=\"\" part=\"0\" file=\"steps/step_00001.vtu\"")
        );
        assert!(two.trim_end().ends_with("</VTKFile>"));
        assert!(pvd.add(f64::NAN, "x.vtu").is_err());
        assert_eq!(pvd.entries().len(), 2);
        pvd.add(0.1, "late.vtu").unwrap();
        assert_eq!(pvd.entries()[1].1, "late.vtu");
    }
}
