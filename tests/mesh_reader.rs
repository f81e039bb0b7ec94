//! MSH reader: the committed meshes, a 2.2/4.1 comparison, and the corpus of malformed files.

use czfem::mesh::{parse_msh, read_msh, Mesh, MeshError};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Counts straight from the file, independently of the reader: nodes declared in `$Nodes`, and the number of
/// elements of each type (1 line, 2 triangle, 15 point) summed over the `$Elements` blocks (MSH 4.1).
fn independent_counts(text: &str) -> (usize, usize, usize, usize) {
    let lines: Vec<&str> = text.lines().map(str::trim).collect();
    let at = |name: &str| lines.iter().position(|l| *l == name).unwrap();
    let nodes: usize = lines[at("$Nodes") + 1]
        .split_whitespace()
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    let e = at("$Elements");
    let blocks: usize = lines[e + 1]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let (mut lin, mut tri, mut pts) = (0, 0, 0);
    let mut i = e + 2;
    for _ in 0..blocks {
        let f: Vec<usize> = lines[i]
            .split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect();
        match f[2] {
            1 => lin += f[3],
            2 => tri += f[3],
            15 => pts += f[3],
            other => panic!("unexpected element type {other}"),
        }
        i += 1 + f[3];
    }
    (nodes, tri, lin, pts)
}

fn twice_area(m: &Mesh, t: [usize; 3]) -> f64 {
    let [a, b, c] = t.map(|i| m.coords[i]);
    (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])
}

fn names<T>(groups: &[T], f: impl Fn(&T) -> &str) -> Vec<String> {
    groups.iter().map(|g| f(g).to_string()).collect()
}

fn check_committed(file: &str, regions: &[&str], curves: &[&str], points: &[&str]) -> Mesh {
    let path = root().join("meshes").join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    let mesh = read_msh(&path).unwrap();
    let (nodes, tri, lin, pts) = independent_counts(&text);
    // Every node gmsh wrote belongs to a triangle in these meshes, so none is dropped.
    assert_eq!(mesh.coords.len(), nodes, "{file}: nodes");
    assert_eq!(mesh.triangles.len(), tri, "{file}: triangles");
    // Each curve/point entity belongs to exactly one physical group in our .geo files.
    assert_eq!(
        mesh.curves.iter().map(|c| c.edges.len()).sum::<usize>(),
        lin,
        "{file}: lines"
    );
    assert_eq!(
        mesh.points.iter().map(|p| p.nodes.len()).sum::<usize>(),
        pts,
        "{file}: points"
    );
    let mut got = names(&mesh.regions, |s| s.as_str());
    got.sort();
    assert_eq!(got, regions, "{file}: regions");
    let mut got = names(&mesh.curves, |c| c.name.as_str());
    got.sort();
    assert_eq!(got, curves, "{file}: curves");
    let mut got = names(&mesh.points, |p| p.name.as_str());
    got.sort();
    assert_eq!(got, points, "{file}: points");
    assert_eq!(mesh.triangle_region.len(), mesh.triangles.len());
    for &t in &mesh.triangles {
        assert!(
            twice_area(&mesh, t) > 0.0,
            "{file}: triangle {t:?} not counter-clockwise"
        );
    }
    mesh
}

#[test]
fn brazilian_disc_parses() {
    let m = check_committed(
        "brazilian_disc.msh",
        &["rock"],
        &["bottom_jaw", "free", "top_jaw"],
        &["bottom", "left", "right", "top"],
    );
    // Every node lies in the disc of radius 25 mm.
    let r = 25e-3;
    assert!(m
        .coords
        .iter()
        .all(|p| p[0].hypot(p[1]) <= r * (1.0 + 1e-12)));
    // The physical points sit where the .geo puts them.
    let at = |name: &str| m.coords[m.points.iter().find(|p| p.name == name).unwrap().nodes[0]];
    assert_eq!(at("top"), [0.0, r]);
    assert_eq!(at("left"), [-r, 0.0]);
    // Jaw arcs: ±6° around the poles.
    let jaw = m.curves.iter().find(|c| c.name == "top_jaw").unwrap();
    for e in &jaw.edges {
        for &v in e {
            let p = m.coords[v];
            assert!(p[1] >= r * (6f64.to_radians()).cos() * (1.0 - 1e-12));
        }
    }
}

