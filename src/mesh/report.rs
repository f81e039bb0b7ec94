//! Counts and sizes of a laced mesh, for `czfem mesh` (a human table via `Display`, or JSON via serde).

use super::LacedMesh;
use serde::Serialize;
use std::fmt;

/// One boundary group in a [`MeshReport`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GroupReport {
    pub name: String,
    /// `"curve"` or `"point"`.
    pub kind: &'static str,
    /// Node copies in the group.
    pub nodes: usize,
    /// Segments (curves only; 0 for points).
    pub edges: usize,
}

/// One region (physical surface) in a [`MeshReport`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RegionReport {
    pub name: String,
    pub triangles: usize,
}

/// Summary of a [`LacedMesh`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MeshReport {
    pub triangles: usize,
    /// Nodes of the mesh before duplication.
    pub original_nodes: usize,
    /// Node copies (= `3 × triangles` when every interior edge carries an interface).
    pub nodes: usize,
    /// Interior edges of the original mesh.
    pub interior_edges: usize,
    pub interfaces: usize,
    pub regions: Vec<RegionReport>,
    pub boundary_groups: Vec<GroupReport>,
    /// Shortest and longest triangle edge (m); 0 for a mesh without triangles.
    pub min_edge_length_m: f64,
    pub max_edge_length_m: f64,
}

/// Counts the entities of `mesh` and measures its edge lengths.
pub fn mesh_report(mesh: &LacedMesh) -> MeshReport {
    let mut min = f64::INFINITY;
    let mut max = 0.0f64;
    let xy = |i: usize| mesh.coords.get(i).copied().unwrap_or([f64::NAN; 2]);
    for t in &mesh.triangles {
        for k in 0..3 {
            let (a, b) = (xy(t[k]), xy(t[(k + 1) % 3]));
            let l = (b[0] - a[0]).hypot(b[1] - a[1]);
            min = min.min(l);
            max = max.max(l);
        }
    }
    if mesh.triangles.is_empty() {
        min = 0.0;
    }
    let mut per_region = vec![0usize; mesh.regions.len()];
    for &r in &mesh.triangle_region {
        if let Some(c) = per_region.get_mut(r) {
            *c += 1;
        }
    }
    MeshReport {
        triangles: mesh.triangles.len(),
        original_nodes: mesh.original_nodes,
        nodes: mesh.coords.len(),
        interior_edges: mesh.interior_edges,
        interfaces: mesh.interfaces.len(),
        regions: mesh
            .regions
            .iter()
            .zip(per_region)
            .map(|(name, triangles)| RegionReport {
                name: name.clone(),
                triangles,
            })
            .collect(),
        boundary_groups: mesh
            .boundary
            .iter()
            .map(|g| GroupReport {
                name: g.name.clone(),
                kind: if g.is_curve { "curve" } else { "point" },
                nodes: g.nodes.len(),
                edges: g.edges.len(),
            })
            .collect(),
        min_edge_length_m: min,
        max_edge_length_m: max,
    }
}

impl fmt::Display for MeshReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names = self
            .regions
            .iter()
            .map(|r| r.name.len())
            .chain(self.boundary_groups.iter().map(|g| g.name.len()))
            .max()
            .unwrap_or(0);
        let w = names.max(16);
        let rows: [(&str, String); 7] = [
            ("triangles", self.triangles.to_string()),
            ("original nodes", self.original_nodes.to_string()),
            ("nodes (copies)", self.nodes.to_string()),
            ("interior edges", self.interior_edges.to_string()),
            ("interfaces", self.interfaces.to_string()),
            ("min edge (m)", format!("{:.4e}", self.min_edge_length_m)),
            ("max edge (m)", format!("{:.4e}", self.max_edge_length_m)),
        ];
        let v = rows.iter().map(|r| r.1.len()).max().unwrap_or(0);
        for (label, value) in &rows {
            writeln!(f, "{label:<w$}  {value:>v$}")?;
        }
        writeln!(f)?;
        writeln!(f, "{:<w$}  {:>9}", "region", "triangles")?;
        for r in &self.regions {
            writeln!(f, "{:<w$}  {:>9}", r.name, r.triangles)?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "{:<w$}  {:<5}  {:>7}  {:>7}",
            "boundary group", "kind", "nodes", "edges"
        )?;
        for g in &self.boundary_groups {
            writeln!(
                f,
                "{:<w$}  {:<5}  {:>7}  {:>7}",
                g.name, g.kind, g.nodes, g.edges
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{insert_interfaces, InsertRule, Mesh};

    fn two_triangles() -> Mesh {
        Mesh {
            coords: vec![[0.0, 0.0], [2.0, 0.0], [0.0, 1.0], [2.0, 1.0]],
            triangles: vec![[0, 1, 2], [1, 3, 2]],
            triangle_region: vec![0, 0],
            regions: vec!["rock".into()],
            curves: vec![crate::mesh::CurveGroup {
                name: "bottom".into(),
                edges: vec![[0, 1]],
            }],
            points: vec![crate::mesh::PointGroup {
                name: "corner_with_a_long_name".into(),
                nodes: vec![1],
            }],
        }
    }

    #[test]
    fn counts_and_lengths() {
        let laced = insert_interfaces(&two_triangles(), &InsertRule::All).unwrap();
        let r = mesh_report(&laced);
        assert_eq!((r.triangles, r.original_nodes, r.nodes), (2, 4, 6));
        assert_eq!((r.interior_edges, r.interfaces), (1, 1));
        assert_eq!(r.min_edge_length_m, 1.0);
        assert_eq!(r.max_edge_length_m, 5f64.sqrt());
        assert_eq!(
            r.regions,
            vec![RegionReport {
                name: "rock".into(),
                triangles: 2
            }]
        );
        // Node 1 is shared by both triangles: two copies.
        assert_eq!(r.boundary_groups[1].nodes, 2);
        assert_eq!(
            (r.boundary_groups[0].nodes, r.boundary_groups[0].edges),
            (3, 1)
        );
        let json = serde_json::to_value(&r).unwrap();
        assert_eq!(json["boundary_groups"][0]["kind"], "curve");
        assert_eq!(json["interfaces"], 1);
    }

    #[test]
    fn display_is_aligned() {
        let laced = insert_interfaces(&two_triangles(), &InsertRule::All).unwrap();
        let text = mesh_report(&laced).to_string();
        let group_lines: Vec<&str> = text
            .lines()
            .skip_while(|l| !l.starts_with("boundary group"))
            .collect();
        assert_eq!(group_lines.len(), 3);
        let widths: Vec<usize> = group_lines.iter().map(|l| l.len()).collect();
        assert!(widths.iter().all(|&w| w == widths[0]), "{text}");
        assert!(text.contains("corner_with_a_long_name  point"));
        let top: Vec<usize> = text.lines().take(7).map(str::len).collect();
        assert!(top.iter().all(|&w| w == top[0]), "{text}");
    }
}
