//! Timing of the mesh pipeline on a Brazilian disc of at least 200 000 triangles.
//!
//! Run in release: `cargo test --release --test mesh_bench -- --ignored --nocapture`
//! (`CZFEM_BENCH_H` overrides the element size, default 0.15 mm).

use czfem::mesh::{insert_interfaces, mesh_report, read_msh, run_gmsh, InsertRule};
use czfem::output::vtu::{write_mesh_vtu_with, Encoding};
use std::path::PathBuf;
use std::time::Instant;

#[test]
#[ignore = "benchmark: run with --release -- --ignored --nocapture"]
fn disc_200k_read_insert_write() {
    let h: f64 = std::env::var("CZFEM_BENCH_H")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.15e-3);
    let geo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("meshes/brazilian_disc.geo");
    let dir = tempfile::tempdir().unwrap();
    let msh = dir.path().join("disc.msh");
    let run = run_gmsh(&geo, Some(h), None, &msh).unwrap();
    let msh_bytes = std::fs::metadata(&msh).unwrap().len();

    let t = Instant::now();
    let mesh = read_msh(&msh).unwrap();
    let read_s = t.elapsed().as_secs_f64();
    assert!(
        mesh.triangles.len() >= 200_000,
        "{} triangles",
        mesh.triangles.len()
    );

    let t = Instant::now();
    let laced = insert_interfaces(&mesh, &InsertRule::All).unwrap();
    let insert_s = t.elapsed().as_secs_f64();
    assert_eq!(laced.coords.len(), 3 * mesh.triangles.len());
    assert_eq!(laced.interfaces.len(), laced.interior_edges);

    let mut writes = Vec::new();
    for (enc, name) in [
        (Encoding::AppendedRaw, "raw"),
        (Encoding::Base64, "base64"),
        (Encoding::Ascii, "ascii"),
    ] {
        let out = dir.path().join(format!("disc_{name}.vtu"));
        let t = Instant::now();
        write_mesh_vtu_with(&out, &laced, enc).unwrap();
        let s = t.elapsed().as_secs_f64();
        writes.push((name, s, std::fs::metadata(&out).unwrap().len()));
    }
    // gmsh's own timing of the 2-D meshing step, e.g. "Info    : Done meshing 2D (Wall 4.2s, CPU 4.1s)".
    let mesh2d = run
        .log
        .lines()
        .find_map(|l| l.split("Done meshing 2D (Wall ").nth(1))
        .and_then(|r| r.split('s').next())
        .and_then(|s| s.parse::<f64>().ok())
        .expect("gmsh reports its 2-D meshing time");
    let report = mesh_report(&laced);
    println!("h = {h} m\n{report}");
    println!(
        "gmsh: 2-D meshing {mesh2d:.3} s, whole process {:.3} s, .msh {:.1} MB",
        run.seconds,
        msh_bytes as f64 / 1e6
    );
    println!("read_msh:                     {read_s:.3} s");
    println!("insert_interfaces(All):       {insert_s:.3} s");
    for (name, s, bytes) in writes {
        println!(
            "write_mesh_vtu ({name:6}):      {s:.3} s, {:.1} MB",
            bytes as f64 / 1e6
        );
    }
}
