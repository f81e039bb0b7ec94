//! Meshes: the Gmsh mesh as read ([`Mesh`]) and the interface-laced mesh the solver uses ([`LacedMesh`]).
//!
//! Units: coordinates in m. Triangles are stored counter-clockwise (positive area).

pub mod gmsh;
pub mod interfaces;
pub mod msh;
pub mod report;
pub(crate) mod union_find;

pub use gmsh::{gmsh_version, mesh_geo, run_gmsh};
pub use interfaces::{insert_interfaces, InsertRule};
pub use msh::{parse_msh, read_msh};
pub use report::{mesh_report, MeshReport};

use std::path::PathBuf;

/// A named physical curve: its 2-node line segments (original node indices).
#[derive(Clone, Debug, PartialEq)]
pub struct CurveGroup {
    pub name: String,
    pub edges: Vec<[usize; 2]>,
}

/// A named physical point group: its nodes (original node indices).
#[derive(Clone, Debug, PartialEq)]
pub struct PointGroup {
    pub name: String,
    pub nodes: Vec<usize>,
}

/// A 2-D triangle mesh as read from a Gmsh file, before any node duplication.
///
/// Node indices are 0-based positions in `coords` (Gmsh tags are renumbered on reading).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Node coordinates (m).
    pub coords: Vec<[f64; 2]>,
    /// 3-node triangles, counter-clockwise.
    pub triangles: Vec<[usize; 3]>,
    /// Region (index into `regions`) of every triangle.
    pub triangle_region: Vec<usize>,
    /// Names of the physical surfaces, in order of first appearance.
    pub regions: Vec<String>,
    /// Physical curves.
    pub curves: Vec<CurveGroup>,
    /// Physical points.
    pub points: Vec<PointGroup>,
}

/// One zero-thickness interface element between triangles `A = triangles[0]` and `B = triangles[1]`.
///
/// Nodes `(a1, a2 | b1, b2)`: `a_k` and `b_k` are copies of the same original node. The edge `a1 → a2` runs
/// counter-clockwise around triangle A, so the unit normal `n` (from A into B) is the edge tangent rotated by
/// −90°, and `s` is `n` rotated by −90°: `(s, n)` is right-handed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Interface {
    /// `[a1, a2, b1, b2]`, indices into [`LacedMesh::coords`].
    pub nodes: [usize; 4],
    /// Triangles on side A and side B.
    pub triangles: [usize; 2],
    /// Local edge index (0, 1, 2; edge k joins local nodes k and k+1 mod 3) of the shared edge in A and in B.
    pub local_edges: [u8; 2],
    /// The parent edge as original node indices `[orig(a1), orig(a2)]`.
    pub parent_edge: [usize; 2],
}

/// A boundary group mapped to the node copies of the laced mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundaryGroup {
    pub name: String,
    /// Every copy of every node of the group, sorted, no repeats.
    pub nodes: Vec<usize>,
    /// For curve groups: the boundary segments as copies (both ends belong to the same triangle), oriented
    /// as in the source mesh. Empty for point groups.
    /// A curve inside the body (e.g. a predefined crack path) lists the copies of its side-A triangle (the
    /// lower triangle index), see [`interfaces`].
    pub edges: Vec<[usize; 2]>,
    /// `true` for a physical curve, `false` for a physical point.
    pub is_curve: bool,
}

/// The mesh the solver works on: triangles with their own node copies where interfaces were inserted.
#[derive(Clone, Debug, PartialEq)]
pub struct LacedMesh {
    /// Node (copy) coordinates (m).
    pub coords: Vec<[f64; 2]>,
    /// Original node of every copy.
    pub parent_node: Vec<usize>,
    /// Triangles as copies, counter-clockwise, same order as [`Mesh::triangles`].
    pub triangles: Vec<[usize; 3]>,
    /// Region of every triangle.
    pub triangle_region: Vec<usize>,
    /// Region names.
    pub regions: Vec<String>,
    /// Interface elements.
    pub interfaces: Vec<Interface>,
    /// Physical curves and points, mapped to copies.
    pub boundary: Vec<BoundaryGroup>,
    /// Number of nodes of the original mesh.
    pub original_nodes: usize,
    /// Interior edges of the original mesh (shared by two triangles), whether or not they carry an interface.
    pub interior_edges: usize,
}

