//! Reader for Gmsh MSH files, ASCII versions 4.1 and 2.2.
//!
//! What is read: `$MeshFormat`, `$PhysicalNames`, `$Entities` (4.1), `$Nodes` and `$Elements`; every other
//! section is skipped. Element types: 3-node triangles (type 2), 2-node lines (type 1) and points (type 15);
//! any other type is an error naming it.
//!
//! Conventions of the resulting [`Mesh`]:
//! - coordinates in m (as written by Gmsh), z must be 0;
//! - nodes are renumbered 0.. in file order, and nodes used by no triangle are dropped (a line or point of a
//!   physical group on such a node is an error: it would carry no stiffness);
//! - triangles are re-ordered counter-clockwise; a triangle of zero area is an error;
//! - regions are the physical surfaces, in order of first appearance in `$Elements`; every triangle needs
//!   exactly one;
//! - curves and points are the physical curves and points, in order of first appearance; groups with the
//!   same name are merged; unnamed groups are called `"<dim>:<tag>"` (e.g. `"1:7"`); line and point
//!   elements on entities of no physical group are ignored.
//!
//! Every malformed input gives a [`MeshError`] with the file and the 1-based line number, never a panic.

use super::{CurveGroup, Mesh, MeshError, PointGroup};
use std::borrow::Cow;
use std::collections::HashMap;
use std::path::Path;

/// Reads a Gmsh MSH 4.1 or 2.2 ASCII file: a regular file of at most [`crate::fsio::MAX_MESH_BYTES`].
pub fn read_msh(path: &Path) -> Result<Mesh, MeshError> {
    let bytes = crate::fsio::read_bounded(path, crate::fsio::MAX_MESH_BYTES, "a mesh file")
        .map_err(|e| MeshError::Io {
            path: path.to_path_buf(),
            source: e.into_io(),
        })?;
    // A binary file is not UTF-8; its header still is, so the version/binary check reports it properly.
    let text: Cow<'_, str> = String::from_utf8_lossy(&bytes);
    parse_msh(&text, &path.display().to_string())
}

/// Parses the text of a Gmsh MSH 4.1 or 2.2 ASCII file; `origin` names it in error messages.
pub fn parse_msh(text: &str, origin: &str) -> Result<Mesh, MeshError> {
    let src = Source {
        file: origin,
        lines: text.lines().collect(),
    };
    let version = src.mesh_format()?;
    let sections = src.sections()?;
    let find = |name: &str| -> Result<Option<&Section<'_>>, MeshError> {
        let mut found = sections.iter().filter(|s| s.name == name);
        let first = found.next();
        if let Some(second) = found.next() {
            return Err(src.malformed(second.header, format!("second `${name}` section")));
        }
        Ok(first)
    };
    let names = match find("PhysicalNames")? {
        Some(s) => src.physical_names(s)?,
        None => HashMap::new(),
    };
    let nodes_section = find("Nodes")?.ok_or_else(|| MeshError::MissingSection {
        file: origin.to_string(),
        line: src.lines.len(),
        section: "Nodes".to_string(),
    })?;
    let elements_section = find("Elements")?.ok_or_else(|| MeshError::MissingSection {
        file: origin.to_string(),
        line: src.lines.len(),
        section: "Elements".to_string(),
    })?;
    let mut builder = Builder::new(names);
    match version {
        Version::V41 => {
            let entities = match find("Entities")? {
                Some(s) => src.entities(s)?,
                None => HashMap::new(),
            };
            src.nodes41(nodes_section, &mut builder)?;
            src.elements41(elements_section, &entities, &mut builder)?;
        }
        Version::V22 => {
            src.nodes22(nodes_section, &mut builder)?;
            src.elements22(elements_section, &mut builder)?;
        }
    }
    builder.finish(&src, elements_section)
}

/// Human name of a Gmsh element type code (for error messages).
pub fn element_type_name(code: i64) -> &'static str {
    match code {
        1 => "2-node line",
        2 => "3-node triangle",
        3 => "4-node quadrangle",
        4 => "4-node tetrahedron",
        5 => "8-node hexahedron",
        6 => "6-node prism",
        7 => "5-node pyramid",
        8 => "3-node second-order line",
        9 => "6-node second-order triangle",
        10 => "9-node second-order quadrangle",
        11 => "10-node second-order tetrahedron",
        12 => "27-node second-order hexahedron",
        13 => "18-node second-order prism",
        14 => "14-node second-order pyramid",
        15 => "1-node point",
        16 => "8-node second-order quadrangle",
        17 => "20-node second-order hexahedron",
        18 => "15-node second-order prism",
        19 => "13-node second-order pyramid",
        20 => "9-node third-order incomplete triangle",
        21 => "10-node third-order triangle",
        22 => "12-node fourth-order incomplete triangle",
        23 => "15-node fourth-order triangle",
        26 => "4-node third-order line",
        27 => "5-node fourth-order line",
        _ => "unknown type",
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Version {
    V41,
    V22,
}

/// A `$Name ... $EndName` section: line indices (0-based) of its header and `$End` line.
struct Section<'a> {
    name: &'a str,
    header: usize,
    end: usize,
}

