//! Sparse direct solver with the symbolic analysis done once per sparsity pattern and a numeric
//! refactorisation per Newton iteration.
//!
//! The matrix is square, stored in compressed sparse columns with `u32` indices; its pattern is symmetric
//! (element blocks are square), its values may not be (the cohesive tangent is unsymmetric after
//! softening). Three factorisations are used, behind one API:
//! - faer's **Cholesky** `LLᵀ` (supernodal, on the fill-reducing ordering of the symmetric pattern) when the values are symmetric
//!   (to `1e-12 √(a_ii a_jj)` per entry) and positive definite: every elastic tangent and every tangent of a
//!   cohesive model before softening. Its fill is that of `A`, not of `AᵀA`.
//! - **LU** otherwise: first the multifrontal LU of [`frontal`] on the same symmetric structure (same
//!   ordering, the Cholesky factor's supernodes; rows swapped only within a supernode), several times
//!   cheaper than faer's LU on these matrices (docs/benchmark.md). When that meets a zero pivot inside a
//!   supernode, or a solution's backward error stays above [`BACKWARD_ERROR_LIMIT`] after refinement
//!   ([`LuSolver::solve_in_place`]), faer's LU with partial pivoting (supernodal, COLAMD ordering, the
//!   row/column structure planned on `AᵀA`) factorises that matrix. A matrix that is symmetric but not
//!   positive definite (Cholesky meets a non-positive pivot) is factorised by LU, and so are all later ones
//!   (the tangent of a softening model rarely returns to definiteness). Each analysis is done on the first
//!   matrix that needs it and kept.
//!
//! The fill-reducing ordering ([`ordering`]) is AMD below [`ordering::NESTED_DISSECTION_MIN_EQUATIONS`]
//! equations and METIS's nested dissection above.
//!
//! [`Method::Lu`] forces faer's LU (the reference, and for measurements). Right-hand sides are
//! column-major blocks, solved in place. faer's factorisations: systems below
//! [`PARALLEL_FACTORISATION_MIN_EQUATIONS`] are factorised and solved on one thread, larger ones on rayon's
//! threads. The multifrontal LU eliminates independent subtrees of its
//! elimination tree side by side on rayon's threads once the work pays for it
//! ([`frontal::PARALLEL_ELIMINATION_MIN_FLOPS`]); its factor is the same to the bit either way.

pub mod frontal;
pub mod ordering;
mod partial;
use ordering::{Order, Ordering};

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, LltRef, SymbolicCholesky};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, NumericLu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{MatMut, Par, Side};
use frontal::FrontalLu;
use rayon::prelude::*;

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

    /// `‖A‖∞`, the largest absolute row sum of the matrix with values `vals`.
    pub fn row_sum_max(&self, vals: &[f64]) -> f64 {
        let mut rows = vec![0.0f64; self.n];
        for (&r, v) in self.row_idx.iter().zip(vals) {
            rows[r as usize] += v.abs();
        }
        rows.into_iter().fold(0.0, f64::max)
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

/// Which factorisation [`LuSolver`] may use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Method {
    /// Cholesky for symmetric positive definite values, LU otherwise (module documentation).
    #[default]
    Auto,
    /// Always faer's LU (COLAMD ordering, planned on `AᵀA`).
    Lu,
}

/// The factorisation of the last successful [`LuSolver::factorize`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Factorisation {
    Cholesky,
    /// The multifrontal LU on the symmetric structure ([`frontal`]).
    FrontalLu,
    /// faer's LU with partial pivoting.
    Lu,
}

impl Factorisation {
    /// `"cholesky"`, `"frontal_lu"` or `"lu"`.
    pub fn name(self) -> &'static str {
        match self {
            Factorisation::Cholesky => "cholesky",
            Factorisation::FrontalLu => "frontal_lu",
            Factorisation::Lu => "lu",
        }
    }
}

/// The Cholesky part: symbolic analysis (AMD), factor values and workspace.
struct CholeskyPart {
    symbolic: SymbolicCholesky<u32>,
    values: Vec<f64>,
    buffer: MemBuffer,
}

/// The LU part: symbolic analysis (COLAMD), numeric factors and workspace.
struct LuPart {
    symbolic: SymbolicLu<u32>,
    numeric: NumericLu<u32, f64>,
    buffer: MemBuffer,
}

