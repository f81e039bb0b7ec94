//! Assembly of the tangent stiffness `K_T`, the internal force and the energies.
//!
//! The sparsity pattern and the value position of every element entry are computed once. The bulk is linear
//! elastic, so its stiffness values are assembled once and copied; per iteration only the interfaces change.
//! Everything runs in parallel (rayon) and gives the same bits for any number of threads: the law updates
//! and each interface point's force and tangent block are computed point by point into a buffer, then every
//! matrix value and every force entry gathers its terms from that buffer in the fixed order a serial pass
//! over the points would add them (a gather map built once); only the energy sums are serial. Nothing is
//! allocated per element or per iteration.
//!
//! [`Assembler::assemble_kept`] keeps the tangent values of its last call and gathers again only the
//! values that a point whose tangent block changed (bit for bit) adds to: an elastic point's block is
//! the same at every iterate (its stiffness and the frame), so from one iteration to the next only the
//! blocks of the inelastic points, and of points that changed piece of the law, move. A value none of
//! whose terms changed would be summed again from the same terms in the same order, so the kept value
//! is the one a full gather would give, to the bit.

use crate::element::triangle;
use crate::law::gbk::{GbkResponse, GbkState, Regime, TrialBranch};
use crate::law::LawError;
use crate::linsolve::{Pattern, SolveError};
use crate::model::{DofSlot, Model};
use nalgebra::{Matrix2, SVector, Vector2};
use rayon::prelude::*;

/// Stiffness added to the tangent (not to the traction) of every interface point that is not intact-elastic, as
/// a fraction of its elastic stiffness: a fragment whose interfaces have all softened completely carries no load and has no stiffness,
/// so `K_T` would be singular; the floor keeps the Newton direction defined. The residual, and so every
/// converged state, is unchanged.
pub const TANGENT_FLOOR: f64 = 1e-6;

/// Marks an entry that involves a fixed DOF (not assembled).
const NONE: u32 = u32::MAX;

/// Errors of the assembly.
#[derive(Debug, thiserror::Error)]
pub enum AssemblyError {
    #[error("cohesive law failed at interface {interface}, point {point}: {source}")]
    Law {
        interface: usize,
        point: usize,
        source: LawError,
    },
    #[error(transparent)]
    Pattern(#[from] SolveError),
}

/// How [`Assembler::update_points`] evaluates the law.
#[derive(Clone, Copy, Debug)]
pub enum PointRule<'a> {
    /// The implicit update at every point.
    Implicit,
    /// The implicit update, except the flagged points take the elastic branch whatever their yield value
    /// (see `solver::newton`).
    Held(&'a [[bool; 2]]),
}

/// The converged (or trial) response of one interface integration point.
#[derive(Clone, Copy, Debug)]
pub struct PointResult {
    /// Law response: traction, tangent, trial state, dissipation increment.
    pub response: GbkResponse,
    /// Local jump `(u_n, u_s)` (m).
    pub jump: Vector2<f64>,
    /// Yield value of the trial (Pa) when the point was held elastic ([`Assembler::update_points`]'s
    /// `PointRule::Held`), else 0. Positive: the traction lies outside the strength surface by that much.
    pub overshoot: f64,
}

impl Default for PointResult {
    fn default() -> Self {
        PointResult {
            response: GbkResponse {
                traction: Vector2::zeros(),
                tangent: Matrix2::zeros(),
                state: GbkState::default(),
                dissipation: 0.0,
                regime: Regime::Elastic,
                branch: TrialBranch::Stiff,
            },
            jump: Vector2::zeros(),
            overshoot: 0.0,
        }
    }
}

/// Sums of an assembly pass.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energies {
    /// Elastic energy of the bulk (J).
    pub bulk: f64,
    /// Stored energy of the interfaces, `Σ w ψ(u; q_trial)` (J).
    pub interfaces: f64,
    /// Dissipation of this increment relative to the committed state, `Σ w ΔD` (J).
    pub dissipation: f64,
}

/// Pattern, positions and the constant bulk part, built once per model.
pub struct Assembler {
    pub pattern: Pattern,
    /// Bulk stiffness values in pattern order.
    bulk_values: Vec<f64>,
    /// Bulk material matrix of every triangle.
    d_matrices: Vec<nalgebra::Matrix3<f64>>,
    /// Bulk stiffness over all node DOFs (fixed ones included), for internal forces and reactions.
    bulk_full: NodeCsr,
    /// Per matrix value: the terms of the interface points' tangent blocks, in point order.
    value_terms: Gather,
    /// Per node DOF: the terms of the interface points' forces, in point order.
    force_terms: Gather,
    /// Per interface point (`2 i + k`): its force, tangent block and energies of the last assembly.
    point_terms: Vec<PointTerms>,
    /// The tangent values of the last [`Assembler::assemble_kept`] call with a matrix, and per point the
    /// tangent block they hold ([`Kept`]).
    kept: Kept,
    /// The bulk force on node DOFs of the last [`Assembler::assemble_kept`] (for its energy).
    f_bulk: Vec<f64>,
}