struct Source<'a> {
    file: &'a str,
    lines: Vec<&'a str>,
}

/// Iterates over the non-blank lines of a section body, yielding (0-based index, trimmed line).
struct Body<'s, 'a> {
    lines: &'s [&'a str],
    pos: usize,
    end: usize,
}

impl<'a> Body<'_, 'a> {
    fn next_line(&mut self) -> Option<(usize, &'a str)> {
        while self.pos < self.end {
            let i = self.pos;
            self.pos += 1;
            if let Some(line) = self.lines.get(i) {
                let t = line.trim();
                if !t.is_empty() {
                    return Some((i, t));
                }
            }
        }
        None
    }
}

/// Physical tags of the entities: (dim, entity tag) → physical tags.
type Entities = HashMap<(u8, i64), Vec<i64>>;

impl<'a> Source<'a> {
    fn malformed(&self, idx: usize, message: String) -> MeshError {
        MeshError::Malformed {
            file: self.file.to_string(),
            line: idx + 1,
            message,
        }
    }

    fn count_mismatch(&self, idx: usize, what: String, expected: usize, found: usize) -> MeshError {
        MeshError::CountMismatch {
            file: self.file.to_string(),
            line: idx + 1,
            what,
            expected,
            found,
        }
    }

    fn bad_number(&self, idx: usize, what: &str, text: &str) -> MeshError {
        MeshError::BadNumber {
            file: self.file.to_string(),
            line: idx + 1,
            what: what.to_string(),
            text: text.to_string(),
        }
    }

    fn int(&self, idx: usize, tok: &str, what: &str) -> Result<i64, MeshError> {
        tok.parse::<i64>()
            .map_err(|_| self.bad_number(idx, what, tok))
    }

    fn count(&self, idx: usize, tok: &str, what: &str) -> Result<usize, MeshError> {
        tok.parse::<usize>()
            .map_err(|_| self.bad_number(idx, what, tok))
    }

    fn tag(&self, idx: usize, tok: &str, what: &str) -> Result<u64, MeshError> {
        tok.parse::<u64>()
            .map_err(|_| self.bad_number(idx, what, tok))
    }

