//! Sparse direct solver: faer's supernodal LU with the symbolic analysis (COLAMD ordering, elimination tree,
//! supernodes) done once per sparsity pattern and a numeric refactorisation per Newton iteration.
//!
//! The matrix is square, stored in compressed sparse columns with `u32` indices; it may be unsymmetric
//! (the cohesive tangent is). Right-hand sides are column-major blocks, solved in place.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, NumericLu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{MatMut, Par};

/// Errors of the linear solver.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    #[error("sparse pattern is inconsistent: {0}")]
    Pattern(String),
    #[error("symbolic factorisation failed: {0}")]
    Symbolic(String),
    #[error(
        "the stiffness matrix is singular (no pivot at elimination step {step}, equation {equation}): \
         some part of the model is not held against rigid-body motion"
    )]
    Singular { step: usize, equation: usize },
    #[error("numeric factorisation failed: {0}")]
    Numeric(String),
    #[error("the solution is not finite: the matrix is singular or very badly conditioned")]
    NotFinite,
}

/// A square sparsity pattern in compressed sparse columns; row indices sorted within each column.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pattern {
    pub n: usize,
    pub col_ptr: Vec<u32>,
    pub row_idx: Vec<u32>,
}

impl Pattern {
    /// Builds the pattern from `(row, col)` pairs (duplicates allowed); every diagonal entry is included.
    pub fn from_entries(n: usize, mut entries: Vec<(u32, u32)>) -> Result<Self, SolveError> {
        if n >= u32::MAX as usize {
            return Err(SolveError::Pattern(format!(
                "{n} equations exceed the u32 index range"
            )));
        }
        entries.extend((0..n as u32).map(|i| (i, i)));
        entries.sort_unstable_by_key(|&(r, c)| (c, r));
        entries.dedup();
        let mut col_ptr = vec![0u32; n + 1];
        let mut row_idx = Vec::with_capacity(entries.len());
        for &(r, c) in &entries {
            if r as usize >= n || c as usize >= n {
                return Err(SolveError::Pattern(format!(
                    "entry ({r}, {c}) outside {n}×{n}"
                )));
            }
            col_ptr[c as usize + 1] += 1;
            row_idx.push(r);
        }
        for c in 0..n {
            col_ptr[c + 1] += col_ptr[c];
        }
        if row_idx.len() >= u32::MAX as usize {
            return Err(SolveError::Pattern("more than 2³² nonzeros".into()));
        }
        Ok(Pattern {
            n,
            col_ptr,
            row_idx,
        })
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Position of entry `(row, col)` in the value array, if it is in the pattern.
    pub fn position(&self, row: u32, col: u32) -> Option<u32> {
        let c = col as usize;
        let (lo, hi) = (self.col_ptr[c] as usize, self.col_ptr[c + 1] as usize);
        self.row_idx[lo..hi]
            .binary_search(&row)
            .ok()
            .map(|p| (lo + p) as u32)
    }

    fn symbolic(&self) -> SymbolicSparseColMatRef<'_, u32> {
        // SAFETY-free: `from_entries` guarantees sorted, in-range, deduplicated indices.
        SymbolicSparseColMatRef::new_checked(self.n, self.n, &self.col_ptr, None, &self.row_idx)
    }

    /// `y = A x` for the values `vals` of this pattern.
    pub fn mul_vec(&self, vals: &[f64], x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for c in 0..self.n {
            let xc = x[c];
            for p in self.col_ptr[c] as usize..self.col_ptr[c + 1] as usize {
                y[self.row_idx[p] as usize] += vals[p] * xc;
            }
        }
    }
}

/// LU factorisation that keeps its symbolic analysis and workspace across refactorisations.
pub struct LuSolver {
    pattern: Pattern,
    symbolic: SymbolicLu<u32>,
    numeric: NumericLu<u32, f64>,
    factor_buffer: MemBuffer,
    factorised: bool,
    par: Par,
}

impl LuSolver {
    /// Symbolic analysis of `pattern` (done once per pattern).
    pub fn new(pattern: Pattern) -> Result<Self, SolveError> {
        let symbolic = factorize_symbolic_lu(pattern.symbolic(), Default::default())
            .map_err(|e| SolveError::Symbolic(format!("{e:?}")))?;
        let par = Par::rayon(0);
        let req = symbolic.factorize_numeric_lu_scratch::<f64>(par, Default::default());
        let factor_buffer = MemBuffer::try_new(req)
            .map_err(|_| SolveError::Symbolic("out of memory for the workspace".into()))?;
        Ok(LuSolver {
            pattern,
            symbolic,
            numeric: NumericLu::new(),
            factor_buffer,
            factorised: false,
            par,
        })
    }

    /// The pattern this solver was built for.
    pub fn pattern(&self) -> &Pattern {
        &self.pattern
    }

