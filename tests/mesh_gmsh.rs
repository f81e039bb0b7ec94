//! Meshing the .geo files with gmsh (must be on PATH): sizes, seeds, and the error messages.

use czfem::mesh::gmsh::{gmsh_version_with, mesh_geo_with, seed_size_factor, GMSH};
use czfem::mesh::{
    gmsh_version, insert_interfaces, mesh_geo, read_msh, run_gmsh, InsertRule, Mesh, MeshError,
};
use std::path::{Path, PathBuf};

fn geo(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("meshes")
        .join(name)
}

/// Meshes `name` at size `h`, checks it against gmsh's own node count and the insertion counts.
fn mesh_at(name: &str, h: f64, seed: Option<u64>) -> Mesh {
    let (mesh, run) = mesh_geo_with(GMSH, &geo(name), Some(h), seed).unwrap();
    let (nodes, _elements) = run.reported_counts().expect("gmsh prints its counts");
    // gmsh also counts geometry points that no element uses: the disc's centre (a circle centre).
    let unused = usize::from(name == "brazilian_disc.geo");
    assert_eq!(
        mesh.coords.len(),
        nodes - unused,
        "{name} h = {h}: gmsh's node count"
    );
    assert!(run.seconds > 0.0);
    let laced = insert_interfaces(&mesh, &InsertRule::All).unwrap();
    assert_eq!(laced.coords.len(), 3 * mesh.triangles.len());
    mesh
}

#[test]
fn version() {
    let v = gmsh_version().unwrap();
    assert!(v.starts_with('4'), "gmsh version {v}");
}

#[test]
fn each_geo_at_two_sizes() {
    for (name, coarse, fine, regions) in [
        ("brazilian_disc.geo", 4e-3, 2e-3, 1),
        ("ucs_specimen.geo", 10e-3, 5e-3, 1),
        ("single_interface.geo", 0.5, 0.25, 2),
    ] {
        let a = mesh_at(name, coarse, None);
        let b = mesh_at(name, fine, None);
        assert_eq!(a.regions.len(), regions);
        assert_eq!(a.regions, b.regions);
        let ratio = b.triangles.len() as f64 / a.triangles.len() as f64;
        // Halving h multiplies the triangle count by about 4.
        assert!(
            (3.0..5.0).contains(&ratio),
            "{name}: {} → {}",
            a.triangles.len(),
            b.triangles.len()
        );
        // Mean triangle area ≈ √3/4 h² for an isotropic mesh: the size parameter is really used.
        let area: f64 = b
            .triangles
            .iter()
            .map(|t| {
                let [p, q, r] = t.map(|v| b.coords[v]);
                0.5 * ((q[0] - p[0]) * (r[1] - p[1]) - (r[0] - p[0]) * (q[1] - p[1]))
            })
            .sum();
        let per = area / b.triangles.len() as f64;
        assert!(
            per > 0.2 * fine * fine && per < 1.0 * fine * fine,
            "{name}: {per} for h = {fine}"
        );
    }
    // The structured mesh has exact counts: 2 blocks × n² cells × 2 triangles, n = 1/h.
    assert_eq!(
        mesh_at("single_interface.geo", 0.25, None).triangles.len(),
        64
    );
}

#[test]
fn seeds_give_distinct_reproducible_meshes() {
    for (name, h) in [("brazilian_disc.geo", 2e-3), ("ucs_specimen.geo", 5e-3)] {
        let plain = mesh_at(name, h, None);
        let s1 = mesh_at(name, h, Some(1));
        let s1_again = mesh_at(name, h, Some(1));
        let s2 = mesh_at(name, h, Some(2));
        let s3 = mesh_at(name, h, Some(3));
        assert_eq!(s1, s1_again, "{name}: same seed, same mesh");
        let all = [&plain, &s1, &s2, &s3];
        for i in 0..all.len() {
            for j in i + 1..all.len() {
                assert_ne!(all[i], all[j], "{name}: meshes {i} and {j} coincide");
            }
        }
        // Same nominal size: triangle counts within 10 %.
        for m in all {
            let r = m.triangles.len() as f64 / plain.triangles.len() as f64;
            assert!((0.9..1.1).contains(&r), "{name}: {r}");
        }
    }
    // A transfinite (structured) mesh does not depend on the seed.
    assert_eq!(
        mesh_at("single_interface.geo", 0.5, Some(1)),
        mesh_at("single_interface.geo", 0.5, Some(2))
    );
    assert!(seed_size_factor(1) != seed_size_factor(2));
}

