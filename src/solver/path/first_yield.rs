//! The load factor of the first yield along the elastic response.

use super::Model;
use crate::law::gbk::{gbk_elastic, gbk_yield, GbkState};
use crate::model::{DofSlot, InterfaceLaw};
use nalgebra::Vector2;
use rayon::prelude::*;

/// The smallest load factor at which an interface point reaches its strength along the elastic response
/// `u0 + λ u_f` (∞ without cohesive laws): bisection on the yield function of the elastic trial.
pub(super) fn first_yield(
    model: &Model,
    committed: &[[GbkState; 2]],
    u0: &[f64],
    d_f: &[f64],
) -> f64 {
    let mut u_f = vec![0.0; 2 * model.nodes()];
    model.dofs.expand(d_f, &mut u_f);
    for (u, s) in u_f.iter_mut().zip(&model.dofs.slots) {
        if matches!(s, DofSlot::Fixed(_)) {
            *u = 0.0; // the response to f̂ is homogeneous
        }
    }
    (0..model.mesh.interfaces.len())
        .into_par_iter()
        .map(|i| {
            let InterfaceLaw::Gbk(p) = &model.laws[i] else {
                return f64::INFINITY;
            };
            let f = &model.mesh.interfaces[i];
            let r = model.frames[i].rotation();
            let jump = |u: &[f64], k: usize| {
                let (a, b) = (f.nodes[k], f.nodes[2 + k]);
                r * Vector2::new(u[2 * b] - u[2 * a], u[2 * b + 1] - u[2 * a + 1])
            };
            let mut best = f64::INFINITY;
            for k in 0..2 {
                let q = &committed[i][k];
                let (j0, jf) = (jump(u0, k), jump(&u_f, k));
                let yields =
                    |lam: f64| gbk_yield(p, gbk_elastic(p, q, j0 + jf * lam).0, q.kappa) > 0.0;
                let tf = gbk_elastic(p, q, jf).0.norm();
                if tf == 0.0 || yields(0.0) {
                    continue;
                }
                // bracket from the scale of the strength, then bisect
                let mut hi = (p.sigma_t0().min(p.c0()) / tf).max(f64::MIN_POSITIVE);
                let mut lo = 0.0;
                let mut n = 0;
                while !yields(hi) && n < 80 {
                    lo = hi;
                    hi *= 2.0;
                    n += 1;
                }
                if n == 80 {
                    continue;
                }
                for _ in 0..50 {
                    let mid = 0.5 * (lo + hi);
                    if yields(mid) {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                best = best.min(lo);
            }
            best
        })
        .reduce(|| f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::Case;
    use crate::solver::newton::{State, StepKind, System};

    /// The cohesive bar (`cases/bar_snapback.toml`: H = 0.02 m, t = 1 m, ν = 0, one interface across it,
    /// σt0 = 2 MPa) pulled by its platen's 1 N reference force: the stress is uniform, `λ / (H t)`, so the
    /// interface first yields at `λ = σt0 H t = 4e4`.
    #[test]
    fn the_bar_first_yields_where_its_uniform_stress_reaches_the_tensile_strength() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let case = Case::load(&root.join("cases/bar_snapback.toml")).expect("bar case");
        let mesh = crate::mesh::msh::read_msh(&case.mesh_path()).expect("bar mesh");
        let laced = crate::mesh::insert_interfaces(
            &mesh,
            &crate::model::insert_rule(&case.interfaces.insert),
        )
        .expect("laced bar");
        let model = crate::model::build_model(&case, laced).expect("bar model");
        let committed = vec![[GbkState::default(); 2]; model.mesh.interfaces.len()];
        let mut system = System::new(&model).expect("system");
        let mut state = State::zero(&model);
        let d_f = system
            .reference_response(&committed, &mut state, StepKind::Implicit)
            .expect("elastic response");
        let u0 = vec![0.0; 2 * model.nodes()];
        let lambda = first_yield(&model, &committed, &u0, &d_f);
        assert!(
            (lambda - 4e4).abs() <= 1e-9 * 4e4,
            "first yield at λ = {lambda}"
        );
        // with elastic interfaces only, nothing ever yields
        let elastic = Model {
            laws: vec![InterfaceLaw::Elastic { kn: 1e14, ks: 1e14 }; model.laws.len()],
            ..model.clone()
        };
        assert_eq!(first_yield(&elastic, &committed, &u0, &d_f), f64::INFINITY);
    }
}