    fn real(&self, idx: usize, tok: &str, what: &str) -> Result<f64, MeshError> {
        match tok.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.bad_number(idx, what, tok)),
        }
    }

    /// Splits the file into sections. Lines outside sections are ignored (as Gmsh does).
    fn sections(&self) -> Result<Vec<Section<'a>>, MeshError> {
        let mut out = Vec::new();
        let mut i = 0;
        while i < self.lines.len() {
            let t = self.lines.get(i).map_or("", |l| l.trim());
            if let Some(name) = t.strip_prefix('$') {
                if name.starts_with("End") {
                    return Err(self.malformed(i, format!("`{t}` without a matching opening line")));
                }
                let name = name.split_whitespace().next().unwrap_or("");
                let end_tag = format!("$End{name}");
                let mut j = i + 1;
                loop {
                    let Some(line) = self.lines.get(j) else {
                        return Err(MeshError::Truncated {
                            file: self.file.to_string(),
                            line: self.lines.len(),
                            section: name.to_string(),
                            opened: i + 1,
                        });
                    };
                    let u = line.trim();
                    if u == end_tag {
                        break;
                    }
                    if u.starts_with('$') {
                        return Err(self.malformed(
                            j,
                            format!(
                                "`{u}` inside `${name}` (opened at line {}): missing `{end_tag}`",
                                i + 1
                            ),
                        ));
                    }
                    j += 1;
                }
                out.push(Section {
                    name,
                    header: i,
                    end: j,
                });
                i = j + 1;
            } else {
                if out.is_empty() && !t.is_empty() {
                    return Err(MeshError::NotMsh {
                        file: self.file.to_string(),
                        line: i + 1,
                    });
                }
                i += 1;
            }
        }
        if out.is_empty() {
            return Err(MeshError::NotMsh {
                file: self.file.to_string(),
                line: 1,
            });
        }
        Ok(out)
    }

    fn body<'s>(&'s self, s: &Section<'_>) -> Body<'s, 'a> {
        Body {
            lines: &self.lines,
            pos: s.header + 1,
            end: s.end,
        }
    }

    /// Next line of a section, or a count error at the section's `$End` line.
    fn expect_line(
        &self,
        body: &mut Body<'_, 'a>,
        s: &Section<'_>,
        what: impl FnOnce() -> (String, usize, usize),
    ) -> Result<(usize, &'a str), MeshError> {
        body.next_line().ok_or_else(|| {
            let (w, expected, found) = what();
            self.count_mismatch(s.end, w, expected, found)
        })
    }

    fn no_trailing(&self, body: &mut Body<'_, 'a>, s: &Section<'_>) -> Result<(), MeshError> {
        match body.next_line() {
            Some((i, _)) => Err(self.malformed(
                i,
                format!(
                    "unexpected data after the last entry of `${}` (opened at line {})",
                    s.name,
                    s.header + 1
                ),
            )),
            None => Ok(()),
        }
    }

    /// Reads the `$MeshFormat` header directly from the first lines, before the file is split into sections
    /// (the body of a binary file could look like anything).
    fn mesh_format(&self) -> Result<Version, MeshError> {
        let mut body = Body {
            lines: &self.lines,
            pos: 0,
            end: self.lines.len(),
        };
        let (h, head) = body.next_line().ok_or_else(|| MeshError::NotMsh {
            file: self.file.to_string(),
            line: 1,
        })?;
        if head != "$MeshFormat" {
            return Err(MeshError::NotMsh {
                file: self.file.to_string(),
                line: h + 1,
            });
        }
        let (i, line) = body.next_line().ok_or_else(|| MeshError::Truncated {
            file: self.file.to_string(),
            line: self.lines.len(),
            section: "MeshFormat".to_string(),
            opened: h + 1,
        })?;
        let f: Vec<&str> = line.split_whitespace().collect();
        let [version, file_type, _data_size] = f[..] else {
            return Err(self.count_mismatch(
                i,
                "fields in the `$MeshFormat` line".into(),
                3,
                f.len(),
            ));
        };
        let v = match version {
            "4.1" => Version::V41,
            "2.2" => Version::V22,
            other => {
                return Err(MeshError::UnsupportedVersion {
                    file: self.file.to_string(),
                    line: i + 1,
                    version: other.to_string(),
                })
            }
        };
        match file_type {
            "0" => Ok(v),
            "1" => Err(MeshError::Binary {
                file: self.file.to_string(),
                line: i + 1,
            }),
            other => Err(self.bad_number(i, "file type (0 = ASCII)", other)),
        }
    }

    /// `$PhysicalNames`: (dim, tag) → name.
    fn physical_names(&self, s: &Section<'_>) -> Result<HashMap<(u8, i64), String>, MeshError> {
        let mut body = self.body(s);
        let (i0, head) =
            self.expect_line(&mut body, s, || ("lines in `$PhysicalNames`".into(), 1, 0))?;
        let n = self.count(i0, head, "number of physical names")?;
        let mut names = HashMap::new();
        for k in 0..n {
            let (i, line) = self.expect_line(&mut body, s, || {
                ("physical names in `$PhysicalNames`".into(), n, k)
            })?;
            // `dim tag "name"`; the name may contain spaces.
            let (head, rest) = line.split_at(line.find('"').unwrap_or(line.len()));
            let rest = rest.trim();
            let f: Vec<&str> = head.split_whitespace().collect();
            let [dim, tag] = f[..] else {
                return Err(self.count_mismatch(
                    i,
                    "fields before the name in a `$PhysicalNames` line".into(),
                    2,
                    f.len(),
                ));
            };
            let dim = self.dim(i, dim)?;
            let tag = self.int(i, tag, "physical tag")?;
            let name = rest
                .strip_prefix('"')
                .and_then(|r| r.strip_suffix('"'))
                .ok_or_else(|| {
                    self.malformed(i, format!("physical name `{rest}` is not in double quotes"))
                })?;
            names.insert((dim, tag), name.to_string());
        }
        self.no_trailing(&mut body, s)?;
        Ok(names)
    }

    fn dim(&self, i: usize, tok: &str) -> Result<u8, MeshError> {
        match tok {
            "0" => Ok(0),
            "1" => Ok(1),
            "2" => Ok(2),
            "3" => Ok(3),
            _ => Err(self.bad_number(i, "dimension (0 to 3)", tok)),
        }
    }

    /// `$Entities` (4.1): physical tags of every entity.
    fn entities(&self, s: &Section<'_>) -> Result<Entities, MeshError> {
        let mut body = self.body(s);
        let (i0, head) =
            self.expect_line(&mut body, s, || ("lines in `$Entities`".into(), 1, 0))?;
        let f: Vec<&str> = head.split_whitespace().collect();
        if f.len() != 4 {
            return Err(self.count_mismatch(
                i0,
                "fields in the `$Entities` header".into(),
                4,
                f.len(),
            ));
        }
        let mut counts = [0usize; 4];
        for (c, tok) in counts.iter_mut().zip(&f) {
            *c = self.count(i0, tok, "number of entities")?;
        }
        let mut map = Entities::new();
        for (dim, &n) in (0u8..).zip(counts.iter()) {
            // Points: tag x y z nphys phys..; others: tag 6 bbox values nphys phys.. nbound bound..
            let nphys_at = if dim == 0 { 4 } else { 7 };
            for k in 0..n {
                let (i, line) = self.expect_line(&mut body, s, || {
                    (format!("dimension-{dim} entities in `$Entities`"), n, k)
                })?;
                let f: Vec<&str> = line.split_whitespace().collect();
                let what = || format!("fields of a dimension-{dim} entity");
                let Some(np_tok) = f.get(nphys_at) else {
                    return Err(self.count_mismatch(i, what(), nphys_at + 1, f.len()));
                };
                let tag = self.int(i, f.first().copied().unwrap_or(""), "entity tag")?;
                let nphys = self.count(i, np_tok, "number of physical tags")?;
                let phys_end = nphys_at + 1 + nphys;
                let expected = if dim == 0 {
                    phys_end
                } else {
                    let nb_tok = f
                        .get(phys_end)
                        .ok_or_else(|| self.count_mismatch(i, what(), phys_end + 1, f.len()))?;
                    phys_end + 1 + self.count(i, nb_tok, "number of bounding entities")?
                };
                if f.len() != expected {
                    return Err(self.count_mismatch(i, what(), expected, f.len()));
                }
                let mut phys = Vec::with_capacity(nphys);
                for tok in f.get(nphys_at + 1..phys_end).unwrap_or(&[]) {
                    phys.push(self.int(i, tok, "physical tag")?);
                }
                if map.insert((dim, tag), phys).is_some() {
                    return Err(
                        self.malformed(i, format!("entity (dim {dim}, tag {tag}) is listed twice"))
                    );
                }
            }
        }
        self.no_trailing(&mut body, s)?;
        Ok(map)
    }

    /// Parses `x y z [params]` of node `tag` (`fields` values expected), checking z = 0.
    fn coords(&self, i: usize, line: &str, tag: u64, fields: usize) -> Result<[f64; 2], MeshError> {
        let found = line.split_ascii_whitespace().count();
        if found != fields {
            return Err(self.count_mismatch(
                i,
                format!("fields in the coordinate line of node {tag}"),
                fields,
                found,
            ));
        }
        let mut it = line.split_ascii_whitespace();
        let x = self.real(i, it.next().unwrap_or(""), "x coordinate")?;
        let y = self.real(i, it.next().unwrap_or(""), "y coordinate")?;
        let z = self.real(i, it.next().unwrap_or(""), "z coordinate")?;
        if z.abs() > 1e-12 * (1.0 + x.abs() + y.abs()) {
            return Err(MeshError::NotPlanar {
                file: self.file.to_string(),
                line: i + 1,
                node: tag,
                z,
            });
        }
        Ok([x, y])
    }

    fn nodes41(&self, s: &Section<'_>, b: &mut Builder) -> Result<(), MeshError> {
        let mut body = self.body(s);
        let (i0, head) = self.expect_line(&mut body, s, || ("lines in `$Nodes`".into(), 1, 0))?;
        let f: Vec<&str> = head.split_whitespace().collect();
        let [nb, nn, _, _] = f[..] else {
            return Err(self.count_mismatch(
                i0,
                "fields in the `$Nodes` header".into(),
                4,
                f.len(),
            ));
        };
        let blocks = self.count(i0, nb, "number of node blocks")?;
        let declared = self.count(i0, nn, "number of nodes")?;
        // Never trust a declared count for allocation: bound it by the size of the section.
        b.reserve_nodes(declared.min(s.end - s.header));
        let mut total = 0usize;
        let mut tags: Vec<(u64, usize)> = Vec::new();
        for k in 0..blocks {
            let (ih, h) = self.expect_line(&mut body, s, || {
                ("node blocks in `$Nodes`".into(), blocks, k)
            })?;
            let f: Vec<&str> = h.split_whitespace().collect();
            let [dim, _etag, param, count] = f[..] else {
                return Err(self.count_mismatch(
                    ih,
                    "fields in a node block header".into(),
                    4,
                    f.len(),
                ));
            };
            let dim = self.dim(ih, dim)?;
            let parametric = match param {
                "0" => false,
                "1" => true,
                other => return Err(self.bad_number(ih, "parametric flag (0 or 1)", other)),
            };
            let count = self.count(ih, count, "number of nodes in block")?;
            let fields = 3 + if parametric { usize::from(dim) } else { 0 };
            tags.clear();
            for j in 0..count {
                let (i, t) = self.expect_line(&mut body, s, || {
                    (
                        format!("node tags in the block at line {}", ih + 1),
                        count,
                        j,
                    )
                })?;
                tags.push((self.tag(i, t, "node tag")?, i));
            }
            for (j, &(tag, tag_line)) in tags.iter().enumerate() {
                let (i, c) = self.expect_line(&mut body, s, || {
                    (
                        format!("coordinate lines in the block at line {}", ih + 1),
                        count,
                        j,
                    )
                })?;
                let xy = self.coords(i, c, tag, fields)?;
                b.add_node(self, tag, tag_line, xy)?;
            }
            total += count;
        }
        self.no_trailing(&mut body, s)?;
        if total != declared {
            return Err(self.count_mismatch(
                i0,
                "nodes in `$Nodes` (sum of the blocks)".into(),
                declared,
                total,
            ));
        }
        Ok(())
    }

    fn nodes22(&self, s: &Section<'_>, b: &mut Builder) -> Result<(), MeshError> {
        let mut body = self.body(s);
        let (i0, head) = self.expect_line(&mut body, s, || ("lines in `$Nodes`".into(), 1, 0))?;
        let n = self.count(i0, head, "number of nodes")?;
        b.reserve_nodes(n.min(s.end - s.header));
        for k in 0..n {
            let (i, line) =
                self.expect_line(&mut body, s, || ("nodes in `$Nodes`".into(), n, k))?;
            let (t, rest) = line.split_once(char::is_whitespace).unwrap_or((line, ""));
            let tag = self.tag(i, t, "node tag")?;
            let xy = self.coords(i, rest, tag, 3)?;
            b.add_node(self, tag, i, xy)?;
        }
        self.no_trailing(&mut body, s)
    }

    fn elements41(
        &self,
        s: &Section<'_>,
        entities: &Entities,
        b: &mut Builder,
    ) -> Result<(), MeshError> {
        let mut body = self.body(s);
        let (i0, head) =
            self.expect_line(&mut body, s, || ("lines in `$Elements`".into(), 1, 0))?;
        let f: Vec<&str> = head.split_whitespace().collect();
        let [nb, ne, _, _] = f[..] else {
            return Err(self.count_mismatch(
                i0,
                "fields in the `$Elements` header".into(),
                4,
                f.len(),
            ));
        };
        let blocks = self.count(i0, nb, "number of element blocks")?;
        let declared = self.count(i0, ne, "number of elements")?;
        b.reserve_triangles(declared.min(s.end - s.header));
        let mut total = 0usize;
        let mut nodes = [0u64; 3];
        for k in 0..blocks {
            let (ih, h) = self.expect_line(&mut body, s, || {
                ("element blocks in `$Elements`".into(), blocks, k)
            })?;
            let f: Vec<&str> = h.split_whitespace().collect();
            let [dim, etag, etype, count] = f[..] else {
                return Err(self.count_mismatch(
                    ih,
                    "fields in an element block header".into(),
                    4,
                    f.len(),
                ));
            };
            let dim = self.dim(ih, dim)?;
            let etag = self.int(ih, etag, "entity tag")?;
            let code = self.int(ih, etype, "element type")?;
            let count = self.count(ih, count, "number of elements in block")?;
            let kind = self.kind(ih, code, dim)?;
            let phys = entities
                .get(&(dim, etag))
                .ok_or_else(|| MeshError::UnknownEntity {
                    file: self.file.to_string(),
                    line: ih + 1,
                    dim,
                    tag: etag,
                })?;
            let target = b.target(self, ih, kind, etag, phys, count)?;
            let nn = kind.nodes();
            for j in 0..count {
                let (i, line) = self.expect_line(&mut body, s, || {
                    (
                        format!("elements in the block at line {}", ih + 1),
                        count,
                        j,
                    )
                })?;
                let mut it = line.split_ascii_whitespace();
                let tag = self.tag(i, it.next().unwrap_or(""), "element tag")?;
                let mut found = 1;
                for tok in it {
                    if let Some(slot) = nodes.get_mut(found - 1) {
                        *slot = self.tag(i, tok, "node tag")?;
                    }
                    found += 1;
                }
                if found != 1 + nn {
                    return Err(self.count_mismatch(
                        i,
                        format!(
                            "fields of a {} element (tag and nodes)",
                            element_type_name(code)
                        ),
                        1 + nn,
                        found,
                    ));
                }
                b.add_element(self, i, tag, &nodes[..nn], &target)?;
            }
            total += count;
        }
        self.no_trailing(&mut body, s)?;
        if total != declared {
            return Err(self.count_mismatch(
                i0,
                "elements in `$Elements` (sum of the blocks)".into(),
                declared,
                total,
            ));
        }
        Ok(())
    }

    fn elements22(&self, s: &Section<'_>, b: &mut Builder) -> Result<(), MeshError> {
        let mut body = self.body(s);
        let (i0, head) =
            self.expect_line(&mut body, s, || ("lines in `$Elements`".into(), 1, 0))?;
        let n = self.count(i0, head, "number of elements")?;
        b.reserve_triangles(n.min(s.end - s.header));
        let mut f: Vec<&str> = Vec::with_capacity(16);
        let mut nodes = [0u64; 3];
        for k in 0..n {
            let (i, line) =
                self.expect_line(&mut body, s, || ("elements in `$Elements`".into(), n, k))?;
            f.clear();
            f.extend(line.split_ascii_whitespace());
            let (Some(t), Some(c), Some(nt)) = (f.first(), f.get(1), f.get(2)) else {
                return Err(self.count_mismatch(
                    i,
                    "fields of an element line (at least)".into(),
                    3,
                    f.len(),
                ));
            };
            let tag = self.tag(i, t, "element tag")?;
            let code = self.int(i, c, "element type")?;
            let ntags = self.count(i, nt, "number of element tags")?;
            let kind = self.kind(i, code, kind_dim(code))?;
            let nn = kind.nodes();
            let expected = 3 + ntags + nn;
            if f.len() != expected {
                return Err(self.count_mismatch(
                    i,
                    format!("fields of a {} element", element_type_name(code)),
                    expected,
                    f.len(),
                ));
            }
            let phys = match f.get(3) {
                Some(p) if ntags >= 1 => self.int(i, p, "physical tag")?,
                _ => 0,
            };
            let entity = match f.get(4) {
                Some(e) if ntags >= 2 => self.int(i, e, "elementary entity tag")?,
                _ => 0,
            };
            for (slot, tok) in nodes.iter_mut().zip(f.iter().skip(3 + ntags)) {
                *slot = self.tag(i, tok, "node tag")?;
            }
            let phys_list: &[i64] = if phys == 0 {
                &[]
            } else {
                std::slice::from_ref(&phys)
            };
            let target = b.target(self, i, kind, entity, phys_list, 1)?;
            b.add_element(self, i, tag, &nodes[..nn], &target)?;
        }
        self.no_trailing(&mut body, s)
    }

    /// The supported kind of element type `code` on an entity of dimension `dim`.
    fn kind(&self, i: usize, code: i64, dim: u8) -> Result<Kind, MeshError> {
        let kind = match code {
            15 => Kind::Point,
            1 => Kind::Line,
            2 => Kind::Triangle,
            _ => {
                return Err(MeshError::UnsupportedElement {
                    file: self.file.to_string(),
                    line: i + 1,
                    code,
                    name: element_type_name(code),
                })
            }
        };
        if kind.dim() != dim {
            return Err(self.malformed(
                i,
                format!(
                    "{}s (type {code}) on an entity of dimension {dim}",
                    element_type_name(code)
                ),
            ));
        }
        Ok(kind)
    }
}

