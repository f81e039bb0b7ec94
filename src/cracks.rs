//! Crack classification of interface states, for records, fields and figures.
//!
//! A point is *softening* once κ > 0 and *cracked* once its effective tensile strength is exhausted (it can no
//! longer carry tension: a macro-crack; its cohesion may remain in compression-shear). An interface counts as
//! cracked when both of its points are, as tension-dominated when `κ_n ≥ κ_s` summed over its points, else
//! shear-dominated.

use crate::law::gbk::{gbk_tension_damage, GbkParams, GbkState};
use crate::model::{InterfaceLaw, Model};

/// A point is cracked once its (effective) tensile strength is exhausted: the interface can no longer carry
/// tension, a macro-crack in the rock-mechanics sense (its cohesion may remain in compression-shear).
pub fn point_cracked(p: &GbkParams, q: &GbkState) -> bool {
    gbk_tension_damage(p, q) >= 1.0 - 1e-9
}

/// Crack counts `(cracked tension, cracked shear, softening)` of a set of point states.
pub fn crack_counts(model: &Model, committed: &[[GbkState; 2]]) -> (usize, usize, usize) {
    let (mut tension, mut shear, mut softening) = (0, 0, 0);
    for (i, q) in committed.iter().enumerate() {
        let InterfaceLaw::Gbk(p) = &model.laws[i] else {
            continue;
        };
        if q[0].kappa > 0.0 || q[1].kappa > 0.0 {
            softening += 1;
        }
        if point_cracked(p, &q[0]) && point_cracked(p, &q[1]) {
            if q[0].kappa_n + q[1].kappa_n >= q[0].kappa_s + q[1].kappa_s {
                tension += 1;
            } else {
                shear += 1;
            }
        }
    }
    (tension, shear, softening)
}

/// Mean tensile softening `1 − σt_e(κ)/σt_e(0)` of an interface, in [0, 1].
pub fn interface_damage(model: &Model, i: usize, q: &[GbkState; 2]) -> f64 {
    match &model.laws[i] {
        InterfaceLaw::Gbk(p) => 0.5 * (gbk_tension_damage(p, &q[0]) + gbk_tension_damage(p, &q[1])),
        InterfaceLaw::Elastic { .. } => 0.0,
    }
}

/// Mode code of an interface: 0 intact, ±1 softening, ±2 cracked (see [`point_cracked`]); positive = tension-dominated
/// (κ_n ≥ κ_s), negative = shear-dominated.
pub fn interface_mode(model: &Model, i: usize, q: &[GbkState; 2]) -> f64 {
    let InterfaceLaw::Gbk(p) = &model.laws[i] else {
        return 0.0;
    };
    let sign = if q[0].kappa_n + q[1].kappa_n >= q[0].kappa_s + q[1].kappa_s {
        1.0
    } else {
        -1.0
    };
    if point_cracked(p, &q[0]) && point_cracked(p, &q[1]) {
        2.0 * sign
    } else if q[0].kappa > 0.0 || q[1].kappa > 0.0 {
        sign
    } else {
        0.0
    }
}

/// Mean midpoint (m) of the interfaces `ids`.
pub fn centroid_of(model: &Model, ids: &[usize]) -> [f64; 2] {
    let mut c = [0.0; 2];
    for &i in ids {
        let n = model.mesh.interfaces[i].nodes;
        for k in 0..2 {
            c[k] += 0.5 * (model.mesh.coords[n[0]][k] + model.mesh.coords[n[1]][k]);
        }
    }
    c.map(|v| v / ids.len().max(1) as f64)
}

/// Midpoint of interface `i` (m).
pub fn interface_midpoint(model: &Model, i: usize) -> [f64; 2] {
    centroid_of(model, &[i])
}

