//! From the block mesh as gmsh wrote it (one physical group per entity: `s<tag>` per surface, `c<tag>` per
//! curve) to the mesh a case uses: the specimen's regions, its physical curves (each boundary curve piece
//! assigned to the specimen curve it lies on), its physical points (the mesh node at the same place), and
//! the block boundaries as the interior curve [`BLOCK_CURVE`].

use super::geom::{contains, dist, segment_distance, Pt};
use super::specimen::Specimen;
use crate::case::blocks::BLOCK_CURVE;
use crate::mesh::{CurveGroup, Mesh, PointGroup};
use std::collections::BTreeMap;

/// Remaps the raw block mesh onto the specimen's groups. `tol` (m) is how far a boundary piece's segment
/// midpoints may lie from a specimen curve it belongs to (chord error of both meshes).
pub fn remap(raw: &Mesh, spec: &Specimen, tol: f64) -> Result<Mesh, String> {
    let centroid = |t: &[usize; 3]| {
        let p = t.map(|n| raw.coords[n]);
        [
            (p[0][0] + p[1][0] + p[2][0]) / 3.0,
            (p[0][1] + p[1][1] + p[2][1]) / 3.0,
        ]
    };
    // Region of every raw surface: the specimen region holding its first triangle's centroid.
    let mut first: Vec<Option<usize>> = vec![None; raw.regions.len()];
    for (t, &r) in raw.triangle_region.iter().enumerate() {
        first[r].get_or_insert(t);
    }
    let region_of = |p: Pt| {
        spec.regions
            .iter()
            .position(|(_, tris)| tris.iter().any(|t| contains(t, p)))
            .or_else(|| {
                // a centroid in the chord sliver of a curved boundary: the region of the nearest triangle
                spec.regions
                    .iter()
                    .enumerate()
                    .flat_map(|(r, (_, tris))| tris.iter().map(move |t| (r, t)))
                    .map(|(r, t)| {
                        (
                            r,
                            t.iter().map(|&v| dist(v, p)).fold(f64::INFINITY, f64::min),
                        )
                    })
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(r, _)| r)
            })
    };
    let mut surface_region = Vec::with_capacity(raw.regions.len());
    for (s, f) in first.iter().enumerate() {
        let t = f.ok_or_else(|| format!("block surface `{}` has no triangle", raw.regions[s]))?;
        surface_region
            .push(region_of(centroid(&raw.triangles[t])).ok_or("the specimen has no region")?);
    }
    let triangle_region = raw
        .triangle_region
        .iter()
        .map(|&s| surface_region[s])
        .collect();

    // Edge use counts of the raw mesh: boundary edges have one triangle.
    let mut uses: BTreeMap<(usize, usize), u8> = BTreeMap::new();
    for t in &raw.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *uses.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    let on_boundary = |e: &[usize; 2]| uses.get(&(e[0].min(e[1]), e[0].max(e[1]))) == Some(&1);
    let mut curves: Vec<CurveGroup> = spec
        .curves
        .iter()
        .map(|(name, _)| CurveGroup {
            name: name.clone(),
            edges: Vec::new(),
        })
        .collect();
    let mut blocks = CurveGroup {
        name: BLOCK_CURVE.to_string(),
        edges: Vec::new(),
    };
    for c in &raw.curves {
        if !c.edges.iter().all(on_boundary) {
            // an interior curve: a block boundary (interior curves of the specimen itself are not kept)
            blocks.edges.extend_from_slice(&c.edges);
            continue;
        }
        // the specimen curve whose segments are nearest to every midpoint of this piece
        let far = |segs: &[[Pt; 2]]| {
            c.edges
                .iter()
                .map(|e| {
                    let (a, b) = (raw.coords[e[0]], raw.coords[e[1]]);
                    let m = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
                    segs.iter()
                        .map(|s| segment_distance(m, s[0], s[1]).0)
                        .fold(f64::INFINITY, f64::min)
                })
                .fold(0.0, f64::max)
        };
        let best = spec
            .curves
            .iter()
            .enumerate()
            .map(|(g, (_, segs))| (g, far(segs)))
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        // a boundary piece of no specimen group stays ungrouped
        if let Some((g, _)) = best.filter(|b| b.1 <= tol) {
            curves[g].edges.extend_from_slice(&c.edges);
        }
    }
    curves.push(blocks);
    let mut points = Vec::with_capacity(spec.points.len());
    for (name, at) in &spec.points {
        let mut nodes = Vec::new();
        for &p in at {
            let (n, d) = raw
                .coords
                .iter()
                .enumerate()
                .map(|(i, &x)| (i, dist(x, p)))
                .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
                .ok_or("the block mesh has no nodes")?;
            if d > tol {
                return Err(format!(
                    "physical point `{name}` at ({:.6e}, {:.6e}) m is no node of the block mesh (nearest \
                     {d:.3e} m away); blocks keep physical points that are vertices of the specimen's curves",
                    p[0], p[1]
                ));
            }
            nodes.push(n);
        }
        points.push(PointGroup {
            name: name.clone(),
            nodes,
        });
    }
    Ok(Mesh {
        coords: raw.coords.clone(),
        triangles: raw.triangles.clone(),
        triangle_region,
        regions: spec.regions.iter().map(|(n, _)| n.clone()).collect(),
        curves,
        points,
    })
}
