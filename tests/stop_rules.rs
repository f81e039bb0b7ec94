//! The `[stop] crack_span` rule: `cases/brazilian.toml` remeshed at h = 4 mm (gmsh on PATH), without its
//! load-fraction stop, ends at the first equilibrium whose main crack spans the set share of the loaded
//! diameter, not later: the VTU (written every step here) of the equilibrium before shows a shorter main
//! crack. Like every stop rule it is checked at equilibria only, not on relaxation steps (damped states on
//! the way to one).
//!
//! `coarse_split_case_main_crack_joins_the_jaws`: `cases/brazilian_split.toml` (the rule at 85 %) at the
//! same h = 4 mm, the reduced-size variant of the split case that tests/brazilian_default.rs runs on the
//! committed mesh: it completes, its main crack runs from y ≤ −0.75 R to y ≥ +0.75 R and lies within
//! |x| < R/5 where |y| ≤ R/2 (a diametral split, not edge spalling), the ledger closes to 1 % at every step
//! and the relaxation damping stays below 10 % of the dissipation. Measured 2026-12-15: step 744, main crack
//! −0.91 R … 0.88 R, |x| ≤ 3.9 mm, largest |imbalance| 6.5e-3, damping 5.1 % of `dissipated_J`; the split halves carry
//! 53 % of the peak (two half-discs between the jaws). At h = 3 mm the same case splits too but its ledger
//! reaches 1.01e-2, at 2 mm it splits at 27 % of the peak with the ledger at 6.4e-3 (28 s). Units: SI (m).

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
    assert!(r.outcome.completed(), "{}", s.status);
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

#[test]
fn coarse_split_case_main_crack_joins_the_jaws() {
    if let Err(e) = czfem::mesh::gmsh_version() {
        panic!("this test needs the gmsh command on PATH: {e}");
    }
    let case = Case::load(&common::root().join("cases/brazilian_split.toml")).expect("case");
    let r = common::run_quiet(&case, Some(4e-3), "stop_rules", "split");
    let s = &r.summary;
    let crack = s.main_crack_final.as_ref().expect("a main crack");
    let radius = 0.5 * (crack.specimen_to_m - crack.specimen_from_m);
    let mesh = &r.model.mesh;
    // Undeformed midpoints of the main crack's interfaces: the copies' coordinates are the original ones.
    let off_axis = crack
        .members
        .iter()
        .map(|&i| {
            let n = mesh.interfaces[i].nodes;
            let (a, b) = (mesh.coords[n[0]], mesh.coords[n[1]]);
            [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])]
        })
        .filter(|m| m[1].abs() <= radius / 2.0)
        .map(|m| m[0].abs())
        .fold(0.0, f64::max);
    let (worst, at) = common::largest_energy_imbalance(&r.outcome.records);
    let last = r.outcome.records.last().expect("records");
    eprintln!(
        "coarse split: status {}, step {}, load {:.1} % of the peak, main crack {} interfaces \
         {:.2} R … {:.2} R, |x| ≤ {:.2} mm within |y| ≤ R/2, damping {:.2} % of the dissipation, \
         largest |imbalance| {worst:.2e} at step {at}",
        s.status,
        last.step,
        100.0 * last.load_n / s.peak_load_N,
        crack.interfaces,
        crack.from_m / radius,
        crack.to_m / radius,
        1e3 * off_axis,
        100.0 * s.relaxation_dissipated_J / s.dissipated_J
    );
    assert_eq!(s.status, "completed");
    assert!(
        crack.from_m <= -0.75 * radius && crack.to_m >= 0.75 * radius,
        "the main crack spans {:.2} R … {:.2} R, not ±0.75 R",
        crack.from_m / radius,
        crack.to_m / radius
    );
    assert!(
        off_axis < radius / 5.0,
        "the main crack lies {:.2} mm off the loaded diameter within |y| ≤ R/2 (limit R/5)",
        1e3 * off_axis
    );
    assert!(worst < 0.01, "energy imbalance {worst:.3e} at step {at}");
    assert!(s.relaxation_dissipated_J < 0.1 * s.dissipated_J);
}
