//! Heterogeneity per block: E scattered per block (every triangle of a block shares one factor) and the
//! strengths σt0, c0 scattered per block-boundary segment (every interface of one block edge, between two
//! junctions, shares one factor). Both are seeded lognormal factors of mean 1, drawn in a fixed order (the
//! blocks by their first triangle, the segments by their smallest edge), like the per-triangle
//! `young_heterogeneity` and the per-interface `[interfaces] heterogeneity`.

use crate::case::blocks::BLOCK_CURVE;
use crate::mesh::union_find::UnionFind;
use crate::mesh::{LacedMesh, Mesh};
use std::collections::BTreeMap;

/// The block-boundary segments: the segment of every block-boundary edge (original node pairs, `lo < hi`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Segments {
    pub count: usize,
    pub of_edge: BTreeMap<(usize, usize), usize>,
}

/// Segments of the block-boundary edges `edges` of a triangulation `triangles` (original node indices):
/// chains of edges through nodes where exactly two block edges meet and that are not on the specimen
/// boundary.
pub fn segments_of(triangles: &[[usize; 3]], edges: &[[usize; 2]]) -> Segments {
    let mut uses: BTreeMap<(usize, usize), u8> = BTreeMap::new();
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *uses.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    let mut on_boundary: BTreeMap<usize, ()> = BTreeMap::new();
    for (&(a, b), &n) in &uses {
        if n == 1 {
            on_boundary.insert(a, ());
            on_boundary.insert(b, ());
        }
    }
    let mut keys: Vec<(usize, usize)> = edges
        .iter()
        .map(|e| (e[0].min(e[1]), e[0].max(e[1])))
        .collect();
    keys.sort_unstable();
    keys.dedup();
    let mut at_node: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for (k, &(a, b)) in keys.iter().enumerate() {
        at_node.entry(a).or_default().push(k);
        at_node.entry(b).or_default().push(k);
    }
    let mut uf = UnionFind::new(keys.len());
    for (node, ks) in &at_node {
        if ks.len() == 2 && !on_boundary.contains_key(node) {
            uf.union(ks[0], ks[1]);
        }
    }
    let mut id: BTreeMap<usize, usize> = BTreeMap::new();
    let mut of_edge = BTreeMap::new();
    for (k, &key) in keys.iter().enumerate() {
        let root = uf.find(k);
        let n = id.len();
        of_edge.insert(key, *id.entry(root).or_insert(n));
    }
    Segments {
        count: id.len(),
        of_edge,
    }
}

/// Segments of a block mesh's [`BLOCK_CURVE`].
pub fn segments(mesh: &Mesh) -> Segments {
    let edges = mesh
        .curves
        .iter()
        .filter(|c| c.name == BLOCK_CURVE)
        .flat_map(|c| c.edges.iter().copied())
        .collect::<Vec<_>>();
    segments_of(&mesh.triangles, &edges)
}

/// Length (m) of every segment.
pub fn segment_lengths(mesh: &Mesh, segs: &Segments) -> Vec<f64> {
    let mut len = vec![0.0; segs.count];
    for (&(a, b), &s) in &segs.of_edge {
        let (p, q) = (mesh.coords[a], mesh.coords[b]);
        len[s] += (p[0] - q[0]).hypot(p[1] - q[1]);
    }
    len
}

/// The block of every triangle of a laced mesh: triangles are in one block when they share a node copy or
/// an interface that is not on [`BLOCK_CURVE`] (an interface of a second material inside the blocks).
/// Blocks are numbered by their first triangle.
pub fn triangle_blocks(mesh: &LacedMesh) -> Vec<usize> {
    let nt = mesh.triangles.len();
    let mut uf = UnionFind::new(nt);
    let mut first_at: Vec<usize> = vec![usize::MAX; mesh.coords.len()];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for &v in tri {
            if first_at[v] == usize::MAX {
                first_at[v] = t;
            } else {
                uf.union(first_at[v], t);
            }
        }
    }
    let block_edges = block_edge_keys(mesh);
    for f in &mesh.interfaces {
        let e = f.parent_edge;
        if !block_edges.contains_key(&(e[0].min(e[1]), e[0].max(e[1]))) {
            uf.union(f.triangles[0], f.triangles[1]);
        }
    }
    let mut id: BTreeMap<usize, usize> = BTreeMap::new();
    (0..nt)
        .map(|t| {
            let r = uf.find(t);
            let n = id.len();
            *id.entry(r).or_insert(n)
        })
        .collect()
}

/// The block-boundary edges of a laced mesh as original node pairs.
fn block_edge_keys(mesh: &LacedMesh) -> BTreeMap<(usize, usize), ()> {
    mesh.group(BLOCK_CURVE)
        .map(|g| {
            g.edges
                .iter()
                .map(|e| {
                    let (a, b) = (mesh.parent_node[e[0]], mesh.parent_node[e[1]]);
                    ((a.min(b), a.max(b)), ())
                })
                .collect()
        })
        .unwrap_or_default()
}

/// Segments of a laced mesh's block boundaries (original node pairs).
pub fn laced_segments(mesh: &LacedMesh) -> Segments {
    let tris: Vec<[usize; 3]> = mesh
        .triangles
        .iter()
        .map(|t| t.map(|v| mesh.parent_node[v]))
        .collect();
    let edges: Vec<[usize; 2]> = block_edge_keys(mesh).keys().map(|&(a, b)| [a, b]).collect();
    segments_of(&tris, &edges)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_split_at_junctions_and_the_boundary() {
        // a 3 × 2 grid of unit squares (nodes 0..12, row-major, 4 per row), each split into two triangles;
        // block edges: the vertical line x = 1 (nodes 1, 5, 9) and the horizontal y = 1 (nodes 4..7).
        let n = |i: usize, j: usize| j * 4 + i;
        let mut tris = Vec::new();
        for j in 0..2 {
            for i in 0..3 {
                tris.push([n(i, j), n(i + 1, j), n(i + 1, j + 1)]);
                tris.push([n(i, j), n(i + 1, j + 1), n(i, j + 1)]);
            }
        }
        let edges = [[1, 5], [5, 9], [4, 5], [5, 6], [6, 7]];
        let s = segments_of(&tris, &edges);
        // node 5 is a junction (4 edges), node 6 joins two edges of one segment: 4 segments
        assert_eq!(s.count, 4);
        assert_eq!(s.of_edge[&(5, 6)], s.of_edge[&(6, 7)]);
        assert_ne!(s.of_edge[&(1, 5)], s.of_edge[&(5, 9)]);
    }
}
