//! Node duplication and insertion of zero-thickness interface elements.
//!
//! [`insert_interfaces`] turns a [`Mesh`] into a [`LacedMesh`]:
//! - [`InsertRule::All`]: every interior edge (shared by two triangles) carries an interface and every
//!   triangle owns its three nodes (`nodes == 3 × triangles`).
//! - [`InsertRule::None`]: the mesh is unchanged (copy `i` is original node `i`), no interfaces.
//! - [`InsertRule::Regions`]: interfaces on the interior edges whose two triangles both lie in the listed
//!   regions (inside them and between them); edges touching other regions stay continuous.
//! - [`InsertRule::Curves`]: interfaces on the interior edges that are segments of the listed physical
//!   curves (a predefined crack path).
//!
//! For `Regions` and `Curves` nodes are duplicated minimally: the copies of an original node are the
//! connected groups of its incident triangles (connected through shared edges at that node) once the
//! edges carrying an interface are cut. A crack line that ends inside the body keeps its tip node shared,
//! so the last interface there has `a1 == b1` (or `a2 == b2`). A node touched by no interface keeps a single
//! copy even if its triangles meet only at that node; `All` gives every triangle its own copies always.
//!
//! Numbering: copy `i < original_nodes` is (the first copy of) original node `i`; further copies follow
//! in order of their first triangle corner (triangle index, then local corner). Interfaces are listed in
//! order of their side-A triangle, then its local edge; side A is the triangle with the lower index, and
//! `a1 → a2` runs counter-clockwise around it, so the normal (edge tangent rotated by −90°) points from A
//! into B.
//!
//! Boundary groups hold every copy of every node of the group (`nodes`, sorted). Curve groups also list
//! their segments as copy edges of one triangle each (`edges`, oriented as in the source mesh): on the
//! outer boundary the triangle owning the edge, on an interior curve (e.g. a predefined crack path) the
//! triangle of side A (the lower index).
//!
//! Cost: linear in the mesh size (one hash of the edges keyed by the sorted node pair, one union–find
//! over triangle corners).

use super::union_find::UnionFind;
use super::{BoundaryGroup, Interface, LacedMesh, Mesh, MeshError};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// Which edges of the mesh receive an interface element.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum InsertRule {
    /// Every interior edge; every triangle owns its nodes.
    All,
    /// No interface: the continuous mesh.
    None,
    /// Interior edges whose two triangles both belong to these regions (physical surfaces).
    Regions(Vec<String>),
    /// Interior edges that are segments of these physical curves.
    Curves(Vec<String>),
}

const NONE: u32 = u32::MAX;

/// Hasher for edge keys `(min << 32) | max`: the SplitMix64 finaliser (keys are not adversarial).
#[derive(Default)]
struct EdgeHasher(u64);

impl Hasher for EdgeHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64((self.0 << 8) | u64::from(b));
        }
    }
    fn write_u64(&mut self, x: u64) {
        let mut z = x ^ self.0.rotate_left(17);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        self.0 = z ^ (z >> 31);
    }
}

type EdgeMap = HashMap<u64, Edge, BuildHasherDefault<EdgeHasher>>;

/// The (up to two) triangles of an edge and the edge's local index in each.
#[derive(Clone, Copy, Debug)]
struct Edge {
    tri: [u32; 2],
    local: [u8; 2],
}

fn key(a: usize, b: usize) -> u64 {
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    ((lo as u64) << 32) | hi as u64
}

