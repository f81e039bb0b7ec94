//! VTU (VTK XML UnstructuredGrid) writer for meshes of triangles and interface quads.
//!
//! Layout: one piece with two cell blocks, all triangles (VTK type 5) first, then all quads (VTK type 9;
//! an interface is written as `[a1, a2, b2, b1]`). Points are written with three components (z = 0);
//! point and cell arrays with two components (vectors in the plane) are padded to three with 0, so that
//! `displacement` is a 3-vector as ParaView expects. Readers such as meshio split the cell data per block,
//! so every cell array exists on both blocks: a block the caller leaves out is filled with NaN (Float64)
//! or −1 (Int32).
//!
//! Field data ([`FieldArray`], [`write_vtu_with_fields`]): one-component arrays of the whole dataset in
//! `<FieldData>` ahead of the piece, with their `NumberOfTuples`.
//!
//! Encodings ([`Encoding`]): appended raw binary (default: smallest and fastest), inline base64, or ASCII.
//! Binary data are little-endian with a `UInt64` byte-count header per array (`header_type="UInt64"`).
//! ASCII numbers are written in the shortest form that reads back to the same `f64`.
//!
//! Files are written atomically ([`super::atomic`]).

use super::atomic::{write_atomic, OutputError};
use crate::mesh::LacedMesh;
use base64::engine::general_purpose::STANDARD;
use std::io::{self, Write};
use std::path::Path;

/// How the data arrays are stored.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Encoding {
    /// `<AppendedData encoding="raw">`: binary after the XML.
    #[default]
    AppendedRaw,
    /// Inline base64 (`format="binary"`).
    Base64,
    /// Inline text (`format="ascii"`).
    Ascii,
}

/// The geometry: points (m) and the two cell blocks (indices into `points`).
#[derive(Clone, Copy, Debug)]
pub struct VtuGrid<'a> {
    pub points: &'a [[f64; 2]],
    pub triangles: &'a [[usize; 3]],
    pub quads: &'a [[usize; 4]],
}

/// Values of a data array, component-interleaved (`[x0, y0, x1, y1, ...]`).
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    Float64(Vec<f64>),
    Int32(Vec<i32>),
}

impl Values {
    fn len(&self) -> usize {
        match self {
            Values::Float64(v) => v.len(),
            Values::Int32(v) => v.len(),
        }
    }
    fn is_int(&self) -> bool {
        matches!(self, Values::Int32(_))
    }
}

/// A point data array: `values.len() == points × components`.
#[derive(Clone, Debug, PartialEq)]
pub struct PointArray {
    pub name: String,
    pub components: usize,
    pub values: Values,
}

/// A cell data array given per block; a missing block is filled with NaN (Float64) or −1 (Int32).
#[derive(Clone, Debug, PartialEq)]
pub struct CellArray {
    pub name: String,
    pub components: usize,
    /// `triangles × components` values, or `None`.
    pub triangles: Option<Values>,
    /// `quads × components` values, or `None`.
    pub quads: Option<Values>,
}

impl CellArray {
    /// A Float64 cell array.
    pub fn float(
        name: &str,
        components: usize,
        triangles: Option<Vec<f64>>,
        quads: Option<Vec<f64>>,
    ) -> Self {
        CellArray {
            name: name.to_string(),
            components,
            triangles: triangles.map(Values::Float64),
            quads: quads.map(Values::Float64),
        }
    }

    /// An Int32 cell array.
    pub fn int(
        name: &str,
        components: usize,
        triangles: Option<Vec<i32>>,
        quads: Option<Vec<i32>>,
    ) -> Self {
        CellArray {
            name: name.to_string(),
            components,
            triangles: triangles.map(Values::Int32),
            quads: quads.map(Values::Int32),
        }
    }
}

/// A field data array: values of the whole dataset, not of points or cells (the step, the load, …), one
/// component, written in `<FieldData>` ahead of the piece. ParaView lists them under "Field Data"; meshio
/// reads them into `field_data`.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldArray {
    pub name: String,
    pub values: Values,
}

impl FieldArray {
    /// A Float64 field array.
    pub fn float(name: &str, values: &[f64]) -> Self {
        FieldArray {
            name: name.to_string(),
            values: Values::Float64(values.to_vec()),
        }
    }

