//! One bordered Newton iteration loop for any path-following constraint.
//!
//! Residual `r = λ f̂ + f_c − f_int(a)`. Each iteration: update the law at every point (parallel), assemble
//! `K_T` and `f_int`, refactorise `K_T` numerically (the symbolic analysis is kept), solve once with the two
//! columns `[f̂ | r]`, then by block elimination `δλ = −(g + h·d_r)/(w + h·d_f)`, `δa = d_r + δλ d_f`.
//! Converged when `‖r‖ ≤ tol · max(‖λ f̂ + f_c‖, F_floor)` and `|g| ≤ tol · scale(g)`.

use super::chord::Chord;
use super::control::{Constraint, Linearised};
use super::held::release_overshooting;
use crate::assembly::{Assembler, AssemblyError, Energies, PointResult, PointRule};
use crate::law::gbk::{GbkState, Regime};
use crate::linsolve::{LuSolver, Pattern, SolveError};
use crate::model::{InterfaceLaw, Model};
use nalgebra::Matrix2;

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
    #[error(
        "a point held elastic overshoots its strength surface by {0:.2e} σt0 (limit {HELD_OVERSHOOT:.0e})"
    )]
    HeldOvershoot(f64),
    #[error(transparent)]
    Law(#[from] AssemblyError),
    #[error(transparent)]
    Linear(#[from] SolveError),
}

/// A point whose regime switches between elastic and inelastic this many times within one step is held
/// elastic for the rest of the step's iterations (see [`System::iterate`]).
pub const HOLD_AFTER_FLIPS: u8 = 3;
/// Largest yield value of a held point at convergence, as a fraction of its σt0; beyond it the step fails
/// (and is cut).
pub const HELD_OVERSHOOT: f64 = 3e-2;
/// A point whose piece of the law (regime or trial branch) changes this many times between accepted
/// iterates of one step keeps its last secant tangent for the rest of the step (the residual stays exact).
pub const FREEZE_SECANT_AFTER_FLIPS: u8 = 3;

/// Inverse iterations of [`System::conditioning`].
pub const CONDITION_ITERATIONS: usize = 12;

/// The conditioning estimate of the initial tangent ([`System::conditioning`]).
#[derive(Clone, Debug)]
pub struct Conditioning {
    /// Estimated condition number of the Jacobi-scaled tangent (∞: singular).
    pub condition: f64,
    /// The softest mode found, on the equations (m, arbitrary scale).
    pub mode: Vec<f64>,
}

/// Tolerances of one step.
#[derive(Clone, Copy, Debug)]
pub struct NewtonSettings {
    /// Relative force tolerance.
    pub tolerance: f64,
    /// Absolute force floor `F_floor` (N).
    pub force_floor: f64,
    pub max_iterations: usize,
    /// Secondary relative tolerance: an iteration that stagnates or runs out of iterations below it is
    /// accepted (non-smooth points switching branch can keep the residual from reaching `tolerance`).
    pub loose_tolerance: f64,
    /// Hold elastic the points that keep switching between loading and unloading ([`HOLD_AFTER_FLIPS`]).
    pub hold_flipping_points: bool,
    /// Keep a copy of the first linear system solved (iteration 0) in [`System::captured`].
    pub capture: bool,
    /// Largest merit ratio of a correction after which the next one reuses the factorisation
    /// ([`Chord`]); 0: every correction factorises.
    pub chord_contraction: f64,
}

/// One bordered solve `K [d_f | d_r] = [f̂ | r]` of Newton's method, as the solver saw it: `K` in compressed
/// columns on the equations (the pattern of the assembler), the two right-hand sides and the two solutions
/// column after column (`n` entries each).
#[derive(Clone, Debug, PartialEq)]
pub struct LinearSystem {
    pub n: usize,
    pub col_ptr: Vec<u32>,
    pub row_idx: Vec<u32>,
    /// `K`: the tangent `K_T`, plus `γ C` in a relaxation step (N/m).
    pub values: Vec<f64>,
    /// `[f̂ | r]` (N).
    pub rhs: Vec<f64>,
    /// `[d_f | d_r]` (m per unit λ, m).
    pub solution: Vec<f64>,
}

/// How a step converged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Converged {
    pub iterations: usize,
    /// Accepted on the secondary tolerance.
    pub loose: bool,
    /// Points held elastic in the step ([`HOLD_AFTER_FLIPS`]).
    pub held: usize,
    /// Of the `iterations`, the corrections that reused a factorisation ([`Chord`]).
    pub chords: usize,
}