/// Inserts interfaces according to `rule` (see the module documentation for the conventions).
///
/// Errors: unknown region or curve names (listing the available ones), edges shared by three or more
/// triangles, and meshes violating the [`Mesh`] invariants (indices out of range, clockwise or degenerate
/// or overlapping triangles, nodes in no triangle, curve segments that are not mesh edges).
pub fn insert_interfaces(mesh: &Mesh, rule: &InsertRule) -> Result<LacedMesh, MeshError> {
    validate(mesh)?;
    let nn = mesh.coords.len();
    let adj = adjacency(mesh)?;
    let interior_edges = adj.edges.values().filter(|e| e.tri[1] != NONE).count();
    let cut = cut_edges(mesh, rule, &adj)?;
    let mut uf = join_corners(mesh, rule, &adj, &cut);
    let (parent_node, slot_copy) = number_copies(mesh, &mut uf);
    let coords: Vec<[f64; 2]> = parent_node.iter().map(|&p| mesh.coords[p]).collect();
    let triangles: Vec<[usize; 3]> = (0..mesh.triangles.len())
        .map(|t| [slot_copy[3 * t], slot_copy[3 * t + 1], slot_copy[3 * t + 2]])
        .collect();
    let capacity = if *rule == InsertRule::All {
        interior_edges
    } else {
        0
    };
    let interfaces = interfaces(mesh, &adj, &cut, &slot_copy, capacity);
    let boundary = boundary_groups(mesh, &adj.edges, &parent_node, &slot_copy)?;
    Ok(LacedMesh {
        coords,
        parent_node,
        triangles,
        triangle_region: mesh.triangle_region.clone(),
        regions: mesh.regions.clone(),
        interfaces,
        boundary,
        original_nodes: nn,
        interior_edges,
    })
}

/// Edge table and triangle neighbours across each local edge.
struct Adjacency {
    edges: EdgeMap,
    /// Neighbour of triangle `t` across its local edge `k` (`NONE` on the boundary).
    nbr: Vec<[u32; 3]>,
    /// Local index of that edge in the neighbour.
    nbr_local: Vec<[u8; 3]>,
}

/// Builds the edge table; refuses edges of three triangles and neighbours that traverse their shared edge the
/// same way (overlapping triangles).
fn adjacency(mesh: &Mesh) -> Result<Adjacency, MeshError> {
    let tris = &mesh.triangles;
    let nt = tris.len();
    let mut edges = EdgeMap::with_capacity_and_hasher(3 * nt / 2 + 16, Default::default());
    let mut nbr = vec![[NONE; 3]; nt];
    let mut nbr_local = vec![[0u8; 3]; nt];
    for (t, tri) in tris.iter().enumerate() {
        for k in 0..3u8 {
            let (a, b) = (tri[k as usize], tri[(k as usize + 1) % 3]);
            let e = edges.entry(key(a, b)).or_insert(Edge {
                tri: [t as u32, NONE],
                local: [k, 0],
            });
            if e.tri[0] == t as u32 {
                continue;
            }
            let (t0, k0) = (e.tri[0] as usize, e.local[0] as usize);
            if e.tri[1] != NONE {
                return Err(MeshError::NonManifoldEdge {
                    nodes: [a, b],
                    at: mesh.coords.get(a).copied().unwrap_or_default(),
                    triangles: [t0, e.tri[1] as usize, t],
                });
            }
            // Counter-clockwise neighbours traverse a shared edge in opposite directions.
            if tris[t0][k0] != b {
                return Err(MeshError::InvalidMesh {
                    reason: format!(
                        "triangles {t0} and {t} overlap: their shared edge ({a}, {b}) runs the same way in both"
                    ),
                });
            }
            e.tri[1] = t as u32;
            e.local[1] = k;
            // Indices are in range: `validate` checked every triangle.
            nbr[t0][k0] = t as u32;
            nbr_local[t0][k0] = k;
            nbr[t][k as usize] = t0 as u32;
            nbr_local[t][k as usize] = k0 as u8;
        }
    }
    Ok(Adjacency {
        edges,
        nbr,
        nbr_local,
    })
}