impl LacedMesh {
    /// The boundary group called `name`, if any.
    pub fn group(&self, name: &str) -> Option<&BoundaryGroup> {
        self.boundary.iter().find(|g| g.name == name)
    }

    /// Index of the region called `name`, if any.
    pub fn region(&self, name: &str) -> Option<usize> {
        self.regions.iter().position(|r| r == name)
    }
}

/// Everything that can go wrong while reading, generating or lacing a mesh.
///
/// File errors carry the file (`file`, as given by the caller) and the 1-based line number (`line`).
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The text does not start with `$MeshFormat`.
    #[error("{file}:{line}: not a Gmsh MSH file (expected `$MeshFormat`)")]
    NotMsh { file: String, line: usize },
    /// Binary MSH (file-type 1 in `$MeshFormat`).
    #[error("{file}:{line}: binary MSH is not supported; save as ASCII (`gmsh -format msh41` without `-bin`, or `Mesh.Binary = 0;`)")]
    Binary { file: String, line: usize },
    /// An MSH version other than 4.1 and 2.2.
    #[error("{file}:{line}: MSH version {version} is not supported; save as 4.1 (`gmsh -format msh41`) or 2.2 (`-format msh22`)")]
    UnsupportedVersion {
        file: String,
        line: usize,
        version: String,
    },
    /// The file ends inside a section (`line` is the last line of the file).
    #[error("{file}:{line}: file ends inside `${section}` (opened at line {opened}); the file is truncated")]
    Truncated {
        file: String,
        line: usize,
        section: String,
        opened: usize,
    },
    /// A required section (`$Nodes`, `$Elements`) is missing.
    #[error("{file}:{line}: no `${section}` section in the file")]
    MissingSection {
        file: String,
        line: usize,
        section: String,
    },
    /// A declared count disagrees with the data (entries in a section, or fields on a line).
    #[error("{file}:{line}: {what}: expected {expected}, found {found}")]
    CountMismatch {
        file: String,
        line: usize,
        what: String,
        expected: usize,
        found: usize,
    },
    /// A field that should be a number is not (or is not finite).
    #[error("{file}:{line}: {what}: `{text}` is not a valid number")]
    BadNumber {
        file: String,
        line: usize,
        what: String,
        text: String,
    },
    /// Any other structural problem of the file.
    #[error("{file}:{line}: {message}")]
    Malformed {
        file: String,
        line: usize,
        message: String,
    },
    /// A node tag defined twice.
    #[error("{file}:{line}: node tag {tag} is defined twice (first at line {first_line})")]
    DuplicateNode {
        file: String,
        line: usize,
        tag: u64,
        first_line: usize,
    },
    /// An element refers to a node tag that `$Nodes` does not define.
    #[error(
        "{file}:{line}: element {element} refers to node tag {node}, which is not in `$Nodes`"
    )]
    MissingNode {
        file: String,
        line: usize,
        element: u64,
        node: u64,
    },
    /// A node with a non-zero z coordinate: the mesh must lie in the plane z = 0.
    #[error("{file}:{line}: node {node} has z = {z}; czfem meshes are 2-D and must lie in the plane z = 0")]
    NotPlanar {
        file: String,
        line: usize,
        node: u64,
        z: f64,
    },
    /// An element block refers to an entity that `$Entities` does not list.
    #[error("{file}:{line}: element block refers to entity (dim {dim}, tag {tag}), which is not in `$Entities`")]
    UnknownEntity {
        file: String,
        line: usize,
        dim: u8,
        tag: i64,
    },
    /// An element type other than 2-node lines, 3-node triangles and points.
    #[error("{file}:{line}: element type {code} ({name}) is not supported; mesh with 3-node triangles (first order, `Mesh.ElementOrder = 1`, no recombination)")]
    UnsupportedElement {
        file: String,
        line: usize,
        code: i64,
        name: &'static str,
    },
    /// The file has no triangles at all.
    #[error("{file}:{line}: the mesh has no triangles; mesh the surfaces in 2-D (`gmsh -2`) and put them in a `Physical Surface` (once any physical group exists, gmsh saves only the elements of physical groups)")]
    NoTriangles { file: String, line: usize },
    /// Triangles exist but no physical surface is defined (`line`: the first triangle block or element).
    #[error("{file}:{line}: no physical surface: define the material regions with `Physical Surface(\"name\") = {{...}};` in the .geo file")]
    NoPhysicalSurface { file: String, line: usize },
    /// Triangles of a surface that belongs to no physical surface.
    #[error("{file}:{line}: {count} triangle(s) of surface {entity} belong to no physical surface; add the surface to a `Physical Surface(\"name\")`")]
    UnassignedTriangles {
        file: String,
        line: usize,
        entity: i64,
        count: usize,
    },
    /// A surface that belongs to several physical surfaces: its region is ambiguous.
    #[error("{file}:{line}: surface {entity} belongs to several physical surfaces ({}); each triangle needs exactly one region", names.join(", "))]
    AmbiguousRegion {
        file: String,
        line: usize,
        entity: i64,
        names: Vec<String>,
    },
    /// A triangle of zero (or round-off) area.
    #[error("{file}:{line}: triangle {element} has zero area (2A = {twice_area:e} m²)")]
    ZeroArea {
        file: String,
        line: usize,
        element: u64,
        twice_area: f64,
    },
    /// A line or point element of a physical group on a node that belongs to no triangle.
    #[error("{file}:{line}: element {element} of group \"{group}\" uses node {node}, which belongs to no triangle")]
    OrphanNode {
        file: String,
        line: usize,
        element: u64,
        node: u64,
        group: String,
    },
    /// The gmsh program could not be started.
    #[error("cannot run `{program}`: {source}; install Gmsh with `pip install gmsh` or `apt-get install gmsh` (it must be on PATH)")]
    GmshNotFound {
        program: String,
        #[source]
        source: std::io::Error,
    },
    /// gmsh ran but failed.
    #[error("gmsh failed on {} ({status}); last lines of its output:\n{output}", geo.display())]
    GmshFailed {
        geo: PathBuf,
        status: String,
        output: String,
    },
    /// gmsh produced a mesh without physical groups.
    #[error("gmsh meshed {} but the mesh has no physical surface; add `Physical Surface(\"name\") = {{...}};` (and `Physical Curve`s for the boundaries) to the .geo file", geo.display())]
    GmshNoPhysicalGroups { geo: PathBuf },
    /// A parameter out of range (e.g. a non-positive mesh size).
    #[error("invalid {parameter} = {value}: {reason}")]
    InvalidParameter {
        parameter: &'static str,
        value: String,
        reason: String,
    },
    /// A region or curve name that the mesh does not define.
    #[error("unknown {kind} \"{name}\"; the mesh has: {}", if available.is_empty() { "none".to_string() } else { available.join(", ") })]
    UnknownGroup {
        kind: &'static str,
        name: String,
        available: Vec<String>,
    },
    /// An edge shared by three or more triangles.
    #[error("non-manifold edge between nodes {} and {} at ({:.6e}, {:.6e}) m: shared by triangles {}, {} and {} (at least)", nodes[0], nodes[1], at[0], at[1], triangles[0], triangles[1], triangles[2])]
    NonManifoldEdge {
        nodes: [usize; 2],
        at: [f64; 2],
        triangles: [usize; 3],
    },
    /// A [`Mesh`] that violates its own invariants (indices out of range, clockwise or overlapping triangles,
    /// nodes in no triangle, group segments that are not mesh edges).
    #[error("invalid mesh: {reason}")]
    InvalidMesh { reason: String },
}