/// The tangent values [`Assembler::assemble_kept`] keeps between calls.
struct Kept {
    /// Bulk plus the interface terms of `blocks`, in pattern order; valid once `valid`.
    values: Vec<f64>,
    valid: bool,
    /// Per point: the tangent block (`PointTerms::kg`) that `values` holds.
    blocks: Vec<[f64; 4]>,
    /// Per point: the matrix values its block adds to (`NONE` where a DOF is fixed).
    entries: Vec<[u32; 16]>,
    /// Per point: whether its block differs from `blocks` in the current call.
    changed: Vec<bool>,
    /// Marks of the values to gather again (one per value), and their list.
    marked: Vec<bool>,
    touched: Vec<u32>,
}

/// Above this share of the values to gather again, [`Assembler::assemble_kept`] gathers them all (in
/// parallel, like [`Assembler::assemble`]) instead of one by one.
const KEPT_FULL_SHARE: f64 = 0.125;

/// The contribution of one interface point, computed in parallel before the gathers.
#[derive(Clone, Copy, Debug, Default)]
struct PointTerms {
    /// Global tangent block `Rᵀ D R w`, row-major 2×2.
    kg: [f64; 4],
    /// Global force `Rᵀ t w`.
    g: [f64; 2],
    /// `w ψ` and `w ΔD`.
    stored: f64,
    dissipated: f64,
}

/// For every target entry, the list of `(slot, coefficient)` terms it adds, in the order of the serial
/// point loop: `target += coefficient · buffer[slot]`.
struct Gather {
    ptr: Vec<u32>,
    slots: Vec<u32>,
    coefs: Vec<f64>,
}

impl Gather {
    /// From `(target, slot, coefficient)` in the serial order; the order is kept within every target.
    fn new(targets: usize, terms: &[(u32, u32, f64)]) -> Self {
        let mut ptr = vec![0u32; targets + 1];
        for &(t, _, _) in terms {
            ptr[t as usize + 1] += 1;
        }
        for t in 0..targets {
            ptr[t + 1] += ptr[t];
        }
        let mut next: Vec<u32> = ptr[..targets].to_vec();
        let mut slots = vec![0u32; terms.len()];
        let mut coefs = vec![0.0; terms.len()];
        for &(t, slot, coef) in terms {
            let at = next[t as usize] as usize;
            slots[at] = slot;
            coefs[at] = coef;
            next[t as usize] += 1;
        }
        Gather { ptr, slots, coefs }
    }

    /// `start + Σ coefficient · source(slot)` over the terms of target `t`, in their order (what
    /// [`Self::add_into`] gives for `t` from `out[t] = start`).
    fn sum(&self, t: usize, start: f64, source: impl Fn(u32) -> f64) -> f64 {
        let mut o = start;
        for p in self.ptr[t] as usize..self.ptr[t + 1] as usize {
            o += self.coefs[p] * source(self.slots[p]);
        }
        o
    }

    /// `out[t] = start(t) + Σ coefficient · source(slot)`, with `first[t] = start(t)`, in parallel over
    /// the targets (as [`Self::add_into`] from `out[t] = start(t)`).
    fn add_into_from(
        &self,
        out: &mut [f64],
        first: &mut [f64],
        start: impl Fn(usize) -> f64 + Sync,
        source: impl Fn(u32) -> f64 + Sync,
    ) {
        const CHUNK: usize = 4096;
        out.par_chunks_mut(CHUNK)
            .zip(first.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(c, (chunk, firsts))| {
                for (j, (o, f)) in chunk.iter_mut().zip(firsts.iter_mut()).enumerate() {
                    let t = c * CHUNK + j;
                    *f = start(t);
                    *o = self.sum(t, *f, &source);
                }
            });
    }

    /// `out[t] += Σ coefficient · source(slot)` over the terms of every `t`, in their order; parallel over
    /// the targets (each sum stays serial, so the bits do not depend on the thread count).
    fn add_into(&self, out: &mut [f64], source: impl Fn(u32) -> f64 + Sync) {
        const CHUNK: usize = 4096;
        out.par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(c, chunk)| {
                for (j, o) in chunk.iter_mut().enumerate() {
                    let t = c * CHUNK + j;
                    let (lo, hi) = (self.ptr[t] as usize, self.ptr[t + 1] as usize);
                    for p in lo..hi {
                        *o += self.coefs[p] * source(self.slots[p]);
                    }
                }
            });
    }
}

/// A square compressed-sparse-row matrix over node DOFs.
struct NodeCsr {
    row_ptr: Vec<usize>,
    cols: Vec<u32>,
    vals: Vec<f64>,
}

