//! The local snap-back guard: the smallest interface stiffnesses for which a single interface point cannot
//! snap back under its own jump.

use crate::law::softening::Softening;

/// Margin of the local snap-back guard: covers mixed mode near σ_dil.
pub const SNAP_BACK_MARGIN: f64 = 1.15;

/// What the guard requires of one set of strengths and fracture energies.
pub(crate) struct Guard {
    /// Smallest normal stiffness (Pa/m).
    pub(crate) kn_min: f64,
    /// Smallest shear stiffness (Pa/m).
    pub(crate) ks_min: f64,
    /// True when the tension cap `c/μ`, not σt, sets `kn_min`.
    pub(crate) kn_from_cap: bool,
    /// True when the tension cap can act before both softening laws end.
    pub(crate) cap_possible: bool,
}

/// The guard for strengths `sigma_t0`, `c0` (Pa), friction coefficient `mu`, fracture energies `gf_i`, `gf_ii`
/// (J/m²) and the softening shape.
pub(crate) fn guard(
    sigma_t0: f64,
    c0: f64,
    mu: f64,
    gf_i: f64,
    gf_ii: f64,
    softening: Softening,
) -> Guard {
    let s = softening.steepest_slope_factor();
    let kn_tension = SNAP_BACK_MARGIN * s * sigma_t0 * sigma_t0 / (2.0 * gf_i);
    let ks_min = SNAP_BACK_MARGIN * s * c0 * c0 / (2.0 * gf_ii);
    let cap_possible = c0 <= mu * sigma_t0 || gf_ii / c0 < gf_i / sigma_t0;
    let kn_cap = if cap_possible {
        SNAP_BACK_MARGIN * s * c0 * c0 / (2.0 * mu * gf_ii)
    } else {
        0.0
    };
    Guard {
        kn_min: kn_tension.max(kn_cap),
        ks_min,
        kn_from_cap: kn_cap > kn_tension,
        cap_possible,
    }
}