/// The assembled system and its workspaces, reused by every iteration of every step.
pub struct System<'m> {
    pub model: &'m Model,
    pub assembler: Assembler,
    pub lu: LuSolver,
    /// `K_T + γ C` of the last evaluation of a relaxation step with a matrix (`damped`); otherwise the
    /// matrix is the assembler's tangent ([`Assembler::values`]).
    values: Vec<f64>,
    damped: bool,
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
    /// Corrections that reused the last factorisation ([`Chord`]), over the run and in this attempt.
    pub chord_solves: usize,
    attempt_chords: usize,
    /// `d_f = K⁻¹ f̂` of the last factorisation, for the chord corrections that reuse it.
    df_last: Vec<f64>,
    /// Points held elastic in the current step, and how often each switched regime in it.
    held: Vec<[bool; 2]>,
    n_held: usize,
    /// Held points released in the current step because they overshot ([`Self::release_held`]).
    released: Vec<[bool; 2]>,
    /// Release a held point that overshoots its strength surface at convergence and iterate on, instead of
    /// failing the step.
    pub release_held: bool,
    /// After a release, the stagnation test starts afresh (its window held the residuals before it).
    pub release_restarts: bool,
    /// Point releases over the run.
    pub points_released: usize,
    flips: Vec<[u8; 2]>,
    /// Changes of piece of every point between accepted iterates of the current step, and the secant
    /// tangent frozen for those that reached [`FREEZE_SECANT_AFTER_FLIPS`].
    piece_flips: Vec<[u8; 2]>,
    frozen: Vec<[Option<Matrix2<f64>>; 2]>,
    /// Point-steps with a frozen secant, over the run.
    pub frozen_secants: usize,
    /// The damping matrix `C` of relaxation steps: the initial (elastic) tangent, in pattern order (N/m;
    /// [`Self::capture_damping`]).
    damping: Vec<f64>,
    /// `γ (a − a₀)` and the damping force (N per equation) of the current evaluation, reused.
    damping_scratch: (Vec<f64>, Vec<f64>),
    /// The linear system of the last iteration asked for by [`NewtonSettings::capture`].
    pub captured: Option<LinearSystem>,
    /// Buffers reused by every iteration: the increment `a − a_start` of an evaluation, and the iterate
    /// a correction starts from.
    da: Vec<f64>,
    base: State,
}

/// The kind of step [`System::iterate`] solves, passed with every call (the system keeps no step mode).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepKind<'a> {
    /// Equilibrium `λ f̂ + f_c − f_int(a) = 0`, the law updated implicitly at every point.
    Implicit,
    /// A relaxation step: pseudo-time Euler on damped equilibrium `λ f̂ + f_c − f_int(a) − γ C (a − a₀) = 0`,
    /// with `C` the elastic tangent (stiffness-proportional damping, [`System::capture_damping`]), `γ ≥ 0` the
    /// (dimensionless) damping and `a₀ = origin` the unknowns at the start of the step (m). The damping
    /// force `γ C (a − a₀)` is the out-of-balance force left at the end of the step; it vanishes at
    /// equilibrium. With `C` the elastic stiffness the iteration matrix `K_T + γ C` is positive definite once
    /// `γ` exceeds the ratio of the steepest softening slopes to the interface stiffness (about 1e-3 here),
    /// and the load still reaches the control's monitor through `C` however large `γ` is (a diagonal damping
    /// would decouple them and make the bordered constraint singular).
    Relaxed { gamma: f64, origin: &'a [f64] },
}

