//! The default Brazilian disc (`cases/brazilian.toml` on its committed h = 1 mm mesh, 29 260 equations) is
//! followed past the peak with implicit Newton steps only (`control.relaxation = false`) until the load has
//! fallen below 65 % of the peak (the case's stop edited from 20 % to 65 % to keep the test near one
//! minute with the multifrontal LU; it took about two with faer's).
//!
//! What it guards: until 2026-12-15 every attempt at the step where the load reached 74 % of the peak
//! (2835 N) cycled at a relative residual of 3e-3. One fully damaged interface (D = 1) sliding closed in
//! compression alternated between a closed and an open trial gap; its normal slope jumps there from ~k_n to
//! ~0 with the regime label unchanged, so the secant update at switches (`solver::newton`) did not see it.
//! With the trial branch in that test the implicit path goes on to 34.6 % of the peak (README, Results).
//! Measured with the solver before the fix and this case: stopped at step 206, 2835 N, "could not be
//! completed by any control mode". Units: N, J.

//!
//! `default_disc_completes_to_the_20_percent_stop` runs the case exactly as committed (the README's main
//! command, about two minutes; the two tests run side by side): it completes below 20 % of the peak, the
//! implicit path reaching below 40 % of the peak before the first relaxation step (34.6 % measured on
//! 2026-12-15), the relaxation steps' damping below 10 % of the cracks' dissipation (3.2 % measured), the
//! ledger closed to 1 % at every step (6.4e-3 measured) and the strength 1.94 MPa ± 0.01.
//!
//! `split_case_runs_until_the_main_crack_joins_the_jaws` runs `cases/brazilian_split.toml` as committed
//! (the same disc, stopped once the main crack spans 85 % of the diameter; about four minutes on one
//! thread, beside the other two): it completes on that rule, the main crack reaching y ≥ +0.75 R and
//! y ≤ −0.75 R (the jaws' compressed wedges, h = 1 mm = 0.04 R, keep it from the contact arcs themselves),
//! the ledger closed to 1 % at every step, the relaxation damping below 10 % of the dissipation. Measured
//! 2026-12-15: step 651, 1.9 % of the peak, 51 interfaces from −0.76 R to 0.96 R, largest |imbalance|
//! 9.1e-3, damping 2.6 %.

use czfem::case::Case;

mod common;

#[test]
fn default_disc_completes_to_the_20_percent_stop() {
    let case =
        Case::load(&common::root().join("cases/brazilian.toml")).expect("brazilian.toml loads");
    let r = common::run_quiet(&case, None, "brazilian_default", "as_committed");
    let s = &r.summary;
    let records = &r.outcome.records;
    let last = records.last().expect("records");
    let first = *s
        .relaxation_steps
        .first()
        .expect("the default disc snaps: relaxation steps expected");
    let before = records[first - 1].load_n / s.peak_load_N;
    let (worst, at) = common::largest_energy_imbalance(records);
    eprintln!(
        "default disc as committed: {} steps, {} relaxation steps from step {first} ({:.1} % of the peak), \
         last load {:.1} % of the peak, damping {:.3e} J of {:.3e} J dissipated, largest |imbalance| \
         {worst:.2e} at step {at}, {:.0} s, status `{}`",
        s.steps,
        s.relaxation_steps.len(),
        100.0 * before,
        100.0 * last.load_n / s.peak_load_N,
        s.relaxation_dissipated_J,
        s.dissipated_J,
        s.wall_s,
        s.status
    );
    assert_eq!(s.status, "completed");
    assert!(last.load_n < 0.2 * s.peak_load_N);
    assert!(
        first > s.peak_step && before < 0.4,
        "relaxation from {before:.3} of the peak"
    );
    assert!(s.relaxation_dissipated_J < 0.1 * s.dissipated_J);
    assert!(worst < 0.01, "energy imbalance {worst:.3e} at step {at}");
    let strength = s.brazilian_strength_Pa.expect("brazilian strength");
    assert!(
        (strength - 1.94e6).abs() < 0.01e6,
        "2P/(πDt) = {strength:.4e} Pa"
    );
}