#[test]
fn ucs_specimen_parses() {
    let m = check_committed(
        "ucs_specimen.msh",
        &["rock"],
        &["bottom", "left", "right", "top"],
        &["bottom_centre", "left_mid", "right_mid"],
    );
    let top = m.curves.iter().find(|c| c.name == "top").unwrap();
    assert!(top.edges.iter().flatten().all(|&v| m.coords[v][1] == 0.1));
    let len: f64 = top
        .edges
        .iter()
        .map(|e| (m.coords[e[1]][0] - m.coords[e[0]][0]).abs())
        .sum();
    assert!((len - 0.05).abs() < 1e-12, "top length {len}");
}

#[test]
fn single_interface_parses() {
    let m = check_committed(
        "single_interface.msh",
        &["left_block", "right_block"],
        &[
            "bottom_face",
            "interface",
            "left_face",
            "right_face",
            "top_face",
        ],
        &["far_corner", "origin"],
    );
    // h = 1: one cell of two triangles per block.
    assert_eq!((m.coords.len(), m.triangles.len()), (6, 4));
    let iface = m.curves.iter().find(|c| c.name == "interface").unwrap();
    assert_eq!(iface.edges.len(), 1);
    assert!(iface.edges[0].iter().all(|&v| m.coords[v][0] == 1.0));
    for (t, &r) in m.triangles.iter().zip(&m.triangle_region) {
        let cx: f64 = t.iter().map(|&v| m.coords[v][0]).sum::<f64>() / 3.0;
        assert_eq!(
            m.regions[r],
            if cx < 1.0 {
                "left_block"
            } else {
                "right_block"
            }
        );
    }
}

#[test]
fn msh22_and_msh41_agree() {
    let d = root().join("tests/data");
    let a = read_msh(&d.join("single_interface_h0.5.msh")).unwrap();
    let b = read_msh(&d.join("single_interface_msh22.msh")).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.triangles.len(), 16);
}

#[test]
fn unnamed_groups_are_dim_colon_tag() {
    let path = root().join("meshes/single_interface.msh");
    let text = std::fs::read_to_string(path).unwrap();
    // Drop the $PhysicalNames section: groups keep their tags but lose their names.
    let start = text.find("$PhysicalNames").unwrap();
    let end = text.find("$EndPhysicalNames").unwrap() + "$EndPhysicalNames\n".len();
    let stripped = format!("{}{}", &text[..start], &text[end..]);
    let m = parse_msh(&stripped, "unnamed.msh").unwrap();
    let mut regions = m.regions.clone();
    regions.sort();
    assert_eq!(regions, ["2:1", "2:2"]);
    assert!(m.curves.iter().any(|c| c.name == "1:3"));
    assert!(m.points.iter().any(|p| p.name == "0:8"));
}

#[test]
fn clockwise_triangles_are_reordered() {
    let path = root().join("meshes/single_interface.msh");
    let text = std::fs::read_to_string(path).unwrap();
    // Triangle 10 "10 1 2 6" → clockwise "10 1 6 2".
    let cw = text.replace("\n10 1 2 6 \n", "\n10 1 6 2 \n");
    assert_ne!(cw, text);
    let a = parse_msh(&text, "ccw.msh").unwrap();
    let b = parse_msh(&cw, "cw.msh").unwrap();
    for (&t, &u) in a.triangles.iter().zip(&b.triangles) {
        assert!(twice_area(&b, u) > 0.0);
        let mut t = t;
        let mut u = u;
        t.sort();
        u.sort();
        assert_eq!(t, u);
    }
}

