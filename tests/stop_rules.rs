//! The `[stop] crack_span` rule: `cases/brazilian.toml` remeshed at h = 4 mm (gmsh on PATH), without its
//! load-fraction stop, ends at the first equilibrium whose main crack spans the set share of the loaded
//! diameter, not later: the VTU (written every step here) of the equilibrium before shows a shorter main
//! crack. Like every stop rule it is checked at equilibria only, not on relaxation steps (damped states on
//! the way to one). Units: SI (m).

use czfem::case::Case;
use czfem::cracks::main_crack;
use czfem::output::pvd::step_file_name;

mod common;

/// The span asked for: a third of the diameter, reached well after the peak on this mesh.
const SPAN: f64 = 1.0 / 3.0;

#[test]
fn the_run_stops_at_the_first_step_whose_main_crack_spans_the_limit() {
    if let Err(e) = czfem::mesh::gmsh_version() {
        panic!("this test needs the gmsh command on PATH: {e}");
    }
    let mut case = Case::load(&common::root().join("cases/brazilian.toml")).expect("case");
    case.stop.load_fraction = None;
    case.stop.crack_span = Some(SPAN);
    case.output.vtu_every = 1;
    case.output.figures = false;
    let r = common::run_quiet(&case, Some(4e-3), "stop_rules", "crack_span");
    let s = &r.summary;
    let last = r.outcome.records.last().expect("records");
    let crack = s.main_crack_final.as_ref().expect("a main crack");
    eprintln!(
        "crack_span {SPAN:.3}: status {}, step {}, load {:.1} % of the peak, main crack {} interfaces, \
         y = {:.2} … {:.2} mm, span {:.3}",
        s.status,
        last.step,
        100.0 * last.load_n / s.peak_load_N,
        crack.interfaces,
        1e3 * crack.from_m,
        1e3 * crack.to_m,
        crack.span_fraction()
    );
    assert!(r.outcome.completed, "{}", s.status);
    assert!(crack.span_fraction() >= SPAN);
    assert!(last.step > s.peak_step, "stopped before the peak");
    // The equilibrium before, read back from its VTU: a main crack shorter than the limit (or none).
    let n = r.outcome.records.len();
    let before = r.outcome.records[..n - 1]
        .iter()
        .rev()
        .find(|rec| !rec.is_relaxation())
        .expect("an equilibrium before the last step")
        .step;
    let mesh = &r.model.mesh;
    let modes = common::vtu_cell_array(&r.out_dir.join(step_file_name(before)), "mode");
    let cracked: Vec<bool> = modes[mesh.triangles.len()..]
        .iter()
        .map(|m| m.abs() == 2.0)
        .collect();
    let span = main_crack(mesh, &cracked, 1).map_or(0.0, |c| c.span_fraction());
    eprintln!("the equilibrium before, step {before}: main crack span {span:.3}");
    assert!(
        span < SPAN,
        "step {before} already had a main crack spanning {span:.3}"
    );
}