/// Which triangle edges carry an interface (symmetric).
fn cut_edges(mesh: &Mesh, rule: &InsertRule, adj: &Adjacency) -> Result<Vec<[bool; 3]>, MeshError> {
    let nbr = &adj.nbr;
    let mut cut = vec![[false; 3]; mesh.triangles.len()];
    match rule {
        InsertRule::All => {
            for (c, n) in cut.iter_mut().zip(nbr) {
                for k in 0..3 {
                    c[k] = n[k] != NONE;
                }
            }
        }
        InsertRule::None => {}
        InsertRule::Regions(names) => {
            let mut chosen = vec![false; mesh.regions.len()];
            for name in names {
                let r = mesh.regions.iter().position(|r| r == name).ok_or_else(|| {
                    MeshError::UnknownGroup {
                        kind: "region",
                        name: name.clone(),
                        available: mesh.regions.clone(),
                    }
                })?;
                if let Some(c) = chosen.get_mut(r) {
                    *c = true;
                }
            }
            let inside = |t: usize| {
                mesh.triangle_region
                    .get(t)
                    .and_then(|&r| chosen.get(r))
                    .copied()
                    .unwrap_or(false)
            };
            for (t, (c, n)) in cut.iter_mut().zip(nbr).enumerate() {
                for k in 0..3 {
                    c[k] = n[k] != NONE && inside(t) && inside(n[k] as usize);
                }
            }
        }
        InsertRule::Curves(names) => {
            for name in names {
                let g = mesh
                    .curves
                    .iter()
                    .find(|c| &c.name == name)
                    .ok_or_else(|| MeshError::UnknownGroup {
                        kind: "curve",
                        name: name.clone(),
                        available: mesh.curves.iter().map(|c| c.name.clone()).collect(),
                    })?;
                for &[p, q] in &g.edges {
                    let e = adj
                        .edges
                        .get(&key(p, q))
                        .ok_or_else(|| not_an_edge(&g.name, p, q))?;
                    if e.tri[1] != NONE {
                        for s in 0..2 {
                            if let Some(c) = cut.get_mut(e.tri[s] as usize) {
                                c[e.local[s] as usize] = true;
                            }
                        }
                    }
                }
            }
        }
    }
    Ok(cut)
}

/// Union–find over triangle corners ("slots" 3t + k): corners of the same original node are joined
/// across every shared edge without interface.
fn join_corners(mesh: &Mesh, rule: &InsertRule, adj: &Adjacency, cut: &[[bool; 3]]) -> UnionFind {
    let tris = &mesh.triangles;
    let (nt, nn) = (tris.len(), mesh.coords.len());
    let mut uf = UnionFind::new(3 * nt);
    if *rule == InsertRule::All {
        return uf;
    }
    for t in 0..nt {
        for k in 0..3 {
            let t2 = adj.nbr[t][k];
            if t2 == NONE || (t2 as usize) < t || cut[t][k] {
                continue;
            }
            let (t2, k2) = (t2 as usize, adj.nbr_local[t][k] as usize);
            // Edge k of t runs v_k → v_{k+1}; in t2 it runs v_{k+1} → v_k (local k2 → k2+1).
            uf.union(3 * t + k, 3 * t2 + (k2 + 1) % 3);
            uf.union(3 * t + (k + 1) % 3, 3 * t2 + k2);
        }
    }
    // Nodes touched by no interface keep one copy.
    let mut touched = vec![false; nn];
    for (tri, c) in tris.iter().zip(cut) {
        for k in 0..3 {
            if c[k] {
                touched[tri[k]] = true;
                touched[tri[(k + 1) % 3]] = true;
            }
        }
    }
    let mut first_slot = vec![usize::MAX; nn];
    for (t, tri) in tris.iter().enumerate() {
        for (k, &v) in tri.iter().enumerate() {
            if touched[v] {
                continue;
            }
            if first_slot[v] == usize::MAX {
                first_slot[v] = 3 * t + k;
            } else {
                uf.union(first_slot[v], 3 * t + k);
            }
        }
    }
    uf
}