#[test]
fn default_disc_is_followed_implicitly_below_65_percent_of_the_peak() {
    let mut case =
        Case::load(&common::root().join("cases/brazilian.toml")).expect("brazilian.toml loads");
    case.control.relaxation = false;
    case.stop.load_fraction = Some(0.65);
    let r = common::run_quiet(&case, None, "brazilian_default", "implicit_to_65");
    let s = &r.summary;
    let records = &r.outcome.records;
    let last = records.last().expect("records");
    let fraction = last.load_n / s.peak_load_N;
    let (worst, at) = common::largest_energy_imbalance(records);
    eprintln!(
        "default disc, implicit: peak {:.1} N at step {}, {} steps, {} Newton iterations, last load {:.1} % of the \
         peak, largest |imbalance| {worst:.2e} at step {at}, {:.0} s, status `{}`",
        s.peak_load_N,
        s.peak_step,
        s.steps,
        s.newton_iterations,
        100.0 * fraction,
        s.wall_s,
        s.status
    );
    assert_eq!(
        s.status,
        "completed",
        "the implicit path stopped at {:.1} % of the peak",
        100.0 * fraction
    );
    assert!(s.relaxation_steps.is_empty());
    assert!(fraction < 0.65, "{fraction}");
    // the Brazilian strength of the default run (README, Results): 2P/(πDt) = 1.940 MPa = 0.97 σt0
    let strength = s.brazilian_strength_Pa.expect("brazilian strength");
    assert!(
        (strength - 1.94e6).abs() < 0.01e6,
        "2P/(πDt) = {strength:.4e} Pa"
    );
    assert!(worst < 0.01, "energy imbalance {worst:.3e} at step {at}");
}

#[test]
fn split_case_runs_until_the_main_crack_joins_the_jaws() {
    let case = Case::load(&common::root().join("cases/brazilian_split.toml"))
        .expect("brazilian_split.toml loads");
    let span = case
        .stop
        .crack_span
        .expect("the split case stops on crack_span");
    let r = common::run_quiet(&case, None, "brazilian_default", "split");
    let s = &r.summary;
    let records = &r.outcome.records;
    let last = records.last().expect("records");
    let (worst, at) = common::largest_energy_imbalance(records);
    let crack = s.main_crack_final.as_ref().expect("a main crack");
    let radius = 0.5 * (crack.specimen_to_m - crack.specimen_from_m);
    eprintln!(
        "split case: {} steps, last load {:.1} % of the peak, main crack {} interfaces from {:.2} R to {:.2} R \
         ({:.0} %), damping {:.3e} J of {:.3e} J, largest |imbalance| {worst:.2e} at step {at}, {:.0} s, \
         status `{}`",
        s.steps,
        100.0 * last.load_n / s.peak_load_N,
        crack.interfaces,
        crack.from_m / radius,
        crack.to_m / radius,
        100.0 * crack.span_fraction(),
        s.relaxation_dissipated_J,
        s.dissipated_J,
        s.wall_s,
        s.status
    );
    assert_eq!(s.status, "completed");
    assert!(
        crack.span_fraction() >= span,
        "stopped with a main crack spanning {:.3}",
        crack.span_fraction()
    );
    assert!(
        crack.from_m <= -0.75 * radius && crack.to_m >= 0.75 * radius,
        "the main crack spans {:.2} R … {:.2} R, not ±0.75 R",
        crack.from_m / radius,
        crack.to_m / radius
    );
    assert!(last.load_n < 0.2 * s.peak_load_N);
    assert!(s.relaxation_dissipated_J < 0.1 * s.dissipated_J);
    assert!(worst < 0.01, "energy imbalance {worst:.3e} at step {at}");
}