    /// An Int32 field array.
    pub fn int(name: &str, values: &[i32]) -> Self {
        FieldArray {
            name: name.to_string(),
            values: Values::Int32(values.to_vec()),
        }
    }
}

/// VTK cell type of a linear triangle.
pub const VTK_TRIANGLE: u8 = 5;
/// VTK cell type of a linear quadrilateral.
pub const VTK_QUAD: u8 = 9;

/// Interfaces of `mesh` as quads `[a1, a2, b2, b1]`.
pub fn interface_quads(mesh: &LacedMesh) -> Vec<[usize; 4]> {
    mesh.interfaces
        .iter()
        .map(|i| {
            let [a1, a2, b1, b2] = i.nodes;
            [a1, a2, b2, b1]
        })
        .collect()
}

/// Writes the laced mesh alone (appended raw encoding): point data `parent_node` (original node of every
/// copy); cell data `region` (triangles; −1 on quads), `interface_length` (m, quads; NaN on triangles) and
/// `cell_kind` (0 triangle, 1 interface).
pub fn write_mesh_vtu(path: &Path, mesh: &LacedMesh) -> Result<(), OutputError> {
    write_mesh_vtu_with(path, mesh, Encoding::AppendedRaw)
}

/// [`write_mesh_vtu`] with a chosen encoding.
pub fn write_mesh_vtu_with(
    path: &Path,
    mesh: &LacedMesh,
    encoding: Encoding,
) -> Result<(), OutputError> {
    let to_i32 = |what: &str, v: usize| {
        i32::try_from(v).map_err(|_| OutputError::Invalid {
            path: path.to_path_buf(),
            message: format!("{what} {v} does not fit an Int32 array"),
        })
    };
    let quads = interface_quads(mesh);
    let parent = mesh
        .parent_node
        .iter()
        .map(|&p| to_i32("node", p))
        .collect::<Result<Vec<i32>, _>>()?;
    let region = mesh
        .triangle_region
        .iter()
        .map(|&r| to_i32("region", r))
        .collect::<Result<Vec<i32>, _>>()?;
    let xy = |i: usize| mesh.coords.get(i).copied().unwrap_or([f64::NAN; 2]);
    let length: Vec<f64> = mesh
        .interfaces
        .iter()
        .map(|i| {
            let (a, b) = (xy(i.nodes[0]), xy(i.nodes[1]));
            (b[0] - a[0]).hypot(b[1] - a[1])
        })
        .collect();
    let grid = VtuGrid {
        points: &mesh.coords,
        triangles: &mesh.triangles,
        quads: &quads,
    };
    let points = [PointArray {
        name: "parent_node".into(),
        components: 1,
        values: Values::Int32(parent),
    }];
    let cells = [
        CellArray::int("region", 1, Some(region), None),
        CellArray::float("interface_length", 1, None, Some(length)),
        CellArray::int(
            "cell_kind",
            1,
            Some(vec![0; mesh.triangles.len()]),
            Some(vec![1; quads.len()]),
        ),
    ];
    write_vtu(path, &grid, &points, &cells, encoding)
}

/// One scalar of a data array.
#[derive(Clone, Copy)]
enum Scalar {
    F64(f64),
    I64(i64),
    I32(i32),
    U8(u8),
}

impl Scalar {
    fn write_le(self, w: &mut dyn Write) -> io::Result<()> {
        match self {
            Scalar::F64(x) => w.write_all(&x.to_le_bytes()),
            Scalar::I64(x) => w.write_all(&x.to_le_bytes()),
            Scalar::I32(x) => w.write_all(&x.to_le_bytes()),
            Scalar::U8(x) => w.write_all(&[x]),
        }
    }

    fn write_ascii(self, w: &mut dyn Write) -> io::Result<()> {
        match self {
            Scalar::F64(x) => write_f64_ascii(w, x),
            Scalar::I64(x) => write!(w, "{x}"),
            Scalar::I32(x) => write!(w, "{x}"),
            Scalar::U8(x) => write!(w, "{x}"),
        }
    }
}

/// Shortest round-trip text of `x`, in exponent form when plain digits would be long.
fn write_f64_ascii(w: &mut dyn Write, x: f64) -> io::Result<()> {
    if x.is_nan() {
        w.write_all(b"nan")
    } else if x.is_infinite() {
        w.write_all(if x > 0.0 { b"inf" } else { b"-inf" })
    } else if x == 0.0 || (1e-4..1e15).contains(&x.abs()) {
        write!(w, "{x}")
    } else {
        write!(w, "{x:e}")
    }
}