/// Numbers the copies: the first copy of node v is v, further ones follow in slot order. Returns the original
/// node of every copy and the copy at every triangle corner (slot 3t + k).
fn number_copies(mesh: &Mesh, uf: &mut UnionFind) -> (Vec<usize>, Vec<usize>) {
    let tris = &mesh.triangles;
    let (nt, nn) = (tris.len(), mesh.coords.len());
    let mut copy_of_root = vec![NONE; 3 * nt];
    let mut primary_used = vec![false; nn];
    let mut parent_node: Vec<usize> = (0..nn).collect();
    let mut slot_copy = vec![0usize; 3 * nt];
    for (t, tri) in tris.iter().enumerate() {
        for (k, &v) in tri.iter().enumerate() {
            let s = 3 * t + k;
            let r = uf.find(s);
            if copy_of_root[r] == NONE {
                let c = if primary_used[v] {
                    parent_node.push(v);
                    parent_node.len() - 1
                } else {
                    primary_used[v] = true;
                    v
                };
                copy_of_root[r] = c as u32;
            }
            slot_copy[s] = copy_of_root[r] as usize;
        }
    }
    (parent_node, slot_copy)
}

/// One interface on every cut edge, side A in the lower-numbered triangle.
fn interfaces(
    mesh: &Mesh,
    adj: &Adjacency,
    cut: &[[bool; 3]],
    slot_copy: &[usize],
    capacity: usize,
) -> Vec<Interface> {
    let tris = &mesh.triangles;
    let mut interfaces = Vec::with_capacity(capacity);
    for t in 0..tris.len() {
        for k in 0..3 {
            let t2 = adj.nbr[t][k];
            if t2 == NONE || (t2 as usize) < t || !cut[t][k] {
                continue;
            }
            let (t2, k2) = (t2 as usize, adj.nbr_local[t][k] as usize);
            let k1 = (k + 1) % 3;
            interfaces.push(Interface {
                nodes: [
                    slot_copy[3 * t + k],
                    slot_copy[3 * t + k1],
                    slot_copy[3 * t2 + (k2 + 1) % 3],
                    slot_copy[3 * t2 + k2],
                ],
                triangles: [t, t2],
                local_edges: [k as u8, k2 as u8],
                parent_edge: [tris[t][k], tris[t][k1]],
            });
        }
    }
    interfaces
}

