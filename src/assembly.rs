//! Assembly of the tangent stiffness `K_T`, the internal force and the energies.
//!
//! The sparsity pattern and the value position of every element entry are computed once. The bulk is linear
//! elastic, so its stiffness values are assembled once and copied; per iteration only the interfaces change.
//! The interface law updates (the costly part) and the bulk internal forces run in parallel (rayon); the
//! scatter into the value array is a short serial pass over precomputed positions. Nothing is allocated per
//! element or per iteration.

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
    /// Per interface point: the 4×4 block over `[a_x, a_y, b_x, b_y]`, row-major.
    iface_pos: Vec<[[u32; 16]; 2]>,
    /// Bulk stiffness values in pattern order.
    bulk_values: Vec<f64>,
    /// Bulk material matrix of every triangle.
    d_matrices: Vec<nalgebra::Matrix3<f64>>,
    /// Bulk stiffness over all node DOFs (fixed ones included), for internal forces and reactions.
    bulk_full: NodeCsr,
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
        y.par_iter_mut().enumerate().for_each(|(r, yr)| {
            let (lo, hi) = (self.row_ptr[r], self.row_ptr[r + 1]);
            *yr = self.cols[lo..hi]
                .iter()
                .zip(&self.vals[lo..hi])
                .map(|(&c, &v)| v * x[c as usize])
                .sum();
        });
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
        Ok(Assembler {
            pattern,
            iface_pos,
            bulk_values,
            d_matrices,
            bulk_full,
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
        points.par_iter_mut().enumerate().try_for_each(|(i, out)| {
            let f = &model.mesh.interfaces[i];
            let frame = &model.frames[i];
            let r = frame.rotation();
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
        })
    }

    /// Assembles the internal force on node DOFs (`f_full`, length 2 × nodes) and, if `values` is given,
    /// the tangent matrix values from the point results of [`Self::update_points`]; returns the energies.
    pub fn assemble(
        &self,
        model: &Model,
        u: &[f64],
        points: &[[PointResult; 2]],
        f_full: &mut [f64],
        values: Option<&mut [f64]>,
    ) -> Energies {
        // Bulk: linear, f = K_bulk u over all node DOFs (parallel over rows); energy ½ uᵀ K u.
        self.bulk_full.mul_vec(u, f_full);
        // sequential: a parallel float sum is not bit-reproducible
        let bulk_energy = 0.5 * u.iter().zip(f_full.iter()).map(|(a, b)| a * b).sum::<f64>();
        let mut energies = Energies {
            bulk: bulk_energy,
            ..Energies::default()
        };
        // Interfaces.
        let mut values = values;
        if let Some(v) = values.as_deref_mut() {
            v.copy_from_slice(&self.bulk_values);
        }
        for (i, f) in model.mesh.interfaces.iter().enumerate() {
            let frame = &model.frames[i];
            let w = frame.weight(model.thickness);
            let r = frame.rotation();
            let (kn, ks) = model.laws[i].stiffness();
            let floor = Matrix2::new(TANGENT_FLOOR * kn, 0.0, 0.0, TANGENT_FLOOR * ks);
            for k in 0..2 {
                let p = &points[i][k];
                energies.interfaces += w * model.laws[i].stored_energy(&p.response.state, p.jump);
                energies.dissipation += w * p.response.dissipation;
                let g = r.transpose() * p.response.traction * w;
                let (a, b) = (f.nodes[k], f.nodes[2 + k]);
                f_full[2 * a] -= g[0];
                f_full[2 * a + 1] -= g[1];
                f_full[2 * b] += g[0];
                f_full[2 * b + 1] += g[1];
                if let Some(v) = values.as_deref_mut() {
                    // the floor only where the tangent is not the intact elastic one (an elastic run and the
                    // intact points of any run keep their exact stiffness)
                    let d = &p.response.tangent;
                    let intact =
                        p.response.regime == Regime::Elastic && d[(0, 0)] == kn && d[(1, 1)] == ks;
                    let kg = if intact {
                        r.transpose() * d * r * w
                    } else {
                        r.transpose() * (d + floor) * r * w
                    };
                    let pos = &self.iface_pos[i][k];
                    // block signs [[+, −], [−, +]] over (a, b), times the direction cosines of the DOFs
                    let sc = scales(model, point_dofs(a, b));
                    let sg = [-sc[0], -sc[1], sc[2], sc[3]];
                    for row in 0..4 {
                        for col in 0..4 {
                            let q = pos[row * 4 + col];
                            if q != NONE {
                                v[q as usize] += sg[row] * sg[col] * kg[(row % 2, col % 2)];
                            }
                        }
                    }
                }
            }
        }
        energies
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