/// Dimension of a supported element type (2.2 has no entity dimension).
fn kind_dim(code: i64) -> u8 {
    match code {
        15 => 0,
        1 => 1,
        _ => 2,
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Point,
    Line,
    Triangle,
}

impl Kind {
    fn nodes(self) -> usize {
        match self {
            Kind::Point => 1,
            Kind::Line => 2,
            Kind::Triangle => 3,
        }
    }
    fn dim(self) -> u8 {
        match self {
            Kind::Point => 0,
            Kind::Line => 1,
            Kind::Triangle => 2,
        }
    }
}

/// Where the elements of a block go.
enum Target {
    /// Triangles of region `region`.
    Region(usize),
    /// Triangles of a surface without physical surface (reported once all elements are read).
    Unassigned,
    /// Lines or points of these groups (indices into `Builder::curves` or `points`); may be empty.
    Groups(Vec<usize>),
}

struct Group {
    name: String,
    items: Vec<[u32; 2]>,
    /// (line index, element tag) of every item, for error messages.
    origin: Vec<(usize, u64)>,
}

struct Builder {
    names: HashMap<(u8, i64), String>,
    coords: Vec<[f64; 2]>,
    /// Node tag → (index into `coords`, line of the tag).
    tags: HashMap<u64, (u32, usize)>,
    triangles: Vec<[u32; 3]>,
    triangle_region: Vec<usize>,
    regions: Vec<String>,
    curves: Vec<Group>,
    points: Vec<Group>,
    /// First unassigned triangle: (line, entity, count in its block).
    unassigned: Option<(usize, i64, usize)>,
    /// First triangle block/element line.
    first_triangle_line: Option<usize>,
    /// (dim, physical tag) → index into `regions`, `curves` or `points`.
    cache: HashMap<(u8, i64), usize>,
}

impl Builder {
    fn new(names: HashMap<(u8, i64), String>) -> Self {
        Builder {
            names,
            coords: Vec::new(),
            tags: HashMap::new(),
            triangles: Vec::new(),
            triangle_region: Vec::new(),
            regions: Vec::new(),
            curves: Vec::new(),
            points: Vec::new(),
            unassigned: None,
            first_triangle_line: None,
            cache: HashMap::new(),
        }
    }

    fn reserve_nodes(&mut self, n: usize) {
        self.coords.reserve(n);
        self.tags.reserve(n);
    }

    fn reserve_triangles(&mut self, n: usize) {
        self.triangles.reserve(n);
        self.triangle_region.reserve(n);
    }

    fn add_node(
        &mut self,
        src: &Source<'_>,
        tag: u64,
        line: usize,
        xy: [f64; 2],
    ) -> Result<(), MeshError> {
        let idx = u32::try_from(self.coords.len())
            .map_err(|_| src.malformed(line, "more than 2^32 nodes".to_string()))?;
        if let Some(&(_, first)) = self.tags.get(&tag) {
            return Err(MeshError::DuplicateNode {
                file: src.file.to_string(),
                line: line + 1,
                tag,
                first_line: first + 1,
            });
        }
        self.tags.insert(tag, (idx, line));
        self.coords.push(xy);
        Ok(())
    }

    fn name(&self, dim: u8, tag: i64) -> String {
        self.names
            .get(&(dim, tag))
            .cloned()
            .unwrap_or_else(|| format!("{dim}:{tag}"))
    }

    /// Resolves the destination of a block of `count` elements of `kind` on entity `entity`.
    fn target(
        &mut self,
        src: &Source<'_>,
        line: usize,
        kind: Kind,
        entity: i64,
        phys: &[i64],
        count: usize,
    ) -> Result<Target, MeshError> {
        match kind {
            Kind::Triangle => {
                if self.first_triangle_line.is_none() && count > 0 {
                    self.first_triangle_line = Some(line);
                }
                match phys {
                    [] => {
                        if self.unassigned.is_none() && count > 0 {
                            self.unassigned = Some((line, entity, count));
                        }
                        Ok(Target::Unassigned)
                    }
                    [p] => {
                        if let Some(&r) = self.cache.get(&(2, *p)) {
                            return Ok(Target::Region(r));
                        }
                        let name = self.name(2, *p);
                        let r = match self.regions.iter().position(|r| *r == name) {
                            Some(r) => r,
                            None => {
                                self.regions.push(name);
                                self.regions.len() - 1
                            }
                        };
                        self.cache.insert((2, *p), r);
                        Ok(Target::Region(r))
                    }
                    many => Err(MeshError::AmbiguousRegion {
                        file: src.file.to_string(),
                        line: line + 1,
                        entity,
                        names: many.iter().map(|&p| self.name(2, p)).collect(),
                    }),
                }
            }
            Kind::Line | Kind::Point => {
                let dim = kind.dim();
                let mut idx = Vec::with_capacity(phys.len());
                for &p in phys {
                    let g = match self.cache.get(&(dim, p)) {
                        Some(&g) => g,
                        None => {
                            let name = self.name(dim, p);
                            let groups = if kind == Kind::Line {
                                &mut self.curves
                            } else {
                                &mut self.points
                            };
                            let g = match groups.iter().position(|g| g.name == name) {
                                Some(g) => g,
                                None => {
                                    groups.push(Group {
                                        name,
                                        items: Vec::new(),
                                        origin: Vec::new(),
                                    });
                                    groups.len() - 1
                                }
                            };
                            self.cache.insert((dim, p), g);
                            g
                        }
                    };
                    if !idx.contains(&g) {
                        idx.push(g);
                    }
                }
                Ok(Target::Groups(idx))
            }
        }
    }

    fn node(
        &self,
        src: &Source<'_>,
        line: usize,
        element: u64,
        tag: u64,
    ) -> Result<u32, MeshError> {
        self.tags
            .get(&tag)
            .map(|&(i, _)| i)
            .ok_or_else(|| MeshError::MissingNode {
                file: src.file.to_string(),
                line: line + 1,
                element,
                node: tag,
            })
    }

    fn xy(&self, i: u32) -> [f64; 2] {
        self.coords
            .get(i as usize)
            .copied()
            .unwrap_or([f64::NAN; 2])
    }

    fn add_element(
        &mut self,
        src: &Source<'_>,
        line: usize,
        tag: u64,
        tags: &[u64],
        target: &Target,
    ) -> Result<(), MeshError> {
        let mut n = [0u32; 3];
        for (slot, &t) in n.iter_mut().zip(tags) {
            *slot = self.node(src, line, tag, t)?;
        }
        match target {
            Target::Region(r) => {
                let [p0, p1, p2] = [self.xy(n[0]), self.xy(n[1]), self.xy(n[2])];
                let twice_area =
                    (p1[0] - p0[0]) * (p2[1] - p0[1]) - (p2[0] - p0[0]) * (p1[1] - p0[1]);
                let l2 = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
                let scale = l2(p0, p1).max(l2(p1, p2)).max(l2(p2, p0));
                if twice_area.abs() <= 1e-12 * scale || twice_area.is_nan() {
                    return Err(MeshError::ZeroArea {
                        file: src.file.to_string(),
                        line: line + 1,
                        element: tag,
                        twice_area,
                    });
                }
                if twice_area < 0.0 {
                    n.swap(1, 2);
                }
                self.triangles.push(n);
                self.triangle_region.push(*r);
            }
            Target::Unassigned => {}
            Target::Groups(groups) => {
                let is_line = tags.len() == 2;
                for &g in groups {
                    let list = if is_line {
                        &mut self.curves
                    } else {
                        &mut self.points
                    };
                    if let Some(group) = list.get_mut(g) {
                        group.items.push([n[0], n[1]]);
                        group.origin.push((line, tag));
                    }
                }
            }
        }
        Ok(())
    }

    fn finish(self, src: &Source<'_>, elements: &Section<'_>) -> Result<Mesh, MeshError> {
        let file = || src.file.to_string();
        if self.first_triangle_line.is_none() {
            return Err(MeshError::NoTriangles {
                file: file(),
                line: elements.header + 1,
            });
        }
        if let Some((line, entity, count)) = self.unassigned {
            return Err(if self.regions.is_empty() {
                MeshError::NoPhysicalSurface {
                    file: file(),
                    line: line + 1,
                }
            } else {
                MeshError::UnassignedTriangles {
                    file: file(),
                    line: line + 1,
                    entity,
                    count,
                }
            });
        }
        // Keep the nodes of triangles, renumbered in file order.
        const UNUSED: u32 = u32::MAX;
        let mut new_index = vec![UNUSED; self.coords.len()];
        for t in &self.triangles {
            for &v in t {
                if let Some(slot) = new_index.get_mut(v as usize) {
                    *slot = 0;
                }
            }
        }
        let mut coords = Vec::with_capacity(self.coords.len());
        for (slot, xy) in new_index.iter_mut().zip(&self.coords) {
            if *slot != UNUSED {
                *slot = coords.len() as u32;
                coords.push(*xy);
            }
        }
        let tag_of = |i: u32| -> u64 {
            self.tags
                .iter()
                .find(|(_, &(j, _))| j == i)
                .map_or(0, |(&t, _)| t)
        };
        let remap = |v: u32, group: &Group, k: usize| -> Result<usize, MeshError> {
            match new_index.get(v as usize) {
                Some(&n) if n != UNUSED => Ok(n as usize),
                _ => {
                    let (line, element) =
                        group.origin.get(k).copied().unwrap_or((elements.header, 0));
                    Err(MeshError::OrphanNode {
                        file: file(),
                        line: line + 1,
                        element,
                        node: tag_of(v),
                        group: group.name.clone(),
                    })
                }
            }
        };
        let triangles = self
            .triangles
            .iter()
            .map(|t| t.map(|v| new_index.get(v as usize).map_or(0, |&n| n as usize)))
            .collect();
        let mut curves = Vec::with_capacity(self.curves.len());
        for g in &self.curves {
            let mut edges = Vec::with_capacity(g.items.len());
            for (k, e) in g.items.iter().enumerate() {
                edges.push([remap(e[0], g, k)?, remap(e[1], g, k)?]);
            }
            curves.push(CurveGroup {
                name: g.name.clone(),
                edges,
            });
        }
        let mut points = Vec::with_capacity(self.points.len());
        for g in &self.points {
            let mut nodes = Vec::with_capacity(g.items.len());
            let mut seen = std::collections::HashSet::with_capacity(g.items.len());
            for (k, e) in g.items.iter().enumerate() {
                let n = remap(e[0], g, k)?;
                if seen.insert(n) {
                    nodes.push(n);
                }
            }
            points.push(PointGroup {
                name: g.name.clone(),
                nodes,
            });
        }
        Ok(Mesh {
            coords,
            triangles,
            triangle_region: self.triangle_region,
            regions: self.regions,
            curves,
            points,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two triangles on one surface, the bottom edge as a named curve, a named point; in MSH 4.1.
    const SQUARE: &str = "$MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
3
1 5 \"bottom edge\"
2 7 \"soft rock\"
0 9 \"corner\"
$EndPhysicalNames
$Entities
1 1 1 0
1 1 0 0 1 9
1 0 0 0 1 0 0 1 5 0
3 0 0 0 1 1 0 1 7 0
$EndEntities
$Nodes
2 4 10 40
0 1 0 1
20
1 0 0
2 3 1 3
10
30
40
0 0 0 0.1 0.2
1 1 0 0.3 0.4
0 1 0 0.5 0.6
$EndNodes
$Elements
3 4 1 4
0 1 15 1
1 20
1 1 1 1
2 10 20
2 3 2 2
3 10 20 30
4 10 30 40
$EndElements
";

    #[test]
    fn parses_a_small_41_file() {
        let m = parse_msh(SQUARE, "square.msh").unwrap();
        // File order of the nodes: 20, 10, 30, 40.
        assert_eq!(
            m.coords,
            vec![[1.0, 0.0], [0.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
        );
        assert_eq!(m.regions, vec!["soft rock"]);
        // 10 20 30 and 10 30 40 are both counter-clockwise already.
        assert_eq!(m.triangles, vec![[1, 0, 2], [1, 2, 3]]);
        assert_eq!(m.curves.len(), 1);
        assert_eq!(m.curves[0].name, "bottom edge");
        assert_eq!(m.curves[0].edges, vec![[1, 0]]);
        assert_eq!(m.points[0].name, "corner");
        assert_eq!(m.points[0].nodes, vec![0]);
    }

    #[test]
    fn tolerates_crlf_and_blank_lines() {
        let crlf = SQUARE
            .replace('\n', "\r\n")
            .replace("$EndNodes", "\r\n$EndNodes");
        assert_eq!(
            parse_msh(&crlf, "crlf.msh").unwrap(),
            parse_msh(SQUARE, "a").unwrap()
        );
    }

    #[test]
    fn parses_22_with_unnamed_groups() {
        let text = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 1 1 0\n4 0 1 0\n$EndNodes\n\
                    $Elements\n4\n1 15 2 3 1 1\n2 1 2 4 1 1 2\n3 2 2 6 1 1 2 3\n4 2 2 6 1 1 3 4\n$EndElements\n";
        let m = parse_msh(text, "v22.msh").unwrap();
        assert_eq!(m.regions, vec!["2:6"]);
        assert_eq!(m.curves[0].name, "1:4");
        assert_eq!(m.points[0].name, "0:3");
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn type_names() {
        assert_eq!(element_type_name(3), "4-node quadrangle");
        assert_eq!(element_type_name(9), "6-node second-order triangle");
        assert_eq!(element_type_name(999), "unknown type");
    }

    #[test]
    fn bad_physical_name_line() {
        let text = SQUARE.replace("2 7 \"soft rock\"", "2 7 soft rock");
        let e = parse_msh(&text, "q.msh").unwrap_err();
        assert!(matches!(e, MeshError::CountMismatch { line: 7, .. }), "{e}");
        let text = SQUARE.replace("2 7 \"soft rock\"", "2 7 \"soft rock");
        let e = parse_msh(&text, "q.msh").unwrap_err();
        assert!(matches!(e, MeshError::Malformed { line: 7, .. }), "{e}");
    }

    #[test]
    fn empty_and_headerless_text() {
        assert!(matches!(
            parse_msh("", "e.msh"),
            Err(MeshError::NotMsh { line: 1, .. })
        ));
        assert!(matches!(
            parse_msh("\n\n$MeshFormat\n", "e.msh"),
            Err(MeshError::Truncated {
                line: 3,
                opened: 3,
                ..
            })
        ));
    }
}