/// The physical curves and points of the mesh on the laced mesh: every copy of their nodes, and the curve
/// segments on side A (the only triangle on the boundary).
fn boundary_groups(
    mesh: &Mesh,
    edges: &EdgeMap,
    parent_node: &[usize],
    slot_copy: &[usize],
) -> Result<Vec<BoundaryGroup>, MeshError> {
    let tris = &mesh.triangles;
    let nn = mesh.coords.len();
    // Copies of every original node (CSR).
    let mut start = vec![0usize; nn + 1];
    for &p in parent_node {
        start[p + 1] += 1;
    }
    for i in 0..nn {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut copies = vec![0usize; parent_node.len()];
    for (c, &p) in parent_node.iter().enumerate() {
        copies[fill[p]] = c;
        fill[p] += 1;
    }
    let copies_of = |v: usize| &copies[start[v]..start[v + 1]];
    let group_nodes = |originals: &mut dyn Iterator<Item = usize>| {
        let mut out: Vec<usize> = originals
            .flat_map(|v| copies_of(v).iter().copied())
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    };

    let mut boundary = Vec::with_capacity(mesh.curves.len() + mesh.points.len());
    for g in &mesh.curves {
        let mut seg = Vec::with_capacity(g.edges.len());
        for &[p, q] in &g.edges {
            let e = edges
                .get(&key(p, q))
                .ok_or_else(|| not_an_edge(&g.name, p, q))?;
            // Side A (the lower index) for an interior curve; the only triangle on the boundary.
            let t = if e.tri[1] == NONE {
                e.tri[0]
            } else {
                e.tri[0].min(e.tri[1])
            } as usize;
            let corner = |v: usize| -> usize {
                let k = tris[t].iter().position(|&w| w == v).unwrap_or(0);
                slot_copy[3 * t + k]
            };
            seg.push([corner(p), corner(q)]);
        }
        boundary.push(BoundaryGroup {
            name: g.name.clone(),
            nodes: group_nodes(&mut g.edges.iter().flat_map(|e| e.iter().copied())),
            edges: seg,
            is_curve: true,
        });
    }
    for g in &mesh.points {
        boundary.push(BoundaryGroup {
            name: g.name.clone(),
            nodes: group_nodes(&mut g.nodes.iter().copied()),
            edges: Vec::new(),
            is_curve: false,
        });
    }
    Ok(boundary)
}

fn not_an_edge(group: &str, p: usize, q: usize) -> MeshError {
    MeshError::InvalidMesh {
        reason: format!("segment ({p}, {q}) of curve \"{group}\" is not an edge of any triangle"),
    }
}

/// Checks the [`Mesh`] invariants that insertion relies on, so that nothing below can panic.
fn validate(mesh: &Mesh) -> Result<(), MeshError> {
    let invalid = |reason: String| Err(MeshError::InvalidMesh { reason });
    let nn = mesh.coords.len();
    if nn >= NONE as usize || 3 * mesh.triangles.len() >= NONE as usize {
        return invalid(format!(
            "{nn} nodes / {} triangles is too many",
            mesh.triangles.len()
        ));
    }
    if let Some(i) = mesh
        .coords
        .iter()
        .position(|c| !(c[0].is_finite() && c[1].is_finite()))
    {
        return invalid(format!("node {i} has a non-finite coordinate"));
    }
    if mesh.triangle_region.len() != mesh.triangles.len() {
        return invalid(format!(
            "{} triangles but {} triangle regions",
            mesh.triangles.len(),
            mesh.triangle_region.len()
        ));
    }
    if let Some(t) = mesh
        .triangle_region
        .iter()
        .position(|&r| r >= mesh.regions.len())
    {
        return invalid(format!(
            "triangle {t} has region {} of {}",
            mesh.triangle_region[t],
            mesh.regions.len()
        ));
    }
    let mut used = vec![false; nn];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if let Some(&v) = tri.iter().find(|&&v| v >= nn) {
            return invalid(format!("triangle {t} refers to node {v} of {nn}"));
        }
        let [p0, p1, p2] = tri.map(|v| mesh.coords[v]);
        let twice_area = (p1[0] - p0[0]) * (p2[1] - p0[1]) - (p2[0] - p0[0]) * (p1[1] - p0[1]);
        let l2 = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
        let scale = l2(p0, p1).max(l2(p1, p2)).max(l2(p2, p0));
        if twice_area <= 1e-12 * scale {
            return invalid(format!(
                "triangle {t} is clockwise or degenerate (2A = {twice_area:e} m²); triangles must be counter-clockwise"
            ));
        }
        for &v in tri {
            used[v] = true;
        }
    }
    if let Some(v) = used.iter().position(|&u| !u) {
        return invalid(format!("node {v} belongs to no triangle"));
    }
    for g in &mesh.curves {
        if let Some(e) = g.edges.iter().find(|e| e[0] >= nn || e[1] >= nn) {
            return invalid(format!(
                "curve \"{}\" refers to node {} of {nn}",
                g.name,
                e[0].max(e[1])
            ));
        }
    }
    for g in &mesh.points {
        if let Some(&v) = g.nodes.iter().find(|&&v| v >= nn) {
            return invalid(format!(
                "point group \"{}\" refers to node {v} of {nn}",
                g.name
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{CurveGroup, PointGroup};

    /// Unit square split by the diagonal 1–2 (nodes 0 (0,0), 1 (1,0), 2 (0,1), 3 (1,1)).
    fn square() -> Mesh {
        Mesh {
            coords: vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]],
            triangles: vec![[0, 1, 2], [1, 3, 2]],
            triangle_region: vec![0, 1],
            regions: vec!["lower".into(), "upper".into()],
            curves: vec![
                CurveGroup {
                    name: "diagonal".into(),
                    edges: vec![[2, 1]],
                },
                CurveGroup {
                    name: "bottom".into(),
                    edges: vec![[0, 1]],
                },
            ],
            points: vec![PointGroup {
                name: "corner".into(),
                nodes: vec![1],
            }],
        }
    }

    #[test]
    fn all_on_two_triangles() {
        let l = insert_interfaces(&square(), &InsertRule::All).unwrap();
        assert_eq!(l.coords.len(), 6);
        assert_eq!(l.parent_node, vec![0, 1, 2, 3, 1, 2]);
        assert_eq!(l.triangles, vec![[0, 1, 2], [4, 3, 5]]);
        assert_eq!(l.interior_edges, 1);
        assert_eq!(
            l.interfaces,
            vec![Interface {
                nodes: [1, 2, 4, 5],
                triangles: [0, 1],
                local_edges: [1, 2],
                parent_edge: [1, 2],
            }]
        );
        // The normal of 1 → 2 rotated by −90° is (1, 1)/√2: from the lower into the upper triangle.
        let g = l.group("corner").unwrap();
        assert_eq!(g.nodes, vec![1, 4]);
        // The interior curve lists the segment of side A (triangle 0), in the source orientation 2 → 1.
        assert_eq!(l.group("diagonal").unwrap().edges, vec![[2, 1]]);
        assert_eq!(l.group("diagonal").unwrap().nodes, vec![1, 2, 4, 5]);
        assert_eq!(l.group("bottom").unwrap().edges, vec![[0, 1]]);
    }

    #[test]
    fn none_is_identity_and_rules_agree_on_this_mesh() {
        let m = square();
        let none = insert_interfaces(&m, &InsertRule::None).unwrap();
        assert_eq!(none.coords, m.coords);
        assert_eq!(none.triangles, m.triangles);
        assert!(none.interfaces.is_empty());
        assert_eq!(none.parent_node, vec![0, 1, 2, 3]);
        let all = insert_interfaces(&m, &InsertRule::All).unwrap();
        let curve = insert_interfaces(&m, &InsertRule::Curves(vec!["diagonal".into()])).unwrap();
        let regions = insert_interfaces(
            &m,
            &InsertRule::Regions(vec!["upper".into(), "lower".into()]),
        )
        .unwrap();
        assert_eq!(all, curve);
        assert_eq!(all, regions);
        // One region only: the diagonal lies between a listed and an unlisted region.
        let one = insert_interfaces(&m, &InsertRule::Regions(vec!["upper".into()])).unwrap();
        assert_eq!(one, none);
        // A boundary curve carries no interface.
        let bottom = insert_interfaces(&m, &InsertRule::Curves(vec!["bottom".into()])).unwrap();
        assert_eq!(bottom, none);
    }

    /// A fan of four triangles around the centre node 4 of the square [−1, 1]²; the crack runs from the
    /// boundary node 0 (−1, 0) to the centre and stops there.
    fn fan() -> Mesh {
        Mesh {
            coords: vec![[-1.0, 0.0], [0.0, -1.0], [1.0, 0.0], [0.0, 1.0], [0.0, 0.0]],
            triangles: vec![[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]],
            triangle_region: vec![0; 4],
            regions: vec!["rock".into()],
            curves: vec![CurveGroup {
                name: "crack".into(),
                edges: vec![[0, 4]],
            }],
            points: vec![],
        }
    }

    #[test]
    fn crack_tip_keeps_its_node() {
        let l = insert_interfaces(&fan(), &InsertRule::Curves(vec!["crack".into()])).unwrap();
        // Node 0 (on the boundary) splits in two, the tip 4 does not.
        assert_eq!(l.coords.len(), 6);
        assert_eq!(l.parent_node[5], 0);
        assert_eq!(l.interfaces.len(), 1);
        let i = l.interfaces[0];
        assert_eq!(i.triangles, [0, 3]);
        let [a1, a2, b1, b2] = i.nodes;
        // Edge 0 → 4 is not an edge of triangle 0 in that direction: triangle 0 has 4 → 0 (local edge 2).
        assert_eq!(i.local_edges[0], 2);
        assert_eq!((l.parent_node[a1], l.parent_node[a2]), (4, 0));
        assert_eq!(a1, b1, "tip copy shared");
        assert_ne!(a2, b2, "mouth copies distinct");
        assert_eq!(l.group("crack").unwrap().nodes, vec![0, 4, 5]);
    }

    #[test]
    fn bow_tie_node_is_kept_unless_all() {
        // Two triangles touching only at node 0.
        let m = Mesh {
            coords: vec![
                [0.0, 0.0],
                [1.0, 0.0],
                [1.0, 1.0],
                [-1.0, 0.0],
                [-1.0, -1.0],
            ],
            triangles: vec![[0, 1, 2], [0, 3, 4]],
            triangle_region: vec![0, 0],
            regions: vec!["rock".into()],
            curves: vec![],
            points: vec![],
        };
        let none = insert_interfaces(&m, &InsertRule::None).unwrap();
        assert_eq!(none.coords.len(), 5);
        let regions = insert_interfaces(&m, &InsertRule::Regions(vec!["rock".into()])).unwrap();
        assert_eq!(regions.coords.len(), 5);
        let all = insert_interfaces(&m, &InsertRule::All).unwrap();
        assert_eq!(all.coords.len(), 6);
        assert_eq!(all.interior_edges, 0);
    }

    #[test]
    fn errors() {
        let m = square();
        let e = insert_interfaces(&m, &InsertRule::Regions(vec!["granite".into()])).unwrap_err();
        assert!(
            matches!(&e, MeshError::UnknownGroup { kind: "region", available, .. } if available.len() == 2),
            "{e}"
        );
        assert!(e.to_string().contains("lower, upper"), "{e}");
        let e = insert_interfaces(&m, &InsertRule::Curves(vec!["crack".into()])).unwrap_err();
        assert!(e.to_string().contains("diagonal, bottom"), "{e}");

        let mut nm = square();
        nm.coords.push([-1.0, 1.0]);
        nm.triangles.push([1, 2, 4]);
        nm.triangle_region.push(0);
        // [1, 2, 4] is (1,0), (0,1), (−1,1): counter-clockwise, and a third triangle on edge 1–2.
        let e = insert_interfaces(&nm, &InsertRule::All).unwrap_err();
        assert!(
            matches!(
                e,
                MeshError::NonManifoldEdge {
                    triangles: [0, 1, 2],
                    ..
                }
            ),
            "{e}"
        );

        let mut cw = square();
        cw.triangles[1] = [1, 2, 3];
        assert!(matches!(
            insert_interfaces(&cw, &InsertRule::All),
            Err(MeshError::InvalidMesh { .. })
        ));
        let mut bad = square();
        bad.triangles[0][2] = 9;
        assert!(matches!(
            insert_interfaces(&bad, &InsertRule::None),
            Err(MeshError::InvalidMesh { .. })
        ));
        let mut orphan = square();
        orphan.coords.push([5.0, 5.0]);
        let e = insert_interfaces(&orphan, &InsertRule::None).unwrap_err();
        assert!(
            e.to_string().contains("node 4 belongs to no triangle"),
            "{e}"
        );
        let mut seg = square();
        seg.curves[0].edges.push([0, 3]);
        let e = insert_interfaces(&seg, &InsertRule::None).unwrap_err();
        assert!(e.to_string().contains("not an edge"), "{e}");
        // Overlap: both triangles on the same side of edge 1–2.
        let mut over = square();
        over.coords[3] = [0.2, 0.2];
        over.triangles[1] = [1, 2, 3];
        let e = insert_interfaces(&over, &InsertRule::All).unwrap_err();
        assert!(e.to_string().contains("overlap"), "{e}");
    }
}
