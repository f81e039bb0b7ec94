//! One bordered Newton iteration loop for any path-following constraint.
//!
//! Residual `r = λ f̂ + f_c − f_int(a)`. Each iteration: update the law at every point (parallel), assemble
//! `K_T` and `f_int`, refactorise `K_T` numerically (the symbolic analysis is kept), solve once with the two
//! columns `[f̂ | r]`, then by block elimination `δλ = −(g + h·d_r)/(w + h·d_f)`, `δa = d_r + δλ d_f`.
//! Converged when `‖r‖ ≤ tol · max(‖λ f̂ + f_c‖, F_floor)` and `|g| ≤ tol · scale(g)`.

use super::control::{Constraint, Linearised};
use crate::assembly::{Assembler, AssemblyError, Energies, PointResult};
use crate::law::gbk::GbkState;
use crate::linsolve::{LuSolver, SolveError};
use crate::model::Model;

/// Why a step's iterations failed (the step is then rolled back and cut).
#[derive(Debug, thiserror::Error)]
pub enum NewtonFailure {
    #[error("no convergence in {0} iterations (relative residual {1:.2e})")]
    MaxIterations(usize, f64),
    #[error("diverging: residual grew to {0:.2e} of the initial one")]
    Diverging(f64),
    #[error("stagnating at relative residual {0:.2e}")]
    Stagnating(f64),
    #[error("non-finite residual or increment")]
    NotFinite,
    #[error("constraint is singular (w + h·d_f = {0:.2e})")]
    SingularConstraint(f64),
    #[error(transparent)]
    Law(#[from] AssemblyError),
    #[error(transparent)]
    Linear(#[from] SolveError),
}

/// Tolerances of one step.
#[derive(Clone, Copy, Debug)]
pub struct NewtonSettings {
    /// Relative force tolerance.
    pub tolerance: f64,
    /// Absolute force floor `F_floor` (N).
    pub force_floor: f64,
    pub max_iterations: usize,
}

/// The assembled system and its workspaces, reused by every iteration of every step.
pub struct System<'m> {
    pub model: &'m Model,
    pub assembler: Assembler,
    pub lu: LuSolver,
    values: Vec<f64>,
    /// Internal force on node DOFs at the last assembly.
    pub f_full: Vec<f64>,
    /// Displacements on node DOFs at the last assembly.
    pub u_full: Vec<f64>,
    f_int: Vec<f64>,
    residual: Vec<f64>,
    rhs: Vec<f64>,
    /// Cumulative times (s) of law updates + assembly, and of factorisation + solve.
    pub time_assembly: f64,
    pub time_factor: f64,
    pub factorisations: usize,
}

/// A trial (or converged) state.
#[derive(Clone, Debug)]
pub struct State {
    /// Equation unknowns (m).
    pub a: Vec<f64>,
    /// Load factor λ.
    pub lambda: f64,
    /// Point results at `a` relative to the committed history.
    pub points: Vec<[PointResult; 2]>,
    pub energies: Energies,
}

impl State {
    /// The undeformed state.
    pub fn zero(model: &Model) -> Self {
        State {
            a: vec![0.0; model.dofs.n_eq],
            lambda: 0.0,
            points: vec![[PointResult::default(); 2]; model.mesh.interfaces.len()],
            energies: Energies::default(),
        }
    }
}

impl<'m> System<'m> {
    /// Pattern, positions, bulk stiffness and symbolic LU of `model`.
    pub fn new(model: &'m Model) -> Result<Self, NewtonFailure> {
        let assembler = Assembler::new(model)?;
        let lu = LuSolver::new(assembler.pattern.clone())?;
        let n = model.dofs.n_eq;
        Ok(System {
            model,
            values: vec![0.0; assembler.nnz()],
            assembler,
            lu,
            f_full: vec![0.0; 2 * model.nodes()],
            u_full: vec![0.0; 2 * model.nodes()],
            f_int: vec![0.0; n],
            residual: vec![0.0; n],
            rhs: vec![0.0; 2 * n],
            time_assembly: 0.0,
            time_factor: 0.0,
            factorisations: 0,
        })
    }

