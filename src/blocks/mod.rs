//! Block structures apart from the finite element mesh (`[blocks]` of a case): the rock model's blocks
//! (Voronoi cells, or Trigon triangles with a seeded jitter, of a mean diameter d) are cut out of the
//! case's specimen `.geo` with gmsh's OpenCASCADE booleans, each block is meshed with triangles of size
//! h ≤ d, and the block boundaries become the physical curve [`BLOCK_CURVE`] that
//! `insert = { curves = ["block_boundaries"] }` laces with interfaces. The specimen's physical groups
//! (platens, jaws, supports, monitor points) are kept, so every boundary condition of the case works
//! unchanged. `--size` refines inside the blocks while the blocks stay fixed; `--seed` changes the mesh,
//! `[blocks] seed` the blocks.
//!
//! Units: m. docs/case_reference.md documents the keys, docs/results_blocks.md the measured results.

pub mod geo;
pub mod geom;
pub mod hetero;
pub mod remap;
pub mod specimen;
pub mod trigon;
pub mod voronoi;

pub use crate::case::blocks::{BlockKind, BlocksSpec, BLOCK_CURVE};

use crate::case::{Case, CaseError};
use crate::mesh::{gmsh::mesh_geo_limited, Mesh};
use geom::Pt;
use serde::Serialize;
use specimen::{strip_physicals, Specimen};
use std::path::PathBuf;

/// What a block structure came out as.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BlockStats {
    pub kind: BlockKind,
    /// Mean block diameter asked for, d (m).
    pub size: f64,
    /// Element size inside the blocks, h (m).
    pub mesh_size: f64,
    /// Number of blocks (gmsh surfaces) in the specimen.
    pub blocks: usize,
    /// Meshed specimen area (m²) and the diameter of the mean block area, `sqrt(4 A / (π n))` (m).
    pub area: f64,
    pub equivalent_diameter: f64,
    /// Block edges collapsed and vertices moved off the boundary by the regularisation (Voronoi).
    pub collapsed_edges: usize,
    pub moved_vertices: usize,
    /// Trigon: triangulation vertices moved by the seeded jitter (`[blocks] jitter`).
    pub jittered_vertices: usize,
    /// Block-boundary segments (block edges between junctions) and the shortest one's length (m).
    pub segments: usize,
    pub shortest_segment: f64,
}

/// A block mesh and how it was made.
#[derive(Clone, Debug)]
pub struct BlockMesh {
    /// The mesh with the specimen's groups and [`BLOCK_CURVE`].
    pub mesh: Mesh,
    /// Block (gmsh surface) of every triangle, numbered 0.. in gmsh's order.
    pub triangle_block: Vec<usize>,
    /// The block polygons before they were cut to the specimen (Voronoi cells, or Trigon triangles).
    pub polygons: Vec<Vec<Pt>>,
    /// The generating points of the Voronoi cells (empty for Trigon).
    pub seeds: Vec<Pt>,
    /// The specimen as meshed without blocks.
    pub specimen: Specimen,
    /// The generated `.geo` text.
    pub geo: String,
    pub stats: BlockStats,
}

/// The `.geo` of a case's specimen: the mesh file itself, or the `.geo` of the same name beside a `.msh`.
fn specimen_geo(case: &Case) -> Result<PathBuf, CaseError> {
    let path = case.mesh_path();
    let geo = path.with_extension("geo");
    if geo.exists() {
        Ok(geo)
    } else {
        Err(case.invalid(
            "blocks",
            format!(
                "blocks are cut out of the specimen's .geo; {} does not exist",
                geo.display()
            ),
        ))
    }
}