/// A trial (or converged) state.
#[derive(Clone, Debug, Default)]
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
    /// Makes `self` a copy of `other`, reusing its buffers.
    pub fn copy_from(&mut self, other: &State) {
        self.a.clone_from(&other.a);
        self.lambda = other.lambda;
        self.points.clone_from(&other.points);
        self.energies = other.energies;
    }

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
            values: Vec::new(),
            damped: false,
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
            chord_solves: 0,
            attempt_chords: 0,
            df_last: Vec::new(),
            held: vec![[false; 2]; model.mesh.interfaces.len()],
            n_held: 0,
            released: vec![[false; 2]; model.mesh.interfaces.len()],
            release_held: false,
            release_restarts: false,
            points_released: 0,
            flips: vec![[0; 2]; model.mesh.interfaces.len()],
            piece_flips: vec![[0; 2]; model.mesh.interfaces.len()],
            frozen: vec![[None; 2]; model.mesh.interfaces.len()],
            frozen_secants: 0,
            damping: Vec::new(),
            damping_scratch: (Vec::new(), Vec::new()),
            captured: None,
            da: Vec::new(),
            base: State::default(),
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
        self.evaluate_against(committed, state, matrix, None, StepKind::Implicit)
    }

    /// [`Self::evaluate`]; with `previous` (the point results of the previous iterate), a point whose regime
    /// or trial branch ([`crate::law::gbk::TrialBranch`]) changed since then gets the secant (Broyden)
    /// update of its tangent through both states, `D ← D + ((Δt − D Δu) Δuᵀ)/|Δu|²`. A consistent tangent
    /// is exact only on one side of such a switch (loading/unloading, contact, corner, the secant branch of
    /// a damaged crack); at the points that flip between two iterations of a softening structure the secant
    /// spans the kink and stops Newton's method from cycling. Only the matrix changes: the residual, and so
    /// the converged state, is exact.
    ///
    /// The branch matters on its own: a fully damaged crack (`D = 1`) sliding closed in compression has
    /// normal slope ≈ `k_n` while its trial is closed and ≈ 0 once its trial gap opens (the secant branch
    /// `(1 − D) k_n`), with the same regime label; in the default Brazilian disc one such point made every
    /// attempt of step 264 cycle at a relative residual of 3e-3 until this update was applied to it.
    fn evaluate_against(
        &mut self,
        committed: &[[GbkState; 2]],
        state: &mut State,
        matrix: bool,
        previous: Option<&[[PointResult; 2]]>,
        kind: StepKind<'_>,
    ) -> Result<(f64, f64), NewtonFailure> {
        let t0 = std::time::Instant::now();
        let model = self.model;
        model.dofs.expand(&state.a, &mut self.u_full);
        let rule = if self.n_held > 0 {
            PointRule::Held(&self.held)
        } else {
            PointRule::Implicit
        };
        let frozen = &self.frozen;
        state.energies = self.assembler.update_and_assemble_kept(
            model,
            committed,
            &self.u_full,
            &mut state.points,
            rule,
            |i, p| super::secant::apply_one(i, p, previous, frozen),
            &mut self.f_full,
            matrix,
        )?;
        if matrix {
            self.damped = false;
        }
        model.dofs.gather(&self.f_full, &mut self.f_int);
        if let StepKind::Relaxed { gamma, origin } = kind {
            // computed apart, then added: the force is the one `damping_force` reports, to the bit
            let (dx, force) = &mut self.damping_scratch;
            damping_force_into(
                &self.assembler.pattern,
                &self.damping,
                (gamma, origin),
                &state.a,
                dx,
                force,
            );
            self.f_int
                .iter_mut()
                .zip(force.iter())
                .for_each(|(f, d)| *f += d);
            if matrix {
                let g = gamma;
                self.values.clear();
                self.values.extend(
                    self.assembler
                        .values()
                        .iter()
                        .zip(&self.damping)
                        .map(|(v, c)| v + g * c),
                );
                self.damped = true;
            }
        }
        let (mut rr, mut ff) = (0.0, 0.0);
        for e in 0..model.dofs.n_eq {
            let ext = state.lambda * model.reference_load[e] + model.constant_load[e];
            let r = ext - self.f_int[e];
            self.residual[e] = r;
            rr += r * r;
            ff += ext * ext;
        }
        self.time_assembly += t0.elapsed().as_secs_f64();
        if !in_square_range(rr) || !in_square_range(ff) {
            // forces beyond ~1e154 N or below ~1e-154 N: their squares overflow or underflow
            let ext = (0..model.dofs.n_eq)
                .map(|e| state.lambda * model.reference_load[e] + model.constant_load[e]);
            return Ok((scaled_norm(self.residual.iter().copied()), scaled_norm(ext)));
        }
        Ok((rr.sqrt(), ff.sqrt()))
    }

    /// Factorises the last assembled tangent and solves `K [d_f | d_r] = [f̂ | r]`; returns `(d_f, d_r)`.
    /// With `capture`, the system and its solution are kept in [`Self::captured`].
    fn solve_bordered(&mut self, capture: bool) -> Result<(&[f64], &[f64]), NewtonFailure> {
        let t0 = std::time::Instant::now();
        let n = self.model.dofs.n_eq;
        let values = if self.damped {
            &self.values
        } else {
            self.assembler.values()
        };
        self.lu.factorize(values)?;
        self.factorisations += 1;
        self.rhs[..n].copy_from_slice(&self.model.reference_load);
        self.rhs[n..].copy_from_slice(&self.residual);
        let rhs = capture.then(|| self.rhs.clone());
        self.lu.solve_in_place(&mut self.rhs, 2)?;
        self.df_last.clear();
        self.df_last.extend_from_slice(&self.rhs[..n]);
        self.time_factor += t0.elapsed().as_secs_f64();
        if let Some(rhs) = rhs {
            let pattern = &self.assembler.pattern;
            self.captured = Some(LinearSystem {
                n,
                col_ptr: pattern.col_ptr.clone(),
                row_idx: pattern.row_idx.clone(),
                values: self.tangent_values().to_vec(),
                rhs,
                solution: self.rhs.clone(),
            });
        }
        let (df, dr) = self.rhs.split_at(n);
        Ok((df, dr))
    }

    /// A chord solve: `d_r = K⁻¹ r` with the last factorisation (not of the current tangent), and that
    /// factorisation's `d_f`; returns `(d_f, d_r)`.
    fn solve_chord(&mut self) -> Result<(&[f64], &[f64]), NewtonFailure> {
        let t0 = std::time::Instant::now();
        let n = self.model.dofs.n_eq;
        self.rhs[..n].copy_from_slice(&self.df_last);
        self.rhs[n..].copy_from_slice(&self.residual);
        self.lu.solve_in_place(&mut self.rhs[n..], 1)?;
        self.chord_solves += 1;
        self.attempt_chords += 1;
        self.time_factor += t0.elapsed().as_secs_f64();
        let (df, dr) = self.rhs.split_at(n);
        Ok((df, dr))
    }

    /// Keeps the last assembled tangent as the damping `C` of relaxation steps: call it after assembling
    /// the initial, elastic tangent (symmetric positive definite).
    pub fn capture_damping(&mut self) {
        self.damping = self.tangent_values().to_vec();
    }

    /// The matrix of the last evaluation with one: the assembler's tangent, or `K_T + γ C` in a relaxation
    /// step.
    fn tangent_values(&self) -> &[f64] {
        if self.damped {
            &self.values
        } else {
            self.assembler.values()
        }
    }

    /// Estimates the conditioning of the initial tangent (the one [`Self::capture_damping`] kept, still
    /// factorised): the condition number of the Jacobi-scaled matrix `S = D^{-½} K D^{-½}` (`D` the diagonal,
    /// which removes the units of the equations), from Gershgorin's bound on its largest eigenvalue and
    /// [`CONDITION_ITERATIONS`] steps of inverse iteration towards its smallest, and the softest mode
    /// found (equation unknowns, scaled back to displacements). A zero or negative diagonal, or a solve that
    /// is not finite, is a singular matrix (condition ∞). Nothing of the solver's state changes but the LU's
    /// counters.
    pub fn conditioning(&mut self) -> Result<Conditioning, NewtonFailure> {
        let n = self.model.dofs.n_eq;
        let pattern = &self.assembler.pattern;
        let k = &self.damping;
        let mut diag = vec![0.0; n];
        for (e, d) in diag.iter_mut().enumerate() {
            *d = pattern
                .position(e as u32, e as u32)
                .map_or(0.0, |p| k[p as usize]);
        }
        if let Some(e) = diag.iter().position(|d| d.is_nan() || *d <= 0.0) {
            let mut mode = vec![0.0; n];
            mode[e] = 1.0;
            return Ok(Conditioning {
                condition: f64::INFINITY,
                mode,
            });
        }
        let sqrt_d: Vec<f64> = diag.iter().map(|d| d.sqrt()).collect();
        // Gershgorin: λ_max(S) ≤ max_i Σ_j |K_ij| / √(D_i D_j)
        let mut rows = vec![0.0; n];
        for col in 0..n {
            for p in pattern.col_ptr[col] as usize..pattern.col_ptr[col + 1] as usize {
                let row = pattern.row_idx[p] as usize;
                rows[row] += k[p].abs() / (sqrt_d[row] * sqrt_d[col]);
            }
        }
        let upper = rows.iter().fold(0.0f64, |m, r| m.max(*r));
        // inverse iteration on S: S y = x ⇔ K z = D^{½} x, y = D^{½} z
        let mut x = vec![1.0 / (n as f64).sqrt(); n];
        let mut kz = vec![0.0; n];
        let mut lowest = f64::INFINITY;
        for _ in 0..CONDITION_ITERATIONS {
            let mut z: Vec<f64> = x.iter().zip(&sqrt_d).map(|(x, d)| x * d).collect();
            self.lu.solve_in_place(&mut z, 1)?;
            let mut y: Vec<f64> = z.iter().zip(&sqrt_d).map(|(z, d)| z * d).collect();
            let ny = norm(&y);
            if !ny.is_finite() || ny == 0.0 {
                return Ok(Conditioning {
                    condition: f64::INFINITY,
                    mode: x.iter().zip(&sqrt_d).map(|(x, d)| x / d).collect(),
                });
            }
            y.iter_mut().for_each(|v| *v /= ny);
            x = y;
            // Rayleigh quotient xᵀ S x = vᵀ K v with v = D^{-½} x
            let v: Vec<f64> = x.iter().zip(&sqrt_d).map(|(x, d)| x / d).collect();
            pattern.mul_vec(k, &v, &mut kz);
            lowest = dot(&v, &kz);
        }
        let condition = if lowest > 0.0 {
            upper / lowest
        } else {
            f64::INFINITY
        };
        Ok(Conditioning {
            condition,
            mode: x.iter().zip(&sqrt_d).map(|(x, d)| x / d).collect(),
        })
    }

    /// The damping force `γ C (a − a₀)` (N per equation) of a relaxation step at unknowns `a`; empty for an
    /// implicit step.
    pub fn damping_force(&self, kind: StepKind<'_>, a: &[f64]) -> Vec<f64> {
        let StepKind::Relaxed { gamma, origin } = kind else {
            return Vec::new();
        };
        let (mut dx, mut y) = (Vec::new(), Vec::new());
        damping_force_into(
            &self.assembler.pattern,
            &self.damping,
            (gamma, origin),
            a,
            &mut dx,
            &mut y,
        );
        y
    }

    /// Solves `K d = f̂` at `state` (the tangent response to the reference load), with `K = K_T` for an
    /// implicit step and `K_T + γ C` for a relaxed one.
    pub fn reference_response(
        &mut self,
        committed: &[[GbkState; 2]],
        state: &mut State,
        kind: StepKind<'_>,
    ) -> Result<Vec<f64>, NewtonFailure> {
        self.evaluate_against(committed, state, true, None, kind)?;
        let (df, _) = self.solve_bordered(false)?;
        Ok(df.to_vec())
    }

    /// Evaluates `state` and its constraint: the relative residual and the linearised constraint.
    #[allow(clippy::too_many_arguments)]
    fn measure(
        &mut self,
        committed: &[[GbkState; 2]],
        start: &State,
        state: &mut State,
        constraint: &Constraint<'_>,
        settings: &NewtonSettings,
        previous: Option<&[[PointResult; 2]]>,
        kind: StepKind<'_>,
    ) -> Result<(f64, Linearised), NewtonFailure> {
        let (rnorm, fnorm) = self.evaluate_against(committed, state, true, previous, kind)?;
        let scale = fnorm.max(settings.force_floor);
        let rel = rnorm / scale.max(f64::MIN_POSITIVE);
        if !rel.is_finite() || !scale.is_finite() {
            return Err(NewtonFailure::NotFinite);
        }
        self.da.clear();
        self.da
            .extend(state.a.iter().zip(&start.a).map(|(a, b)| a - b));
        let lin = constraint.linearise(
            self.model,
            &state.points,
            &state.a,
            &self.da,
            state.lambda - start.lambda,
        );
        Ok((rel, lin))
    }

    /// Iterates from `state` (the predictor, relative to the committed `start`) until the residual and the
    /// constraint converge. Each correction is damped by backtracking (halving, up to 4 times) when it
    /// does not decrease `rel + |g|/scale(g)`: softening points switching branch make full Newton steps
    /// overshoot. `kind` is the kind of step solved. On failure `state` is left in an undefined trial
    /// state; the caller restores it.
    #[allow(clippy::too_many_arguments)]
    pub fn iterate(
        &mut self,
        committed: &[[GbkState; 2]],
        start: &State,
        state: &mut State,
        constraint: &Constraint<'_>,
        settings: &NewtonSettings,
        kind: StepKind<'_>,
    ) -> Result<Converged, NewtonFailure> {
        let n = self.model.dofs.n_eq;
        self.reset_step_marks();
        let loose_ok = |rel: f64, lin: &Linearised| {
            rel <= settings.loose_tolerance
                && lin.g.abs() <= settings.loose_tolerance * lin.scale.max(f64::MIN_POSITIVE)
        };
        let merit =
            |rel: f64, lin: &Linearised| rel + lin.g.abs() / lin.scale.max(f64::MIN_POSITIVE);
        let (mut rel, mut lin) =
            self.measure(committed, start, state, constraint, settings, None, kind)?;
        let mut first = None;
        let mut budget = Budget::new(settings.max_iterations);
        let mut delta_a = vec![0.0; n];
        let mut previous_points: Option<Vec<[PointResult; 2]>> = None;
        let mut chord = Chord::new(settings.chord_contraction);
        for it in 0..=2 * settings.max_iterations {
            trace_switches(
                self.model,
                committed,
                &mut previous_points,
                &state.points,
                it,
            );
            let g_ok = lin.g.abs() <= settings.tolerance * lin.scale.max(f64::MIN_POSITIVE)
                || lin.g == 0.0;
            if debug_enabled() {
                debug_iteration(it, rel, &lin, state);
            }
            if it > 0 && rel <= settings.tolerance && g_ok {
                if let Some(m) =
                    self.release(committed, start, state, constraint, settings, kind)?
                {
                    (rel, lin) = m;
                    budget.restart(it, self.release_restarts);
                    continue;
                }
                return self.converged(state, it, false);
            }
            if it == budget.limit {
                if loose_ok(rel, &lin) {
                    return self.converged(state, it, true);
                }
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
            budget.history.push(rel);
            if let Some(old) = budget.window_start(it) {
                if rel > 0.9 * old && rel > 1e3 * settings.tolerance {
                    return Err(NewtonFailure::Stagnating(rel));
                }
                if rel > 0.9 * old && loose_ok(rel, &lin) {
                    if let Some(m) =
                        self.release(committed, start, state, constraint, settings, kind)?
                    {
                        (rel, lin) = m;
                        budget.restart(it, self.release_restarts);
                        continue;
                    }
                    return self.converged(state, it, true);
                }
            }
            if lin.h.is_none() {
                lin.h = constraint.gradient(self.model, committed, &state.points);
            }
            let dl = self.correction(
                &lin,
                settings.capture && it == 0,
                it > 0 && chord.reuse(),
                &mut delta_a,
            )?;
            // Backtracking along (δa, δλ) from `base` (a buffer kept between iterations).
            let base = self.take_base(state);
            let m0 = merit(rel, &lin);
            let mut best: Option<(f64, f64)> = None; // (merit, alpha)
            let mut alpha = 1.0;
            let mut accepted = false;
            let mut full = false;
            for ls in 0..5 {
                for e in 0..n {
                    state.a[e] = base.a[e] + alpha * delta_a[e];
                }
                state.lambda = base.lambda + alpha * dl;
                match self.measure(
                    committed,
                    start,
                    state,
                    constraint,
                    settings,
                    Some(&base.points),
                    kind,
                ) {
                    Ok((r, l)) => {
                        let m = merit(r, &l);
                        if m < m0 || it == 0 || r <= settings.tolerance {
                            rel = r;
                            lin = l;
                            accepted = true;
                            full = ls == 0;
                            break;
                        }
                        if best.is_none_or(|b| m < b.0) {
                            best = Some((m, alpha));
                        }
                    }
                    Err(NewtonFailure::Law(_)) if ls < 4 => {}
                    Err(e) => return Err(e),
                }
                alpha *= 0.5;
            }
            if !accepted {
                // no decrease: take the best damped step (or the full one) and let the iteration go on
                let alpha = best.map_or(1.0, |b| b.1);
                for e in 0..n {
                    state.a[e] = base.a[e] + alpha * delta_a[e];
                }
                state.lambda = base.lambda + alpha * dl;
                let (r, l) = self.measure(
                    committed,
                    start,
                    state,
                    constraint,
                    settings,
                    Some(&base.points),
                    kind,
                )?;
                rel = r;
                lin = l;
            }
            self.freeze_flipping_secants(committed, &state.points, &base.points);
            chord.record(m0, merit(rel, &lin), full);
            if settings.hold_flipping_points
                && self.hold_flipping_points(&state.points, &base.points)
            {
                chord.record(m0, f64::NAN, false);
                // the residual changes with the held points: measure it again
                let (r, l) =
                    self.measure(committed, start, state, constraint, settings, None, kind)?;
                rel = r;
                lin = l;
            }
            self.base = base;
        }
        Err(NewtonFailure::MaxIterations(
            settings.max_iterations,
            f64::NAN,
        ))
    }
}

