//! Singular and ill-conditioned systems: the diagnosis of the initial tangent and where its softest mode
//! lives, so that a run that cannot converge says *why* before any advice about limit points.
//!
//! The estimate ([`System::conditioning`]) is the condition number `κ` of the Jacobi-scaled initial tangent.
//! A direct solve loses about `log10(κ ε)` of the 16 digits of a double (`ε = 2.2e-16`): beyond
//! [`CONDITION_REFUSED`] (κ ε ≥ 1e-2) no Newton residual test at the default tolerance 1e-6 can be met
//! reliably and the run is refused at set-up; beyond [`CONDITION_WARNED`] the run goes on but a stop for
//! want of convergence names the conditioning first.

use super::newton::{Conditioning, NewtonFailure, System};
use crate::law::elastic::Analysis;
use crate::model::{InterfaceLaw, Model};

/// Estimated condition number from which a run is refused: `κ ε ≥ 1e-2`, two digits left in a solution.
pub const CONDITION_REFUSED: f64 = 1e-2 / f64::EPSILON;
/// Estimated condition number from which a stop for want of convergence is blamed on the conditioning
/// first: `κ ε ≥ 1e-6`, the default Newton tolerance.
pub const CONDITION_WARNED: f64 = 1e-6 / f64::EPSILON;
/// Poisson's ratio from which a plane-strain (or axisymmetric-like) bulk is named as nearly
/// incompressible in a diagnosis.
pub const NEAR_INCOMPRESSIBLE: f64 = 0.499;

/// The conditioning of a model's initial tangent, and a sentence saying where its softest mode lives.
#[derive(Clone, Debug)]
pub struct Diagnosis {
    pub condition: f64,
    pub description: String,
}

impl Diagnosis {
    /// Whether the run must be refused ([`CONDITION_REFUSED`]).
    pub fn refused(&self) -> bool {
        self.condition.is_nan() || self.condition >= CONDITION_REFUSED
    }

    /// Whether a stop for want of convergence names it first ([`CONDITION_WARNED`]).
    pub fn suspect(&self) -> bool {
        self.condition.is_nan() || self.condition >= CONDITION_WARNED
    }
}

/// Diagnoses the initial tangent of `system` (factorised and captured, see [`System::conditioning`]).
pub fn diagnose(system: &mut System<'_>) -> Result<Diagnosis, NewtonFailure> {
    let c = system.conditioning()?;
    Ok(Diagnosis {
        condition: c.condition,
        description: describe(system.model, &c),
    })
}

/// Where the softest mode lives: the interface it opens or slides most (when the jump there is at least
/// half the mode's largest displacement), else the node it moves most; and the nearly incompressible
/// plane-strain materials.
fn describe(model: &Model, c: &Conditioning) -> String {
    let kind = if c.condition.is_finite() {
        format!(
            "the stiffness matrix is ill-conditioned (estimated condition number {:.1e})",
            c.condition
        )
    } else {
        "the stiffness matrix is singular (or ill-conditioned beyond the precision of doubles)"
            .to_string()
    };
    let mut u = vec![0.0f64; 2 * model.nodes()];
    model.dofs.expand(&c.mode, &mut u);
    let (node, largest) = (0..model.nodes()).fold((0, 0.0f64), |(best, m), i| {
        let a = u[2 * i].hypot(u[2 * i + 1]);
        if a > m {
            (i, a)
        } else {
            (best, m)
        }
    });
    let mut parts = vec![kind];
    let worst_interface = model
        .mesh
        .interfaces
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let jump = (0..2)
                .map(|k| {
                    let (a, b) = (f.nodes[k], f.nodes[2 + k]);
                    (u[2 * b] - u[2 * a]).hypot(u[2 * b + 1] - u[2 * a + 1])
                })
                .fold(0.0, f64::max);
            (i, jump)
        })
        .max_by(|a, b| a.1.total_cmp(&b.1));
    match worst_interface {
        Some((i, jump)) if largest > 0.0 && jump >= 0.5 * largest => {
            let [x, y] = crate::cracks::interface_midpoint(model, i);
            let law = match &model.laws[i] {
                InterfaceLaw::Elastic { kn, ks } => {
                    format!("elastic, k_n = {kn:e}, k_s = {ks:e} Pa/m")
                }
                InterfaceLaw::Gbk(p) => format!("GBK, k_n = {:e}, k_s = {:e} Pa/m", p.kn(), p.ks()),
            };
            parts.push(format!(
                "its softest mode opens or slides interface {i} at ({x:.4e}, {y:.4e}) m ({law}): \
                 an interface too soft to hold the blocks it joins, or a block held only through it"
            ));
        }
        _ if largest > 0.0 => {
            let [x, y] = model.mesh.coords[node];
            parts.push(format!(
                "its softest mode moves the node at ({x:.4e}, {y:.4e}) m most: a part of the model free \
                 to move as a rigid body or a mechanism (check the supports and platens), or a material \
                 close to incompressible"
            ));
        }
        _ => {}
    }
    if model.analysis == Analysis::PlaneStrain {
        for (name, m) in &model.materials {
            if m.poisson >= NEAR_INCOMPRESSIBLE {
                parts.push(format!(
                    "material `{name}` has ν = {} in plane strain: nearly incompressible, its bulk modulus \
                     is {:.1e} times its shear modulus",
                    m.poisson,
                    (2.0 * (1.0 + m.poisson)) / (3.0 * (1.0 - 2.0 * m.poisson))
                ));
            }
        }
    }
    parts.join("; ")
}
