//! The GBK mixed-mode cohesive law (Gui, Bui & Kodikara 2015, after Cervenka et al. 1998) as pure functions.
//!
//! The law is stated in `docs/cohesive_law.md` ("Equations in brief"), with every choice of ours under
//! "Choices \[ours\]". Conventions: jump `u = (u_n, u_s)` (m), `u_n > 0` opens; traction `t = (σ, τ)` (Pa),
//! `σ > 0` tension; stiffnesses Pa/m; energies J/m².
//!
//! Use: [`gbk_update`] evaluates the trial (elastic rule at the committed state), returns to the strength
//! surface if needed and gives the traction, the consistent tangent, the trial state to commit once the global
//! step converges, and the dissipation increment. The committed state is never changed.

pub mod params;
mod return_map;
mod strength;
mod surface;
mod trial;

use nalgebra::{Matrix2, Vector2};
use serde::Serialize;

pub use params::GbkParams;

use crate::law::spec::OpenShear;
use crate::law::LawError;
pub(crate) use return_map::find_root as find_root_bracketed;
use return_map::{return_map, ReturnInput, ReturnKind};
use surface::yield_value;
use trial::{elastic_rule, stored_energy};

/// History variables of one integration point (all start at 0).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GbkState {
    /// Plastic normal jump u_pn (m).
    pub u_pn: f64,
    /// Plastic shear jump u_ps (m).
    pub u_ps: f64,
    /// Fracture opening at the last inelastic step u_fc ≥ 0 (m).
    pub u_fc: f64,
    /// Normal fracture (secant) ratio D ∈ [0, 1].
    pub d: f64,
    /// Softening driver κ ≥ 0 (m): path length of the inelastic displacement.
    pub kappa: f64,
    /// Σ|Δu_i,n| (m): accumulated normal inelastic displacement (tension-vs-shear classification).
    pub kappa_n: f64,
    /// Σ|Δu_i,s| (m): accumulated shear inelastic displacement.
    pub kappa_s: f64,
    /// The crack faces are apart at the jump of this state (fracture opening `u_f > 0`). Set by every update,
    /// elastic ones included; under `open_shear = "slide"` the next step of an open crack has no dilatancy.
    pub open: bool,
}

impl std::fmt::Display for GbkState {
    /// The state as a user reads it in an error message, with the symbols of docs/cohesive_law.md.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "u_pn = {:e} m, u_ps = {:e} m, u_fc = {:e} m, D = {}, κ = {:e} m (κ_n = {:e}, κ_s = {:e}), {}",
            self.u_pn,
            self.u_ps,
            self.u_fc,
            self.d,
            self.kappa,
            self.kappa_n,
            self.kappa_s,
            if self.open { "open" } else { "closed" }
        )
    }
}

/// How a point responded in one update.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Regime {
    /// No inelastic increment (loading inside the surface, unloading, reloading, contact).
    Elastic,
    /// Smooth return on the tensile side (σ ≥ 0), opening-dominated (|Δu_i,n| ≥ |Δu_i,s|), incl. the smooth apex.
    Tension,
    /// Smooth return on the tensile side (σ ≥ 0), slip-dominated.
    Shear,
    /// Smooth return in compression (σ < 0) with the dilatant flow, cohesion not exhausted.
    CompressionShear,
    /// Smooth return in compression with the cohesion exhausted (`c = 0`): pure Coulomb friction.
    Friction,
    /// Corner return at the sharp apex `(σt_e, 0)` of the capped surface (`a = 0`, `σt_e > 0`).
    Corner,
    /// An open crack sliding (open_shear = "slide"): the smooth return with the open-crack ramp flow landing
    /// within the ramp (0 ≤ σ < 0.05 σt0), or the σ = 0 corner at τ0(κ).
    OpenShear,
    /// Return to `t = 0`: the crack is fully opened (`σt_e = 0`, open) or both strengths are exhausted.
    FullySoftened,
}

