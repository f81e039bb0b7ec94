//! The path does not depend on the number of threads: the coarse Brazilian disc (relaxation steps
//! included) run on a one-thread and on a two-thread rayon pool writes the same path.csv, byte for byte.
//! The assembly is parallel with a fixed summation order (`czfem::assembly`), the multifrontal LU's lanes
//! give the one-lane factor to the bit (`czfem::linsolve::frontal`).

mod common;

use czfem::case::Case;
use std::path::PathBuf;

/// Coarse enough for seconds, fine enough to soften, crack and relax.
const SIZE: f64 = 4e-3;

fn run_on(threads: usize) -> (Vec<u8>, String, usize) {
    if let Err(e) = czfem::mesh::gmsh_version() {
        panic!("this test needs the gmsh command on PATH: {e}");
    }
    let case =
        Case::load(&common::root().join("cases/brazilian.toml")).expect("brazilian.toml loads");
    let out_dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("thread_count")
        .join(format!("threads-{threads}"));
    if out_dir.exists() {
        std::fs::remove_dir_all(&out_dir).expect("clear the output folder");
    }
    let options = czfem::run::RunOptions {
        out_dir: Some(out_dir.clone()),
        size: Some(SIZE),
        seed: None,
        quiet: true,
        ..Default::default()
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("rayon pool");
    let result = pool
        .install(|| czfem::run::run(&case, &options))
        .unwrap_or_else(|e| panic!("the run on {threads} threads failed: {e}"));
    let csv = std::fs::read(out_dir.join("path.csv")).expect("path.csv");
    (
        csv,
        result.summary.status.clone(),
        result.summary.solver.factorisations,
    )
}

#[test]
fn one_and_two_threads_give_the_same_path_to_the_byte() {
    let (one, status_one, fact_one) = run_on(1);
    let (two, status_two, fact_two) = run_on(2);
    assert_eq!(status_one, status_two);
    assert_eq!(fact_one, fact_two);
    // the run is nonlinear: more than a few steps
    assert!(
        one.iter().filter(|&&b| b == b'\n').count() > 20,
        "too short a path"
    );
    assert!(one == two, "path.csv differs between one and two threads");
}
