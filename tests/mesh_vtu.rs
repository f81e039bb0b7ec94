//! VTU files read back by meshio (tests/meshio_check.py) for all three encodings (field, point and cell
//! data), and the PVD collection.
//!
//! Needs `python3` with meshio and numpy; without them the test fails and says `pip install meshio`.

use czfem::mesh::{insert_interfaces, read_msh, InsertRule, LacedMesh};
use czfem::output::pvd::{step_file_name, PvdWriter};
use czfem::output::vtu::{
    interface_quads, write_mesh_vtu, write_vtu_with_fields, CellArray, Encoding, FieldArray,
    PointArray, Values, VtuGrid,
};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn laced(file: &str, rule: InsertRule) -> LacedMesh {
    insert_interfaces(&read_msh(&root().join(file)).unwrap(), &rule).unwrap()
}

/// JSON rows of `components` values (2 padded to 3, as the writer does); NaN becomes null.
fn rows_f64(v: &[f64], components: usize) -> Value {
    let pad = components == 2;
    Value::Array(
        v.chunks(components)
            .map(|r| {
                let mut row: Vec<Value> = r
                    .iter()
                    .map(|&x| if x.is_nan() { Value::Null } else { json!(x) })
                    .collect();
                if pad {
                    row.push(json!(0.0));
                }
                Value::Array(row)
            })
            .collect(),
    )
}

fn rows_i32(v: &[i32], components: usize) -> Value {
    Value::Array(v.chunks(components).map(|r| json!(r)).collect())
}

fn expected_values(v: &Values, components: usize) -> Value {
    match v {
        Values::Float64(x) => rows_f64(x, components),
        Values::Int32(x) => rows_i32(x, components),
    }
}

fn dtype(v: &Values) -> &'static str {
    match v {
        Values::Float64(_) => "float64",
        Values::Int32(_) => "int32",
    }
}

/// The case file for meshio_check.py: what every one of `files` must contain.
fn case(
    files: &[PathBuf],
    grid: &VtuGrid<'_>,
    field_data: &[FieldArray],
    point_data: &[PointArray],
    cell_data: &[CellArray],
) -> Value {
    let (nt, nq) = (grid.triangles.len(), grid.quads.len());
    let mut fd = serde_json::Map::new();
    for a in field_data {
        fd.insert(
            a.name.clone(),
            json!({"dtype": dtype(&a.values), "values": expected_values(&a.values, 1)}),
        );
    }
    let mut pd = serde_json::Map::new();
    for a in point_data {
        pd.insert(
            a.name.clone(),
            json!({"dtype": dtype(&a.values), "values": expected_values(&a.values, a.components)}),
        );
    }
    let mut cd = serde_json::Map::new();
    for a in cell_data {
        let kind = a.triangles.as_ref().or(a.quads.as_ref()).unwrap();
        let c = a.components;
        // A missing block is filled in every written component (2 are written as 3).
        let wc = if c == 2 { 3 } else { c };
        let block = |v: &Option<Values>, n: usize| match (v, kind) {
            (Some(v), _) => expected_values(v, c),
            (None, Values::Float64(_)) => Value::Array(vec![json!(vec![Value::Null; wc]); n]),
            (None, Values::Int32(_)) => Value::Array(vec![json!(vec![-1; wc]); n]),
        };
        cd.insert(
            a.name.clone(),
            json!({"dtype": dtype(kind), "triangle": block(&a.triangles, nt), "quad": block(&a.quads, nq)}),
        );
    }
    json!({
        "files": files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>(),
        "points": grid.points.iter().map(|p| json!([p[0], p[1], 0.0])).collect::<Vec<_>>(),
        "cells": {"triangle": grid.triangles, "quad": grid.quads},
        "field_data": fd,
        "point_data": pd,
        "cell_data": cd,
    })
}

/// Runs tests/meshio_check.py on the case files; fails (never skips) without python3 or meshio.
fn meshio_check(cases: &[PathBuf]) {
    let script = root().join("tests/meshio_check.py");
    let out = match Command::new("python3").arg(&script).args(cases).output() {
        Ok(out) => out,
        Err(e) => panic!(
            "cannot run python3 ({e}): the VTU check needs Python 3 with meshio: install Python 3, then `pip install meshio`"
        ),
    };
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    match out.status.code() {
        Some(0) => println!("{stdout}"),
        Some(3) => panic!("meshio is missing: `pip install meshio`\n{stderr}"),
        _ => panic!("meshio read-back failed:\n{stdout}\n{stderr}"),
    }
}