#[test]
fn missing_file_is_io_error() {
    let e = read_msh(Path::new("/nonexistent/czfem.msh")).unwrap_err();
    assert!(matches!(e, MeshError::Io { .. }), "{e}");
    assert!(e.to_string().contains("/nonexistent/czfem.msh"));
}

fn malformed(name: &str) -> MeshError {
    let path = root().join("tests/data/malformed").join(name);
    let e = read_msh(&path).expect_err(name);
    let text = e.to_string();
    assert!(
        text.contains(name),
        "{name}: message lacks the file name: {text}"
    );
    e
}

/// Line number of an error, checking that the message carries it too.
fn line_of(name: &str, e: &MeshError) -> usize {
    use MeshError::*;
    let line = match e {
        NotMsh { line, .. }
        | Binary { line, .. }
        | UnsupportedVersion { line, .. }
        | Truncated { line, .. }
        | MissingSection { line, .. }
        | CountMismatch { line, .. }
        | BadNumber { line, .. }
        | Malformed { line, .. }
        | DuplicateNode { line, .. }
        | MissingNode { line, .. }
        | NotPlanar { line, .. }
        | UnknownEntity { line, .. }
        | UnsupportedElement { line, .. }
        | NoTriangles { line, .. }
        | NoPhysicalSurface { line, .. }
        | UnassignedTriangles { line, .. }
        | AmbiguousRegion { line, .. }
        | ZeroArea { line, .. }
        | OrphanNode { line, .. } => *line,
        other => panic!("{name}: not a file error: {other}"),
    };
    assert!(e.to_string().contains(&format!("{name}:{line}:")), "{e}");
    line
}

#[test]
fn malformed_corpus_gives_specific_errors() {
    use MeshError::*;
    let check = |name: &str, line: usize, ok: &dyn Fn(&MeshError) -> bool| {
        let e = malformed(name);
        assert!(ok(&e), "{name}: unexpected error {e:?}");
        assert_eq!(line_of(name, &e), line, "{name}: {e}");
    };
    check(
        "truncated.msh",
        86,
        &|e| matches!(e, Truncated { section, opened: 64, .. } if section == "Elements"),
    );
    check("node_total.msh", 35, &|e| {
        matches!(
            e,
            CountMismatch {
                expected: 7,
                found: 6,
                ..
            }
        )
    });
    check("element_count.msh", 90, &|e| {
        matches!(
            e,
            CountMismatch {
                expected: 3,
                found: 2,
                ..
            }
        )
    });
    check(
        "non_numeric.msh",
        41,
        &|e| matches!(e, BadNumber { text, .. } if text == "0x"),
    );
    check("missing_node.msh", 89, &|e| {
        matches!(
            e,
            MissingNode {
                element: 13,
                node: 42,
                ..
            }
        )
    });
    check("duplicate_node.msh", 43, &|e| {
        matches!(
            e,
            DuplicateNode {
                tag: 2,
                first_line: 40,
                ..
            }
        )
    });
    check(
        "version40.msh",
        2,
        &|e| matches!(e, UnsupportedVersion { version, .. } if version == "4"),
    );
    check("binary.msh", 2, &|e| matches!(e, Binary { .. }));
    check("zero_area.msh", 85, &|e| {
        matches!(e, ZeroArea { element: 10, .. })
    });
    check("nonzero_z.msh", 47, &|e| {
        matches!(e, NotPlanar { node: 4, .. })
    });
    check("unknown_entity.msh", 84, &|e| {
        matches!(e, UnknownEntity { dim: 2, tag: 9, .. })
    });
    check("unassigned.msh", 87, &|e| {
        matches!(
            e,
            UnassignedTriangles {
                entity: 2,
                count: 2,
                ..
            }
        )
    });
    check(
        "ambiguous.msh",
        84,
        &|e| matches!(e, AmbiguousRegion { entity: 1, names, .. } if names.len() == 2),
    );
    check("quad.msh", 84, &|e| {
        matches!(e, UnsupportedElement { code: 3, .. })
    });
    check("second_order.msh", 84, &|e| {
        matches!(e, UnsupportedElement { code: 9, .. })
    });
    check(
        "missing_end.msh",
        63,
        &|e| matches!(e, Malformed { message, .. } if message.contains("$EndNodes")),
    );
    check("bad_fields.msh", 86, &|e| {
        matches!(
            e,
            CountMismatch {
                expected: 4,
                found: 3,
                ..
            }
        )
    });
    check("no_triangles.msh", 64, &|e| matches!(e, NoTriangles { .. }));
    check(
        "no_nodes_section.msh",
        60,
        &|e| matches!(e, MissingSection { section, .. } if section == "Nodes"),
    );
    check("no_physical.msh", 72, &|e| {
        matches!(e, NoPhysicalSurface { .. })
    });
    check(
        "orphan_node.msh",
        69,
        &|e| matches!(e, OrphanNode { node: 7, group, .. } if group == "origin"),
    );
    check("not_msh.msh", 1, &|e| matches!(e, NotMsh { .. }));
    check("msh22_no_physical.msh", 52, &|e| {
        matches!(e, NoPhysicalSurface { .. })
    });
}