impl NodeCsr {
    /// From `(row, col, value)` triplets; duplicates are summed.
    fn from_triplets(n: usize, mut t: Vec<(u32, u32, f64)>) -> Self {
        t.sort_unstable_by_key(|&(r, c, _)| (r, c));
        let mut row_ptr = vec![0usize; n + 1];
        let mut cols = Vec::with_capacity(t.len());
        let mut vals: Vec<f64> = Vec::with_capacity(t.len());
        let mut last = None;
        for (r, c, v) in t {
            if last == Some((r, c)) {
                if let Some(x) = vals.last_mut() {
                    *x += v;
                }
            } else {
                row_ptr[r as usize + 1] += 1;
                cols.push(c);
                vals.push(v);
                last = Some((r, c));
            }
        }
        for r in 0..n {
            row_ptr[r + 1] += row_ptr[r];
        }
        NodeCsr {
            row_ptr,
            cols,
            vals,
        }
    }

    /// `y = A x`, parallel over rows.
    fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        y.par_iter_mut()
            .enumerate()
            .for_each(|(r, yr)| *yr = self.row_dot(r, x));
    }

    /// Row `r` of `A x`.
    fn row_dot(&self, r: usize, x: &[f64]) -> f64 {
        let (lo, hi) = (self.row_ptr[r], self.row_ptr[r + 1]);
        self.cols[lo..hi]
            .iter()
            .zip(&self.vals[lo..hi])
            .map(|(&c, &v)| v * x[c as usize])
            .sum()
    }
}

/// Equation numbers of node DOFs (`NONE` where fixed).
fn equations<const N: usize>(model: &Model, node_dofs: [usize; N]) -> [u32; N] {
    node_dofs.map(|d| match model.dofs.slots[d] {
        DofSlot::Free { eq, .. } => eq,
        DofSlot::Fixed(_) => NONE,
    })
}

/// Direction cosines of node DOFs (`u_dof = scale · a[eq]`; 0 where fixed).
fn scales<const N: usize>(model: &Model, node_dofs: [usize; N]) -> [f64; N] {
    node_dofs.map(|d| match model.dofs.slots[d] {
        DofSlot::Free { scale, .. } => scale,
        DofSlot::Fixed(_) => 0.0,
    })
}

fn triangle_dofs(tri: [usize; 3]) -> [usize; 6] {
    [
        2 * tri[0],
        2 * tri[0] + 1,
        2 * tri[1],
        2 * tri[1] + 1,
        2 * tri[2],
        2 * tri[2] + 1,
    ]
}

fn point_dofs(a: usize, b: usize) -> [usize; 4] {
    [2 * a, 2 * a + 1, 2 * b, 2 * b + 1]
}

impl Assembler {
    /// Builds the pattern (symbolic assembly), the entry positions and the bulk stiffness.
    pub fn new(model: &Model) -> Result<Self, AssemblyError> {
        let mesh = &model.mesh;
        let mut entries: Vec<(u32, u32)> =
            Vec::with_capacity(36 * mesh.triangles.len() + 32 * mesh.interfaces.len());
        let mut add = |eqs: &[u32]| {
            for &r in eqs {
                for &c in eqs {
                    if r != NONE && c != NONE {
                        entries.push((r, c));
                    }
                }
            }
        };
        for t in &mesh.triangles {
            add(&equations(model, triangle_dofs(*t)));
        }
        for f in &mesh.interfaces {
            for k in 0..2 {
                add(&equations(model, point_dofs(f.nodes[k], f.nodes[2 + k])));
            }
        }
        let pattern = Pattern::from_entries(model.dofs.n_eq, entries)?;
        let pos = |eqs: &[u32], out: &mut [u32]| {
            let n = eqs.len();
            for i in 0..n {
                for j in 0..n {
                    out[i * n + j] = if eqs[i] == NONE || eqs[j] == NONE {
                        NONE
                    } else {
                        pattern.position(eqs[i], eqs[j]).unwrap_or(NONE)
                    };
                }
            }
        };
        let tri_pos: Vec<[u32; 36]> = mesh
            .triangles
            .iter()
            .map(|t| {
                let mut p = [NONE; 36];
                pos(&equations(model, triangle_dofs(*t)), &mut p);
                p
            })
            .collect();
        let iface_pos: Vec<[[u32; 16]; 2]> = mesh
            .interfaces
            .iter()
            .map(|f| {
                let mut p = [[NONE; 16]; 2];
                for (k, pk) in p.iter_mut().enumerate() {
                    pos(
                        &equations(model, point_dofs(f.nodes[k], f.nodes[2 + k])),
                        pk,
                    );
                }
                p
            })
            .collect();
        let material_d: Vec<_> = model
            .materials
            .iter()
            .map(|(_, m)| m.matrix(model.analysis))
            .collect();
        // D is linear in E: the triangle's factor scales its material's matrix
        let d_matrices: Vec<_> = (0..mesh.triangles.len())
            .map(|t| material_d[model.triangle_material[t]] * model.triangle_young_factor[t])
            .collect();
        let mut bulk_values = vec![0.0; pattern.nnz()];
        let mut triplets = Vec::with_capacity(36 * mesh.triangles.len());
        for (t, p) in tri_pos.iter().enumerate() {
            let k = triangle::stiffness(&model.triangle_coords(t), &d_matrices[t], model.thickness);
            let dofs = triangle_dofs(mesh.triangles[t]);
            let sc = scales(model, dofs);
            for (idx, &q) in p.iter().enumerate() {
                let v = k[(idx / 6, idx % 6)];
                if q != NONE {
                    bulk_values[q as usize] += sc[idx / 6] * sc[idx % 6] * v;
                }
                triplets.push((dofs[idx / 6] as u32, dofs[idx % 6] as u32, v));
            }
        }
        let bulk_full = NodeCsr::from_triplets(2 * mesh.coords.len(), triplets);
        let (value_terms, force_terms) = gathers(model, &pattern, &iface_pos);
        let n_points = 2 * mesh.interfaces.len();
        let kept = Kept {
            values: vec![0.0; pattern.nnz()],
            valid: false,
            blocks: vec![[0.0; 4]; n_points],
            entries: iface_pos.iter().flatten().copied().collect(),
            changed: vec![false; n_points],
            marked: vec![false; pattern.nnz()],
            touched: Vec::new(),
        };
        Ok(Assembler {
            pattern,
            bulk_values,
            d_matrices,
            bulk_full,
            value_terms,
            force_terms,
            point_terms: vec![PointTerms::default(); n_points],
            kept,
            f_bulk: vec![0.0; 2 * mesh.coords.len()],
        })
    }