fn write_all_encodings(
    dir: &Path,
    stem: &str,
    grid: &VtuGrid<'_>,
    field_data: &[FieldArray],
    point_data: &[PointArray],
    cell_data: &[CellArray],
) -> Vec<PathBuf> {
    [
        (Encoding::AppendedRaw, "raw"),
        (Encoding::Base64, "base64"),
        (Encoding::Ascii, "ascii"),
    ]
    .iter()
    .map(|(enc, tag)| {
        let p = dir.join(format!("{stem}_{tag}.vtu"));
        write_vtu_with_fields(&p, grid, field_data, point_data, cell_data, *enc).unwrap();
        p
    })
    .collect()
}

#[test]
fn meshio_reads_back_every_encoding() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = laced("tests/data/single_interface_h0.5.msh", InsertRule::All);
    let quads = interface_quads(&mesh);
    let grid = VtuGrid {
        points: &mesh.coords,
        triangles: &mesh.triangles,
        quads: &quads,
    };
    let np = mesh.coords.len();
    let (nt, nq) = (mesh.triangles.len(), quads.len());
    // Awkward floats: tiny, huge, negative zero, many digits.
    let disp: Vec<f64> = (0..2 * np)
        .map(|i| match i % 5 {
            0 => 1e-300 * (i as f64 + 1.0),
            1 => -0.0,
            2 => 1.0 / 3.0 + i as f64,
            3 => -7.25e12 * i as f64,
            _ => f64::MIN_POSITIVE,
        })
        .collect();
    let stress: Vec<f64> = (0..3 * np).map(|i| (i as f64).sqrt() * 1e6).collect();
    let point_data = [
        PointArray {
            name: "displacement".into(),
            components: 2,
            values: Values::Float64(disp),
        },
        PointArray {
            name: "vector3".into(),
            components: 3,
            values: Values::Float64(stress),
        },
        PointArray {
            name: "parent".into(),
            components: 1,
            values: Values::Int32(mesh.parent_node.iter().map(|&p| p as i32 - 3).collect()),
        },
    ];
    let cell_data = [
        CellArray::float(
            "sigma_xx",
            1,
            Some((0..nt).map(|t| -1.5e6 * t as f64).collect()),
            None,
        ),
        CellArray::float(
            "opening",
            1,
            None,
            Some((0..nq).map(|i| 1e-7 * i as f64).collect()),
        ),
        CellArray::float(
            "traction",
            2,
            None,
            Some((0..2 * nq).map(|i| i as f64 - 10.5).collect()),
        ),
        CellArray::float("both", 1, Some(vec![0.5; nt]), Some(vec![-0.25; nq])),
        CellArray::int(
            "region",
            1,
            Some(mesh.triangle_region.iter().map(|&r| r as i32).collect()),
            None,
        ),
        CellArray::int(
            "mode",
            1,
            None,
            Some((0..nq).map(|i| (i % 3) as i32 - 1).collect()),
        ),
    ];
    // The run writer's six fields: in raw appended data laid out in document order, meshio 5.3 read
    // `load_N` and `platen_disp_m` swapped (its re-encoded offset of one equals the raw offset of the other).
    let field_data = [
        FieldArray::int("step", &[17]),
        FieldArray::int("relaxation", &[1]),
        FieldArray::float("lambda", &[3808.946378379985]),
        FieldArray::float("load_N", &[-3808.946378379985]),
        FieldArray::float("platen_disp_m", &[-3.0438e-4]),
        FieldArray::float("monitor_m", &[5.467e-5]),
        FieldArray::float("pair", &[f64::NAN, 1e-300]),
    ];
    let files = write_all_encodings(
        dir.path(),
        "full",
        &grid,
        &field_data,
        &point_data,
        &cell_data,
    );
    let full = dir.path().join("full.json");
    std::fs::write(
        &full,
        case(&files, &grid, &field_data, &point_data, &cell_data).to_string(),
    )
    .unwrap();

    // The mesh writer (appended raw) with its own arrays.
    let mesh_file = dir.path().join("mesh.vtu");
    write_mesh_vtu(&mesh_file, &mesh).unwrap();
    let lengths: Vec<f64> = mesh
        .interfaces
        .iter()
        .map(|i| {
            let (a, b) = (mesh.coords[i.nodes[0]], mesh.coords[i.nodes[1]]);
            (b[0] - a[0]).hypot(b[1] - a[1])
        })
        .collect();
    assert!(
        lengths.iter().all(|&l| l > 0.2 && l < 0.8),
        "h = 0.5 mesh: {lengths:?}"
    );
    let mesh_arrays = [
        CellArray::int(
            "region",
            1,
            Some(mesh.triangle_region.iter().map(|&r| r as i32).collect()),
            None,
        ),
        CellArray::float("interface_length", 1, None, Some(lengths)),
        CellArray::int("cell_kind", 1, Some(vec![0; nt]), Some(vec![1; nq])),
    ];
    let mesh_points = [PointArray {
        name: "parent_node".into(),
        components: 1,
        values: Values::Int32(mesh.parent_node.iter().map(|&p| p as i32).collect()),
    }];
    let mesh_case = dir.path().join("mesh.json");
    std::fs::write(
        &mesh_case,
        case(&[mesh_file], &grid, &[], &mesh_points, &mesh_arrays).to_string(),
    )
    .unwrap();

    // A continuous mesh: no quad block at all.
    let plain = laced("meshes/single_interface.msh", InsertRule::None);
    let no_quads: Vec<[usize; 4]> = Vec::new();
    let grid2 = VtuGrid {
        points: &plain.coords,
        triangles: &plain.triangles,
        quads: &no_quads,
    };
    let cells2 = [CellArray::float(
        "sigma_yy",
        1,
        Some(vec![2.0; plain.triangles.len()]),
        None,
    )];
    let files2 = write_all_encodings(dir.path(), "plain", &grid2, &[], &[], &cells2);
    let plain_case = dir.path().join("plain.json");
    std::fs::write(
        &plain_case,
        case(&files2, &grid2, &[], &[], &cells2).to_string(),
    )
    .unwrap();

    meshio_check(&[full, mesh_case, plain_case]);
}