#[test]
fn error_messages_explain_the_fix() {
    let quad = malformed("quad.msh").to_string();
    assert!(
        quad.contains("element type 3 (4-node quadrangle) is not supported"),
        "{quad}"
    );
    assert!(quad.contains("triangles"), "{quad}");
    let phys = malformed("no_physical.msh").to_string();
    assert!(phys.contains("Physical Surface"), "{phys}");
    let unassigned = malformed("unassigned.msh").to_string();
    assert!(unassigned.contains("Physical Surface"), "{unassigned}");
    let version = malformed("version40.msh").to_string();
    assert!(
        version.contains("4.1") && version.contains("msh41"),
        "{version}"
    );
    let binary = malformed("binary.msh").to_string();
    assert!(binary.contains("ASCII"), "{binary}");
}

mod fuzz {
    use super::*;
    use proptest::prelude::*;

    fn base() -> String {
        std::fs::read_to_string(root().join("tests/data/single_interface_h0.5.msh")).unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]

        /// Random damage (truncation, lost or repeated lines, garbage tokens) gives an error or a mesh,
        /// never a panic; a mesh that still parses is consistent.
        #[test]
        fn damaged_files_never_panic(
            op in 0usize..5,
            at in 0usize..100_000,
            junk in prop::sample::select(vec!["", "x", "-1", "1e400", "nan", "$End", "$Nodes", "99999", "0", "3", "\"", "1 2 3 4 5"]),
        ) {
            let text = base();
            let mut lines: Vec<String> = text.lines().map(String::from).collect();
            let n = lines.len();
            let damaged = match op {
                0 => text[..at % text.len()].to_string(),
                1 => { lines.remove(at % n); lines.join("\n") }
                2 => { let l = lines[at % n].clone(); lines.insert(at % n, l); lines.join("\n") }
                3 => {
                    let i = at % n;
                    let mut f: Vec<&str> = lines[i].split_whitespace().collect();
                    if f.is_empty() { f.push(junk) } else { let k = (at / n) % f.len(); f[k] = junk; }
                    lines[i] = f.join(" ");
                    lines.join("\n")
                }
                _ => { lines.insert(at % n, junk.to_string()); lines.join("\n") }
            };
            if let Ok(m) = parse_msh(&damaged, "damaged.msh") {
                prop_assert_eq!(m.triangles.len(), m.triangle_region.len());
                for t in &m.triangles {
                    prop_assert!(t.iter().all(|&v| v < m.coords.len()));
                    prop_assert!(twice_area(&m, *t) > 0.0);
                }
                let laced = czfem::mesh::insert_interfaces(&m, &czfem::mesh::InsertRule::All);
                let acceptable = matches!(
                    laced,
                    Ok(_) | Err(MeshError::NonManifoldEdge { .. }) | Err(MeshError::InvalidMesh { .. })
                );
                prop_assert!(acceptable);
            }
        }
    }
}
