//! Relaxation steps (`control.relaxation = true`, `solver::path::RELAX_AFTER_ATTEMPTS`) on the coarse
//! Brazilian disc: `cases/brazilian.toml` remeshed at h = 4 mm by gmsh (which must be on PATH), once with
//! relaxation and once without. Units: N, m, J.
//!
//! Without relaxation Newton's method stops in the post-peak ("could not be completed by any control
//! mode", 54 % of the peak when measured on 2026-12-15): points of the process zone switch between loading
//! and unloading at a bifurcation. With it the disc snaps at the held lateral expansion to the next
//! equilibrium and the run completes below 20 % of the peak (18.8 % measured). Checked: the path up to the
//! first relaxation step is the plain one (relaxation changes nothing before it is needed); relaxation
//! happens after the peak; within a relaxation the monitor is held (after the first step, which advances
//! it); every VTU's field data names its step and flags it as a relaxation step or not; the run completes
//! below 20 % of the peak;
//! the ledger, damping work included, closes to 1 % at every step; the damping work is a minor part of the
//! dissipated energy (below 25 %; 3–6 % measured: the snap releases energy the cracks do not consume).
//!
//! Second case: a jump of the equilibrium at the held control (`solver::path::JUMP_INCREMENT_RATIO`) on the
//! UCS specimen with interfaces soft in shear, taken as a relaxation step.

use czfem::output::pvd::step_file_name;
use czfem::run::RunResult;

mod common;

const SIZE: f64 = 4e-3;

fn coarse(relaxation: bool) -> RunResult {
    let tag = if relaxation { "relaxation" } else { "plain" };
    common::coarse_disc(SIZE, relaxation, "relaxation", tag)
}

#[test]
fn relaxation_carries_the_coarse_disc_through_its_snap_to_20_percent() {
    let (plain, relaxed) = common::without_and_with(coarse);
    let s = &relaxed.summary;
    let steps = &s.relaxation_steps;
    let (a, b) = (&plain.outcome.records, &relaxed.outcome.records);
    let peak = s.peak_load_N;
    let last = b.last().expect("records");
    eprintln!(
        "without relaxation: {} steps, {:.3} of the peak, `{}`; with: {} steps, {} relaxation steps (first {:?}), \
         {:.3} of the peak, damping work {:.3e} J of {:.3e} J dissipated, largest |imbalance| {:.2e}, `{}`",
        plain.summary.steps,
        a.last().expect("records").load_n / peak,
        plain.summary.status,
        s.steps,
        steps.len(),
        steps.first(),
        last.load_n / peak,
        s.relaxation_dissipated_J,
        s.dissipated_J,
        s.energy_imbalance_max_rel,
        s.status
    );
    assert!(plain.summary.relaxation_steps.is_empty());
    assert!(
        plain.summary.status.starts_with("stopped"),
        "the plain run completed: this disc no longer needs relaxation to test it"
    );
    let first = *steps
        .first()
        .expect("the coarse disc needs relaxation steps");
    assert!(first > s.peak_step, "a relaxation before the peak");
    // identical path before the first relaxation step
    assert!(a.len() >= first && b.len() > first);
    for (x, y) in a[..first].iter().zip(&b[..first]) {
        assert_eq!(x, y, "paths differ at step {} before relaxation", x.step);
    }
    assert_eq!(peak, plain.summary.peak_load_N);
    // the relaxation steps are marked, and the monitor is held within each relaxation after its first step
    for &k in steps {
        assert_eq!(b[k].control_mode, "relaxation", "step {k}");
        let held_from_before = steps.contains(&(k - 1));
        if held_from_before {
            let (m0, m1) = (b[k - 1].monitor_m, b[k].monitor_m);
            assert!(
                (m1 - m0).abs() <= 1e-9 * m0.abs(),
                "step {k}: monitor moved from {m0:e} to {m1:e} m during a relaxation"
            );
        }
    }
    assert!(b.iter().filter(|r| r.control_mode == "relaxation").count() == steps.len());
    // Every VTU says in its field data which step it is and whether it is a relaxation step.
    let mut flagged = 0;
    for rec in b {
        let file = relaxed.out_dir.join(step_file_name(rec.step));
        if !file.exists() {
            continue;
        }
        assert_eq!(common::vtu_field_array(&file, "step"), [rec.step as f64]);
        let flag = common::vtu_field_array(&file, "relaxation");
        assert_eq!(
            flag,
            [f64::from(u8::from(rec.is_relaxation()))],
            "step {}",
            rec.step
        );
        assert_eq!(common::vtu_field_array(&file, "load_N"), [rec.load_n]);
        flagged += usize::from(rec.is_relaxation());
    }
    assert!(flagged > 0, "no VTU of a relaxation step was written");
    assert_eq!(s.status, "completed");
    assert!(
        last.load_n < 0.2 * peak,
        "completed at {:.3} of the peak",
        last.load_n / peak
    );
    let (worst, at) = common::largest_energy_imbalance(b);
    assert!(worst < 0.01, "energy imbalance {worst:.3e} at step {at}");
    for r in b {
        let closed = r.external_work_j - r.stored_j - r.dissipated_j - r.relaxation_j;
        let scale = r
            .external_work_j
            .abs()
            .max(r.stored_j + r.dissipated_j + r.relaxation_j);
        assert!(
            closed.abs() <= 0.01 * scale + 1e-12,
            "step {}: W − S − D − R = {closed:.3e} J",
            r.step
        );
    }
    assert!(
        s.relaxation_dissipated_J > 0.0 && s.relaxation_dissipated_J < 0.25 * s.dissipated_J,
        "damping work {:.3e} J against {:.3e} J dissipated by the cracks",
        s.relaxation_dissipated_J,
        s.dissipated_J
    );
}

