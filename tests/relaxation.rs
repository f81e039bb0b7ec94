//! Relaxation steps (`control.relaxation = true`, `solver::path::RELAX_AFTER_ATTEMPTS`) on the coarse
//! Brazilian disc: `cases/brazilian.toml` remeshed at h = 4 mm by gmsh (which must be on PATH), once with
//! relaxation and once with neither relaxation nor rescue steps. Units: N, m, J.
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

use czfem::output::pvd::step_file_name;
use czfem::run::RunResult;

mod common;

const SIZE: f64 = 4e-3;

fn coarse(relaxation: bool) -> RunResult {
    let tag = if relaxation { "relaxation" } else { "plain" };
    common::coarse_disc(SIZE, false, relaxation, "relaxation", tag)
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