/// Builds the block mesh of `case` with element size `size` (else `[mesh] size`, else d/2) and gmsh seed
/// `seed` (else `[mesh] seed`).
pub fn block_mesh(
    case: &Case,
    spec: &BlocksSpec,
    size: Option<f64>,
    seed: Option<u64>,
) -> Result<BlockMesh, CaseError> {
    let bad = |key: &str, m: String| case.invalid(key, m);
    let d = spec.size;
    let h = size.or(case.mesh.size).unwrap_or(0.5 * d);
    if !(h.is_finite() && h > 0.0) {
        return Err(bad(
            "mesh.size",
            format!("must be a positive number, got {h}"),
        ));
    }
    if h > d * (1.0 + 1e-12) {
        return Err(bad(
            "mesh.size",
            format!("the element size h = {h:e} m exceeds the block size d = {d:e} m; blocks are meshed with h ≤ d"),
        ));
    }
    let geo_path = specimen_geo(case)?;
    let text =
        crate::fsio::read_text_bounded(&geo_path, crate::fsio::MAX_TEXT_BYTES, "specimen .geo")
            .map_err(|e| bad("blocks", e.to_string()))?;
    let gmsh = |e: crate::mesh::MeshError| bad("blocks", e.to_string());
    let limits = case.gmsh_limits();
    let h1 = h.min(0.25 * d);
    let specimen =
        Specimen::from_mesh(&mesh_geo_limited(&geo_path, Some(h1), None, &limits).map_err(gmsh)?)
            .map_err(|m| bad("blocks", m))?;
    let n = voronoi::block_count(specimen.area, d);
    if n < 4 {
        return Err(bad(
            "blocks.size",
            format!(
                "d = {d:e} m gives {n} block(s) in the specimen of area {:.4e} m² (at least 4 are needed); \
                 use a smaller size",
                specimen.area
            ),
        ));
    }
    let stripped = strip_physicals(&text);
    let mut jittered = 0;
    let (geo, polygons, seeds, collapsed, moved) = match spec.kind {
        BlockKind::Voronoi => {
            let g = voronoi::voronoi_blocks(
                &specimen,
                d,
                spec.seed,
                spec.lloyd_iterations,
                spec.min_edge,
            )
            .map_err(|m| bad("blocks", m))?;
            let polys = (0..g.cells.len()).map(|c| g.polygon(c)).collect();
            (
                geo::voronoi_geo(&stripped, &g, h),
                polys,
                g.seeds.clone(),
                g.collapsed_edges,
                g.moved_vertices,
            )
        }
        BlockKind::Trigon => {
            let tri = trigon::calibrated_triangulation(&geo_path, d, n, spec.seed, &limits)
                .map_err(gmsh)?;
            let j = trigon::jitter(
                &tri,
                &specimen.pinned_points(),
                1e-9 * d,
                spec.trigon_jitter() * d,
                spec.min_edge * d,
                spec.seed,
            );
            let (pts, edges) = trigon::interior_edges(&tri, &j.coords);
            let polys = tri
                .triangles
                .iter()
                .map(|t| t.map(|n| j.coords[n]).to_vec())
                .collect();
            jittered = j.interior_moved + j.boundary_moved;
            (
                geo::trigon_geo(&stripped, &pts, &edges, h),
                polys,
                Vec::new(),
                0,
                0,
            )
        }
    };
    let dir = tempfile::Builder::new()
        .prefix("czfem-blocks-")
        .tempdir()
        .map_err(|e| bad("blocks", format!("cannot create a temporary folder: {e}")))?;
    let path = dir.path().join("blocks.geo");
    std::fs::write(&path, &geo)
        .map_err(|e| bad("blocks", format!("cannot write {}: {e}", path.display())))?;
    let raw = mesh_geo_limited(&path, Some(h), seed.or(case.mesh.seed), &limits).map_err(gmsh)?;
    let mesh = remap::remap(&raw, &specimen, 0.1 * h1).map_err(|m| bad("blocks", m))?;
    let blocks = raw.regions.len();
    let area: f64 = mesh
        .triangles
        .iter()
        .map(|t| geom::polygon_area(&t.map(|n| mesh.coords[n])))
        .sum();
    let segs = hetero::segments(&mesh);
    let shortest = hetero::segment_lengths(&mesh, &segs)
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    let stats = BlockStats {
        kind: spec.kind,
        size: d,
        mesh_size: h,
        blocks,
        area,
        equivalent_diameter: (4.0 * area / (std::f64::consts::PI * blocks as f64)).sqrt(),
        collapsed_edges: collapsed,
        moved_vertices: moved,
        jittered_vertices: jittered,
        segments: segs.count,
        shortest_segment: shortest,
    };
    Ok(BlockMesh {
        triangle_block: raw.triangle_region.clone(),
        mesh,
        polygons,
        seeds,
        specimen,
        geo,
        stats,
    })
}