    /// Law update and assembly at `state` (point results and energies written into it); with `matrix`, the
    /// tangent values too. Returns `‖r‖` and the force scale `‖λ f̂ + f_c‖`.
    pub fn evaluate(
        &mut self,
        committed: &[[GbkState; 2]],
        state: &mut State,
        matrix: bool,
    ) -> Result<(f64, f64), NewtonFailure> {
        let t0 = std::time::Instant::now();
        let model = self.model;
        model.dofs.expand(&state.a, &mut self.u_full);
        self.assembler
            .update_points(model, committed, &self.u_full, &mut state.points)?;
        let values = if matrix {
            Some(self.values.as_mut_slice())
        } else {
            None
        };
        state.energies =
            self.assembler
                .assemble(model, &self.u_full, &state.points, &mut self.f_full, values);
        model.dofs.gather(&self.f_full, &mut self.f_int);
        let (mut rr, mut ff) = (0.0, 0.0);
        for e in 0..model.dofs.n_eq {
            let ext = state.lambda * model.reference_load[e] + model.constant_load[e];
            let r = ext - self.f_int[e];
            self.residual[e] = r;
            rr += r * r;
            ff += ext * ext;
        }
        self.time_assembly += t0.elapsed().as_secs_f64();
        Ok((rr.sqrt(), ff.sqrt()))
    }

    /// Factorises the last assembled tangent and solves `K [d_f | d_r] = [f̂ | r]`; returns `(d_f, d_r)`.
    fn solve_bordered(&mut self) -> Result<(&[f64], &[f64]), NewtonFailure> {
        let t0 = std::time::Instant::now();
        let n = self.model.dofs.n_eq;
        self.lu.factorize(&self.values)?;
        self.factorisations += 1;
        self.rhs[..n].copy_from_slice(&self.model.reference_load);
        self.rhs[n..].copy_from_slice(&self.residual);
        self.lu.solve_in_place(&mut self.rhs, 2)?;
        self.time_factor += t0.elapsed().as_secs_f64();
        let (df, dr) = self.rhs.split_at(n);
        Ok((df, dr))
    }

    /// Solves `K_T d = f̂` at `state` (the tangent response to the reference load).
    pub fn reference_response(
        &mut self,
        committed: &[[GbkState; 2]],
        state: &mut State,
    ) -> Result<Vec<f64>, NewtonFailure> {
        self.evaluate(committed, state, true)?;
        let (df, _) = self.solve_bordered()?;
        Ok(df.to_vec())
    }

    /// Iterates from `state` (the predictor, relative to the committed `start`) until the residual and the
    /// constraint converge. On failure `state` is left in an undefined trial state; the caller restores it.
    pub fn iterate(
        &mut self,
        committed: &[[GbkState; 2]],
        start: &State,
        state: &mut State,
        constraint: &Constraint<'_>,
        settings: &NewtonSettings,
    ) -> Result<usize, NewtonFailure> {
        let n = self.model.dofs.n_eq;
        let mut da = vec![0.0; n];
        let mut first = None;
        let mut history: Vec<f64> = Vec::new();
        for it in 0..=settings.max_iterations {
            let (rnorm, fnorm) = self.evaluate(committed, state, true)?;
            let scale = fnorm.max(settings.force_floor).max(f64::MIN_POSITIVE);
            let rel = rnorm / scale;
            if !rel.is_finite() {
                return Err(NewtonFailure::NotFinite);
            }
            for e in 0..n {
                da[e] = state.a[e] - start.a[e];
            }
            let lin: Linearised = constraint.linearise(
                self.model,
                committed,
                &state.points,
                &da,
                state.lambda - start.lambda,
            );
            let g_ok = lin.g.abs() <= settings.tolerance * lin.scale.max(f64::MIN_POSITIVE)
                || lin.g == 0.0;
            if it > 0 && rel <= settings.tolerance && g_ok {
                return Ok(it);
            }
            if it == settings.max_iterations {
                return Err(NewtonFailure::MaxIterations(it, rel));
            }
            // Divergence is judged against the residual after the first correction (the predictor's one):
            // at iteration 0 the residual is that of the previous equilibrium and tells nothing.
            if it == 1 {
                first = Some(rel.max(settings.tolerance));
            }
            if let Some(r1) = first {
                if it > 3 && rel > 1e3 * r1 {
                    return Err(NewtonFailure::Diverging(rel / r1));
                }
            }
            history.push(rel);
            if it >= 8 {
                let old = history[history.len() - 6];
                if rel > 0.9 * old && rel > 1e3 * settings.tolerance {
                    return Err(NewtonFailure::Stagnating(rel));
                }
            }
            let (df, dr) = self.solve_bordered()?;
            let (hdr, hdf) = match &lin.h {
                Some(h) => (dot(h, dr), dot(h, df)),
                None => (0.0, 0.0),
            };
            let denom = lin.w + hdf;
            if denom == 0.0 || !denom.is_finite() {
                return Err(NewtonFailure::SingularConstraint(denom));
            }
            let dl = -(lin.g + hdr) / denom;
            if !dl.is_finite() {
                return Err(NewtonFailure::NotFinite);
            }
            for e in 0..n {
                state.a[e] += dr[e] + dl * df[e];
            }
            state.lambda += dl;
        }
        Err(NewtonFailure::MaxIterations(
            settings.max_iterations,
            f64::NAN,
        ))
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
