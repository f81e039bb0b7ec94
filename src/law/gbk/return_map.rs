//! Implicit return mapping of the GBK law with full `K = diag(k_n, k_s)` (docs/cohesive_law.md, "Return algorithm").
//!
//! Unknowns `(σ, w = |τ|, Δλ)` with `sign τ = sign τ_tr` (the shear equation keeps the sign). Three return
//! types, tried in this order:
//! 1. **apex corner** (only where `a(κ_n + Δλ) = 0`, to within the return's tolerance): `t = (σt_e, 0)`, `Δλ = |K⁻¹(t_tr − t)|`;
//! 2. **open crack** (committed crack open under `open_shear = "slide"`, σ_tr ≥ 0): `t = 0` when fully
//!    opened, else the smooth return with the ramp flow (`Flow::OpenRamp`), the σ = 0 corner
//!    `t = (0, ±τ0)`, `Δλ = |K⁻¹(t_tr − t)|` as fallback;
//! 3. **smooth return**: Newton on the 3×3 system, with a bracketed fallback that parametrises the surface by
//!    `w` (monotone shear equation, bisected) and brackets `Δλ` on the normal equation.
//!
//! Everything is allocation-free (nalgebra fixed-size types, closures on the stack).

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

use super::params::GbkParams;
use super::surface::{
    hypot, surface_sigma, yield_value, Flow, Strength, OPEN_RAMP, OPEN_RAMP_SHIFT,
};

/// Which return was taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ReturnKind {
    Smooth,
    Apex,
    OpenCorner,
    /// Smooth return of an open crack with the ramp flow (`Flow::OpenRamp`).
    OpenRamp,
}

/// Result of a successful return.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Returned {
    pub t: Vector2<f64>,
    pub dlam: f64,
    pub tangent: Matrix2<f64>,
    pub kind: ReturnKind,
    /// The returned point lies on the tensile side (the σ ≥ 0 bookkeeping).
    pub tensile: bool,
    /// Strengths at κ_n + Δλ.
    pub strength: Strength,
}

const MAX_NEWTON: usize = 40;
const MAX_POLISH: usize = 4;
/// Step halvings of the local Newton iteration's backtracking.
const MAX_BACKTRACK: usize = 6;
const MAX_BRACKET: usize = 4000;
/// Relative slack of the cone (acceptance) tests of the corner returns.
const CONE_SLACK: f64 = 1e-12;