/// Sparse direct solver that keeps its symbolic analyses and workspaces across refactorisations (module
/// documentation). The name is historical: it factorises by Cholesky when it can.
pub struct LuSolver {
    pattern: Pattern,
    method: Method,
    /// Position of entry `(c, r)` for every entry `(r, c)`; empty if the pattern is not symmetric.
    transpose: Vec<u32>,
    /// Position of the diagonal entry of every column.
    diagonal: Vec<u32>,
    cholesky: Option<CholeskyPart>,
    frontal: Option<FrontalLu>,
    lu: Option<LuPart>,
    /// Matrices the multifrontal LU refused (a zero pivot, or an inaccurate solution) and faer's LU
    /// factorised, and the iterative refinement steps done on its solutions.
    frontal_refusals: usize,
    refinements: usize,
    /// The multifrontal analysis failed: faer's LU for every unsymmetric matrix.
    frontal_unavailable: bool,
    /// `‖A‖∞` of the matrix the multifrontal LU factorised.
    norm_inf: f64,
    /// Set once a symmetric matrix was not positive definite: LU from then on.
    cholesky_failed: bool,
    factorised: Option<Factorisation>,
    /// Values of the last successful factorisation.
    last_values: Vec<f64>,
    /// The right-hand sides of the last multifrontal solve, kept for its backward-error check.
    rhs_copy: Vec<f64>,
    reused: usize,
    par: Par,
    /// The fill-reducing ordering of the Cholesky and multifrontal analyses (`None`: AMD).
    order: Option<Order>,
}

/// Relative asymmetry `|a_ij − a_ji| ≤ SYMMETRY_TOLERANCE √(|a_ii a_jj|)` accepted as symmetric (round-off of
/// `BᵀDB` products and of rotated interface blocks is ~1e-16 of that scale).
const SYMMETRY_TOLERANCE: f64 = 1e-12;

/// Systems with at least this many equations are factorised and solved on rayon's threads, smaller ones on
/// one thread: faer's parallel kernels pay for their synchronisation only on large systems (`czfem bench`;
/// docs/benchmark.md).
pub const PARALLEL_FACTORISATION_MIN_EQUATIONS: usize = 200_000;

/// A multifrontal solution whose normwise backward error exceeds this is refined (a stable LU gives a few
/// 1e-16; docs/benchmark.md).
pub const REFINE_ABOVE: f64 = 1e-14;
/// Refinement steps at most per right-hand side.
pub const MAX_REFINEMENTS: usize = 2;
/// A multifrontal solution still less accurate than this after refinement: the matrix is factorised by
/// faer's LU with partial pivoting instead.
pub const BACKWARD_ERROR_LIMIT: f64 = 1e-11;

impl LuSolver {
    /// Symbolic analysis of `pattern` (done once per pattern) for [`Method::Auto`].
    pub fn new(pattern: Pattern) -> Result<Self, SolveError> {
        Self::with_method(pattern, Method::Auto)
    }

    /// Symbolic analysis for the given method: the Cholesky analysis for `Auto` on a symmetric pattern, the
    /// LU analysis for `Lu` (or an unsymmetric pattern).
    pub fn with_method(pattern: Pattern, method: Method) -> Result<Self, SolveError> {
        let ordering = Ordering::for_size(pattern.n);
        Self::with_ordering(pattern, method, ordering)
    }

    /// [`Self::with_method`] with the fill-reducing ordering of the Cholesky and multifrontal analyses
    /// given (faer's LU keeps its COLAMD).
    pub fn with_ordering(
        pattern: Pattern,
        method: Method,
        ordering: Ordering,
    ) -> Result<Self, SolveError> {
        let n = pattern.n;
        let mut diagonal = vec![u32::MAX; n];
        for c in 0..n {
            if let Some(p) = pattern.position(c as u32, c as u32) {
                diagonal[c] = p;
            }
        }
        if diagonal.contains(&u32::MAX) {
            return Err(SolveError::Pattern("a diagonal entry is missing".into()));
        }
        let mut transpose = Vec::with_capacity(pattern.nnz());
        for c in 0..n {
            for p in pattern.col_ptr[c] as usize..pattern.col_ptr[c + 1] as usize {
                match pattern.position(c as u32, pattern.row_idx[p]) {
                    Some(q) => transpose.push(q),
                    None => {
                        transpose.clear();
                        break;
                    }
                }
            }
            if transpose.len() < pattern.col_ptr[c + 1] as usize {
                transpose.clear();
                break;
            }
        }
        let par = if n >= PARALLEL_FACTORISATION_MIN_EQUATIONS {
            Par::rayon(0)
        } else {
            Par::Seq
        };
        let order = Order::of(&pattern, ordering)?;
        let mut solver = LuSolver {
            order,
            pattern,
            method,
            transpose,
            diagonal,
            cholesky: None,
            frontal: None,
            lu: None,
            frontal_refusals: 0,
            refinements: 0,
            frontal_unavailable: false,
            norm_inf: 0.0,
            cholesky_failed: false,
            factorised: None,
            last_values: Vec::new(),
            rhs_copy: Vec::new(),
            reused: 0,
            par,
        };
        if method == Method::Auto && !solver.transpose.is_empty() {
            solver.cholesky = Some(solver.cholesky_symbolic()?);
        } else {
            solver.lu = Some(solver.lu_symbolic()?);
        }
        Ok(solver)
    }