    /// Number of stored matrix entries.
    pub fn nnz(&self) -> usize {
        self.pattern.nnz()
    }

    /// The material matrix of triangle `t` (its material's, times its Young's-modulus factor).
    pub fn d_matrix(&self, t: usize) -> &nalgebra::Matrix3<f64> {
        &self.d_matrices[t]
    }

    /// Evaluates every interface point for the full node-DOF displacements `u` from the committed states,
    /// writing the trial results into `points` by `rule`. Parallel over interfaces.
    pub fn update_points(
        &self,
        model: &Model,
        committed: &[[GbkState; 2]],
        u: &[f64],
        points: &mut [[PointResult; 2]],
        rule: PointRule<'_>,
    ) -> Result<(), AssemblyError> {
        self.update_points_then(model, committed, u, points, rule, |_, _| {})
    }

    /// [`Self::update_points`], then `then(i, results)` on the results of every interface `i` in the same
    /// parallel pass (one pass instead of two: on a loaded machine every pass waits for its slowest thread).
    pub fn update_points_then(
        &self,
        model: &Model,
        committed: &[[GbkState; 2]],
        u: &[f64],
        points: &mut [[PointResult; 2]],
        rule: PointRule<'_>,
        then: impl Fn(usize, &mut [PointResult; 2]) + Sync,
    ) -> Result<(), AssemblyError> {
        points.par_iter_mut().enumerate().try_for_each(|(i, out)| {
            update_interface(model, committed, u, i, out, rule)?;
            then(i, out);
            Ok(())
        })
    }

    /// [`Self::update_points_then`] and [`Self::assemble_kept`] in two parallel passes instead of three:
    /// every interface's point terms are computed right after its law update (and `then`), and the bulk
    /// force of every node DOF in the pass that gathers its interface forces. The same results to the bit.
    #[allow(clippy::too_many_arguments)]
    pub fn update_and_assemble_kept(
        &mut self,
        model: &Model,
        committed: &[[GbkState; 2]],
        u: &[f64],
        points: &mut [[PointResult; 2]],
        rule: PointRule<'_>,
        then: impl Fn(usize, &mut [PointResult; 2]) + Sync,
        f_full: &mut [f64],
        matrix: bool,
    ) -> Result<Energies, AssemblyError> {
        let (terms, kept) = (&mut self.point_terms, &mut self.kept);
        let (blocks, changed) = (&kept.blocks, &mut kept.changed);
        points
            .par_iter_mut()
            .zip(terms.par_chunks_mut(2))
            .zip(changed.par_chunks_mut(2))
            .enumerate()
            .try_for_each(|(i, ((out, t), c))| {
                update_interface(model, committed, u, i, out, rule)?;
                then(i, out);
                interface_terms(model, i, out, matrix, t, c, blocks);
                Ok::<(), AssemblyError>(())
            })?;
        Ok(self.finish_kept(u, f_full, matrix))
    }

    /// Assembles the internal force on node DOFs (`f_full`, length 2 × nodes) and, if `values` is given,
    /// the tangent matrix values from the point results of [`Self::update_points`]; returns the energies.
    /// The result is the same to the bit as a serial pass adding the points in order, for any number of
    /// threads (module documentation). Every value is gathered (see [`Self::assemble_kept`]).
    pub fn assemble(
        &mut self,
        model: &Model,
        u: &[f64],
        points: &[[PointResult; 2]],
        f_full: &mut [f64],
        values: Option<&mut [f64]>,
    ) -> Energies {
        let energies = self.forces_and_terms(model, u, points, f_full, values.is_some());
        let terms = &self.point_terms;
        rayon::join(
            || self.gather_forces(f_full),
            || {
                if let Some(v) = values {
                    v.copy_from_slice(&self.bulk_values);
                    self.value_terms
                        .add_into(v, |slot| terms[slot as usize / 4].kg[slot as usize % 4]);
                }
            },
        );
        energies
    }