/// Root of a continuous `f` on `[a, b]` where `f(a)`, `f(b)` have opposite signs (either may be zero).
///
/// Regula falsi with the Illinois modification; a bisection step is forced whenever three steps failed to
/// halve the bracket. Stops when `|b − a| ≤ max(xtol, 4ε max(|a|, |b|))` (so a root far below the initial
/// bracket is still found to full relative precision) or at an exact zero; returns the endpoint with the
/// smaller |f|.
pub(crate) fn find_root(
    mut f: impl FnMut(f64) -> f64,
    a: f64,
    b: f64,
    fa: f64,
    fb: f64,
    xtol: f64,
) -> f64 {
    let (mut a, mut b, mut fa, mut fb) = (a, b, fa, fb);
    if fa == 0.0 {
        return a;
    }
    if fb == 0.0 {
        return b;
    }
    let mut side = 0i8;
    let mut since_check = 0;
    let mut width_check = (b - a).abs();
    for _ in 0..600 {
        let width = (b - a).abs();
        if width <= xtol.max(4.0 * f64::EPSILON * a.abs().max(b.abs())) {
            break;
        }
        since_check += 1;
        let force_bisection = since_check > 3 && width > 0.5 * width_check;
        if since_check > 3 {
            since_check = 0;
            width_check = width;
        }
        let mut x = if force_bisection {
            0.5 * (a + b)
        } else {
            b - fb * (b - a) / (fb - fa)
        };
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        if !(x > lo && x < hi) {
            x = 0.5 * (a + b);
            if !(x > lo && x < hi) {
                break;
            }
        }
        let fx = f(x);
        if fx == 0.0 {
            return x;
        }
        if !fx.is_finite() {
            break;
        }
        if (fx > 0.0) == (fb > 0.0) {
            b = x;
            fb = fx;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = x;
            fa = fx;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    if fa.abs() < fb.abs() {
        a
    } else {
        b
    }
}

/// Inputs of one return.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ReturnInput {
    pub kappa_n: f64,
    pub t_tr: Vector2<f64>,
    /// Normal trial tangent k_nn (Pa/m).
    pub k_nn: f64,
    /// The committed crack was open (faces apart, `u_f > 0`) under `open_shear = "slide"`: no dilatancy in
    /// this step (γ = 0 for σ < 0) and the σ = 0 corner.
    pub open: bool,
    /// Yield value of the trial (Pa, > 0).
    pub f_tr: f64,
}

pub(crate) fn return_map(p: &GbkParams, inp: &ReturnInput) -> Result<Returned, String> {
    let s = if inp.t_tr.y < 0.0 { -1.0 } else { 1.0 };
    if let Some(r) = apex_corner(p, inp) {
        return Ok(r);
    }
    if !inp.open {
        return smooth(p, inp, s, Flow::Dilatant);
    }
    if inp.t_tr.x < 0.0 {
        // closing in this step: slides at σ = σ_tr without riding up
        return smooth(p, inp, s, Flow::Slip);
    }
    if p.strength(inp.kappa_n).ste == 0.0 {
        // fully opened crack: t = 0
        if let Some(r) = open_corner(p, inp, s) {
            return Ok(r);
        }
    }
    let sol = match smooth(p, inp, s, Flow::OpenRamp) {
        Ok(sol) => Returned {
            kind: ReturnKind::OpenRamp,
            ..sol
        },
        Err(e) => return open_corner(p, inp, s).ok_or(e),
    };
    if sol.strength.ste == 0.0 {
        // the return exhausted the tensile strength: the crack is fully opened in this step, t = 0
        if let Some(r) = open_corner(p, inp, s) {
            return Ok(r);
        }
    }
    // the ramp flow may land a hair below σ = 0 (at most its shift, within the return's own tolerance)
    let floor = residual_tolerance(p, inp).max(10.0 * OPEN_RAMP_SHIFT * OPEN_RAMP * p.sigma_t0);
    if sol.t.x >= -floor {
        let mut sol = sol;
        sol.tensile = true;
        return Ok(sol);
    }
    // Below σ = 0 the ramp's answer is not the tensile side's: the σ = 0 corner is (an almost fully opened
    // crack, whose strengths are nearly but not exactly exhausted, under a shear trial far outside the surface).
    open_corner(p, inp, s).ok_or_else(|| {
        format!(
            "open crack: the tensile-side return lands at sigma = {:e} Pa < 0 and the sigma = 0 corner was rejected",
            sol.t.x
        )
    })
}

/// Tolerance on the residuals of the return (Pa).
fn residual_tolerance(p: &GbkParams, inp: &ReturnInput) -> f64 {
    let scale = p.c0.max(inp.t_tr.x.abs()).max(inp.t_tr.y.abs());
    (1e-3 * p.tol_f).max(8.0 * f64::EPSILON * scale)
}

/// Row vector `d̂ᵀ K⁻¹ K_tr`.
fn dir_row(p: &GbkParams, k_nn: f64, d: &Vector2<f64>) -> (f64, f64) {
    (d.x * k_nn / p.kn, d.y)
}

/// Corner at the sharp apex `(σt_e, 0)` where `a = 0` (tension cap, or both strengths exhausted).
fn apex_corner(p: &GbkParams, inp: &ReturnInput) -> Option<Returned> {
    let (sig_tr, tau_tr) = (inp.t_tr.x, inp.t_tr.y);
    let ste_n = p.strength(inp.kappa_n).ste;
    // Φ(hi) ≥ hi/2 > 0 since |x| ≤ hypot((|σ_tr| + σt_e(κ_n))/k_n, τ_tr/k_s) = hi/2
    let hi = 2.0 * hypot((sig_tr.abs() + ste_n) / p.kn, tau_tr / p.ks);
    if hi.is_nan() || hi <= 0.0 {
        return None;
    }
    // The apex is on the surface for any a; it is the return where a = 0, and also where a is below the
    // return's own tolerance (an exponential tail a few hundred lengths out, a ≈ 1e-300 Pa, where the smooth
    // return's Jacobian overflows): there the hyperbola is the cone to within that tolerance.
    let a_tol = residual_tolerance(p, inp);
    // Without the cap, a(κ) vanishes only where the laws end (or underflow, exponential) and stays 0 beyond:
    // if a > 0 at κ_n + hi, no corner can be the answer.
    if !p.cap_possible && p.strength(inp.kappa_n + hi).a > a_tol {
        return None;
    }
    let x_of = |dlam: f64| {
        let st = p.strength(inp.kappa_n + dlam);
        (Vector2::new((sig_tr - st.ste) / p.kn, tau_tr / p.ks), st)
    };
    let phi = |dlam: f64| dlam - x_of(dlam).0.norm();
    let phi0 = phi(0.0);
    let phi_hi = phi(hi);
    if !(phi0 <= 0.0 && phi_hi >= 0.0) {
        return None;
    }
    let dlam = find_root(phi, 0.0, hi, phi0, phi_hi, 4.0 * f64::EPSILON * hi);
    let (x, st) = x_of(dlam);
    if st.a > a_tol {
        return None;
    }
    let gamma = if inp.open && st.ste == 0.0 { 0.0 } else { 1.0 };
    let xn = x.norm();
    if x.x.is_nan() || x.x < gamma * p.mu * x.y.abs() - CONE_SLACK * xn {
        return None;
    }
    let t = Vector2::new(st.ste, 0.0);
    let mut tangent = Matrix2::zeros();
    if xn > 0.0 && st.dste != 0.0 {
        let d = x / xn;
        let (r0, r1) = dir_row(p, inp.k_nn, &d);
        let den = 1.0 + d.x * st.dste / p.kn;
        if den > 0.0 {
            tangent[(0, 0)] = st.dste * r0 / den;
            tangent[(0, 1)] = st.dste * r1 / den;
        }
    }
    Some(Returned {
        t,
        dlam,
        tangent,
        kind: ReturnKind::Apex,
        tensile: true,
        strength: st,
    })
}

/// Corner at σ = 0 of an open crack: `t = (0, sign(τ_tr) τ0(κ))`, flow between pure slip and the normal of
/// the tensile side.
fn open_corner(p: &GbkParams, inp: &ReturnInput, s: f64) -> Option<Returned> {
    let sig_tr = inp.t_tr.x;
    let w_tr = inp.t_tr.y.abs();
    if sig_tr < 0.0 {
        return None;
    }
    let tau0_n = p.strength(inp.kappa_n).tau0();
    let xn = sig_tr / p.kn;
    let x_of = |dlam: f64| {
        let st = p.strength(inp.kappa_n + dlam);
        (Vector2::new(xn, (w_tr - st.tau0()) / p.ks), st)
    };
    let phi = |dlam: f64| dlam - x_of(dlam).0.norm();
    // Φ(hi) ≥ hi/2 > 0: |x| ≤ hypot(x_n, (w_tr + τ0(κ_n))/k_s) = hi/2
    let hi = 2.0 * hypot(xn, (w_tr + tau0_n) / p.ks);
    if hi.is_nan() || hi <= 0.0 {
        return None;
    }
    let phi0 = phi(0.0);
    let mut b = hi;
    let mut fb = phi(b);
    if !(phi0 <= 0.0 && fb >= 0.0) {
        return None;
    }
    // Prefer the smallest root: a root where Φ decreases has another one to its left.
    let mut dlam = 0.0;
    for _ in 0..8 {
        dlam = find_root(phi, 0.0, b, phi0, fb, 4.0 * f64::EPSILON * hi);
        let (x, st) = x_of(dlam);
        let norm = x.norm();
        let slope = if norm > 0.0 {
            1.0 + (x.y.abs() / norm) * st.dtau0() / p.ks
        } else {
            1.0
        };
        if slope >= 0.0 {
            break;
        }
        // step left until Φ > 0 to bracket the smaller root
        let mut found = false;
        let mut step = 1e-9 * dlam.max(f64::MIN_POSITIVE);
        for _ in 0..60 {
            let y = dlam - step;
            if y <= 0.0 {
                break;
            }
            let fy = phi(y);
            if fy > 0.0 {
                b = y;
                fb = fy;
                found = true;
                break;
            }
            step *= 4.0;
        }
        if !found {
            break;
        }
    }
    let (x, st) = x_of(dlam);
    let tau0 = st.tau0();
    let norm = x.norm();
    // cone: x_n ≥ 0 (given), slip along τ_tr, and x_n τ0 ≤ μ c |x_s|
    if !(x.y >= -CONE_SLACK * norm
        && x.x * tau0 <= p.mu * st.c * x.y + CONE_SLACK * norm * st.c.max(tau0))
    {
        return None;
    }
    let t = Vector2::new(0.0, s * tau0);
    let mut tangent = Matrix2::zeros();
    let dt0 = st.dtau0();
    if norm > 0.0 && dt0 != 0.0 {
        let d = Vector2::new(x.x, s * x.y) / norm;
        let (r0, r1) = dir_row(p, inp.k_nn, &d);
        let den = 1.0 + d.y.abs() * dt0 / p.ks;
        if den > 0.0 {
            tangent[(1, 0)] = s * dt0 * r0 / den;
            tangent[(1, 1)] = s * dt0 * r1 / den;
        }
    }
    Some(Returned {
        t,
        dlam,
        tangent,
        kind: ReturnKind::OpenCorner,
        tensile: true,
        strength: st,
    })
}

/// Residual and Jacobian of the smooth return in `x = (σ, w, Δλ)`.
struct Eval {
    r: Vector3<f64>,
    jac: Matrix3<f64>,
}

fn eval_smooth(p: &GbkParams, inp: &ReturnInput, flow: Flow, x: &Vector3<f64>) -> Option<Eval> {
    let (sigma, w, dlam) = (x[0], x[1], x[2]);
    let (sig_tr, w_tr) = (inp.t_tr.x, inp.t_tr.y.abs());
    let kappa = inp.kappa_n + dlam;
    let st = p.strength(kappa);
    let gm = p.gamma(sigma, kappa, flow);
    let r_ = hypot(w, st.a);
    if r_.is_nan() || r_ <= 0.0 {
        return None;
    }
    let q = w / r_;
    let ar = st.a / r_;
    let dq_dw = ar * ar / r_;
    let dq_dk = -q * ar * st.da / r_;
    let gmu = gm.g * p.mu;
    let mn = hypot(gmu, q);
    if mn.is_nan() || mn <= 0.0 {
        return None;
    }
    let (hn, hw) = (gmu / mn, q / mn);
    // d m̂ = (I − m̂ m̂ᵀ) dm / |m|
    let proj = |dmn: f64, dmw: f64| {
        let dot = hn * dmn + hw * dmw;
        ((dmn - hn * dot) / mn, (dmw - hw * dot) / mn)
    };
    let (hn_s, hw_s) = proj(p.mu * gm.ds, 0.0);
    let (hn_w, hw_w) = proj(0.0, dq_dw);
    let (hn_k, hw_k) = proj(p.mu * gm.dk, dq_dk);
    let r = Vector3::new(
        sigma - sig_tr + dlam * p.kn * hn,
        w - w_tr + dlam * p.ks * hw,
        yield_value(sigma, w, &st),
    );
    let jac = Matrix3::new(
        1.0 + dlam * p.kn * hn_s,
        dlam * p.kn * hn_w,
        p.kn * (hn + dlam * hn_k),
        dlam * p.ks * hw_s,
        1.0 + dlam * p.ks * hw_w,
        p.ks * (hw + dlam * hw_k),
        p.mu,
        q,
        ar * st.da - st.dc,
    );
    if r.iter().chain(jac.iter()).all(|v| v.is_finite()) {
        Some(Eval { r, jac })
    } else {
        None
    }
}

fn converged(r: &Vector3<f64>, tol: f64) -> bool {
    r.iter().all(|v| v.abs() <= tol)
}

/// Smooth return: Newton first, the bracketed nested solve if Newton fails.
fn smooth(p: &GbkParams, inp: &ReturnInput, s: f64, flow: Flow) -> Result<Returned, String> {
    let tol = residual_tolerance(p, inp);
    let w_tr = inp.t_tr.y.abs();
    let x0 = Vector3::new(inp.t_tr.x, w_tr, 0.0);
    let newton = newton(p, inp, flow, x0, MAX_NEWTON, tol);
    let (x, ev) = match newton {
        Some(v) => v,
        None => {
            let xb = bracketed(p, inp, flow)?;
            let (x, ev) = polish(p, inp, flow, xb, tol)
                .ok_or_else(|| "bracketed smooth return gave a degenerate point".to_string())?;
            if !converged(&ev.r, 1e3 * tol) {
                return Err(format!(
                    "bracketed smooth return did not converge: residual ({:e}, {:e}, {:e}) Pa",
                    ev.r[0], ev.r[1], ev.r[2]
                ));
            }
            (x, ev)
        }
    };
    // The ramp flow makes the σ-equation nearly degenerate at the ramp's foot, where Newton meets the residual
    // tolerance before the iterate is accurate enough for the consistent tangent: polish it to round-off.
    let (x, ev) = if flow == Flow::OpenRamp {
        polish(p, inp, flow, x, 0.0).unwrap_or((x, ev))
    } else {
        (x, ev)
    };
    if !(x[1] >= 0.0 && x[2] >= 0.0) {
        return Err(format!(
            "smooth return left its domain: w = {:e}, dlam = {:e}",
            x[1], x[2]
        ));
    }
    let lu = ev.jac.lu();
    let c0 = lu.solve(&Vector3::new(1.0, 0.0, 0.0));
    let c1 = lu.solve(&Vector3::new(0.0, 1.0, 0.0));
    let (c0, c1) = match (c0, c1) {
        (Some(a), Some(b)) => (a, b),
        _ => return Err("singular consistent-tangent system of the smooth return".to_string()),
    };
    let m = Matrix2::new(c0[0], s * c1[0], s * c0[1], c1[1]);
    let tangent = m * Matrix2::new(inp.k_nn, 0.0, 0.0, p.ks);
    // Put the point exactly on the surface: the solve is accurate to round-off of the trial traction, which
    // after a huge increment exceeds tol_F; F is linear in σ, so one shift by −F/μ removes it (a change far
    // below the accuracy of the solve) and the state re-evaluates as elastic.
    let st = p.strength(inp.kappa_n + x[2]);
    let sigma = x[0] - yield_value(x[0], x[1], &st) / p.mu;
    let t = Vector2::new(sigma, s * x[1]);
    Ok(Returned {
        t,
        dlam: x[2],
        tangent,
        kind: ReturnKind::Smooth,
        tensile: sigma >= 0.0,
        strength: st,
    })
}

fn newton(
    p: &GbkParams,
    inp: &ReturnInput,
    flow: Flow,
    x0: Vector3<f64>,
    iters: usize,
    tol: f64,
) -> Option<(Vector3<f64>, Eval)> {
    // The ramp flow's solution has σ ≥ −σ_s (its trial is tensile); below, γ = 0 and the iterate cycles.
    let sigma_floor = if flow == Flow::OpenRamp {
        -OPEN_RAMP_SHIFT * OPEN_RAMP * p.sigma_t0
    } else {
        f64::NEG_INFINITY
    };
    let project = |mut y: Vector3<f64>| {
        y[0] = y[0].max(sigma_floor);
        y[1] = y[1].max(0.0);
        y[2] = y[2].max(0.0);
        y
    };
    let mut x = x0;
    let mut ev = eval_smooth(p, inp, flow, &x)?;
    for _ in 0..iters {
        if x[2] > 0.0 && converged(&ev.r, tol) {
            return Some((x, ev));
        }
        let dx = ev.jac.lu().solve(&(-ev.r))?;
        // Backtracking on max|r|: a full step from a trial far outside the surface (a large increment)
        // can overshoot across the kinks of γ and the w ≥ 0 bound and cycle.
        let r0 = ev.r.amax();
        let mut alpha = 1.0;
        let mut next = None;
        for _ in 0..MAX_BACKTRACK {
            let y = project(x + alpha * dx);
            if !y.iter().all(|v| v.is_finite()) {
                return None;
            }
            match eval_smooth(p, inp, flow, &y) {
                Some(e) if e.r.amax() < r0 || x[2] == 0.0 => {
                    next = Some((y, e));
                    break;
                }
                Some(e) if next.is_none() => next = Some((y, e)),
                _ => {}
            }
            alpha *= 0.5;
        }
        let (y, e) = next?;
        x = y;
        ev = e;
    }
    None
}

/// A few Newton steps from a bracketed solution, kept only while they reduce the residual.
fn polish(
    p: &GbkParams,
    inp: &ReturnInput,
    flow: Flow,
    x0: Vector3<f64>,
    tol: f64,
) -> Option<(Vector3<f64>, Eval)> {
    let mut x = x0;
    let mut ev = eval_smooth(p, inp, flow, &x)?;
    for _ in 0..MAX_POLISH {
        if converged(&ev.r, tol) {
            break;
        }
        let Some(dx) = ev.jac.lu().solve(&(-ev.r)) else {
            break;
        };
        let mut y = x + dx;
        y[1] = y[1].max(0.0);
        y[2] = y[2].max(0.0);
        match eval_smooth(p, inp, flow, &y) {
            Some(e2) if e2.r.amax() < ev.r.amax() => {
                x = y;
                ev = e2;
            }
            _ => break,
        }
    }
    Some((x, ev))
}

/// Point of the surface at κ = κ_n + Δλ solving the shear equation `w_tr − w − Δλ k_s m̂_w(w) = 0`;
/// returns `(σ, w, m̂_n, m̂_w)`.
fn surface_point(
    p: &GbkParams,
    st: &Strength,
    kappa: f64,
    dlam: f64,
    w_tr: f64,
    flow: Flow,
) -> (f64, f64, f64, f64) {
    let dir = |w: f64| {
        let r_ = hypot(w, st.a);
        let sigma = surface_sigma(w, st);
        let q = if r_ > 0.0 { w / r_ } else { 1.0 };
        let gmu = p.gamma(sigma, kappa, flow).g * p.mu;
        let mn = hypot(gmu, q);
        if mn > 0.0 {
            (sigma, gmu / mn, q / mn)
        } else {
            (sigma, 0.0, 0.0)
        }
    };
    let shear = |w: f64| w_tr - w - dlam * p.ks * dir(w).2;
    let s0 = shear(0.0);
    let w = if w_tr == 0.0 || s0 <= 0.0 {
        0.0
    } else {
        let s1 = shear(w_tr);
        find_root(shear, 0.0, w_tr, s0, s1, f64::MIN_POSITIVE)
    };
    let (sigma, hn, hw) = dir(w);
    (sigma, w, hn, hw)
}

/// Bracketed fallback: Δλ from the normal equation `N(Δλ) = σ_tr − Δλ k_n m̂_n − σ(w*(Δλ)) = 0`.
///
/// Where `a(κ) = 0` and the shear equation has no root with `w > 0`, the surface point is the sharp apex:
/// that is the corner return, not a smooth point, and `N` jumps there (the flow direction changes abruptly).
/// The scan therefore stops at the end of the smooth region and brackets the first root before it.
fn bracketed(p: &GbkParams, inp: &ReturnInput, flow: Flow) -> Result<Vector3<f64>, String> {
    let sig_tr = inp.t_tr.x;
    let w_tr = inp.t_tr.y.abs();
    // (N, degenerate)
    let normal = |dlam: f64| {
        let kappa = inp.kappa_n + dlam;
        let st = p.strength(kappa);
        let (sigma, w, hn, _) = surface_point(p, &st, kappa, dlam, w_tr, flow);
        (sig_tr - dlam * p.kn * hn - sigma, st.a == 0.0 && w == 0.0)
    };
    let (n0, _) = normal(0.0);
    if n0.is_nan() || n0 <= 0.0 {
        return Err(format!(
            "bracketed return: trial not outside the surface (N(0) = {n0:e} Pa)"
        ));
    }
    // First sign change on a geometric grid (ratio 1.25) from far below the elastic estimate.
    let mut lo = 0.0;
    let mut flo = n0;
    let mut hi = (inp.f_tr / (p.mu * p.kn)).max(f64::MIN_POSITIVE * 1e10) * 1e-6;
    let mut k = 0;
    let fhi = loop {
        k += 1;
        if k > MAX_BRACKET || !hi.is_finite() {
            return Err("bracketed return: no sign change of the normal equation".to_string());
        }
        let (f, degenerate) = normal(hi);
        if degenerate {
            // last smooth point before the apex region, by bisection
            let (mut a, mut b) = (lo, hi);
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                if !(m > a && m < b) {
                    break;
                }
                if normal(m).1 {
                    b = m;
                } else {
                    a = m;
                }
            }
            let (fa, _) = normal(a);
            if fa <= 0.0 {
                hi = a;
                break fa;
            }
            lo = a;
            flo = fa;
        } else if f <= 0.0 {
            break f;
        } else {
            lo = hi;
            flo = f;
        }
        hi *= 1.25;
    };
    let dlam = find_root(|x| normal(x).0, lo, hi, flo, fhi, 4.0 * f64::EPSILON * hi);
    let kappa = inp.kappa_n + dlam;
    let st = p.strength(kappa);
    let (sigma, w, _, _) = surface_point(p, &st, kappa, dlam, w_tr, flow);
    Ok(Vector3::new(sigma, w, dlam))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn find_root_brackets() {
        let f = |x: f64| x * x * x - 2.0;
        let r = find_root(f, 0.0, 2.0, f(0.0), f(2.0), 1e-15);
        assert!((r - 2f64.cbrt()).abs() < 1e-14);
        // a nasty flat function still converges by forced bisection
        let g = |x: f64| if x < 0.3 { -1e-300 } else { 1.0 };
        let r = find_root(g, 0.0, 1.0, g(0.0), g(1.0), 1e-12);
        assert!((r - 0.3).abs() < 1e-11);
        let h = |x: f64| (x - 0.7).powi(9);
        let r = find_root(h, 0.0, 1.0, h(0.0), h(1.0), 1e-14);
        assert!((r - 0.7).abs() < 1e-4);
    }
}
