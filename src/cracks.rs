//! Crack classification of interface states, for records, fields and figures.
//!
//! A point is *softening* once κ > 0 and *cracked* once its effective tensile strength is exhausted (it can no
//! longer carry tension: a macro-crack; its cohesion may remain in compression-shear). An interface counts as
//! cracked when both of its points are, as tension-dominated when `κ_n ≥ κ_s` summed over its points, else
//! shear-dominated.

use crate::law::gbk::{gbk_tension_damage, GbkParams, GbkState};
use crate::mesh::LacedMesh;
use crate::model::{InterfaceLaw, Model};
use serde::Serialize;

/// A point is cracked once its (effective) tensile strength is exhausted: the interface can no longer carry
/// tension, a macro-crack in the rock-mechanics sense (its cohesion may remain in compression-shear).
pub fn point_cracked(p: &GbkParams, q: &GbkState) -> bool {
    gbk_tension_damage(p, q) >= 1.0 - 1e-9
}

/// Whether interface `i` is cracked: a GBK interface with both points cracked ([`point_cracked`]).
pub fn interface_cracked(model: &Model, i: usize, q: &[GbkState; 2]) -> bool {
    match &model.laws[i] {
        InterfaceLaw::Gbk(p) => point_cracked(p, &q[0]) && point_cracked(p, &q[1]),
        InterfaceLaw::Elastic { .. } => false,
    }
}

