//! Path-following constraints `g(Δa, Δλ) = 0` closing the bordered Newton system.
//!
//! Each constraint returns its residual `g`, its gradient `h = ∂g/∂a` (on the equations) and `w = ∂g/∂λ`:
//! - load: `g = Δλ − Δλ̄`;
//! - displacement / indirect displacement: `g = cᵀΔa − Δη̄` for a platen master (`c = e_m`) or a monitor
//!   functional `c` (m);
//! - dissipation: `g = Σ_ip w_ip ΔD_ip(a) − Δτ̄` with the local dissipation increments of the law (J). Its
//!   gradient is assembled from per-point central differences of `ΔD_ip` with respect to the local jump, at
//!   the points that dissipate (elsewhere `ΔD_ip ≡ 0` near the current state).

use crate::assembly::PointResult;
use crate::law::gbk::{GbkState, Regime};
use crate::model::{DofSlot, Model};
use nalgebra::Vector2;
use rayon::prelude::*;

/// Which quantity a step prescribes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    Load,
    Displacement,
    Indirect,
    Dissipation,
}

impl Mode {
    /// Name used in `path.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Load => "load",
            Mode::Displacement => "displacement",
            Mode::Indirect => "indirect",
            Mode::Dissipation => "dissipation",
        }
    }
}

/// A constraint with its prescribed increment.
#[derive(Clone, Debug)]
pub enum Constraint<'a> {
    /// `Δλ = target`.
    Load { target: f64 },
    /// `cᵀ Δa = target` (m).
    Linear { c: &'a [f64], target: f64 },
    /// `Σ ΔD = target` (J).
    Dissipation { target: f64 },
}

/// Value and linearisation of a constraint at a trial state.
pub struct Linearised {
    pub g: f64,
    /// `∂g/∂a`, absent when zero or not yet computed ([`Constraint::gradient`]).
    pub h: Option<Vec<f64>>,
    pub w: f64,
    /// Scale of `g` for the convergence test (the prescribed increment, or its unit).
    pub scale: f64,
}

impl Constraint<'_> {
    /// Evaluates the constraint at the trial unknowns `a` (increment `da`, `dlambda` from the committed state)
    /// and trial point results; the dissipation's gradient is left to [`Self::gradient`].
    pub fn linearise(
        &self,
        model: &Model,
        points: &[[PointResult; 2]],
        a: &[f64],
        da: &[f64],
        dlambda: f64,
    ) -> Linearised {
        match *self {
            Constraint::Load { target } => Linearised {
                g: dlambda - target,
                h: None,
                w: 1.0,
                scale: target.abs(),
            },
            Constraint::Linear { c, target } => {
                let g = c.iter().zip(da).map(|(x, y)| x * y).sum::<f64>() - target;
                // an increment tiny against the accumulated value cannot be met better than round-off
                let total: f64 = c.iter().zip(a).map(|(x, y)| (x * y).abs()).sum();
                Linearised {
                    g,
                    h: Some(c.to_vec()),
                    w: 0.0,
                    scale: target.abs().max(1e-9 * total),
                }
            }
            Constraint::Dissipation { target } => Linearised {
                g: dissipation(model, points) - target,
                // costly (central differences of the law at every dissipating point) and needed only for
                // the iterate that is solved from: `gradient`
                h: None,
                w: 0.0,
                scale: target.abs(),
            },
        }
    }

    /// `∂g/∂a` where [`Self::linearise`] leaves it out (the dissipation's); `None` for the others.
    pub fn gradient(
        &self,
        model: &Model,
        committed: &[[GbkState; 2]],
        points: &[[PointResult; 2]],
    ) -> Option<Vec<f64>> {
        match self {
            Constraint::Dissipation { .. } => Some(dissipation_gradient(model, committed, points)),
            Constraint::Load { .. } | Constraint::Linear { .. } => None,
        }
    }
}

/// `Σ w ΔD` of the trial point results (J), summed sequentially (bit-reproducible).
pub fn dissipation(model: &Model, points: &[[PointResult; 2]]) -> f64 {
    points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            model.frames[i].weight(model.thickness)
                * (p[0].response.dissipation + p[1].response.dissipation)
        })
        .sum()
}

/// Gradient of `Σ w ΔD` with respect to the equations, from central differences of the local law.
pub fn dissipation_gradient(
    model: &Model,
    committed: &[[GbkState; 2]],
    points: &[[PointResult; 2]],
) -> Vec<f64> {
    // Local gradients ∂ΔD/∂(u_n, u_s) at the dissipating points.
    let local: Vec<(usize, usize, Vector2<f64>)> = points
        .par_iter()
        .enumerate()
        .flat_map_iter(|(i, p)| {
            (0..2).filter_map(move |k| {
                let r = &p[k];
                if r.response.regime == Regime::Elastic && r.response.dissipation == 0.0 {
                    return None;
                }
                let j = r.jump;
                let eps = 1e-6 * j.norm().max(1e-12);
                let mut grad = Vector2::zeros();
                for c in 0..2 {
                    let mut e = Vector2::zeros();
                    e[c] = eps;
                    let plus = model.laws[i].update(&committed[i][k], j + e).ok()?;
                    let minus = model.laws[i].update(&committed[i][k], j - e).ok()?;
                    grad[c] = (plus.dissipation - minus.dissipation) / (2.0 * eps);
                }
                Some((i, k, grad))
            })
        })
        .collect();
    let mut h = vec![0.0; model.dofs.n_eq];
    for (i, k, grad) in local {
        let frame = &model.frames[i];
        let g = frame.rotation().transpose() * grad * frame.weight(model.thickness);
        let f = &model.mesh.interfaces[i];
        for (node, sign) in [(f.nodes[k], -1.0), (f.nodes[2 + k], 1.0)] {
            for c in 0..2 {
                if let DofSlot::Free { eq, scale } = model.dofs.slots[2 * node + c] {
                    h[eq as usize] += sign * scale * g[c];
                }
            }
        }
    }
    h
}