    /// [`Self::assemble`] into the tangent values the assembler keeps ([`Self::values`]), with `matrix`:
    /// only the values that a point whose tangent block changed since the last call adds to are gathered
    /// again (module documentation); the values are those of [`Self::assemble`] to the bit. Without
    /// `matrix` the kept values stay those of the last call with one.
    pub fn assemble_kept(
        &mut self,
        model: &Model,
        u: &[f64],
        points: &[[PointResult; 2]],
        f_full: &mut [f64],
        matrix: bool,
    ) -> Energies {
        let (terms, kept) = (&mut self.point_terms, &mut self.kept);
        let (blocks, changed) = (&kept.blocks, &mut kept.changed);
        terms
            .par_chunks_mut(2)
            .zip(changed.par_chunks_mut(2))
            .enumerate()
            .for_each(|(i, (t, c))| interface_terms(model, i, &points[i], matrix, t, c, blocks));
        self.finish_kept(u, f_full, matrix)
    }

    /// The second half of [`Self::assemble_kept`], from the point terms: the bulk and interface forces of
    /// every node DOF in one pass (the bulk row first, then the interface terms in their order, as
    /// [`Self::assemble`] adds them), beside the values to gather again; then the energies.
    fn finish_kept(&mut self, u: &[f64], f_full: &mut [f64], matrix: bool) -> Energies {
        let full = matrix && (!self.kept.valid || self.mark_changed_values());
        let (terms, kept) = (&self.point_terms, &mut self.kept);
        let (value_terms, bulk_values) = (&self.value_terms, &self.bulk_values);
        let (force_terms, bulk, f_bulk) = (&self.force_terms, &self.bulk_full, &mut self.f_bulk);
        rayon::join(
            || {
                force_terms.add_into_from(
                    f_full,
                    f_bulk,
                    |t| bulk.row_dot(t, u),
                    |slot| point_force(terms, slot),
                )
            },
            || {
                if !matrix {
                    return;
                }
                let source = |slot: u32| terms[slot as usize / 4].kg[slot as usize % 4];
                if full {
                    kept.values.copy_from_slice(bulk_values);
                    value_terms.add_into(&mut kept.values, source);
                } else {
                    for &q in &kept.touched {
                        let q = q as usize;
                        kept.values[q] = value_terms.sum(q, bulk_values[q], source);
                        kept.marked[q] = false;
                    }
                }
                kept.touched.clear();
                // the unchanged blocks are the kept ones to the bit already
                for ((b, t), _) in kept
                    .blocks
                    .iter_mut()
                    .zip(terms)
                    .zip(&kept.changed)
                    .filter(|(_, c)| **c)
                {
                    *b = t.kg;
                }
                kept.valid = true;
            },
        );
        energies(u, &self.f_bulk, &self.point_terms)
    }

    /// The tangent values of the last [`Self::assemble_kept`] call with a matrix (pattern order; zeros
    /// before the first).
    pub fn values(&self) -> &[f64] {
        &self.kept.values
    }

    /// Marks the values that the points whose block changed add to (`kept.touched`); returns whether they
    /// are so many that a full gather is cheaper (then nothing is marked).
    fn mark_changed_values(&mut self) -> bool {
        let kept = &mut self.kept;
        let limit = (KEPT_FULL_SHARE * kept.values.len() as f64) as usize;
        kept.touched.clear();
        for (p, _) in kept.changed.iter().enumerate().filter(|(_, c)| **c) {
            for &q in kept.entries[p].iter().filter(|&&q| q != NONE) {
                if !kept.marked[q as usize] {
                    kept.marked[q as usize] = true;
                    kept.touched.push(q);
                }
            }
            if kept.touched.len() > limit {
                for &q in &kept.touched {
                    kept.marked[q as usize] = false;
                }
                kept.touched.clear();
                return true;
            }
        }
        false
    }

    /// The bulk force into `f_full` side by side with every interface point's terms; returns the
    /// energies. The interface forces are added by [`Self::gather_forces`].
    fn forces_and_terms(
        &mut self,
        model: &Model,
        u: &[f64],
        points: &[[PointResult; 2]],
        f_full: &mut [f64],
        matrix: bool,
    ) -> Energies {
        // Bulk: linear, f = K_bulk u over all node DOFs (parallel over rows), side by side with the
        // interface points' terms; energy ½ uᵀ K u.
        let (bulk, terms) = (&self.bulk_full, &mut self.point_terms);
        rayon::join(
            || bulk.mul_vec(u, f_full),
            || {
                terms
                    .par_chunks_mut(2)
                    .enumerate()
                    .for_each(|(i, t)| point_terms(model, i, &points[i], matrix, t))
            },
        );
        energies(u, f_full, &self.point_terms)
    }

    /// Adds the interface points' forces of the last [`Self::forces_and_terms`] into `f_full`.
    fn gather_forces(&self, f_full: &mut [f64]) {
        let terms = &self.point_terms;
        self.force_terms
            .add_into(f_full, |slot| point_force(terms, slot));
    }

