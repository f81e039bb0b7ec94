//! Rescue steps (`control.rescue = true`, `solver::path::RESCUE_AFTER_ATTEMPTS`): the coarse Brazilian disc
//! (cases/brazilian.toml remeshed at h = 4 mm by gmsh, which must be on PATH) where Newton's method stops
//! at 40 % of the peak (48 % before the trial-branch secant update of 2026-12-15, 92 % before the
//! dissipation threshold of the same day). With rescue steps the path goes on further into the post-peak
//! tail.
//!
//! Checked: the path up to the first rescue step is the one without rescue (a rescue changes nothing before
//! it is needed); rescue steps happen after the peak and are listed in summary.json; the run gets below
//! 80 % of the peak; the energy ledger's imbalance stays below 2 % at every step (rescue steps are first-order;
//! the run stops before a rescue step would exceed `RESCUE_MAX_IMBALANCE` = 1 %; implicit steps add the
//! accuracy control's share). Measured on 2026-12-15 (multifrontal LU): 39.4 % of the peak, worst imbalance
//! 9.94e-3, 117 rescue steps from step 329 (569 steps in all); without rescue 54.3 % (step 420); with faer's
//! LU the same run gave 39.1 % / 40.1 %: the coarse path is sensitive to round-off. The rescue steps start
//! earlier than Newton's method stops (after 8 failed attempts at step 329, which a ninth implicit attempt
//! under another mode would pass) and then cluster at a fixed lateral expansion (docs/solver.md, known
//! issue 3), so on this mesh they gain little.

use czfem::run::RunResult;

mod common;

const SIZE: f64 = 4e-3;

fn coarse(rescue: bool) -> RunResult {
    let tag = if rescue { "rescue" } else { "no_rescue" };
    common::coarse_disc(SIZE, rescue, false, "rescue", tag)
}

#[test]
fn rescue_steps_carry_the_coarse_disc_into_the_post_peak() {
    let (plain, rescued) = common::without_and_with(coarse);
    let steps = &rescued.summary.rescue_steps;
    eprintln!(
        "without rescue: {} steps, `{}`; with: {} steps, {} rescue steps (first {:?}), `{}`",
        plain.summary.steps,
        plain.summary.status,
        rescued.summary.steps,
        steps.len(),
        steps.first(),
        rescued.summary.status
    );
    assert!(plain.summary.rescue_steps.is_empty());
    let first = *steps.first().expect("the coarse disc needs rescue steps");
    assert!(
        first > rescued.summary.peak_step,
        "a rescue before the peak"
    );
    // identical path before the first rescue step
    let (a, b) = (&plain.outcome.records, &rescued.outcome.records);
    assert!(a.len() >= first && b.len() > first);
    for (x, y) in a[..first].iter().zip(&b[..first]) {
        assert_eq!(
            x, y,
            "paths differ at step {} before the first rescue",
            x.step
        );
    }
    let peak = rescued.summary.peak_load_N;
    assert_eq!(peak, plain.summary.peak_load_N);
    let last = b.last().expect("records").load_n;
    let plain_last = a.last().expect("records").load_n;
    eprintln!(
        "final load: {:.3} of the peak with rescue, {:.3} without",
        last / peak,
        plain_last / peak
    );
    assert!(
        last < 0.8 * peak,
        "with rescue steps the path ends at {:.3} of the peak",
        last / peak
    );
    assert!(last < plain_last);
    let (worst, _) = common::largest_energy_imbalance(b);
    eprintln!("largest |energy imbalance| with rescue: {worst:.3e}");
    assert!(worst < 2e-2, "energy imbalance {worst:.3e}");
    assert!(
        rescued.summary.status.contains("rescue") || rescued.summary.status == "completed",
        "{}",
        rescued.summary.status
    );
}