    fn cholesky_symbolic(&self) -> Result<CholeskyPart, SolveError> {
        let symbolic = factorize_symbolic_cholesky(
            self.pattern.symbolic(),
            Side::Lower,
            ordering::faer_ordering(self.order.as_ref()),
            Default::default(),
        )
        .map_err(|e| SolveError::Symbolic(format!("{e:?}")))?;
        let req = symbolic.factorize_numeric_llt_scratch::<f64>(self.par, Default::default());
        let buffer = MemBuffer::try_new(req)
            .map_err(|_| SolveError::Symbolic("out of memory for the workspace".into()))?;
        let mut values = Vec::new();
        values
            .try_reserve_exact(symbolic.len_val())
            .map_err(|_| SolveError::Symbolic("out of memory for the Cholesky factor".into()))?;
        values.resize(symbolic.len_val(), 0.0);
        Ok(CholeskyPart {
            symbolic,
            values,
            buffer,
        })
    }

    fn lu_symbolic(&self) -> Result<LuPart, SolveError> {
        let symbolic = factorize_symbolic_lu(self.pattern.symbolic(), Default::default())
            .map_err(|e| SolveError::Symbolic(format!("{e:?}")))?;
        let req = symbolic.factorize_numeric_lu_scratch::<f64>(self.par, Default::default());
        let buffer = MemBuffer::try_new(req)
            .map_err(|_| SolveError::Symbolic("out of memory for the workspace".into()))?;
        Ok(LuPart {
            symbolic,
            numeric: NumericLu::new(),
            buffer,
        })
    }

    /// The pattern this solver was built for.
    pub fn pattern(&self) -> &Pattern {
        &self.pattern
    }

    /// The method this solver was built with.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The factorisation of the last successful [`Self::factorize`], if any.
    pub fn factorisation(&self) -> Option<Factorisation> {
        self.factorised
    }

    /// Stored entries of the factor(s) prepared so far: `L` of the Cholesky analysis (supernodal storage),
    /// `None` when only the LU analysis exists (faer does not expose its fill).
    pub fn cholesky_factor_entries(&self) -> Option<usize> {
        self.cholesky.as_ref().map(|c| c.symbolic.len_val())
    }

    /// Whether `vals` are symmetric to [`SYMMETRY_TOLERANCE`] (always false on an unsymmetric pattern).
    fn is_symmetric(&self, vals: &[f64]) -> bool {
        if self.transpose.is_empty() {
            return false;
        }
        let p = &self.pattern;
        (0..p.n).all(|c| {
            let dc = vals[self.diagonal[c] as usize].abs();
            (p.col_ptr[c] as usize..p.col_ptr[c + 1] as usize).all(|k| {
                let r = p.row_idx[k] as usize;
                if r <= c {
                    return true;
                }
                let scale = (dc * vals[self.diagonal[r] as usize].abs()).sqrt();
                (vals[k] - vals[self.transpose[k] as usize]).abs() <= SYMMETRY_TOLERANCE * scale
            })
        })
    }

    /// Numeric factorisation of the matrix with values `vals` (same order as the pattern's entries). Values
    /// bit-identical to those of the last successful factorisation keep it (an elastic tangent, or any
    /// tangent before the first inelastic point, is refactorised only once); otherwise the multifrontal
    /// LU eliminates again only what changed (`linsolve::partial`).
    pub fn factorize(&mut self, vals: &[f64]) -> Result<(), SolveError> {
        if self.factorised.is_some() && vals == self.last_values.as_slice() {
            self.reused += 1;
            return Ok(());
        }
        self.numeric(vals)
    }