/// A data array ready to be written.
struct Array<'a> {
    name: Option<String>,
    vtk_type: &'static str,
    size: usize,
    components: usize,
    /// `NumberOfTuples` of a field data array (written only for those).
    tuples: Option<usize>,
    count: usize,
    values: Box<dyn Iterator<Item = Scalar> + 'a>,
}

/// VTK type name and byte size of a data array's values: Int32 or Float64.
fn value_type(int: bool) -> (&'static str, usize) {
    if int {
        ("Int32", 4)
    } else {
        ("Float64", 8)
    }
}

/// Values of `v` with `c` components, padded to 3 when `c == 2`.
fn padded<'a>(v: &'a Values, c: usize) -> Box<dyn Iterator<Item = Scalar> + 'a> {
    match (v, c) {
        (Values::Float64(x), 2) => Box::new(
            x.chunks_exact(2)
                .flat_map(|p| [Scalar::F64(p[0]), Scalar::F64(p[1]), Scalar::F64(0.0)]),
        ),
        (Values::Int32(x), 2) => Box::new(
            x.chunks_exact(2)
                .flat_map(|p| [Scalar::I32(p[0]), Scalar::I32(p[1]), Scalar::I32(0)]),
        ),
        (Values::Float64(x), _) => Box::new(x.iter().map(|&a| Scalar::F64(a))),
        (Values::Int32(x), _) => Box::new(x.iter().map(|&a| Scalar::I32(a))),
    }
}

fn written_components(c: usize) -> usize {
    if c == 2 {
        3
    } else {
        c
    }
}

/// Writes a VTU file: `grid`, point data and cell data, with the chosen encoding.
///
/// Errors: arrays of the wrong length, cells referring to missing points, arrays without components or
/// without any block, mixed Float64/Int32 blocks, and I/O failures.
pub fn write_vtu(
    path: &Path,
    grid: &VtuGrid<'_>,
    point_data: &[PointArray],
    cell_data: &[CellArray],
    encoding: Encoding,
) -> Result<(), OutputError> {
    write_vtu_with_fields(path, grid, &[], point_data, cell_data, encoding)
}

/// [`write_vtu`] with field data: arrays of the whole dataset (`<FieldData>`, before the piece).
pub fn write_vtu_with_fields(
    path: &Path,
    grid: &VtuGrid<'_>,
    field_data: &[FieldArray],
    point_data: &[PointArray],
    cell_data: &[CellArray],
    encoding: Encoding,
) -> Result<(), OutputError> {
    check_cells(path, grid)?;
    let doc = Document {
        points: grid.points.len(),
        cells: grid.triangles.len() + grid.quads.len(),
        field: field_arrays(path, field_data)?,
        point: point_arrays(path, grid.points.len(), point_data)?,
        cell: cell_arrays(path, grid, cell_data)?,
        geometry: geometry_arrays(grid),
    };
    write_atomic(path, move |w| doc.write(w, encoding))
}

/// Every cell refers to an existing point.
fn check_cells(path: &Path, grid: &VtuGrid<'_>) -> Result<(), OutputError> {
    let np = grid.points.len();
    let check_index = |block: &'static str, cell: usize, nodes: &[usize]| match nodes
        .iter()
        .find(|&&i| i >= np)
    {
        Some(&index) => Err(OutputError::CellIndex {
            path: path.to_path_buf(),
            block,
            cell,
            index,
            points: np,
        }),
        None => Ok(()),
    };
    for (c, t) in grid.triangles.iter().enumerate() {
        check_index("triangle", c, t)?;
    }
    for (c, q) in grid.quads.iter().enumerate() {
        check_index("quad", c, q)?;
    }
    Ok(())
}

fn invalid(path: &Path, message: String) -> OutputError {
    OutputError::Invalid {
        path: path.to_path_buf(),
        message,
    }
}

/// `found` values where `expected` are needed is an error naming the array and its block.
fn check_len(
    path: &Path,
    array: &str,
    block: &'static str,
    expected: usize,
    found: usize,
) -> Result<(), OutputError> {
    if expected == found {
        Ok(())
    } else {
        Err(OutputError::ArrayLength {
            path: path.to_path_buf(),
            array: array.to_string(),
            block,
            expected,
            found,
        })
    }
}