/// Branch of the normal slope of the elastic rule at the trial jump (docs/cohesive_law.md, "Equations in brief"): the trial
/// traction is linear in the jump within a branch, and its normal slope jumps between branches. Newton's
/// method treats a change of branch between iterates like a change of [`Regime`] (a secant update of the
/// point's tangent), since the return inherits the kink with the regime label unchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrialBranch {
    /// `g < 0` at a damaged point (`D > 0`, `u_fc > 0`): the faces in contact, slope `k_n`, below a secant
    /// branch.
    Contact,
    /// `0 ≤ g`, `D g < u_fc`: the secant towards the plastic offset, slope `(1 − D) k_n`.
    Secant,
    /// Slope `k_n` with no kink at `g = 0`: beyond the last inelastic gap `g_c = u_fc / D`, or a point
    /// without a secant branch (undamaged), closed or open.
    Stiff,
}

impl Regime {
    /// snake_case name (CSV output).
    pub fn name(self) -> &'static str {
        match self {
            Regime::Elastic => "elastic",
            Regime::Tension => "tension",
            Regime::Shear => "shear",
            Regime::CompressionShear => "compression_shear",
            Regime::Friction => "friction",
            Regime::Corner => "corner",
            Regime::OpenShear => "open_shear",
            Regime::FullySoftened => "fully_softened",
        }
    }
}

/// Result of one [`gbk_update`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GbkResponse {
    /// Traction (σ, τ) (Pa).
    pub traction: Vector2<f64>,
    /// Consistent tangent ∂t/∂u (Pa/m); generally unsymmetric.
    pub tangent: Matrix2<f64>,
    /// Trial state: commit it only when the global step converges.
    pub state: GbkState,
    /// Dissipation increment ΔD (J/m²) relative to the committed state (docs/cohesive_law.md, "Equations in brief").
    pub dissipation: f64,
    /// What happened.
    pub regime: Regime,
    /// Branch of the elastic rule at the trial jump.
    pub branch: TrialBranch,
}

impl GbkResponse {
    /// Whether `other` lies on the same smooth piece of the law as `self`: the same regime and the same
    /// trial branch. Between two such responses the tangent is consistent; across pieces it has a kink.
    pub fn same_piece(&self, other: &GbkResponse) -> bool {
        self.regime == other.regime && self.branch == other.branch
    }
}

/// Largest accepted `k·|u|` in units of `max(c0, σt0)`: beyond, the jump is refused as non-physical (a
/// diverging global iteration) with [`LawError::BadInput`]; below, every return is well conditioned.
pub const MAX_JUMP_SCALE: f64 = 1e12;
// (the scale is k_n max(|u_n|, |u_pn|, u_fc) and k_s max(|u_s|, |u_ps|))

fn bad(reason: &'static str, q: &GbkState, u: &Vector2<f64>) -> LawError {
    LawError::BadInput {
        reason,
        un: u.x,
        us: u.y,
        state: q.to_string(),
    }
}

fn check_input(p: &GbkParams, q: &GbkState, u: &Vector2<f64>) -> Result<(), LawError> {
    if !(u.x.is_finite() && u.y.is_finite()) {
        return Err(bad("non-finite jump", q, u));
    }
    let vals = [q.u_pn, q.u_ps, q.u_fc, q.d, q.kappa, q.kappa_n, q.kappa_s];
    if !vals.iter().all(|v| v.is_finite()) {
        return Err(bad("non-finite committed state", q, u));
    }
    if !(q.u_fc >= 0.0
        && (0.0..=1.0).contains(&q.d)
        && q.kappa >= 0.0
        && q.kappa_n >= 0.0
        && q.kappa_s >= 0.0)
    {
        return Err(bad(
            "committed state out of range (need u_fc, kappa ≥ 0 and D in [0, 1])",
            q,
            u,
        ));
    }
    let scale =
        (p.kn * u.x.abs().max(q.u_pn.abs()).max(q.u_fc)).max(p.ks * u.y.abs().max(q.u_ps.abs()));
    if scale.is_nan() || scale > MAX_JUMP_SCALE * p.c0.max(p.sigma_t0) {
        return Err(bad(
            "jump too large: k·|u| exceeds 1e12 max(c0, sigma_t0)",
            q,
            u,
        ));
    }
    Ok(())
}