#[test]
fn the_check_detects_a_wrong_value() {
    // Guard against a checker that always passes: a case that disagrees with the file (a cell array and a
    // field array) must fail, naming both.
    let dir = tempfile::tempdir().unwrap();
    let mesh = laced("meshes/single_interface.msh", InsertRule::All);
    let quads = interface_quads(&mesh);
    let grid = VtuGrid {
        points: &mesh.coords,
        triangles: &mesh.triangles,
        quads: &quads,
    };
    let written = [CellArray::float(
        "damage",
        1,
        None,
        Some(vec![0.5; quads.len()]),
    )];
    let claimed = [CellArray::float(
        "damage",
        1,
        None,
        Some(vec![0.25; quads.len()]),
    )];
    let file = dir.path().join("d.vtu");
    write_vtu_with_fields(
        &file,
        &grid,
        &[FieldArray::int("step", &[3])],
        &[],
        &written,
        Encoding::AppendedRaw,
    )
    .unwrap();
    let c = dir.path().join("wrong.json");
    std::fs::write(
        &c,
        case(
            &[file],
            &grid,
            &[FieldArray::int("step", &[4])],
            &[],
            &claimed,
        )
        .to_string(),
    )
    .unwrap();
    let out = Command::new("python3")
        .arg(root().join("tests/meshio_check.py"))
        .arg(&c)
        .output()
        .expect("python3 is needed for the VTU checks: install it, then `pip install meshio`");
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("damage"), "{stderr}");
    assert!(stderr.contains("field data step"), "{stderr}");
}

#[test]
fn pvd_lists_steps_in_order() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("steps")).unwrap();
    let mesh = laced("meshes/single_interface.msh", InsertRule::All);
    let mut pvd = PvdWriter::new(&dir.path().join("result.pvd"));
    for step in 0..3 {
        let name = step_file_name(step);
        write_mesh_vtu(&dir.path().join(&name), &mesh).unwrap();
        pvd.add(step as f64 * 0.5, &name).unwrap();
    }
    pvd.write().unwrap();
    let text = std::fs::read_to_string(dir.path().join("result.pvd")).unwrap();
    let files: Vec<&str> = text
        .lines()
        .filter_map(|l| l.split("file=\"").nth(1))
        .map(|r| r.trim_end_matches("\"/>"))
        .collect();
    assert_eq!(
        files,
        [
            "steps/step_00000.vtu",
            "steps/step_00001.vtu",
            "steps/step_00002.vtu"
        ]
    );
    for f in files {
        assert!(dir.path().join(f).is_file());
    }
    // Nothing but the results: no temporary files left behind.
    let names: Vec<String> = std::fs::read_dir(dir.path().join("steps"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 3, "{names:?}");
}
