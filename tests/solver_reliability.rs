//! The solver never returns a silent wrong answer on hostile but valid input: the regression tests of the
//! solver-side defect classes of the reliability work, each on the single-interface Mode I case
//! (`cases/verification/mode_i.toml`: one GBK interface opened to full separation, 19.876 J dissipated of
//! the 20 J of `GfI × area` at the last target, peak σt0 × 1 m² = 2e6 N) or as small, runs of milliseconds.
//!
//! - energy accuracy: an increment clamped to a control target is cut below the target when the accuracy
//!   control rejects it, and a step the control cannot accept is never committed;
//! - scale-free convergence: a reference force of 1e±200 N or 1e300 N gives the same path as 1 N (the
//!   squares of such forces overflow or underflow; the norms are computed scaled).
//!
//! Units: SI (m, N, J).

use czfem::case::Case;
use czfem::solver::path::{run_path, Observer, PathOutcome, PathSettings, StepView};

mod common;

struct Quiet;

impl Observer for Quiet {
    fn step(&mut self, _view: &StepView<'_>) -> std::io::Result<()> {
        Ok(())
    }
}

fn mode_i() -> Case {
    Case::load(&common::root().join("cases/verification/mode_i.toml")).expect("mode_i case")
}

fn run(case: &Case) -> PathOutcome {
    let model = common::model_of(case);
    let settings = PathSettings {
        control: case.control.clone(),
        stop: case.stop.clone(),
    };
    run_path(&model, &settings, &mut Quiet).expect("run_path")
}

/// Dissipated energy (J), peak load (N) and the largest |relative energy imbalance| of a run.
fn summary(o: &PathOutcome) -> (f64, f64, f64) {
    let last = o.records.last().expect("records");
    let peak = o.records.iter().map(|r| r.load_n).fold(0.0, f64::max);
    let (imbalance, _) = common::largest_energy_imbalance(&o.records);
    (last.dissipated_j, peak, imbalance)
}

/// The shipped case's own run: the reference of the others.
fn reference() -> (f64, f64, f64) {
    let o = run(&mode_i());
    assert!(o.completed(), "{}", o.status());
    summary(&o)
}

#[test]
fn a_huge_first_increment_is_cut_below_the_target_and_gives_the_reference_path() {
    let (d_ref, peak_ref, imb_ref) = reference();
    let mut case = mode_i();
    case.control.initial_increment = Some(1e10);
    let o = run(&case);
    let (d, peak, imb) = summary(&o);
    eprintln!("initial_increment 1e10: {} — D {d:.6} J (reference {d_ref:.6}), peak {peak:.6e} N, imbalance {imb:.2e}", o.status());
    assert!(o.completed(), "{}", o.status());
    assert!(
        (d - d_ref).abs() <= 1e-3 * d_ref,
        "dissipated {d} J, reference {d_ref} J"
    );
    assert!((peak - peak_ref).abs() <= 1e-9 * peak_ref, "peak {peak} N");
    assert!(imb <= imb_ref.max(1e-2), "imbalance {imb}");
}

#[test]
fn the_path_does_not_depend_on_the_scale_of_the_reference_force() {
    let (d_ref, peak_ref, _) = reference();
    for force in [1e200, 1e-200, 1e300] {
        let mut case = mode_i();
        case.platens[0].force = force;
        let o = run(&case);
        let (d, peak, _) = summary(&o);
        eprintln!(
            "force {force:e}: {} — peak {peak:.6e} N, D {d:.6} J",
            o.status()
        );
        assert!(o.completed(), "force {force:e}: {}", o.status());
        assert!(
            (peak - peak_ref).abs() <= 1e-9 * peak_ref,
            "force {force:e}: peak {peak} N, reference {peak_ref} N"
        );
        assert!(
            (d - d_ref).abs() <= 1e-6 * d_ref,
            "force {force:e}: dissipated {d} J, reference {d_ref} J"
        );
    }
}

#[test]
fn a_reference_force_too_small_to_compute_with_is_refused() {
    let mut case = mode_i();
    case.platens[0].force = 1e-320;
    let model = common::model_of(&case);
    let settings = PathSettings {
        control: case.control.clone(),
        stop: case.stop.clone(),
    };
    let Err(e) = run_path(&model, &settings, &mut Quiet) else {
        panic!("a reference force of 1e-320 N must be refused");
    };
    assert!(e.to_string().contains("too small"), "{e}");
}

/// A shipped case's text with `edits` (from, to) applied, parsed as if it were that file.
fn edited(case: &str, edits: &[(&str, &str)]) -> Case {
    let path = common::root().join(case);
    let mut text = std::fs::read_to_string(&path).expect("case text");
    for (from, to) in edits {
        assert!(text.contains(from), "{case} has no `{from}`");
        text = text.replace(from, to);
    }
    Case::parse(&text, &path).expect("edited case parses")
}

fn setup_error(case: &Case) -> String {
    let model = common::model_of(case);
    let settings = PathSettings {
        control: case.control.clone(),
        stop: case.stop.clone(),
    };
    match run_path(&model, &settings, &mut Quiet) {
        Err(e) => e.to_string(),
        Ok(o) => panic!("the run was not refused: {}", o.status()),
    }
}

#[test]
fn a_block_held_only_by_a_vanishing_shear_stiffness_is_reported_singular_at_that_interface() {
    let case = edited(
        "cases/verification/mode_i.toml",
        &[
            (
                "stiffness = { kn = 2.5e13, ks = 1.0e13 }",
                "stiffness = { kn = 2.5e13, ks = 1e-10 }\nlaw = \"elastic\"",
            ),
            // the right block then slides on the interface alone
            ("[[supports]]                                 # the right block cannot slide: pure Mode I\ngroup = \"right_block\"\ny = 0.0\n", ""),
        ],
    );
    let e = setup_error(&case);
    eprintln!("{e}");
    assert!(e.contains("singular"), "{e}");
    assert!(e.contains("interface 0"), "names the interface: {e}");
    assert!(!e.contains("limit point"), "{e}");
}

#[test]
fn a_nearly_incompressible_plane_strain_bulk_is_reported_ill_conditioned() {
    let case = edited(
        "cases/brazilian_elastic.toml",
        &[
            ("type = \"plane_stress\"", "type = \"plane_strain\""),
            ("poisson = 0.25", "poisson = 0.49999999999999"),
        ],
    );
    let e = setup_error(&case);
    eprintln!("{e}");
    assert!(
        e.contains("singular") || e.contains("ill-conditioned"),
        "{e}"
    );
    assert!(
        e.contains("ν = 0.49999999999999 in plane strain"),
        "names the material: {e}"
    );
}