/// Yield tolerance of the elastic check (Pa): `max(tol_F, 1e-13 |t_tr|, round-off of k·u)`.
///
/// The last term, `32 ε (1 + μ) (k_n (|u_n| + |u_pn| + u_fc) + k_s (|u_s| + |u_ps|))`, bounds the
/// floating-point error of re-evaluating the traction from the jump, so that a converged state re-evaluated
/// stays elastic even for large jumps.
pub fn gbk_yield_tolerance(
    p: &GbkParams,
    committed: &GbkState,
    jump: Vector2<f64>,
    t_tr: Vector2<f64>,
) -> f64 {
    let q = committed;
    let roundoff = 32.0
        * f64::EPSILON
        * (1.0 + p.mu)
        * (p.kn * (jump.x.abs() + q.u_pn.abs() + q.u_fc) + p.ks * (jump.y.abs() + q.u_ps.abs()));
    p.tol_f.max(1e-13 * t_tr.norm()).max(roundoff)
}

/// Elastic rule at a frozen state: traction (Pa) and tangent `diag(k_nn, k_s)` (Pa/m).
pub fn gbk_elastic(
    p: &GbkParams,
    state: &GbkState,
    jump: Vector2<f64>,
) -> (Vector2<f64>, Matrix2<f64>) {
    let tr = elastic_rule(p, state, &jump);
    (tr.t, Matrix2::new(tr.k_nn, 0.0, 0.0, p.ks))
}

/// The elastic branch of the update whatever the trial's yield value, with that value `F_tr` (Pa; > 0 is an
/// overshoot of the strength surface). For a point that the global Newton iteration holds elastic because
/// it kept switching between loading and unloading (see `solver::newton`); the next step returns it.
pub fn gbk_held_elastic(
    p: &GbkParams,
    committed: &GbkState,
    jump: Vector2<f64>,
) -> Result<(GbkResponse, f64), LawError> {
    check_input(p, committed, &jump)?;
    let tr = elastic_rule(p, committed, &jump);
    let f_tr = yield_value(tr.t.x, tr.t.y, &p.strength(committed.kappa));
    Ok((elastic_response(p, committed, &tr), f_tr))
}

/// `K⁻¹(t_tr − t)` (m), `K = diag(k_n, k_s)`.
fn inelastic_jump(p: &GbkParams, t_tr: Vector2<f64>, t: Vector2<f64>) -> Vector2<f64> {
    Vector2::new((t_tr.x - t.x) / p.kn, (t_tr.y - t.y) / p.ks)
}

fn elastic_response(p: &GbkParams, committed: &GbkState, tr: &trial::Trial) -> GbkResponse {
    GbkResponse {
        traction: tr.t,
        tangent: Matrix2::new(tr.k_nn, 0.0, 0.0, p.ks),
        state: GbkState {
            open: tr.u_f > 0.0,
            ..*committed
        },
        dissipation: 0.0,
        regime: Regime::Elastic,
        branch: tr.branch,
    }
}