impl System<'_> {
    /// Counts the points whose regime switched between elastic and inelastic from `before` to `now`, and
    /// holds elastic those that did so [`HOLD_AFTER_FLIPS`] times in this step. Near a peak, a few points of
    /// a softening structure can alternate between loading and unloading from one iterate to the next
    /// (each choice pushes the neighbours the other way), so Newton's method cycles; holding them makes the
    /// residual smooth. A held point carries the elastic traction even if it lies a little outside the
    /// strength surface; the step fails if that overshoot exceeds [`HELD_OVERSHOOT`], and the next step
    /// returns it to the surface. Returns whether a point was newly held.
    fn hold_flipping_points(
        &mut self,
        now: &[[PointResult; 2]],
        before: &[[PointResult; 2]],
    ) -> bool {
        let mut newly = 0;
        for (i, (p, q)) in now.iter().zip(before).enumerate() {
            for k in 0..2 {
                let (a, b) = (p[k].response.regime, q[k].response.regime);
                if a == b
                    || (a != Regime::Elastic && b != Regime::Elastic)
                    || self.held[i][k]
                    || self.released[i][k]
                {
                    continue;
                }
                self.flips[i][k] = self.flips[i][k].saturating_add(1);
                if self.flips[i][k] >= HOLD_AFTER_FLIPS {
                    self.held[i][k] = true;
                    newly += 1;
                }
            }
        }
        self.n_held += newly;
        newly > 0
    }

    /// Counts the points whose piece of the law (regime or trial branch) changed from the accepted iterate
    /// `before` to `now`, and freezes the tangent `now` carries (the secant through both, see
    /// [`Self::evaluate_against`]) for those that did so [`FREEZE_SECANT_AFTER_FLIPS`] times in this step.
    /// A point that keeps crossing a kink gets the secant only in the iterations right after a crossing and
    /// its one-sided tangent in between, which sends the next iterate back across: on the frictionless UCS a
    /// fully damaged interface sliding in contact alternated between friction and its open branch at every
    /// iterate of step 437 and no control mode converged. With the secant kept, the iteration sees one
    /// slope across the kink and contracts.
    fn freeze_flipping_secants(
        &mut self,
        committed: &[[GbkState; 2]],
        now: &[[PointResult; 2]],
        before: &[[PointResult; 2]],
    ) {
        for (i, (p, q)) in now.iter().zip(before).enumerate() {
            for k in 0..2 {
                // Only fully damaged points (their kinks are the contact ones); loading ↔ unloading flips of
                // softening points are the held points' business (`hold_flipping_points`).
                if p[k].response.same_piece(&q[k].response) || committed[i][k].d < 1.0 {
                    continue;
                }
                self.piece_flips[i][k] = self.piece_flips[i][k].saturating_add(1);
                if self.piece_flips[i][k] >= FREEZE_SECANT_AFTER_FLIPS {
                    if self.frozen[i][k].is_none() {
                        self.frozen_secants += 1;
                    }
                    self.frozen[i][k] = Some(p[k].response.tangent);
                }
            }
        }
    }

    /// A copy of `state` in the buffer of the iterate a correction starts from (give it back to
    /// `self.base` after the iteration; it is allocated again only if not).
    fn take_base(&mut self, state: &State) -> State {
        let mut base = std::mem::take(&mut self.base);
        base.copy_from(state);
        base
    }

    /// Clears the marks a step's iterations set on points (held, flip counts, frozen secants, released).
    fn reset_step_marks(&mut self) {
        self.held.iter_mut().for_each(|h| *h = [false; 2]);
        self.flips.iter_mut().for_each(|f| *f = [0; 2]);
        self.piece_flips.iter_mut().for_each(|f| *f = [0; 2]);
        self.frozen.iter_mut().for_each(|f| *f = [None; 2]);
        self.n_held = 0;
        self.attempt_chords = 0;
        self.released.iter_mut().for_each(|r| *r = [false; 2]);
    }

    /// One bordered Newton correction: solves `[f̂ | r]` (`capture`: handed to the observer; `reuse`: with
    /// the last factorisation, [`Chord`]), eliminates
    /// the constraint row `lin` and writes `δa = d_r + δλ d_f` into `delta_a`; returns `δλ`.
    fn correction(
        &mut self,
        lin: &Linearised,
        capture: bool,
        reuse: bool,
        delta_a: &mut [f64],
    ) -> Result<f64, NewtonFailure> {
        let (df, dr) = if reuse && !capture {
            self.solve_chord()?
        } else {
            self.solve_bordered(capture)?
        };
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
        for (e, d) in delta_a.iter_mut().enumerate() {
            *d = dr[e] + dl * df[e];
        }
        Ok(dl)
    }

    /// [`Self::release_overshooting`], and the residual and constraint measured again if a point was
    /// released (the iteration then goes on).
    #[allow(clippy::too_many_arguments)]
    fn release(
        &mut self,
        committed: &[[GbkState; 2]],
        start: &State,
        state: &mut State,
        constraint: &Constraint<'_>,
        settings: &NewtonSettings,
        kind: StepKind<'_>,
    ) -> Result<Option<(f64, Linearised)>, NewtonFailure> {
        if !self.release_overshooting(state) {
            return Ok(None);
        }
        self.measure(committed, start, state, constraint, settings, None, kind)
            .map(Some)
    }

    /// With [`Self::release_held`]: releases the held points whose overshoot exceeds [`HELD_OVERSHOOT`]
    /// (`solver::held`); returns whether one was released.
    fn release_overshooting(&mut self, state: &State) -> bool {
        if !self.release_held || self.n_held == 0 {
            return false;
        }
        let laws = &self.model.laws;
        let ratio = |i: usize, k: usize| match &laws[i] {
            InterfaceLaw::Gbk(law) => state.points[i][k].overshoot / law.sigma_t0(),
            _ => 0.0,
        };
        let released =
            release_overshooting(&mut self.held, &mut self.released, ratio, HELD_OVERSHOOT);
        self.n_held -= released;
        self.points_released += released;
        released > 0
    }

    /// The converged result, after checking the overshoot of the held points.
    fn converged(
        &self,
        state: &State,
        iterations: usize,
        loose: bool,
    ) -> Result<Converged, NewtonFailure> {
        if self.n_held > 0 {
            let mut worst = 0.0f64;
            for (i, (p, h)) in state.points.iter().zip(&self.held).enumerate() {
                if let InterfaceLaw::Gbk(law) = &self.model.laws[i] {
                    for k in 0..2 {
                        if h[k] {
                            worst = worst.max(p[k].overshoot / law.sigma_t0());
                        }
                    }
                }
            }
            if worst > HELD_OVERSHOOT {
                return Err(NewtonFailure::HeldOvershoot(worst));
            }
        }
        Ok(Converged {
            iterations,
            loose,
            held: self.n_held,
            chords: self.attempt_chords,
        })
    }
}

