//! `czfem run CASE --dump-tangent STEP`: the linear system of one Newton iteration as Matrix Market files
//! (through `sprs`), so that any other solver can be handed a czfem system.
//!
//! Three files, `tangent_step_NNNNN_{K,rhs,solution}.mtx`, all `coordinate real general`, on the equation
//! numbering of the model (the free DOFs and the platen masters, see docs/solver.md):
//! - `K`: the `n × n` matrix factorised in the first iteration of the first attempt at step STEP: the
//!   tangent `K_T` at the predictor (plus `γ C` for a relaxation step), every entry of its sparsity pattern;
//! - `rhs`: the `n × 2` right-hand side of that solve, `[f̂ | r]` (N): the reference load and the residual
//!   `λ f̂ + f_c − f_int(a)` at the predictor;
//! - `solution`: the `n × 2` solution the run computed, `[d_f | d_r]` (m per unit λ, m), from which Newton's
//!   method forms the correction `δa = d_r + δλ d_f` with the constraint's `δλ`.

use crate::fsio::{write_atomic, FileError};
use crate::solver::newton::LinearSystem;
use crate::solver::path::{Observer, StepView};
use sprs::TriMat;
use std::path::{Path, PathBuf};

/// An observer that passes every step on to `inner` and writes the linear system of step `step` into
/// `dir` ([`write_linear_system`]).
pub struct TangentDump<'a> {
    pub inner: &'a mut dyn Observer,
    pub dir: PathBuf,
    pub step: usize,
    /// The files written, once they are.
    pub written: Option<[String; 3]>,
}

impl Observer for TangentDump<'_> {
    fn step(&mut self, view: &StepView<'_>) -> std::io::Result<()> {
        self.inner.step(view)
    }

    fn message(&mut self, text: &str) {
        self.inner.message(text);
    }

    fn linear_system_step(&self) -> Option<usize> {
        self.written.is_none().then_some(self.step)
    }

    fn linear_system(&mut self, step: usize, system: &LinearSystem) -> std::io::Result<()> {
        let names = write_linear_system(&self.dir, step, system).map_err(FileError::into_io)?;
        self.inner.message(&format!(
            "step {step}: linear system of the first iteration written to {}",
            names.join(", ")
        ));
        self.written = Some(names);
        Ok(())
    }
}

/// The names of the three files of step `step`, in the order K, rhs, solution.
pub fn tangent_file_names(step: usize) -> [String; 3] {
    ["K", "rhs", "solution"].map(|what| format!("tangent_step_{step:05}_{what}.mtx"))
}

/// Writes the linear system of step `step` into `dir` (atomically, file by file); returns the names.
pub fn write_linear_system(
    dir: &Path,
    step: usize,
    system: &LinearSystem,
) -> Result<[String; 3], FileError> {
    let n = system.n;
    let mut k = TriMat::with_capacity((n, n), system.values.len());
    for col in 0..n {
        for p in system.col_ptr[col] as usize..system.col_ptr[col + 1] as usize {
            k.add_triplet(system.row_idx[p] as usize, col, system.values[p]);
        }
    }
    let dense = |v: &[f64]| {
        let mut m = TriMat::with_capacity((n, 2), 2 * n);
        for (i, x) in v.iter().enumerate() {
            m.add_triplet(i % n, i / n, *x);
        }
        m.to_csc::<usize>()
    };
    let names = tangent_file_names(step);
    let matrices = [
        k.to_csc::<usize>(),
        dense(&system.rhs),
        dense(&system.solution),
    ];
    for (name, m) in names.iter().zip(&matrices) {
        write_atomic(&dir.join(name), |w| {
            sprs::io::write_matrix_market_to_bufwrite(w, m)
        })?;
    }
    Ok(names)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2 × 2 system written and read back through sprs: every entry, to the bit.
    #[test]
    fn a_linear_system_round_trips_through_matrix_market() {
        let dir = std::env::temp_dir().join(format!("czfem_tangent_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // K = [[4, 1], [2, 3]] in compressed columns, f̂ = (1, 0), r = (0.5, -0.25)
        let system = LinearSystem {
            n: 2,
            col_ptr: vec![0, 2, 4],
            row_idx: vec![0, 1, 0, 1],
            values: vec![4.0, 2.0, 1.0, 3.0],
            rhs: vec![1.0, 0.0, 0.5, -0.25],
            solution: vec![0.3, -0.2, 0.1 + 1.0 / 7.0, -0.25],
        };
        let names = write_linear_system(&dir, 7, &system).unwrap();
        assert_eq!(names[0], "tangent_step_00007_K.mtx");
        let k: TriMat<f64> = sprs::io::read_matrix_market(dir.join(&names[0])).unwrap();
        let k = k.to_csc::<usize>();
        assert_eq!(k.shape(), (2, 2));
        for (v, (i, j)) in [(4.0, (0, 0)), (2.0, (1, 0)), (1.0, (0, 1)), (3.0, (1, 1))] {
            assert_eq!(k.get(i, j), Some(&v));
        }
        let s: TriMat<f64> = sprs::io::read_matrix_market(dir.join(&names[2])).unwrap();
        let s = s.to_csc::<usize>();
        assert_eq!(s.shape(), (2, 2));
        assert_eq!(s.get(0, 1), Some(&(0.1 + 1.0 / 7.0)));
        let rhs: TriMat<f64> = sprs::io::read_matrix_market(dir.join(&names[1])).unwrap();
        // the zero of f̂ is written too: every entry of the dense columns
        assert_eq!(rhs.nnz(), 4);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
