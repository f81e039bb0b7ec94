//! Chord corrections (`control.chord_contraction`, `czfem::solver::chord`): the coarse Brazilian disc run
//! with a factorisation at every Newton correction and with chord corrections reaches the same stop with the
//! same peak (within 0.1 %) and an energy ledger as good (largest imbalance within 10 % of full Newton's), in
//! fewer factorisations. Needs gmsh.

mod common;

use czfem::case::Case;
use czfem::output::summary::Summary;

/// Coarse enough for seconds, fine enough to soften, crack and relax.
const SIZE: f64 = 3e-3;

/// The coarse disc with `control.chord_contraction = contraction` (by [`common::run_quiet`]).
fn run_with(contraction: f64) -> Summary {
    if let Err(e) = czfem::mesh::gmsh_version() {
        panic!("this test needs the gmsh command on PATH: {e}");
    }
    let mut case =
        Case::load(&common::root().join("cases/brazilian.toml")).expect("brazilian.toml loads");
    case.control.chord_contraction = contraction;
    let tag = format!("contraction-{contraction}");
    common::run_quiet(&case, Some(SIZE), "chord", &tag).summary
}

#[test]
fn chord_corrections_reach_the_same_peak_and_stop_in_fewer_factorisations() {
    let (full, chord) = common::without_and_with(|on| run_with(if on { 0.5 } else { 0.0 }));
    assert_eq!(full.status, "completed");
    assert_eq!(chord.status, full.status);
    assert_eq!(full.solver.chord_solves, 0);
    assert!(
        chord.solver.chord_solves > 0,
        "no correction reused a factorisation"
    );
    let peak = (chord.peak_load_N - full.peak_load_N).abs() / full.peak_load_N;
    assert!(
        peak <= 1e-3,
        "peaks {} N and {} N differ by {peak:.2e}",
        chord.peak_load_N,
        full.peak_load_N
    );
    // the ledger no worse: the largest imbalance over the path within 10 % of full Newton's
    assert!(
        chord.energy_imbalance_max_rel <= 1.1 * full.energy_imbalance_max_rel,
        "largest ledger imbalance {:.3e} with chord corrections, {:.3e} without",
        chord.energy_imbalance_max_rel,
        full.energy_imbalance_max_rel
    );
    assert!(
        chord.solver.factorisations < full.solver.factorisations,
        "{} factorisations with chord corrections, {} without",
        chord.solver.factorisations,
        full.solver.factorisations
    );
    println!(
        "full Newton: {} steps, {} iterations, {} factorisations, peak {} N, ledger {:.2e}; chord: {} steps, {} \
         iterations, {} factorisations + {} chord solves, peak {} N, ledger {:.2e}",
        full.steps,
        full.newton_iterations,
        full.solver.factorisations,
        full.peak_load_N,
        full.energy_imbalance_max_rel,
        chord.steps,
        chord.newton_iterations,
        chord.solver.factorisations,
        chord.solver.chord_solves,
        chord.peak_load_N,
        chord.energy_imbalance_max_rel
    );
}