fn field_arrays<'a>(
    path: &Path,
    field_data: &'a [FieldArray],
) -> Result<Vec<Array<'a>>, OutputError> {
    let mut arrays = Vec::with_capacity(field_data.len());
    for a in field_data {
        let n = a.values.len();
        if n == 0 {
            return Err(invalid(
                path,
                format!("field array \"{}\" has no values", a.name),
            ));
        }
        let (vtk_type, size) = value_type(a.values.is_int());
        arrays.push(Array {
            name: Some(a.name.clone()),
            vtk_type,
            size,
            components: 1,
            tuples: Some(n),
            count: n,
            values: padded(&a.values, 1),
        });
    }
    Ok(arrays)
}

fn point_arrays<'a>(
    path: &Path,
    np: usize,
    point_data: &'a [PointArray],
) -> Result<Vec<Array<'a>>, OutputError> {
    let mut arrays = Vec::with_capacity(point_data.len());
    for a in point_data {
        if a.components == 0 {
            return Err(invalid(
                path,
                format!("point array \"{}\" has 0 components", a.name),
            ));
        }
        check_len(path, &a.name, "points", np * a.components, a.values.len())?;
        let (vtk_type, size) = value_type(a.values.is_int());
        arrays.push(Array {
            name: Some(a.name.clone()),
            vtk_type,
            size,
            components: written_components(a.components),
            tuples: None,
            count: np * written_components(a.components),
            values: padded(&a.values, a.components),
        });
    }
    Ok(arrays)
}

fn cell_arrays<'a>(
    path: &Path,
    grid: &VtuGrid<'_>,
    cell_data: &'a [CellArray],
) -> Result<Vec<Array<'a>>, OutputError> {
    let (nt, nq) = (grid.triangles.len(), grid.quads.len());
    let mut arrays = Vec::with_capacity(cell_data.len());
    for a in cell_data {
        let c = a.components;
        if c == 0 {
            return Err(invalid(
                path,
                format!("cell array \"{}\" has 0 components", a.name),
            ));
        }
        let int = match (&a.triangles, &a.quads) {
            (None, None) => {
                return Err(invalid(
                    path,
                    format!("cell array \"{}\" has no values", a.name),
                ))
            }
            (Some(t), Some(q)) if t.is_int() != q.is_int() => {
                return Err(invalid(
                    path,
                    format!("cell array \"{}\" mixes Float64 and Int32 blocks", a.name),
                ))
            }
            (Some(v), _) | (None, Some(v)) => v.is_int(),
        };
        if let Some(t) = &a.triangles {
            check_len(path, &a.name, "triangles", nt * c, t.len())?;
        }
        if let Some(q) = &a.quads {
            check_len(path, &a.name, "quads", nq * c, q.len())?;
        }
        let wc = written_components(c);
        let fill = |n: usize| -> Box<dyn Iterator<Item = Scalar>> {
            let s = if int {
                Scalar::I32(-1)
            } else {
                Scalar::F64(f64::NAN)
            };
            Box::new(std::iter::repeat_n(s, n * wc))
        };
        let tri = a
            .triangles
            .as_ref()
            .map_or_else(|| fill(nt), |v| padded(v, c));
        let quad = a.quads.as_ref().map_or_else(|| fill(nq), |v| padded(v, c));
        let (vtk_type, size) = value_type(int);
        arrays.push(Array {
            name: Some(a.name.clone()),
            vtk_type,
            size,
            components: wc,
            tuples: None,
            count: (nt + nq) * wc,
            values: Box::new(tri.chain(quad)),
        });
    }
    Ok(arrays)
}