    /// Cauchy stress `(σ_xx, σ_yy, σ_xy)` (Pa) of every triangle.
    pub fn stresses(&self, model: &Model, u: &[f64]) -> Vec<[f64; 3]> {
        model
            .mesh
            .triangles
            .par_iter()
            .enumerate()
            .map(|(t, tri)| {
                let ue =
                    SVector::<f64, 6>::from_iterator(triangle_dofs(*tri).iter().map(|&d| u[d]));
                let s = triangle::stress(&model.triangle_coords(t), self.d_matrix(t), &ue);
                [s[0], s[1], s[2]]
            })
            .collect()
    }
}

/// The law update of the two points of interface `i` at the node-DOF displacements `u`, by `rule`.
fn update_interface(
    model: &Model,
    committed: &[[GbkState; 2]],
    u: &[f64],
    i: usize,
    out: &mut [PointResult; 2],
    rule: PointRule<'_>,
) -> Result<(), AssemblyError> {
    let f = &model.mesh.interfaces[i];
    let r = model.frames[i].rotation();
    for k in 0..2 {
        let (a, b) = (f.nodes[k], f.nodes[2 + k]);
        let d = Vector2::new(u[2 * b] - u[2 * a], u[2 * b + 1] - u[2 * a + 1]);
        let jump = r * d;
        let law_error = |source| AssemblyError::Law {
            interface: i,
            point: k,
            source,
        };
        out[k] = if matches!(rule, PointRule::Held(h) if h[i][k]) {
            let (response, overshoot) = model.laws[i]
                .held_elastic(&committed[i][k], jump)
                .map_err(law_error)?;
            PointResult {
                response,
                jump,
                overshoot,
            }
        } else {
            let response = model.laws[i]
                .update(&committed[i][k], jump)
                .map_err(law_error)?;
            PointResult {
                response,
                jump,
                overshoot: 0.0,
            }
        };
    }
    Ok(())
}

/// [`point_terms`] of interface `i` into `t`, and into `c` whether (with `matrix`) each point's tangent
/// block differs from the kept one in `blocks`.
fn interface_terms(
    model: &Model,
    i: usize,
    points: &[PointResult; 2],
    matrix: bool,
    t: &mut [PointTerms],
    c: &mut [bool],
    blocks: &[[f64; 4]],
) {
    point_terms(model, i, points, matrix, t);
    for k in 0..2 {
        c[k] = matrix && !same_bits(&t[k].kg, &blocks[2 * i + k]);
    }
}

/// The energies of an assembly: `½ uᵀ f_bulk` and the sums of the point terms, summed sequentially (a
/// parallel float sum is not bit-reproducible).
fn energies(u: &[f64], f_bulk: &[f64], terms: &[PointTerms]) -> Energies {
    let bulk = 0.5 * u.iter().zip(f_bulk.iter()).map(|(a, b)| a * b).sum::<f64>();
    let mut energies = Energies {
        bulk,
        ..Energies::default()
    };
    for t in terms {
        energies.interfaces += t.stored;
        energies.dissipation += t.dissipated;
    }
    energies
}

/// Component `slot % 2` of the force of point `slot / 2`.
fn point_force(terms: &[PointTerms], slot: u32) -> f64 {
    terms[slot as usize / 2].g[slot as usize % 2]
}

