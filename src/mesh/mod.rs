//! Meshes: the Gmsh mesh as read ([`Mesh`]) and the interface-laced mesh the solver uses ([`LacedMesh`]).
//!
//! Units: coordinates in m. Triangles are stored counter-clockwise (positive area).

pub mod gmsh;
pub mod interfaces;
pub mod msh;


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
/// −90°, and `s` is `n` rotated by −90°: `(s, n)` is right-handed (model.md, "Kinematics and sign").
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