/// The points and the three arrays of the cells: connectivity, offsets, types.
fn geometry_arrays<'a>(grid: &VtuGrid<'a>) -> [Array<'a>; 4] {
    let (np, nt, nq) = (grid.points.len(), grid.triangles.len(), grid.quads.len());
    let points = Array {
        name: None,
        vtk_type: "Float64",
        size: 8,
        components: 3,
        tuples: None,
        count: 3 * np,
        values: Box::new(
            grid.points
                .iter()
                .flat_map(|p| [Scalar::F64(p[0]), Scalar::F64(p[1]), Scalar::F64(0.0)]),
        ),
    };
    let as_i64 = |i: usize| Scalar::I64(i as i64);
    let connectivity = Array {
        name: Some("connectivity".into()),
        vtk_type: "Int64",
        size: 8,
        components: 1,
        tuples: None,
        count: 3 * nt + 4 * nq,
        values: Box::new(
            grid.triangles
                .iter()
                .flat_map(move |t| t.map(as_i64))
                .chain(grid.quads.iter().flat_map(move |q| q.map(as_i64))),
        ),
    };
    let offsets = Array {
        name: Some("offsets".into()),
        vtk_type: "Int64",
        size: 8,
        components: 1,
        tuples: None,
        count: nt + nq,
        values: Box::new(
            (1..=nt)
                .map(|i| 3 * i)
                .chain((1..=nq).map(move |i| 3 * nt + 4 * i))
                .map(as_i64),
        ),
    };
    let types = Array {
        name: Some("types".into()),
        vtk_type: "UInt8",
        size: 1,
        components: 1,
        tuples: None,
        count: nt + nq,
        values: Box::new(
            std::iter::repeat_n(Scalar::U8(VTK_TRIANGLE), nt)
                .chain(std::iter::repeat_n(Scalar::U8(VTK_QUAD), nq)),
        ),
    };
    [points, connectivity, offsets, types]
}

/// The checked arrays of one VTU file, in document order.
struct Document<'a> {
    points: usize,
    cells: usize,
    field: Vec<Array<'a>>,
    point: Vec<Array<'a>>,
    cell: Vec<Array<'a>>,
    /// Points, connectivity, offsets, types.
    geometry: [Array<'a>; 4],
}

impl<'a> Document<'a> {
    fn write(self, w: &mut dyn Write, encoding: Encoding) -> io::Result<()> {
        // The appended block holds the arrays in reverse document order (the last declared array at offset
        // 0). Readers go by the offsets, so the order is free; this one is what meshio (5.3) needs: it
        // re-encodes raw data array by array and looks up each array by its offset among the offsets it has
        // already rewritten, which in document order would take a rewritten offset for a later raw one and
        // swap values.
        let mut end: usize = self
            .field
            .iter()
            .chain(&self.point)
            .chain(&self.cell)
            .chain(&self.geometry)
            .map(Array::appended_bytes)
            .sum();
        let mut appended: Vec<Array<'a>> = Vec::new();
        let mut emit = |w: &mut dyn Write, a, indent| {
            emit_array(w, a, indent, encoding, &mut end, &mut appended)
        };
        writeln!(w, "<?xml version=\"1.0\"?>")?;
        writeln!(
            w,
            "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
        )?;
        writeln!(w, "  <UnstructuredGrid>")?;
        if !self.field.is_empty() {
            writeln!(w, "    <FieldData>")?;
            for a in self.field {
                emit(w, a, "      ")?;
            }
            writeln!(w, "    </FieldData>")?;
        }
        writeln!(
            w,
            "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
            self.points, self.cells
        )?;
        writeln!(w, "      <PointData>")?;
        for a in self.point {
            emit(w, a, "        ")?;
        }
        writeln!(w, "      </PointData>")?;
        writeln!(w, "      <CellData>")?;
        for a in self.cell {
            emit(w, a, "        ")?;
        }
        writeln!(w, "      </CellData>")?;
        let [points, connectivity, offsets, types] = self.geometry;
        writeln!(w, "      <Points>")?;
        emit(w, points, "        ")?;
        writeln!(w, "      </Points>")?;
        writeln!(w, "      <Cells>")?;
        emit(w, connectivity, "        ")?;
        emit(w, offsets, "        ")?;
        emit(w, types, "        ")?;
        writeln!(w, "      </Cells>")?;
        writeln!(w, "    </Piece>")?;
        writeln!(w, "  </UnstructuredGrid>")?;
        if encoding == Encoding::AppendedRaw {
            writeln!(w, "  <AppendedData encoding=\"raw\">")?;
            write!(w, "   _")?;
            for a in appended.into_iter().rev() {
                write_binary(w, a)?;
            }
            writeln!(w, "\n  </AppendedData>")?;
        }
        writeln!(w, "</VTKFile>")?;
        Ok(())
    }
}