/// Whether two tangent blocks are the same to the bit.
fn same_bits(a: &[f64; 4], b: &[f64; 4]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// The force, tangent block (if `matrix`) and energies of the two points of interface `i`.
fn point_terms(
    model: &Model,
    i: usize,
    points: &[PointResult; 2],
    matrix: bool,
    out: &mut [PointTerms],
) {
    let frame = &model.frames[i];
    let w = frame.weight(model.thickness);
    let r = frame.rotation();
    let (kn, ks) = model.laws[i].stiffness();
    let floor = Matrix2::new(TANGENT_FLOOR * kn, 0.0, 0.0, TANGENT_FLOOR * ks);
    for (p, t) in points.iter().zip(out.iter_mut()) {
        t.stored = w * model.laws[i].stored_energy(&p.response.state, p.jump);
        t.dissipated = w * p.response.dissipation;
        let g = r.transpose() * p.response.traction * w;
        t.g = [g[0], g[1]];
        if matrix {
            // the floor only where the tangent is not the intact elastic one (an elastic run and the intact
            // points of any run keep their exact stiffness)
            let d = &p.response.tangent;
            let intact = p.response.regime == Regime::Elastic && d[(0, 0)] == kn && d[(1, 1)] == ks;
            let kg = if intact {
                r.transpose() * d * r * w
            } else {
                r.transpose() * (d + floor) * r * w
            };
            t.kg = [kg[(0, 0)], kg[(0, 1)], kg[(1, 0)], kg[(1, 1)]];
        }
    }
}

/// The gather maps of the interface terms into the matrix values and the node-DOF forces, in the order of a
/// serial loop over interfaces, points, block rows and columns.
fn gathers(model: &Model, pattern: &Pattern, iface_pos: &[[[u32; 16]; 2]]) -> (Gather, Gather) {
    let mesh = &model.mesh;
    let mut value_terms = Vec::with_capacity(32 * mesh.interfaces.len());
    let mut force_terms = Vec::with_capacity(16 * mesh.interfaces.len());
    for (i, f) in mesh.interfaces.iter().enumerate() {
        for k in 0..2 {
            let point = (2 * i + k) as u32;
            let (a, b) = (f.nodes[k], f.nodes[2 + k]);
            for (dof, sign, c) in [
                (2 * a, -1.0, 0),
                (2 * a + 1, -1.0, 1),
                (2 * b, 1.0, 0),
                (2 * b + 1, 1.0, 1),
            ] {
                force_terms.push((dof as u32, 2 * point + c, sign));
            }
            // block signs [[+, −], [−, +]] over (a, b), times the direction cosines of the DOFs
            let sc = scales(model, point_dofs(a, b));
            let sg = [-sc[0], -sc[1], sc[2], sc[3]];
            let pos = &iface_pos[i][k];
            for row in 0..4 {
                for col in 0..4 {
                    let q = pos[row * 4 + col];
                    if q != NONE {
                        let slot = 4 * point + (2 * (row % 2) + col % 2) as u32;
                        value_terms.push((q, slot, sg[row] * sg[col]));
                    }
                }
            }
        }
    }
    (
        Gather::new(pattern.nnz(), &value_terms),
        Gather::new(2 * model.nodes(), &force_terms),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::gbk::GbkState;

    /// The default disc (committed mesh, 29 260 equations) and a displacement that opens, closes and
    /// shears its interfaces far enough that points are elastic, softening, cracked and in contact.
    fn disc_and_points() -> (Model, Vec<f64>, Vec<[PointResult; 2]>) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/brazilian.toml");
        let case = crate::case::Case::load(&path).unwrap();
        let mesh = crate::mesh::msh::read_msh(&case.mesh_path()).unwrap();
        let rule = crate::model::insert_rule(&case.interfaces.insert);
        let laced = crate::mesh::insert_interfaces(&mesh, &rule).unwrap();
        let model = crate::model::build_model(&case, laced).unwrap();
        let u: Vec<f64> = (0..2 * model.nodes())
            .map(|d| 4e-5 * ((d as f64 * 0.618_033_988_75).fract() - 0.5))
            .collect();
        let committed = vec![[GbkState::default(); 2]; model.mesh.interfaces.len()];
        let mut points = vec![[PointResult::default(); 2]; model.mesh.interfaces.len()];
        let assembler = Assembler::new(&model).unwrap();
        assembler
            .update_points(&model, &committed, &u, &mut points, PointRule::Implicit)
            .unwrap();
        (model, u, points)
    }

    /// The serial pass over the points that the gathers replace, term by term in the same order.
    fn serial_assembly(
        asm: &Assembler,
        model: &Model,
        u: &[f64],
        points: &[[PointResult; 2]],
    ) -> (Vec<f64>, Vec<f64>, Energies) {
        let mut f = vec![0.0; 2 * model.nodes()];
        asm.bulk_full.mul_vec(u, &mut f);
        let bulk = 0.5 * u.iter().zip(&f).map(|(a, b)| a * b).sum::<f64>();
        let mut e = Energies {
            bulk,
            ..Energies::default()
        };
        let mut v = asm.bulk_values.clone();
        for (i, fc) in model.mesh.interfaces.iter().enumerate() {
            let mut t = [PointTerms::default(); 2];
            point_terms(model, i, &points[i], true, &mut t);
            for k in 0..2 {
                e.interfaces += t[k].stored;
                e.dissipation += t[k].dissipated;
                let (a, b) = (fc.nodes[k], fc.nodes[2 + k]);
                f[2 * a] -= t[k].g[0];
                f[2 * a + 1] -= t[k].g[1];
                f[2 * b] += t[k].g[0];
                f[2 * b + 1] += t[k].g[1];
                let eqs: Vec<u32> = equations(model, point_dofs(a, b)).to_vec();
                let sc = scales(model, point_dofs(a, b));
                let sg = [-sc[0], -sc[1], sc[2], sc[3]];
                for row in 0..4 {
                    for col in 0..4 {
                        if eqs[row] == NONE || eqs[col] == NONE {
                            continue;
                        }
                        let q = asm.pattern.position(eqs[row], eqs[col]).unwrap();
                        v[q as usize] += sg[row] * sg[col] * t[k].kg[2 * (row % 2) + col % 2];
                    }
                }
            }
        }
        (f, v, e)
    }

    fn assemble_in_pool(
        threads: usize,
        model: &Model,
        u: &[f64],
        points: &[[PointResult; 2]],
    ) -> (Vec<f64>, Vec<f64>, Energies) {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut asm = Assembler::new(model).unwrap();
            let mut f = vec![0.0; 2 * model.nodes()];
            let mut v = vec![f64::NAN; asm.nnz()];
            let e = asm.assemble(model, u, points, &mut f, Some(&mut v));
            (f, v, e)
        })
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn the_parallel_assembly_is_the_serial_one_to_the_bit_for_any_thread_count() {
        let (model, u, points) = disc_and_points();
        // the state exercises the law: not every point is intact-elastic, and the tangent is unsymmetric
        let regimes: std::collections::BTreeSet<_> = points
            .iter()
            .flatten()
            .map(|p| p.response.regime.name())
            .collect();
        assert!(regimes.len() >= 3, "regimes {regimes:?}");
        let one = assemble_in_pool(1, &model, &u, &points);
        let two = assemble_in_pool(2, &model, &u, &points);
        let three = assemble_in_pool(3, &model, &u, &points);
        let serial = serial_assembly(&Assembler::new(&model).unwrap(), &model, &u, &points);
        for other in [&two, &three, &serial] {
            assert_eq!(bits(&one.0), bits(&other.0), "internal force");
            assert_eq!(bits(&one.1), bits(&other.1), "tangent values");
            assert_eq!(one.2.bulk.to_bits(), other.2.bulk.to_bits());
            assert_eq!(one.2.interfaces.to_bits(), other.2.interfaces.to_bits());
            assert_eq!(one.2.dissipation.to_bits(), other.2.dissipation.to_bits());
        }
        assert!(one.2.dissipation > 0.0 && one.1.iter().all(|v| v.is_finite()));
    }

    /// `points` with the tangent and traction of every `every`-th point changed (and one tangent entry
    /// set to −0, which differs from +0 only in its bits).
    fn changed(points: &[[PointResult; 2]], every: usize) -> Vec<[PointResult; 2]> {
        let mut out = points.to_vec();
        for (i, p) in out.iter_mut().enumerate().step_by(every) {
            p[i % 2].response.tangent *= 0.5;
            p[i % 2].response.tangent[(0, 1)] = 1e9;
            p[i % 2].response.traction *= 0.25;
        }
        out[1][0].response.tangent[(1, 0)] = -0.0;
        out
    }

    #[test]
    fn the_kept_values_are_those_of_a_full_assembly_to_the_bit() {
        let (model, u, points) = disc_and_points();
        let mut kept = Assembler::new(&model).unwrap();
        let full = |p: &[[PointResult; 2]]| {
            let mut asm = Assembler::new(&model).unwrap();
            let mut f = vec![0.0; 2 * model.nodes()];
            let mut v = vec![f64::NAN; asm.nnz()];
            let e = asm.assemble(&model, &u, p, &mut f, Some(&mut v));
            (f, v, e)
        };
        let few = changed(&points, 97);
        let many = changed(&points, 3);
        // the first call gathers all; then few points change (one by one), many (all again), back to the
        // first, and a call without a matrix in between keeps the values
        for (step, p) in [&points, &few, &many, &points, &few]
            .into_iter()
            .enumerate()
        {
            let mut f = vec![0.0; 2 * model.nodes()];
            if step == 4 {
                let mut g = vec![0.0; 2 * model.nodes()];
                kept.assemble_kept(&model, &u, &many, &mut g, false);
            }
            let e = kept.assemble_kept(&model, &u, p, &mut f, true);
            let (f_ref, v_ref, e_ref) = full(p);
            assert_eq!(bits(kept.values()), bits(&v_ref), "values, call {step}");
            assert_eq!(bits(&f), bits(&f_ref), "force, call {step}");
            assert_eq!(e, e_ref);
        }
        // the changes do change values (the test is not of unchanged values)
        assert_ne!(bits(&full(&few).1), bits(&full(&points).1));
        // the law updates and the assembly in one pass: the same as the two apart
        let committed = vec![[GbkState::default(); 2]; model.mesh.interfaces.len()];
        let mut fused = vec![[PointResult::default(); 2]; model.mesh.interfaces.len()];
        let mut f = vec![0.0; 2 * model.nodes()];
        let e = kept
            .update_and_assemble_kept(
                &model,
                &committed,
                &u,
                &mut fused,
                PointRule::Implicit,
                |_, _| {},
                &mut f,
                true,
            )
            .unwrap();
        let (f_ref, v_ref, e_ref) = full(&points);
        assert_eq!(bits(kept.values()), bits(&v_ref));
        assert_eq!(bits(&f), bits(&f_ref));
        assert_eq!(e, e_ref);
    }

    #[test]
    fn without_a_matrix_the_force_and_energies_are_those_with_one() {
        let (model, u, points) = disc_and_points();
        let mut asm = Assembler::new(&model).unwrap();
        let (mut f1, mut f2) = (vec![0.0; 2 * model.nodes()], vec![0.0; 2 * model.nodes()]);
        let mut v = vec![0.0; asm.nnz()];
        let e1 = asm.assemble(&model, &u, &points, &mut f1, Some(&mut v));
        let e2 = asm.assemble(&model, &u, &points, &mut f2, None);
        assert_eq!(bits(&f1), bits(&f2));
        assert_eq!(e1, e2);
    }
}