/// One implicit update of the law at jump `jump` (m) from the committed state.
///
/// Allocation-free and deterministic; never mutates `committed`. Errors: non-finite or out-of-range input
/// ([`LawError::BadInput`]) or a failed local return ([`LawError::ReturnFailed`], with the input and state).
pub fn gbk_update(
    p: &GbkParams,
    committed: &GbkState,
    jump: Vector2<f64>,
) -> Result<GbkResponse, LawError> {
    check_input(p, committed, &jump)?;
    let tr = elastic_rule(p, committed, &jump);
    let st_n = p.strength(committed.kappa);
    let f_tr = yield_value(tr.t.x, tr.t.y, &st_n);
    if f_tr <= gbk_yield_tolerance(p, committed, jump, tr.t) {
        return Ok(elastic_response(p, committed, &tr));
    }
    let open = p.open_shear == OpenShear::Slide && committed.open;
    let inp = ReturnInput {
        kappa_n: committed.kappa,
        t_tr: tr.t,
        k_nn: tr.k_nn,
        open,
        f_tr,
    };
    let ret = return_map(p, &inp).map_err(|reason| LawError::ReturnFailed {
        reason,
        un: jump.x,
        us: jump.y,
        st: tr.t.x,
        tt: tr.t.y,
        state: committed.to_string(),
    })?;
    let t = ret.t;
    // inelastic increment Δu_i = K⁻¹(t_tr − t) (= Δλ m̂ at convergence; exact for the bookkeeping)
    let du = inelastic_jump(p, tr.t, t);

    // Bookkeeping (docs/cohesive_law.md, "Equations in brief"). The offsets are written as `u − t/k` where that is algebraically
    // identical to `u_p + Δu_i` (e.g. u_ps + Δu_i,s = u_s − τ/k_s): the elastic rule at the new state then
    // reproduces t to round-off of t itself, even after a huge increment.
    let mut s = *committed;
    if ret.tensile {
        if p.beta == 1.0 {
            // pure plasticity: u_fc keeps u_f,tr, all of Δu_i,n is plastic
            s.u_fc = tr.u_f;
            s.u_pn = jump.x - tr.u_f - t.x / p.kn;
        } else {
            // u_pn += β Δu_i,n, u_fc = u_f,tr + (1 − β) Δu_i,n = u_n − u_pn − σ/k_n
            s.u_pn += p.beta * du.x;
            s.u_fc = (jump.x - s.u_pn - t.x / p.kn).max(0.0);
        }
    } else if tr.u_f > 0.0 {
        // σ < 0 from an open trial: the crack closed in the step
        s.u_pn = jump.x - t.x / p.kn;
        s.u_fc = (committed.u_fc - tr.u_f).max(0.0);
    } else {
        // σ < 0, trial closed: u_pn += Δu_i,n (dilatancy is plastic) = u_n − σ/k_n
        s.u_pn = jump.x - t.x / p.kn;
    }
    s.u_ps = jump.y - t.y / p.ks;
    s.kappa = committed.kappa + ret.dlam;
    s.kappa_n += du.x.abs();
    s.kappa_s += du.y.abs();
    let g = jump.x - s.u_pn;
    if g > 0.0 {
        s.d = s.d.max(s.u_fc / g).min(1.0);
    }
    s.open = elastic_rule(p, &s, &jump).u_f > 0.0;

    let dissipation = stored_energy(p, committed, &jump)
        - stored_energy(p, &s, &jump)
        - 0.5 * (p.kn * du.x * du.x + p.ks * du.y * du.y);

    let regime = match ret.kind {
        ReturnKind::Apex => {
            if t.x == 0.0 {
                Regime::FullySoftened
            } else {
                Regime::Corner
            }
        }
        ReturnKind::OpenCorner => {
            if t.y == 0.0 {
                Regime::FullySoftened
            } else {
                Regime::OpenShear
            }
        }
        ReturnKind::OpenRamp if t == Vector2::zeros() => Regime::FullySoftened,
        ReturnKind::OpenRamp if t.x < surface::OPEN_RAMP * p.sigma_t0 => Regime::OpenShear,
        ReturnKind::Smooth | ReturnKind::OpenRamp => {
            if ret.tensile {
                if du.x.abs() >= du.y.abs() {
                    Regime::Tension
                } else {
                    Regime::Shear
                }
            } else if ret.strength.c == 0.0 {
                Regime::Friction
            } else {
                Regime::CompressionShear
            }
        }
    };
    Ok(GbkResponse {
        traction: t,
        tangent: ret.tangent,
        state: s,
        dissipation,
        regime,
        branch: tr.branch,
    })
}

/// Stored energy ψ(u; q) (J/m²) of the elastic rule at state `state`.
pub fn gbk_stored_energy(p: &GbkParams, state: &GbkState, jump: Vector2<f64>) -> f64 {
    stored_energy(p, state, &jump)
}