/// Writes the `<DataArray>` element of `a`; for the appended encoding only the element, with its offset,
/// and `a` is queued in `appended`. `end` is where `a`'s bytes end in the appended block (the arrays are
/// laid out backwards from the block's end); it moves to where they start.
fn emit_array<'a>(
    w: &mut dyn Write,
    a: Array<'a>,
    indent: &str,
    encoding: Encoding,
    end: &mut usize,
    appended: &mut Vec<Array<'a>>,
) -> io::Result<()> {
    write!(w, "{indent}<DataArray type=\"{}\"", a.vtk_type)?;
    if let Some(n) = &a.name {
        write!(w, " Name=\"{}\"", xml_escape(n))?;
    }
    write!(w, " NumberOfComponents=\"{}\"", a.components)?;
    if let Some(n) = a.tuples {
        write!(w, " NumberOfTuples=\"{n}\"")?;
    }
    match encoding {
        Encoding::AppendedRaw => {
            *end -= a.appended_bytes();
            writeln!(w, " format=\"appended\" offset=\"{end}\"/>")?;
            appended.push(a);
        }
        Encoding::Base64 => {
            write!(w, " format=\"binary\">\n{indent}  ")?;
            {
                let mut enc = base64::write::EncoderWriter::new(&mut *w, &STANDARD);
                write_binary(&mut enc, a)?;
                enc.finish()?;
            }
            writeln!(w, "\n{indent}</DataArray>")?;
        }
        Encoding::Ascii => {
            write!(w, " format=\"ascii\">\n{indent}  ")?;
            for (k, s) in a.values.enumerate() {
                if k > 0 && k % 12 == 0 {
                    write!(w, "\n{indent}  ")?;
                } else if k > 0 {
                    w.write_all(b" ")?;
                }
                s.write_ascii(w)?;
            }
            writeln!(w, "\n{indent}</DataArray>")?;
        }
    }
    Ok(())
}

impl Array<'_> {
    /// Bytes in the appended block: the UInt64 byte count and the values.
    fn appended_bytes(&self) -> usize {
        8 + self.count * self.size
    }
}

/// UInt64 byte count, then the little-endian values.
fn write_binary(w: &mut dyn Write, a: Array<'_>) -> io::Result<()> {
    let bytes = (a.count * a.size) as u64;
    w.write_all(&bytes.to_le_bytes())?;
    let mut n = 0usize;
    for s in a.values {
        s.write_le(w)?;
        n += 1;
    }
    if n != a.count {
        return Err(io::Error::other(format!(
            "internal: array {:?} produced {n} values, expected {}",
            a.name, a.count
        )));
    }
    Ok(())
}

fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    type GridData = (Vec<[f64; 2]>, Vec<[usize; 3]>, Vec<[usize; 4]>);

    fn grid_data() -> GridData {
        (
            vec![
                [0.0, 0.0],
                [1.0, 0.0],
                [0.0, 1.0],
                [1.0, 0.0],
                [1.0, 1.0],
                [0.0, 1.0],
            ],
            vec![[0, 1, 2], [3, 4, 5]],
            vec![[1, 2, 5, 3]],
        )
    }

    fn grid_of(data: &GridData) -> VtuGrid<'_> {
        VtuGrid {
            points: &data.0,
            triangles: &data.1,
            quads: &data.2,
        }
    }

    #[test]
    fn ascii_float_format_round_trips() {
        for x in [
            0.0,
            -0.0,
            1.0,
            0.1,
            1e-300,
            -2.5e-7,
            123456.789,
            1e20,
            f64::MIN_POSITIVE,
            f64::MAX,
        ] {
            let mut buf = Vec::new();
            write_f64_ascii(&mut buf, x).unwrap();
            let s = String::from_utf8(buf).unwrap();
            assert_eq!(s.parse::<f64>().unwrap(), x, "{s}");
            assert!(s.len() < 26, "{s}");
        }
    }

    #[test]
    fn raw_appended_layout() {
        let data = grid_data();
        let grid = grid_of(&data);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("g.vtu");
        let cells = [CellArray::float("opening", 1, None, Some(vec![2.5]))];
        write_vtu(&path, &grid, &[], &cells, Encoding::AppendedRaw).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let start = bytes.windows(2).position(|w| w == b"\n ").unwrap();
        let head = String::from_utf8_lossy(&bytes[..start]);
        assert!(head.contains("header_type=\"UInt64\""));
        let marker = bytes.windows(4).position(|w| w == b"   _").unwrap() + 4;
        let close = bytes
            .windows(17)
            .position(|w| w == b"\n  </AppendedData")
            .unwrap();
        let text = String::from_utf8_lossy(&bytes);
        // Reverse document order: the cell types (declared last; 3 cells of UInt8) start the block, the first
        // declared array, "opening" (3 cells of Float64: 24 bytes after its 24u64 count), ends it.
        assert!(text
            .contains("Name=\"types\" NumberOfComponents=\"1\" format=\"appended\" offset=\"0\""));
        assert_eq!(&bytes[marker..marker + 8], &3u64.to_le_bytes());
        let opening = marker + (close - marker - 32);
        assert!(text.contains(&format!(
            "Name=\"opening\" NumberOfComponents=\"1\" format=\"appended\" offset=\"{}\"",
            opening - marker
        )));
        assert_eq!(&bytes[opening..opening + 8], &24u64.to_le_bytes());
        let v0 = f64::from_le_bytes(bytes[opening + 8..opening + 16].try_into().unwrap());
        let v2 = f64::from_le_bytes(bytes[opening + 24..opening + 32].try_into().unwrap());
        assert!(v0.is_nan());
        assert_eq!(v2, 2.5);
        assert!(text.trim_end().ends_with("</AppendedData>\n</VTKFile>"));
    }

    #[test]
    fn rejects_bad_input() {
        let data = grid_data();
        let p = &data.0;
        let t = &data.1;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.vtu");
        let grid = grid_of(&data);
        let short = [PointArray {
            name: "displacement".into(),
            components: 2,
            values: Values::Float64(vec![0.0; 11]),
        }];
        let e = write_vtu(&path, &grid, &short, &[], Encoding::Ascii).unwrap_err();
        assert!(
            matches!(
                e,
                OutputError::ArrayLength {
                    expected: 12,
                    found: 11,
                    ..
                }
            ),
            "{e}"
        );
        let mixed = [CellArray {
            name: "m".into(),
            components: 1,
            triangles: Some(Values::Int32(vec![0, 0])),
            quads: Some(Values::Float64(vec![0.0])),
        }];
        assert!(matches!(
            write_vtu(&path, &grid, &[], &mixed, Encoding::Ascii),
            Err(OutputError::Invalid { .. })
        ));
        let bad_quads = [[0, 1, 2, 6]];
        let grid2 = VtuGrid {
            points: p,
            triangles: t,
            quads: &bad_quads,
        };
        assert!(matches!(
            write_vtu(&path, &grid2, &[], &[], Encoding::Base64),
            Err(OutputError::CellIndex {
                index: 6,
                points: 6,
                ..
            })
        ));
        let empty = [FieldArray::float("load_N", &[])];
        assert!(matches!(
            write_vtu_with_fields(&path, &grid, &empty, &[], &[], Encoding::Ascii),
            Err(OutputError::Invalid { .. })
        ));
        assert!(!path.exists());
    }

    #[test]
    fn field_data_precede_the_piece_with_their_tuple_count() {
        let data = grid_data();
        let grid = grid_of(&data);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.vtu");
        let fields = [
            FieldArray::int("step", &[7]),
            FieldArray::float("pair", &[0.5, -2.0]),
        ];
        write_vtu_with_fields(&path, &grid, &fields, &[], &[], Encoding::Ascii).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let (field, piece) = (
            text.find("<FieldData>").unwrap(),
            text.find("<Piece").unwrap(),
        );
        assert!(field < piece, "{text}");
        assert!(text.contains(
            "<DataArray type=\"Int32\" Name=\"step\" NumberOfComponents=\"1\" NumberOfTuples=\"1\" format=\"ascii\">\n        7\n"
        ), "{text}");
        assert!(
            text.contains("NumberOfTuples=\"2\" format=\"ascii\">\n        0.5 -2\n"),
            "{text}"
        );
        // Without field data there is no FieldData element.
        write_vtu(&path, &grid, &[], &[], Encoding::Ascii).unwrap();
        assert!(!std::fs::read_to_string(&path)
            .unwrap()
            .contains("FieldData"));
    }

    #[test]
    fn names_are_escaped() {
        assert_eq!(xml_escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}