/// The damping force `γ C (a − a₀)` of `(γ, a₀) = relax` into `out` (N per equation; resized), by
/// [`Pattern::mul_vec`] of `C` with `dx = γ (a − a₀)` (resized); `damping` holds `C` in the order of
/// `pattern` ([`System::capture_damping`]).
fn damping_force_into(
    pattern: &Pattern,
    damping: &[f64],
    relax: (f64, &[f64]),
    a: &[f64],
    dx: &mut Vec<f64>,
    out: &mut Vec<f64>,
) {
    assert!(
        !damping.is_empty(),
        "System::capture_damping must be called before a relaxation step"
    );
    dx.clear();
    let (gamma, origin) = relax;
    dx.extend(a.iter().zip(origin).map(|(a, o)| gamma * (a - o)));
    out.resize(pattern.n, 0.0);
    pattern.mul_vec(damping, dx, out);
}

/// The residuals of an iteration for its stagnation test, and its last iteration. After a release of held
/// points with [`System::release_restarts`] both restart: the test forgets the residuals before the
/// release, and the iteration gets `max_iterations` more (twice `max_iterations` in all at most).
struct Budget {
    history: Vec<f64>,
    limit: usize,
    max: usize,
}

impl Budget {
    fn new(max: usize) -> Self {
        Budget {
            history: Vec::new(),
            limit: max,
            max,
        }
    }