/// Crack counts `(cracked tension, cracked shear, softening)` of a set of point states.
pub fn crack_counts(model: &Model, committed: &[[GbkState; 2]]) -> (usize, usize, usize) {
    let (mut tension, mut shear, mut softening) = (0, 0, 0);
    for (i, q) in committed.iter().enumerate() {
        if !matches!(model.laws[i], InterfaceLaw::Gbk(_)) {
            continue;
        }
        if q[0].kappa > 0.0 || q[1].kappa > 0.0 {
            softening += 1;
        }
        if interface_cracked(model, i, q) {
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
    if !matches!(model.laws[i], InterfaceLaw::Gbk(_)) {
        return 0.0;
    }
    let sign = if q[0].kappa_n + q[1].kappa_n >= q[0].kappa_s + q[1].kappa_s {
        1.0
    } else {
        -1.0
    };
    if interface_cracked(model, i, q) {
        2.0 * sign
    } else if q[0].kappa > 0.0 || q[1].kappa > 0.0 {
        sign
    } else {
        0.0
    }
}

/// Softening interfaces (κ > 0, cracked ones included) split by dominant mode, `(tension, shear)`, from the
/// mode codes of [`interface_mode`]: positive codes are tension-dominated (κ_n ≥ κ_s), negative ones
/// shear-dominated. Their sum is the softening count of the same state.
pub fn softening_split(modes: &[f64]) -> (usize, usize) {
    let tension = modes.iter().filter(|&&m| m > 0.0).count();
    let shear = modes.iter().filter(|&&m| m < 0.0).count();
    (tension, shear)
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

/// The axis (0 = x, 1 = y) of the loading platen's motion (the nearer one for an inclined platen), if the
/// model has a loading platen.
pub fn loading_axis(model: &Model) -> Option<usize> {
    let d = model.platens[model.load_platen?].direction;
    Some(usize::from(d[1].abs() >= d[0].abs()))
}

/// The main crack of a crack pattern: of the connected sets of cracked interfaces (two interfaces are
/// connected when their parent edges share a mesh node, so a set is one continuous, possibly branched,
/// crack line), the one that reaches furthest along the loading axis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MainCrack {
    /// The axis it is measured along: `"x"` or `"y"` (the loading platen's direction).
    pub axis: &'static str,
    /// Its interfaces (indices into [`LacedMesh::interfaces`], increasing).
    #[serde(skip)]
    pub members: Vec<usize>,
    /// Number of interfaces in it.
    pub interfaces: usize,
    /// Extent of its nodes along the axis (m, undeformed coordinates).
    pub from_m: f64,
    pub to_m: f64,
    /// Extent of the specimen along the axis (m): the crack joins the loaded faces as these are approached.
    pub specimen_from_m: f64,
    pub specimen_to_m: f64,
}

impl MainCrack {
    /// Share of the specimen's extent along the axis that the crack spans, in [0, 1].
    pub fn span_fraction(&self) -> f64 {
        (self.to_m - self.from_m) / (self.specimen_to_m - self.specimen_from_m)
    }
}

/// The main crack along `axis` (0 = x, 1 = y) of the interfaces flagged `cracked` (one flag per interface of
/// `mesh`); `None` when none is cracked. Of two sets with the same extent, the one with the lowest interface
/// index is taken.
///
/// # Panics
/// If `cracked` does not have one flag per interface (a caller's error, not an input's).
pub fn main_crack(mesh: &LacedMesh, cracked: &[bool], axis: usize) -> Option<MainCrack> {
    assert_eq!(
        cracked.len(),
        mesh.interfaces.len(),
        "one flag per interface"
    );
    let mut coords = vec![[f64::NAN; 2]; mesh.original_nodes];
    for (copy, &node) in mesh.parent_node.iter().enumerate() {
        coords[node] = mesh.coords[copy];
    }
    let (mut specimen_from, mut specimen_to) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in &mesh.coords {
        specimen_from = specimen_from.min(x[axis]);
        specimen_to = specimen_to.max(x[axis]);
    }
    // Union-find over the original nodes, linked by the cracked interfaces' parent edges.
    let mut root: Vec<usize> = (0..mesh.original_nodes).collect();
    fn find(root: &mut [usize], mut i: usize) -> usize {
        while root[i] != i {
            root[i] = root[root[i]];
            i = root[i];
        }
        i
    }
    let ids: Vec<usize> = (0..cracked.len()).filter(|&i| cracked[i]).collect();
    for &i in &ids {
        let [p, q] = mesh.interfaces[i].parent_edge;
        let (rp, rq) = (find(&mut root, p), find(&mut root, q));
        root[rp] = rq;
    }
    // Every set's (members, extent from, to), in order of first member.
    let mut sets: Vec<(Vec<usize>, f64, f64)> = Vec::new();
    let mut set_of_root = std::collections::HashMap::new();
    for &i in &ids {
        let r = find(&mut root, mesh.interfaces[i].parent_edge[0]);
        let k = *set_of_root.entry(r).or_insert_with(|| {
            sets.push((Vec::new(), f64::INFINITY, f64::NEG_INFINITY));
            sets.len() - 1
        });
        let set = &mut sets[k];
        set.0.push(i);
        for n in mesh.interfaces[i].parent_edge {
            set.1 = set.1.min(coords[n][axis]);
            set.2 = set.2.max(coords[n][axis]);
        }
    }
    let mut best: Option<(Vec<usize>, f64, f64)> = None;
    for (members, from, to) in sets {
        if best.as_ref().is_none_or(|b| to - from > b.2 - b.1) {
            best = Some((members, from, to));
        }
    }
    best.map(|(members, from, to)| MainCrack {
        axis: if axis == 0 { "x" } else { "y" },
        interfaces: members.len(),
        members,
        from_m: from,
        to_m: to,
        specimen_from_m: specimen_from,
        specimen_to_m: specimen_to,
    })
}

/// Where a Brazilian disc cracked: the first full crack's distance from the centre, and how far the main
/// crack strays from the loaded diameter and whether it joins the jaws.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DiscCracks {
    /// Centre (m) of the disc, the centre of the mesh's bounding box, and its radius R (m), half the
    /// box's extent across the loading axis.
    pub centre_m: [f64; 2],
    pub radius_m: f64,
    /// Distance from the centre of the first fully cracked interfaces (their mean midpoint), in R.
    pub first_full_crack_r: Option<f64>,
    /// Largest distance of the main crack's nodes from the loaded diameter (the line through the centre
    /// along the loading axis), in R; `None` without a fully cracked interface.
    pub main_crack_offset_r: Option<f64>,
    /// Whether the main crack reaches the loaded jaw and the opposite one: a node of it within the jaw's
    /// depth of the disc's end along the axis (the depth of the loading platen's group, the same at the
    /// opposite end).
    pub joins_loaded_jaw: bool,
    pub joins_opposite_jaw: bool,
}

/// [`DiscCracks`] of a disc meshed as `mesh`, loaded along `axis` (0 = x, 1 = y) through the boundary
/// group `loaded_group`, with fully cracked interfaces `cracked` (one flag per interface) and the first
/// full crack at `first_full` (m). `None` when `loaded_group` has no node.
///
/// # Panics
/// If `cracked` does not have one flag per interface (a caller's error, not an input's).
pub fn disc_cracks(
    mesh: &LacedMesh,
    cracked: &[bool],
    axis: usize,
    loaded_group: &str,
    first_full: Option<[f64; 2]>,
) -> Option<DiscCracks> {
    let across = 1 - axis;
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for x in &mesh.coords {
        for c in 0..2 {
            lo[c] = lo[c].min(x[c]);
            hi[c] = hi[c].max(x[c]);
        }
    }
    let centre = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
    let radius = 0.5 * (hi[across] - lo[across]);
    let half = 0.5 * (hi[axis] - lo[axis]);
    let jaw = mesh.group(loaded_group).filter(|g| !g.nodes.is_empty())?;
    let along = |x: &[f64; 2]| x[axis] - centre[axis];
    let mean = jaw
        .nodes
        .iter()
        .map(|&n| along(&mesh.coords[n]))
        .sum::<f64>()
        / jaw.nodes.len() as f64;
    let side = if mean >= 0.0 { 1.0 } else { -1.0 };
    // how far the jaw reaches into the disc from its end, with a round-off margin
    let depth = jaw
        .nodes
        .iter()
        .map(|&n| half - side * along(&mesh.coords[n]))
        .fold(0.0f64, f64::max)
        + 1e-9 * radius;
    let main = main_crack(mesh, cracked, axis);
    let mut nodes: Vec<usize> = main
        .iter()
        .flat_map(|c| c.members.iter())
        .flat_map(|&i| mesh.interfaces[i].nodes)
        .collect();
    nodes.sort_unstable();
    nodes.dedup();
    let reaches = |s: f64| {
        nodes
            .iter()
            .any(|&n| s * along(&mesh.coords[n]) >= half - depth)
    };
    let offset = nodes
        .iter()
        .map(|&n| (mesh.coords[n][across] - centre[across]).abs() / radius)
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))));
    Some(DiscCracks {
        centre_m: centre,
        radius_m: radius,
        first_full_crack_r: first_full
            .map(|p| ((p[0] - centre[0]).powi(2) + (p[1] - centre[1]).powi(2)).sqrt() / radius),
        main_crack_offset_r: offset,
        joins_loaded_jaw: reaches(side),
        joins_opposite_jaw: reaches(-side),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{insert_interfaces, CurveGroup, InsertRule, Mesh};

    /// A 3 × 3 grid of unit squares (nodes `j * 4 + i` at (i, j)), each split by its rising diagonal.
    fn grid() -> LacedMesh {
        let node = |i: usize, j: usize| j * 4 + i;
        let mut coords = Vec::new();
        for j in 0..4 {
            for i in 0..4 {
                coords.push([i as f64, j as f64]);
            }
        }
        let mut triangles = Vec::new();
        for j in 0..3 {
            for i in 0..3 {
                let (a, b, c, d) = (
                    node(i, j),
                    node(i + 1, j),
                    node(i + 1, j + 1),
                    node(i, j + 1),
                );
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            }
        }
        let n = triangles.len();
        let mesh = Mesh {
            coords,
            triangles,
            triangle_region: vec![0; n],
            regions: vec!["rock".into()],
            curves: vec![
                CurveGroup {
                    name: "top".into(),
                    edges: vec![[12, 13], [13, 14], [14, 15]],
                },
                CurveGroup {
                    name: "bottom".into(),
                    edges: vec![[0, 1], [1, 2], [2, 3]],
                },
            ],
            points: vec![],
        };
        insert_interfaces(&mesh, &InsertRule::All).unwrap()
    }

    /// The interface on the parent edge between original nodes `p` and `q`.
    fn edge(mesh: &LacedMesh, p: usize, q: usize) -> usize {
        mesh.interfaces
            .iter()
            .position(|f| {
                let [a, b] = f.parent_edge;
                (a, b) == (p, q) || (a, b) == (q, p)
            })
            .expect("an interior edge")
    }

    #[test]
    fn the_main_crack_is_the_connected_set_reaching_furthest_along_the_axis() {
        let mesh = grid();
        let mut cracked = vec![false; mesh.interfaces.len()];
        assert_eq!(main_crack(&mesh, &cracked, 1), None);
        // A vertical line x = 1 from y = 1 to y = 3 (edges 5–9, 9–13), a separate short one at x = 2
        // (edge 2–6), and a diagonal touching the first line's bottom node (5–10): one set of three edges
        // spanning y = 1 … 3, and a set of one spanning 0 … 1.
        for (p, q) in [(5, 9), (9, 13), (2, 6), (5, 10)] {
            cracked[edge(&mesh, p, q)] = true;
        }
        let c = main_crack(&mesh, &cracked, 1).unwrap();
        assert_eq!(c.axis, "y");
        assert_eq!(c.interfaces, 3);
        assert_eq!((c.from_m, c.to_m), (1.0, 3.0));
        assert_eq!((c.specimen_from_m, c.specimen_to_m), (0.0, 3.0));
        assert!((c.span_fraction() - 2.0 / 3.0).abs() < 1e-15);
        let mut expected = vec![edge(&mesh, 5, 9), edge(&mesh, 9, 13), edge(&mesh, 5, 10)];
        expected.sort();
        assert_eq!(c.members, expected);
        // Along x the same set spans 1 … 2, the single edge 2–6 none: the set is still the main one.
        let cx = main_crack(&mesh, &cracked, 0).unwrap();
        assert_eq!((cx.axis, cx.from_m, cx.to_m), ("x", 1.0, 2.0));
        // Linking the short piece through 6–10 makes one set from y = 0 to 3.
        cracked[edge(&mesh, 6, 10)] = true;
        let c = main_crack(&mesh, &cracked, 1).unwrap();
        assert_eq!((c.interfaces, c.from_m, c.to_m), (5, 0.0, 3.0));
    }

    #[test]
    fn softening_split_counts_softening_and_cracked_codes_by_sign() {
        // intact, softening tension, softening shear, cracked tension, cracked shear, softening tension
        let modes = [0.0, 1.0, -1.0, 2.0, -2.0, 1.0];
        assert_eq!(softening_split(&modes), (3, 2));
        assert_eq!(softening_split(&[]), (0, 0));
    }

    #[test]
    fn disc_cracks_measure_the_first_crack_the_offset_and_the_jaws() {
        // The 3 × 3 grid as a "disc" loaded along y through `top`: centre (1.5, 1.5), R = 1.5.
        let mesh = grid();
        let mut cracked = vec![false; mesh.interfaces.len()];
        let none = disc_cracks(&mesh, &cracked, 1, "top", None).unwrap();
        assert_eq!((none.centre_m, none.radius_m), ([1.5, 1.5], 1.5));
        assert_eq!(none.first_full_crack_r, None);
        assert_eq!(none.main_crack_offset_r, None);
        assert!(!none.joins_loaded_jaw && !none.joins_opposite_jaw);
        assert!(disc_cracks(&mesh, &cracked, 1, "no_such_group", None).is_none());
        // one crack x = 1 from y = 1 to 2: offset |1 − 1.5|/1.5, joins neither jaw
        cracked[edge(&mesh, 5, 9)] = true;
        let c = disc_cracks(&mesh, &cracked, 1, "top", Some([1.0, 2.0])).unwrap();
        assert!((c.main_crack_offset_r.unwrap() - 1.0 / 3.0).abs() < 1e-15);
        assert!((c.first_full_crack_r.unwrap() - 0.5f64.sqrt() / 1.5).abs() < 1e-15);
        assert!(!c.joins_loaded_jaw && !c.joins_opposite_jaw);
        // grown to the top (9–13): joins the loaded jaw only; then down the diagonal 5–0 to the corner
        // (0, 0): both, offset |0 − 1.5|/1.5 = 1
        cracked[edge(&mesh, 9, 13)] = true;
        let c = disc_cracks(&mesh, &cracked, 1, "top", None).unwrap();
        assert!(c.joins_loaded_jaw && !c.joins_opposite_jaw);
        cracked[edge(&mesh, 0, 5)] = true;
        let c = disc_cracks(&mesh, &cracked, 1, "top", None).unwrap();
        assert!(c.joins_loaded_jaw && c.joins_opposite_jaw);
        assert!((c.main_crack_offset_r.unwrap() - 1.0).abs() < 1e-15);
        // loaded from the bottom instead: the same crack joins both, the sides swapped
        let b = disc_cracks(&mesh, &cracked, 1, "bottom", None).unwrap();
        assert!(b.joins_loaded_jaw && b.joins_opposite_jaw);
        // a separate crack further out (x = 3 is the rim; 2–6 at x = 2) does not change the main one
        cracked[edge(&mesh, 2, 6)] = true;
        let c2 = disc_cracks(&mesh, &cracked, 1, "top", None).unwrap();
        assert_eq!(c2.main_crack_offset_r, c.main_crack_offset_r);
    }
}