    /// Numeric factorisation of the matrix with values `vals` (same order as the pattern's entries).
    pub fn factorize(&mut self, vals: &[f64]) -> Result<(), SolveError> {
        if vals.len() != self.pattern.nnz() {
            return Err(SolveError::Pattern(format!(
                "{} values for a pattern of {} entries",
                vals.len(),
                self.pattern.nnz()
            )));
        }
        self.factorised = false;
        let a = SparseColMatRef::new(self.pattern.symbolic(), vals);
        let stack = MemStack::new(&mut self.factor_buffer);
        self.symbolic
            .factorize_numeric_lu(&mut self.numeric, a, self.par, stack, Default::default())
            .map_err(|e| match e {
                faer::sparse::linalg::LuError::SymbolicSingular { index } => {
                    let perm = self.symbolic.col_perm().arrays().0;
                    let equation = perm.get(index).map_or(index, |&c| c as usize);
                    SolveError::Singular {
                        step: index,
                        equation,
                    }
                }
                other => SolveError::Numeric(format!("{other:?}")),
            })?;
        self.factorised = true;
        Ok(())
    }

    /// Solves `A X = B` in place for the `ncols` column-major right-hand sides in `rhs` (length `n·ncols`).
    pub fn solve_in_place(&self, rhs: &mut [f64], ncols: usize) -> Result<(), SolveError> {
        let n = self.pattern.n;
        if !self.factorised {
            return Err(SolveError::Numeric(
                "solve called before a successful factorisation".into(),
            ));
        }
        if rhs.len() != n * ncols {
            return Err(SolveError::Pattern(format!(
                "right-hand side of length {} for n = {n}",
                rhs.len()
            )));
        }
        // `factorised` guarantees `numeric` came from `factorize_numeric_lu` on this pattern.
        let lu = faer::sparse::linalg::lu::LuRef::new_unchecked(&self.symbolic, &self.numeric);
        let req = self.symbolic.solve_in_place_scratch::<f64>(ncols, self.par);
        let mut buf =
            MemBuffer::try_new(req).map_err(|_| SolveError::Numeric("out of memory".into()))?;
        let mat = MatMut::from_column_major_slice_mut(rhs, n, ncols);
        lu.solve_in_place_with_conj(faer::Conj::No, mat, self.par, MemStack::new(&mut buf));
        if rhs.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(SolveError::NotFinite)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1-D Laplacian plus an unsymmetric perturbation, n unknowns.
    fn matrix(n: usize) -> (Pattern, Vec<f64>) {
        let mut e = Vec::new();
        for i in 0..n as u32 {
            if i > 0 {
                e.push((i, i - 1));
                e.push((i - 1, i));
            }
        }
        let p = Pattern::from_entries(n, e).unwrap();
        let mut v = vec![0.0; p.nnz()];
        for c in 0..n as u32 {
            for r in c.saturating_sub(1)..=(c + 1).min(n as u32 - 1) {
                let pos = p.position(r, c).unwrap() as usize;
                v[pos] = if r == c {
                    2.5
                } else if r > c {
                    -1.0
                } else {
                    -1.2
                };
            }
        }
        (p, v)
    }

    #[test]
    fn solves_two_columns_and_refactorises() {
        let n = 500;
        let (p, mut v) = matrix(n);
        let mut lu = LuSolver::new(p.clone()).unwrap();
        for round in 0..2 {
            lu.factorize(&v).unwrap();
            let x: Vec<f64> = (0..2 * n)
                .map(|i| ((i * 7 + round) % 13) as f64 - 6.0)
                .collect();
            let mut b = vec![0.0; 2 * n];
            p.mul_vec(&v, &x[..n], &mut b[..n]);
            p.mul_vec(&v, &x[n..], &mut b[n..]);
            lu.solve_in_place(&mut b, 2).unwrap();
            let err = b
                .iter()
                .zip(&x)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(err < 1e-10, "round {round}: error {err}");
            v.iter_mut().for_each(|a| *a *= 1.5);
        }
    }

    #[test]
    fn singular_matrix_is_reported() {
        let (p, mut v) = matrix(20);
        // zero out column 7 entirely: structurally present, numerically singular
        for pos in p.col_ptr[7]..p.col_ptr[8] {
            v[pos as usize] = 0.0;
        }
        let mut lu = LuSolver::new(p).unwrap();
        let r = lu.factorize(&v).and_then(|_| {
            let mut b = vec![1.0; 20];
            lu.solve_in_place(&mut b, 1)
        });
        assert!(r.is_err(), "singular matrix accepted");
    }

    #[test]
    fn wrong_lengths_are_errors_not_panics() {
        let (p, v) = matrix(10);
        let mut lu = LuSolver::new(p).unwrap();
        assert!(lu.factorize(&v[..5]).is_err());
        lu.factorize(&v).unwrap();
        let mut b = vec![0.0; 7];
        assert!(lu.solve_in_place(&mut b, 1).is_err());
    }
}