    /// Numeric factorisation of `vals`, always and whole: nothing kept from an earlier one (what
    /// `czfem bench` times).
    pub fn refactorize(&mut self, vals: &[f64]) -> Result<(), SolveError> {
        if let Some(frontal) = self.frontal.as_mut() {
            frontal.forget();
        }
        self.numeric(vals)
    }

    fn numeric(&mut self, vals: &[f64]) -> Result<(), SolveError> {
        if vals.len() != self.pattern.nnz() {
            return Err(SolveError::Pattern(format!(
                "{} values for a pattern of {} entries",
                vals.len(),
                self.pattern.nnz()
            )));
        }
        self.factorised = None;
        self.last_values.clear();
        let which = self.factorize_values(vals)?;
        self.factorised = Some(which);
        self.last_values.extend_from_slice(vals);
        Ok(())
    }

    /// Whether `Method::Auto` has switched to LU for good (a symmetric matrix was not positive definite).
    /// Part of the solver's history: path following saves it with a step and restores it when the step is
    /// rolled back, so a rejected attempt leaves no trace.
    pub fn lu_fallback(&self) -> bool {
        self.cholesky_failed
    }

    /// Restores [`Self::lu_fallback`] (see there).
    pub fn set_lu_fallback(&mut self, fallback: bool) {
        self.cholesky_failed = fallback;
    }

    /// Lanes of the multifrontal LU's numeric factorisation, once it has been analysed (see
    /// [`FrontalLu::lanes`]).
    pub fn frontal_lanes(&self) -> Option<usize> {
        self.frontal.as_ref().map(FrontalLu::lanes)
    }

    /// Flops of one numeric factorisation by the multifrontal LU, once it has been analysed.
    pub fn frontal_flops(&self) -> Option<f64> {
        self.frontal.as_ref().map(FrontalLu::flops)
    }

    /// Share of the multifrontal elimination work that partial refactorisation kept, once the multifrontal
    /// LU has been analysed with its contribution blocks kept ([`FrontalLu::kept_share`]).
    pub fn frontal_kept_share(&self) -> Option<f64> {
        self.frontal.as_ref().and_then(FrontalLu::kept_share)
    }

    /// Number of matrices the multifrontal LU refused (a zero pivot inside a supernode, or a solution whose
    /// backward error stayed above [`BACKWARD_ERROR_LIMIT`]), which faer's LU factorised instead.
    pub fn frontal_refusals(&self) -> usize {
        self.frontal_refusals
    }

    /// Replaces the multifrontal analysis (tests: one built on other supernodes).
    #[cfg(test)]
    pub(crate) fn set_frontal(&mut self, frontal: FrontalLu) {
        self.frontal = Some(frontal);
    }

    /// Iterative refinement steps done on the multifrontal LU's solutions.
    pub fn refinements(&self) -> usize {
        self.refinements
    }

    /// Number of [`Self::factorize`] calls that kept the previous factorisation.
    pub fn reused_factorisations(&self) -> usize {
        self.reused
    }

    fn factorize_values(&mut self, vals: &[f64]) -> Result<Factorisation, SolveError> {
        if self.method == Method::Auto && !self.cholesky_failed && self.is_symmetric(vals) {
            if let Some(ch) = self.cholesky.as_mut() {
                let a = SparseColMatRef::new(self.pattern.symbolic(), vals);
                let stack = MemStack::new(&mut ch.buffer);
                let result = ch.symbolic.factorize_numeric_llt(
                    &mut ch.values,
                    a,
                    Side::Lower,
                    LltRegularization::default(),
                    self.par,
                    stack,
                    Default::default(),
                );
                match result {
                    Ok(_) => return Ok(Factorisation::Cholesky),
                    // Not positive definite (or singular): LU decides, now and from now on.
                    Err(_) => self.cholesky_failed = true,
                }
            }
        }
        if self.method == Method::Auto && !self.transpose.is_empty() {
            if self.frontal.is_none() && !self.frontal_unavailable {
                // An analysis that fails (out of memory, an unexpected structure) leaves faer's LU.
                match FrontalLu::new(&self.pattern, &self.transpose, self.order.as_ref()) {
                    Ok(f) => self.frontal = Some(f),
                    Err(_) => self.frontal_unavailable = true,
                }
            }
            if let Some(frontal) = self.frontal.as_mut() {
                self.norm_inf = self.pattern.row_sum_max(vals);
                match frontal.factorize(vals) {
                    Ok(()) => return Ok(Factorisation::FrontalLu),
                    Err(frontal::FrontalError::ZeroPivot { .. }) => self.frontal_refusals += 1,
                }
            }
        }
        self.factorize_faer_lu(vals)
    }