    /// The residual the stagnation test compares with at iteration `it` (6 iterations back), from the
    /// 10th iteration of the step and the 11th residual since the last restart.
    fn window_start(&self, it: usize) -> Option<f64> {
        let n = self.history.len();
        (it >= 10 && n > 10).then(|| self.history[n - 6])
    }

    /// After a release at iteration `it`, if `on`.
    fn restart(&mut self, it: usize, on: bool) {
        if on {
            self.history.clear();
            self.limit = (it + self.max).min(2 * self.max);
        }
    }
}

/// `CZFEM_DEBUG_POINTS=1` prints the points whose regime or trial branch changed between iterations (from
/// the third) and scans the law between their two jumps for traction jumps, and the points whose tangent
/// jumped within one regime and branch (diagnostics).
fn debug_points() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| std::env::var_os("CZFEM_DEBUG_POINTS").is_some())
}

/// With `CZFEM_DEBUG_POINTS`: the switches since the previous iterate (from the third on), then keeps
/// this iterate's points for the next call.
fn trace_switches(
    model: &Model,
    committed: &[[GbkState; 2]],
    previous: &mut Option<Vec<[PointResult; 2]>>,
    points: &[[PointResult; 2]],
    it: usize,
) {
    if !debug_points() {
        return;
    }
    if let (true, Some(prev)) = (it >= 3, previous.as_deref()) {
        debug_switches(model, committed, prev, points);
    }
    *previous = Some(points.to_vec());
}

