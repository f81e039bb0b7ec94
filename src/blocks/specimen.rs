//! The specimen of a case's `.geo` as the block generator sees it: its outline (a polygon through the
//! boundary nodes of a fine gmsh mesh), its area, and the geometry of its physical groups, by which the
//! groups are found again on the block mesh. Also the `.geo` text without its physical groups, which the
//! block geometry includes.

use super::geom::{polygon_area, Pt};
use crate::mesh::Mesh;
use std::collections::BTreeMap;

/// The specimen outline and groups (from a gmsh mesh of the case's `.geo`).
#[derive(Clone, Debug)]
pub struct Specimen {
    /// The boundary loop, counter-clockwise (the boundary nodes of the mesh).
    pub outline: Vec<Pt>,
    /// Area of the meshed specimen (m²): the sum of its triangles, equal to the outline's area.
    pub area: f64,
    /// Bounding box `[xmin, ymin, xmax, ymax]` (m).
    pub bbox: [f64; 4],
    /// Physical surfaces: name and their triangles as coordinates.
    pub regions: Vec<(String, Vec<[Pt; 3]>)>,
    /// Physical curves: name and segments.
    pub curves: Vec<(String, Vec<[Pt; 2]>)>,
    /// Physical points: name and positions.
    pub points: Vec<(String, Vec<Pt>)>,
}

impl Specimen {
    /// The specimen of a mesh; errors if it is not one simply connected part.
    pub fn from_mesh(mesh: &Mesh) -> Result<Specimen, String> {
        // Boundary edges: edges of one triangle, oriented as in their counter-clockwise triangle.
        let mut count: BTreeMap<(usize, usize), (usize, usize, u32)> = BTreeMap::new();
        for t in &mesh.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let e = count.entry((a.min(b), a.max(b))).or_insert((a, b, 0));
                e.2 += 1;
            }
        }
        let mut next: BTreeMap<usize, usize> = BTreeMap::new();
        for &(a, b, n) in count.values() {
            if n == 1 && next.insert(a, b).is_some() {
                return Err("the specimen's boundary touches itself at a node".into());
            }
        }
        let Some((&start, _)) = next.iter().next() else {
            return Err("the specimen mesh has no boundary".into());
        };
        let mut outline = vec![mesh.coords[start]];
        let mut at = next[&start];
        while at != start {
            outline.push(mesh.coords[at]);
            at = *next
                .get(&at)
                .ok_or("the specimen's boundary is not closed")?;
            if outline.len() > next.len() {
                return Err("the specimen's boundary is not one loop".into());
            }
        }
        if outline.len() != next.len() {
            return Err(format!(
                "blocks need a simply connected specimen (one boundary loop); this one has {} boundary \
                 nodes of which one loop holds {}: holes or several parts",
                next.len(),
                outline.len()
            ));
        }
        let area: f64 = mesh
            .triangles
            .iter()
            .map(|t| polygon_area(&t.map(|n| mesh.coords[n])))
            .sum();
        let mut bbox = [f64::INFINITY, f64::INFINITY, -f64::INFINITY, -f64::INFINITY];
        for p in &outline {
            bbox = [
                bbox[0].min(p[0]),
                bbox[1].min(p[1]),
                bbox[2].max(p[0]),
                bbox[3].max(p[1]),
            ];
        }
        let regions = mesh
            .regions
            .iter()
            .enumerate()
            .map(|(r, name)| {
                let tris = mesh
                    .triangles
                    .iter()
                    .zip(&mesh.triangle_region)
                    .filter(|(_, &tr)| tr == r)
                    .map(|(t, _)| t.map(|n| mesh.coords[n]))
                    .collect();
                (name.clone(), tris)
            })
            .collect();
        let curves = mesh
            .curves
            .iter()
            .map(|c| {
                let segs = c.edges.iter().map(|e| e.map(|n| mesh.coords[n])).collect();
                (c.name.clone(), segs)
            })
            .collect();
        let points = mesh
            .points
            .iter()
            .map(|p| {
                (
                    p.name.clone(),
                    p.nodes.iter().map(|&n| mesh.coords[n]).collect(),
                )
            })
            .collect();
        Ok(Specimen {
            outline,
            area,
            bbox,
            regions,
            curves,
            points,
        })
    }

    /// The points a block vertex on the outline must not slide off: the physical points and the ends of
    /// the physical curves (nodes of one segment of their curve), in group order.
    pub fn pinned_points(&self) -> Vec<Pt> {
        let mut out: Vec<Pt> = self.points.iter().flat_map(|(_, p)| p.clone()).collect();
        for (_, segs) in &self.curves {
            let mut uses: BTreeMap<(u64, u64), (Pt, u32)> = BTreeMap::new();
            for p in segs.iter().flatten() {
                uses.entry((p[0].to_bits(), p[1].to_bits()))
                    .or_insert((*p, 0))
                    .1 += 1;
            }
            out.extend(uses.values().filter(|u| u.1 == 1).map(|u| u.0));
        }
        out
    }

    /// Largest extent of the bounding box (m).
    pub fn extent(&self) -> f64 {
        (self.bbox[2] - self.bbox[0]).max(self.bbox[3] - self.bbox[1])
    }
}

/// The `.geo` text with every `Physical …` statement removed (comments dropped too): booleans renumber the
/// entities, so the block geometry defines its groups afresh after them.
pub fn strip_physicals(geo: &str) -> String {
    let mut code = String::with_capacity(geo.len());
    let mut chars = geo.chars().peekable();
    let mut in_string = false;
    while let Some(c) = chars.next() {
        if in_string {
            code.push(c);
            in_string = c != '"';
            continue;
        }
        match (c, chars.peek()) {
            ('"', _) => {
                in_string = true;
                code.push(c);
            }
            ('/', Some('/')) => {
                for d in chars.by_ref() {
                    if d == '\n' {
                        code.push('\n');
                        break;
                    }
                }
            }
            ('/', Some('*')) => {
                chars.next();
                let mut prev = ' ';
                for d in chars.by_ref() {
                    if prev == '*' && d == '/' {
                        break;
                    }
                    prev = d;
                }
            }
            _ => code.push(c),
        }
    }
    let mut out = String::with_capacity(code.len());
    for stmt in code.split_inclusive(';') {
        if !stmt.trim_start().starts_with("Physical") {
            out.push_str(stmt);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_physical_statements_and_comments() {
        let geo = "h = 1; // size; with a semicolon\nPoint(1) = {0, 0, 0, h};\n/* block; comment */\
                   Physical Curve(\"a\") =\n  {1, 2};\nPhysical Surface(\"rock\") = {1};\nLine(1) = {1, 2};\n";
        let s = strip_physicals(geo);
        assert!(!s.contains("Physical"), "{s}");
        assert!(s.contains("Point(1) = {0, 0, 0, h};"));
        assert!(s.contains("Line(1) = {1, 2};"));
        assert!(!s.contains("comment"));
    }
}