    /// faer's LU with partial pivoting of `vals` (its analysis is made on first use).
    fn factorize_faer_lu(&mut self, vals: &[f64]) -> Result<Factorisation, SolveError> {
        if self.lu.is_none() {
            self.lu = Some(self.lu_symbolic()?);
        }
        let Some(lu) = self.lu.as_mut() else {
            return Err(SolveError::Symbolic("LU analysis unavailable".into()));
        };
        let a = SparseColMatRef::new(self.pattern.symbolic(), vals);
        let stack = MemStack::new(&mut lu.buffer);
        lu.symbolic
            .factorize_numeric_lu(&mut lu.numeric, a, self.par, stack, Default::default())
            .map_err(|e| match e {
                faer::sparse::linalg::LuError::SymbolicSingular { index } => {
                    let perm = lu.symbolic.col_perm().arrays().0;
                    let equation = perm.get(index).map_or(index, |&c| c as usize);
                    SolveError::Singular {
                        step: index,
                        equation,
                    }
                }
                other => SolveError::Numeric(format!("{other:?}")),
            })?;
        Ok(Factorisation::Lu)
    }

    /// Solves `A X = B` in place for the `ncols` column-major right-hand sides in `rhs` (length `n·ncols`).
    ///
    /// A solution of the multifrontal LU is checked: its normwise backward error
    /// `‖b − A x‖∞ / (‖A‖∞ ‖x‖∞ + ‖b‖∞)` above [`REFINE_ABOVE`] gets up to [`MAX_REFINEMENTS`] steps of iterative
    /// refinement, and if it is still above [`BACKWARD_ERROR_LIMIT`] the matrix is factorised again by faer's
    /// LU with partial pivoting (counted in [`Self::frontal_refusals`]) and solved by that.
    pub fn solve_in_place(&mut self, rhs: &mut [f64], ncols: usize) -> Result<(), SolveError> {
        let n = self.pattern.n;
        let Some(which) = self.factorised else {
            return Err(SolveError::Numeric(
                "solve called before a successful factorisation".into(),
            ));
        };
        if rhs.len() != n * ncols {
            return Err(SolveError::Pattern(format!(
                "right-hand side of length {} for n = {n}",
                rhs.len()
            )));
        }
        if which == Factorisation::FrontalLu {
            let mut b = std::mem::take(&mut self.rhs_copy);
            b.clear();
            b.extend_from_slice(rhs);
            let checked = self
                .solve_with(which, rhs, ncols)
                .and_then(|()| self.refine(&b, rhs, ncols));
            self.rhs_copy = b;
            if checked? <= BACKWARD_ERROR_LIMIT {
                return Ok(());
            }
            let b = std::mem::take(&mut self.rhs_copy);
            // Unstable without pivoting across supernodes: faer's LU for this matrix.
            self.frontal_refusals += 1;
            let vals = std::mem::take(&mut self.last_values);
            let result = self.factorize_faer_lu(&vals);
            self.last_values = vals;
            self.factorised = None;
            result?;
            self.factorised = Some(Factorisation::Lu);
            rhs.copy_from_slice(&b);
            self.rhs_copy = b;
            return self.solve_with(Factorisation::Lu, rhs, ncols);
        }
        self.solve_with(which, rhs, ncols)
    }

    /// Iterative refinement of the multifrontal solutions `x` of `A x = b` (column-major, `ncols`
    /// columns); returns the largest backward error left. The columns are independent and run side by side.
    fn refine(&mut self, b: &[f64], x: &mut [f64], ncols: usize) -> Result<f64, SolveError> {
        let n = self.pattern.n;
        if n == 0 {
            return Ok(0.0);
        }
        let this = &*self;
        let columns: Vec<Result<(f64, usize), SolveError>> = x[..n * ncols]
            .par_chunks_mut(n)
            .zip(b[..n * ncols].par_chunks(n))
            .map(|(xc, bc)| this.refine_column(bc, xc))
            .collect();
        let mut worst = 0.0f64;
        for column in columns {
            let (eta, refinements) = column?;
            worst = worst.max(eta);
            self.refinements += refinements;
        }
        Ok(worst)
    }