fn debug_switches(
    model: &Model,
    committed: &[[GbkState; 2]],
    prev: &[[PointResult; 2]],
    now: &[[PointResult; 2]],
) {
    for (i, (p, q)) in prev.iter().zip(now).enumerate() {
        for k in 0..2 {
            let (p, q, c) = (&p[k], &q[k], &committed[i][k]);
            let (rp, rq) = (&p.response, &q.response);
            if rp.same_piece(rq) {
                // a large tangent jump within one regime and branch is a kink the labels do not see
                let jump = (rp.tangent - rq.tangent).norm();
                let size = rp.tangent.norm().max(rq.tangent.norm());
                if jump > UNLABELLED_KINK * size {
                    eprintln!(
                        "      point {i}/{k}: {:?}/{:?} tangent jump {:.3} of its norm  D {:.4} κ {:.4e}  jump ({:.4e},{:.4e}) -> ({:.4e},{:.4e})  tangent {:?} -> {:?}",
                        rq.regime, rq.branch, jump / size, c.d, c.kappa,
                        p.jump[0], p.jump[1], q.jump[0], q.jump[1],
                        rp.tangent.as_slice(), rq.tangent.as_slice()
                    );
                }
                continue;
            }
            // largest traction jump along the segment between the two jumps
            let mut worst = (0.0, 0.0);
            let mut last: Option<nalgebra::Vector2<f64>> = None;
            for s in 0..=400 {
                let x = s as f64 / 400.0;
                let j = p.jump * (1.0 - x) + q.jump * x;
                if let Ok(r) = model.laws[i].update(c, j) {
                    if let Some(t0) = last {
                        let d: f64 = (r.traction - t0).norm();
                        if d > worst.0 {
                            worst = (d, x);
                        }
                    }
                    last = Some(r.traction);
                }
            }
            eprintln!(
                "      point {i}/{k}: {:?}/{:?} -> {:?}/{:?}  open {} κ {:.4e} D {:.3}  jump ({:.4e},{:.4e}) -> ({:.4e},{:.4e})  t ({:.4e},{:.4e}) -> ({:.4e},{:.4e})  max Δt on segment {:.3e} at {:.3}",
                rp.regime, rp.branch, rq.regime, rq.branch, c.open, c.kappa, c.d,
                p.jump[0], p.jump[1], q.jump[0], q.jump[1],
                rp.traction[0], rp.traction[1], rq.traction[0], rq.traction[1],
                worst.0, worst.1
            );
        }
    }
}