/// Yield function F(t, κ) = sqrt(τ² + a²) − (c − μσ) (Pa); ≤ 0 inside.
pub fn gbk_yield(p: &GbkParams, t: Vector2<f64>, kappa: f64) -> f64 {
    yield_value(t.x, t.y, &p.strength(kappa))
}

/// Softening measure in [0, 1]: `1 − max(σt(κ)/σt0, c(κ)/c0)` — 0 intact, 1 only when both the tensile
/// strength and the cohesion are exhausted (a Mode-I crack that still has cohesion in compression stays < 1).
pub fn gbk_damage(p: &GbkParams, state: &GbkState) -> f64 {
    let rt = p.tensile_strength(state.kappa) / p.sigma_t0;
    let rc = p.cohesion(state.kappa) / p.c0;
    (1.0 - rt.max(rc)).clamp(0.0, 1.0)
}

/// Tensile softening measure `1 − σt_e(κ)/σt_e(0)` in [0, 1]: 1 when an open crack carries no traction.
pub fn gbk_tension_damage(p: &GbkParams, state: &GbkState) -> f64 {
    let e0 = p.effective_tensile_strength(0.0);
    (1.0 - p.effective_tensile_strength(state.kappa) / e0).clamp(0.0, 1.0)
}

/// Both σt and c at 0 (end of law) or [`gbk_damage`] ≥ 1 − 1e-9.
pub fn gbk_fully_cracked(p: &GbkParams, state: &GbkState) -> bool {
    (p.tensile_strength(state.kappa) == 0.0 && p.cohesion(state.kappa) == 0.0)
        || gbk_damage(p, state) >= 1.0 - 1e-9
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::spec::CohesiveSpec;

    /// A fully damaged crack (D = 1) closed and sliding in compression keeps its regime when its trial gap
    /// opens by a nanometre, but its trial branch changes (contact → secant) and its normal slope falls
    /// from the order of k_n to nearly 0: the kink that Newton's secant update must see
    /// (`solver::newton`, the branch test beside the regime test).
    #[test]
    fn a_state_in_a_message_reads_as_symbols_not_a_debug_dump() {
        let q = GbkState {
            kappa: 1e-5,
            open: true,
            ..GbkState::default()
        };
        let text = q.to_string();
        assert!(
            text.contains("κ = 1e-5 m") && text.ends_with("open"),
            "{text}"
        );
        assert!(!text.contains("GbkState"), "{text}");
    }

    #[test]
    fn trial_branch_marks_the_contact_kink_of_a_damaged_sliding_crack() {
        let p = GbkParams::new(&CohesiveSpec::sr1(), 1e13, 4e12).unwrap();
        let committed = GbkState {
            u_pn: 1e-7,
            u_fc: 2.5e-8,
            d: 1.0,
            kappa: 2e-7,
            ..Default::default()
        };
        let at = |dg: f64| gbk_update(&p, &committed, Vector2::new(1e-7 + dg, 2e-6)).unwrap();
        let (closed, open) = (at(-1e-9), at(1e-9));
        assert_eq!(closed.regime, Regime::CompressionShear);
        assert_eq!(open.regime, Regime::CompressionShear);
        assert_eq!(
            (closed.branch, open.branch),
            (TrialBranch::Contact, TrialBranch::Secant)
        );
        assert!(open.traction.x < 0.0, "{:?}", open.traction);
        // the traction is continuous across g = 0 (to the slope times the 2 nm apart) ...
        assert!(
            (closed.traction - open.traction).norm() <= 2e-9 * p.kn,
            "{:?} vs {:?}",
            closed.traction,
            open.traction
        );
        // ... but its normal slope is not
        let (kc, ko) = (closed.tangent[(0, 0)], open.tangent[(0, 0)]);
        assert!(
            kc > 0.1 * p.kn && ko.abs() < 1e-3 * p.kn,
            "{kc:e} vs {ko:e}"
        );
    }
}