/// `cases/ucs.toml` with interfaces soft in shear (kn = 4e12, ks = 2e11 Pa/m: 1/200 of SR1's shear
/// stiffness on these 2.5 mm edges) and the 80 % stop, with relaxation steps or without.
fn soft_shear_ucs(relaxation: bool) -> RunResult {
    let mut case =
        czfem::case::Case::load(&common::root().join("cases/ucs.toml")).expect("ucs.toml");
    let cohesive = case
        .materials
        .get_mut("sr1")
        .and_then(|m| m.cohesive.as_mut())
        .expect("sr1 has a cohesive law");
    cohesive.stiffness = czfem::law::spec::StiffnessSpec::Explicit { kn: 4e12, ks: 2e11 };
    case.control.relaxation = relaxation;
    case.stop.load_fraction = Some(0.8);
    let tag = if relaxation { "jump" } else { "jump_plain" };
    common::run_quiet(&case, None, "relaxation", tag)
}

/// A jump of the equilibrium (`solver::path::JUMP_INCREMENT_RATIO`): on the soft-shear UCS specimen, from
/// step 76 on, indirect steps converge on an equilibrium a finite distance away at the held lateral
/// expansion, with an energy imbalance of 1.1e-2 J that stays as the increment shrinks tenfold at a time.
/// Without relaxation the step is retried smaller until it creeps and the stall rule stops the run near
/// 12 MPa (or, depending on rounding, the path gets past that point another way, below the relaxed peak). With relaxation the jump is taken as a relaxation step and its imbalance booked as the energy the
/// snap released: the run completes past its peak (14.2 MPa measured) with the ledger closed. Checked: the
/// plain run takes no relaxation step and peaks lower; the two paths agree up to the first jump; the jump steps are flagged as relaxation
/// steps, none is the peak; the booked energy (relaxation_J) is positive, the sum of the jump steps'
/// imbalances, and a small part of the dissipation; the ledger closes to 1e-3 at every step.
#[test]
fn a_jump_of_the_equilibrium_at_the_held_control_is_taken_as_a_relaxation_step() {
    let (plain, jumped) = common::without_and_with(soft_shear_ucs);
    let s = &jumped.summary;
    eprintln!(
        "without relaxation: `{}` at {:.4e} N; with: `{}`, jump steps {:?}, booked {:.3e} J of {:.3e} J \
         dissipated, peak {:.4e} N at step {}, largest |imbalance| {:.2e}",
        plain.summary.status,
        plain.summary.peak_load_N,
        s.status,
        s.relaxation_steps,
        s.relaxation_dissipated_J,
        s.dissipated_J,
        s.peak_load_N,
        s.peak_step,
        s.energy_imbalance_max_rel
    );
    // Whether the plain run stalls at the first jump or finds another way past it is decided by rounding:
    // it stalls (near 12 MPa) with scalar loops in the multifrontal solves and completes (at a lower peak
    // than the relaxed run's) with faer's vectorised kernels. Either way it takes no relaxation step.
    assert!(
        plain.summary.status.starts_with("stopped: stalled") || plain.summary.status == "completed",
        "the plain run: `{}`",
        plain.summary.status
    );
    assert!(plain.summary.relaxation_steps.is_empty());
    assert_eq!(s.status, "completed");
    let jumps = &s.relaxation_steps;
    let first = *jumps.first().expect("the soft-shear specimen jumps");
    let (a, b) = (&plain.outcome.records, &jumped.outcome.records);
    for (x, y) in a.iter().zip(b).take(first) {
        assert_eq!(
            (x.step, x.load_n, x.monitor_m),
            (y.step, y.load_n, y.monitor_m)
        );
    }
    for &j in jumps {
        assert_eq!(b[j].control_mode, "relaxation", "step {j}");
        assert_ne!(j, s.peak_step, "a jump is not the peak");
    }
    assert!(s.peak_load_N > plain.summary.peak_load_N);
    assert!(s.relaxation_dissipated_J > 0.0);
    assert!(s.relaxation_dissipated_J < 0.1 * s.dissipated_J);
    // the booking is each jump's own imbalance: W − S − D over the jump step, in path.csv's cumulative columns
    let booked: f64 = jumps
        .iter()
        .map(|&j| {
            let (x, y) = (&b[j - 1], &b[j]);
            (y.external_work_j - x.external_work_j)
                - (y.stored_j - x.stored_j)
                - (y.dissipated_j - x.dissipated_j)
        })
        .sum();
    assert!(
        (booked - s.relaxation_dissipated_J).abs() <= 1e-9 * s.external_work_J,
        "booked {booked:e} J against relaxation_J {:e} J",
        s.relaxation_dissipated_J
    );
    let (worst, at) = common::largest_energy_imbalance(b);
    assert!(worst < 1e-3, "imbalance {worst:e} at step {at}");
}