#[test]
fn run_gmsh_writes_a_readable_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ucs.msh");
    let run = run_gmsh(&geo("ucs_specimen.geo"), Some(10e-3), None, &out).unwrap();
    assert!(run.log.contains("Meshing 2D"));
    let m = read_msh(&out).unwrap();
    assert_eq!(
        m,
        mesh_geo(&geo("ucs_specimen.geo"), Some(10e-3), None).unwrap()
    );
}

#[test]
fn missing_gmsh_says_how_to_install() {
    let e = mesh_geo_with("czfem-no-such-gmsh", &geo("ucs_specimen.geo"), None, None).unwrap_err();
    assert!(
        matches!(&e, MeshError::GmshNotFound { program, .. } if program == "czfem-no-such-gmsh"),
        "{e}"
    );
    let text = e.to_string();
    assert!(
        text.contains("pip install gmsh") && text.contains("apt-get install gmsh"),
        "{text}"
    );
    assert!(matches!(
        gmsh_version_with("/nonexistent/gmsh"),
        Err(MeshError::GmshNotFound { .. })
    ));
}

fn write_geo(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn failing_geo_quotes_gmsh() {
    let dir = tempfile::tempdir().unwrap();
    let bad = write_geo(dir.path(), "bad.geo", "Point(1) = {0, 0, 0;\n");
    let e = mesh_geo(&bad, None, None).unwrap_err();
    let MeshError::GmshFailed { output, status, .. } = &e else {
        panic!("expected GmshFailed, got {e}");
    };
    assert!(output.contains("syntax error"), "{output}");
    assert!(output.lines().count() <= 15);
    assert!(!status.is_empty());
    assert!(e.to_string().contains("bad.geo"));
}

#[test]
fn geo_without_physical_groups() {
    let dir = tempfile::tempdir().unwrap();
    let g = write_geo(
        dir.path(),
        "nophys.geo",
        "Point(1) = {0, 0, 0, 0.3};\nPoint(2) = {1, 0, 0, 0.3};\nPoint(3) = {0, 1, 0, 0.3};\n\
         Line(1) = {1, 2};\nLine(2) = {2, 3};\nLine(3) = {3, 1};\nCurve Loop(1) = {1, 2, 3};\n\
         Plane Surface(1) = {1};\n",
    );
    let e = mesh_geo(&g, None, None).unwrap_err();
    assert!(matches!(e, MeshError::GmshNoPhysicalGroups { .. }), "{e}");
    assert!(e.to_string().contains("Physical Surface"), "{e}");
    // Physical curves but no physical surface: gmsh writes no triangle at all.
    let text = std::fs::read_to_string(&g).unwrap() + "Physical Curve(\"edge\") = {1};\n";
    let g = write_geo(dir.path(), "curves_only.geo", &text);
    let e = mesh_geo(&g, None, None).unwrap_err();
    assert!(matches!(e, MeshError::GmshNoPhysicalGroups { .. }), "{e}");
}

#[test]
fn bad_arguments() {
    for h in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let e = mesh_geo(&geo("ucs_specimen.geo"), Some(h), None).unwrap_err();
        assert!(matches!(e, MeshError::InvalidParameter { .. }), "{e}");
    }
    let e = mesh_geo(Path::new("/nonexistent/specimen.geo"), None, None).unwrap_err();
    assert!(matches!(e, MeshError::Io { .. }), "{e}");
    assert!(e.to_string().contains("/nonexistent/specimen.geo"));
}

#[test]
fn committed_meshes_are_what_the_geo_files_give() {
    for name in ["brazilian_disc", "ucs_specimen", "single_interface"] {
        let fresh = mesh_geo(&geo(&format!("{name}.geo")), None, None).unwrap();
        let committed = read_msh(&geo(&format!("{name}.msh"))).unwrap();
        assert!(
            fresh == committed,
            "meshes/{name}.msh is stale: regenerate it with \
             `gmsh meshes/{name}.geo -2 -format msh41 -o meshes/{name}.msh` (gmsh {})",
            gmsh_version().unwrap_or_default()
        );
    }
}