    /// [`Self::refine`] of one column: its backward error left and the refinement steps taken.
    fn refine_column(&self, bc: &[f64], xc: &mut [f64]) -> Result<(f64, usize), SolveError> {
        let mut r = vec![0.0; self.pattern.n];
        let mut refinements = 0;
        loop {
            self.pattern.mul_vec(&self.last_values, xc, &mut r);
            r.iter_mut().zip(bc).for_each(|(r, b)| *r = b - *r);
            let norm = |v: &[f64]| v.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let eta = norm(&r) / (self.norm_inf * norm(xc) + norm(bc)).max(f64::MIN_POSITIVE);
            if !eta.is_finite() {
                return Err(SolveError::NotFinite);
            }
            if eta <= REFINE_ABOVE || refinements == MAX_REFINEMENTS {
                return Ok((eta, refinements));
            }
            self.solve_with(Factorisation::FrontalLu, &mut r, 1)?;
            xc.iter_mut().zip(&r).for_each(|(x, d)| *x += d);
            refinements += 1;
        }
    }

    fn solve_with(
        &self,
        which: Factorisation,
        rhs: &mut [f64],
        ncols: usize,
    ) -> Result<(), SolveError> {
        let n = self.pattern.n;
        match which {
            Factorisation::Cholesky => {
                let Some(ch) = self.cholesky.as_ref() else {
                    return Err(SolveError::Numeric("Cholesky factor missing".into()));
                };
                let mut buf =
                    MemBuffer::try_new(ch.symbolic.solve_in_place_scratch::<f64>(ncols, self.par))
                        .map_err(|_| SolveError::Numeric("out of memory".into()))?;
                LltRef::new(&ch.symbolic, &ch.values).solve_in_place_with_conj(
                    faer::Conj::No,
                    MatMut::from_column_major_slice_mut(rhs, n, ncols),
                    self.par,
                    MemStack::new(&mut buf),
                );
            }
            Factorisation::FrontalLu => {
                let Some(frontal) = self.frontal.as_ref() else {
                    return Err(SolveError::Numeric("frontal LU factor missing".into()));
                };
                frontal.solve_in_place(rhs, ncols);
            }
            Factorisation::Lu => {
                let Some(lu) = self.lu.as_ref() else {
                    return Err(SolveError::Numeric("LU factor missing".into()));
                };
                // `factorised` guarantees `numeric` came from `factorize_numeric_lu` on this pattern.
                let lu_ref =
                    faer::sparse::linalg::lu::LuRef::new_unchecked(&lu.symbolic, &lu.numeric);
                let mut buf =
                    MemBuffer::try_new(lu.symbolic.solve_in_place_scratch::<f64>(ncols, self.par))
                        .map_err(|_| SolveError::Numeric("out of memory".into()))?;
                lu_ref.solve_in_place_with_conj(
                    faer::Conj::No,
                    MatMut::from_column_major_slice_mut(rhs, n, ncols),
                    self.par,
                    MemStack::new(&mut buf),
                );
            }
        }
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

    /// A symmetric 2-D five-point Laplacian on an `m × m` grid with `shift` on the diagonal, plus random
    /// symmetric off-diagonal couplings of distant pairs (a pattern AMD has to work on).
    pub(super) fn symmetric(m: usize, shift: f64) -> (Pattern, Vec<f64>) {
        let n = m * m;
        let id = |i: usize, j: usize| (j * m + i) as u32;
        let mut e = Vec::new();
        for j in 0..m {
            for i in 0..m {
                if i + 1 < m {
                    e.push((id(i, j), id(i + 1, j)));
                    e.push((id(i + 1, j), id(i, j)));
                }
                if j + 1 < m {
                    e.push((id(i, j), id(i, j + 1)));
                    e.push((id(i, j + 1), id(i, j)));
                }
            }
        }
        for k in 0..n / 7 {
            let (a, b) = ((k * 31) % n, (k * 17 + 5) % n);
            if a != b {
                e.push((a as u32, b as u32));
                e.push((b as u32, a as u32));
            }
        }
        let p = Pattern::from_entries(n, e).unwrap();
        let mut v = vec![0.0; p.nnz()];
        for c in 0..n {
            for k in p.col_ptr[c] as usize..p.col_ptr[c + 1] as usize {
                let r = p.row_idx[k] as usize;
                v[k] = if r == c {
                    0.0
                } else {
                    -0.5 - 0.4 * (((r.min(c) * 13 + r.max(c) * 7) % 10) as f64 / 10.0)
                };
            }
        }
        // Diagonal: row sum magnitude (diagonally dominant, positive definite) plus the shift.
        for c in 0..n {
            let (lo, hi) = (p.col_ptr[c] as usize, p.col_ptr[c + 1] as usize);
            let sum: f64 = v[lo..hi].iter().map(|x| x.abs()).sum();
            let d = p.position(c as u32, c as u32).unwrap() as usize;
            v[d] = sum + 0.1 + shift;
        }
        (p, v)
    }

    fn residual(p: &Pattern, v: &[f64], x: &[f64], b: &[f64]) -> f64 {
        let mut ax = vec![0.0; p.n];
        p.mul_vec(v, x, &mut ax);
        ax.iter()
            .zip(b)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / b.iter().map(|b| b.abs()).fold(0.0, f64::max)
    }

    fn solve_with(method: Method, p: &Pattern, v: &[f64], b: &[f64]) -> (Vec<f64>, Factorisation) {
        let mut s = LuSolver::with_method(p.clone(), method).unwrap();
        s.factorize(v).unwrap();
        let mut x = b.to_vec();
        s.solve_in_place(&mut x, b.len() / p.n).unwrap();
        (x, s.factorisation().unwrap())
    }

    #[test]
    fn symmetric_positive_definite_uses_cholesky_and_agrees_with_lu() {
        let (p, v) = symmetric(30, 0.0);
        let n = p.n;
        let b: Vec<f64> = (0..3 * n).map(|i| ((i * 11) % 17) as f64 - 8.0).collect();
        let (xc, fc) = solve_with(Method::Auto, &p, &v, &b);
        let (xl, fl) = solve_with(Method::Lu, &p, &v, &b);
        assert_eq!((fc, fl), (Factorisation::Cholesky, Factorisation::Lu));
        for k in 0..3 {
            let cols = k * n..(k + 1) * n;
            assert!(residual(&p, &v, &xc[cols.clone()], &b[cols.clone()]) < 1e-13);
            assert!(residual(&p, &v, &xl[cols.clone()], &b[cols]) < 1e-13);
        }
        let diff = xc
            .iter()
            .zip(&xl)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let scale = xl.iter().map(|a| a.abs()).fold(0.0, f64::max);
        assert!(diff < 1e-12 * scale, "Cholesky and LU differ by {diff}");
        let s = LuSolver::new(p).unwrap();
        assert!(s.cholesky_factor_entries().is_some_and(|e| e >= n));
    }

    #[test]
    fn nested_dissection_solves_as_amd_does_with_less_fill_on_a_grid() {
        let (p, v) = symmetric(60, 0.0);
        let n = p.n;
        // the same values made unsymmetric (above-diagonal entries 1 % larger): the multifrontal LU
        let mut u = v.clone();
        for c in 0..n {
            for k in p.col_ptr[c] as usize..p.col_ptr[c + 1] as usize {
                if (p.row_idx[k] as usize) < c {
                    u[k] *= 1.01;
                }
            }
        }
        let b: Vec<f64> = (0..2 * n).map(|i| ((i * 11) % 17) as f64 - 8.0).collect();
        let mut entries = Vec::new();
        for ordering in [Ordering::Amd, Ordering::NestedDissection] {
            let mut s = LuSolver::with_ordering(p.clone(), Method::Auto, ordering).unwrap();
            entries.push(s.cholesky_factor_entries().unwrap());
            for (values, kind) in [
                (&v, Factorisation::Cholesky),
                (&u, Factorisation::FrontalLu),
            ] {
                s.factorize(values).unwrap();
                assert_eq!(s.factorisation(), Some(kind), "{ordering:?}");
                let mut x = b.clone();
                s.solve_in_place(&mut x, 2).unwrap();
                for k in 0..2 {
                    let cols = k * n..(k + 1) * n;
                    let r = residual(&p, values, &x[cols.clone()], &b[cols]);
                    assert!(r < 1e-13, "{ordering:?} {kind:?}: residual {r}");
                }
            }
        }
        assert!(
            entries[1] < entries[0],
            "nested dissection {} factor entries, AMD {}",
            entries[1],
            entries[0]
        );
        assert_eq!(Ordering::for_size(1000), Ordering::Amd);
        assert_eq!(
            Ordering::for_size(ordering::NESTED_DISSECTION_MIN_EQUATIONS),
            Ordering::NestedDissection
        );
    }

    #[test]
    fn round_off_asymmetry_is_symmetric_but_a_real_one_is_not() {
        let (p, mut v) = symmetric(12, 0.0);
        let b: Vec<f64> = (0..p.n).map(|i| (i % 5) as f64).collect();
        // Perturb one off-diagonal entry by round-off: still Cholesky.
        let k = p.position(1, 0).unwrap() as usize;
        v[k] *= 1.0 + 1e-15;
        assert_eq!(
            solve_with(Method::Auto, &p, &v, &b).1,
            Factorisation::Cholesky
        );
        // A real asymmetry (the cohesive tangent after softening): the multifrontal LU, and the solution
        // is right.
        v[k] *= 1.0 + 1e-6;
        let (x, f) = solve_with(Method::Auto, &p, &v, &b);
        assert_eq!(f, Factorisation::FrontalLu);
        assert!(residual(&p, &v, &x, &b) < 1e-13);
    }

    #[test]
    fn symmetric_indefinite_falls_back_to_lu_and_stays_there() {
        let (p, spd) = symmetric(12, 0.0);
        let (_, mut indefinite) = symmetric(12, 0.0);
        // Flip the sign of a few diagonal entries: symmetric, nonsingular, not positive definite.
        for c in [3u32, 40, 77] {
            let d = p.position(c, c).unwrap() as usize;
            indefinite[d] = -indefinite[d];
        }
        let b: Vec<f64> = (0..p.n).map(|i| (i % 3) as f64 - 1.0).collect();
        let mut s = LuSolver::new(p.clone()).unwrap();
        s.factorize(&spd).unwrap();
        assert_eq!(s.factorisation(), Some(Factorisation::Cholesky));
        s.factorize(&indefinite).unwrap();
        assert_eq!(s.factorisation(), Some(Factorisation::FrontalLu));
        let mut x = b.clone();
        s.solve_in_place(&mut x, 1).unwrap();
        assert!(residual(&p, &indefinite, &x, &b) < 1e-12);
        // Positive definite again: LU is kept (sticky), still correct.
        let spd2: Vec<f64> = spd.iter().map(|a| 2.0 * a).collect();
        s.factorize(&spd2).unwrap();
        assert_eq!(s.factorisation(), Some(Factorisation::FrontalLu));
        let mut x = b.clone();
        s.solve_in_place(&mut x, 1).unwrap();
        assert!(residual(&p, &spd2, &x, &b) < 1e-13);
    }

    #[test]
    fn unchanged_values_keep_the_factorisation() {
        let (p, v) = symmetric(10, 0.0);
        let mut s = LuSolver::new(p.clone()).unwrap();
        s.factorize(&v).unwrap();
        s.factorize(&v).unwrap();
        assert_eq!(s.reused_factorisations(), 1);
        let mut w = v.clone();
        w[0] *= 1.5;
        s.factorize(&w).unwrap();
        assert_eq!(
            s.reused_factorisations(),
            1,
            "changed values are refactorised"
        );
        let b = vec![1.0; p.n];
        let mut x = b.clone();
        s.solve_in_place(&mut x, 1).unwrap();
        assert!(residual(&p, &w, &x, &b) < 1e-13);
        s.refactorize(&w).unwrap();
        assert_eq!(s.reused_factorisations(), 1);
        // A failed factorisation forgets the old one: no stale reuse, no stale solve.
        let mut bad = w.clone();
        for k in p.col_ptr[4] as usize..p.col_ptr[5] as usize {
            bad[k] = 0.0;
        }
        for c in 0..p.n as u32 {
            if let Some(k) = p.position(4, c) {
                bad[k as usize] = 0.0;
            }
        }
        let r = s.factorize(&bad).and_then(|_| {
            let mut y = b.clone();
            s.solve_in_place(&mut y, 1)
        });
        assert!(r.is_err(), "singular symmetric matrix accepted");
    }

    #[test]
    fn unsymmetric_pattern_uses_lu() {
        // Lower bidiagonal: (i, i−1) present, (i−1, i) absent.
        let n = 50;
        let e: Vec<(u32, u32)> = (1..n as u32).map(|i| (i, i - 1)).collect();
        let p = Pattern::from_entries(n, e).unwrap();
        let mut v = vec![0.0; p.nnz()];
        for c in 0..n as u32 {
            v[p.position(c, c).unwrap() as usize] = 2.0;
            if let Some(k) = p.position(c + 1, c) {
                v[k as usize] = -1.0;
            }
        }
        let b = vec![1.0; n];
        let (x, f) = solve_with(Method::Auto, &p, &v, &b);
        assert_eq!(f, Factorisation::Lu);
        assert!(residual(&p, &v, &x, &b) < 1e-14);
        assert!(LuSolver::new(p)
            .unwrap()
            .cholesky_factor_entries()
            .is_none());
    }
}