/// Relative tangent change between two iterates, within one regime and trial branch, that
/// `CZFEM_DEBUG_POINTS=1` reports as a kink of the law that no label marks.
const UNLABELLED_KINK: f64 = 0.05;

/// The line `CZFEM_DEBUG_NEWTON=1` prints for iteration `it`: residual, constraint, λ and the regimes.
fn debug_iteration(it: usize, rel: f64, lin: &Linearised, state: &State) {
    let mut regimes = std::collections::BTreeMap::new();
    for p in state.points.iter().flatten() {
        *regimes.entry(p.response.regime.name()).or_insert(0usize) += 1;
    }
    eprintln!(
        "    it {it:2}: rel {rel:.3e}  g {:.3e} (scale {:.3e})  λ {:.6e}  {regimes:?}",
        lin.g, lin.scale, state.lambda
    );
}

/// `CZFEM_DEBUG_NEWTON=1` prints every iteration (diagnostics).
fn debug_enabled() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| std::env::var_os("CZFEM_DEBUG_NEWTON").is_some())
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Whether a sum of squares can be trusted: finite and normal (an overflowed sum is infinite; a subnormal
/// or zero sum may have lost nonzero squares to underflow, and [`scaled_norm`] tells).
fn in_square_range(sum: f64) -> bool {
    sum.is_finite() && sum >= f64::MIN_POSITIVE
}

/// `‖v‖₂` computed as `m ‖v/m‖₂` with `m = max |v_i|`: free of overflow and underflow at any scale
/// (`NaN` if an entry is).
pub fn scaled_norm(v: impl Iterator<Item = f64> + Clone) -> f64 {
    let m = v.clone().fold(0.0f64, |m, x| m.max(x.abs()));
    if m == 0.0 || !m.is_finite() {
        return if v.clone().any(f64::is_nan) {
            f64::NAN
        } else {
            m
        };
    }
    m * v.map(|x| (x / m) * (x / m)).sum::<f64>().sqrt()
}

/// `‖v‖₂`: the plain sum of squares where it is exact to round-off, else [`scaled_norm`].
pub fn norm(v: &[f64]) -> f64 {
    let s: f64 = v.iter().map(|x| x * x).sum();
    if in_square_range(s) {
        s.sqrt()
    } else {
        scaled_norm(v.iter().copied())
    }
}
