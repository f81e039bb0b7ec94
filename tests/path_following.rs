//! Path following past the peak (issue 5): the bar with one cohesive crack against its closed form
//! (`czfem::analytical::bar`) with and without snap-back, clean stops of load and displacement control at the
//! limit point, the energy ledger at every step, roll-back of failed and rejected steps, and a block with four
//! weak planes traced past its peak.
//!
//! Cases: `cases/bar_snapback.toml` (L = 0.2 m > 2 E GfI/σt0² = 50 mm: snap-back), `cases/bar_no_snapback.toml`
//! (the same bar with GfI = 200 J/m²: 2 E GfI/σt0² = 0.5 m > L, no snap-back) and `cases/multi_crack.toml`.
//! Variants (stop rule, control mode, first increment, iteration limit) are made by editing the case text;
//! every edit must match exactly once, so a changed case file fails loudly instead of silently testing
//! something else.
//!
//! Tolerances (each a constant below, each measured in `docs/solver.md`):
//! - curve: every computed `(u, F)` lies within [`CURVE_TOL`] of the analytic curve in `(u/u_peak, F/F_peak)`;
//!   and the load at the computed crack opening (the opening is single-valued along the whole path, the end
//!   displacement is not through a snap-back) is within [`CURVE_TOL`] × F_peak of the closed form.
//! - dissipation at full separation: `|D − GfI A| ≤` [`GF_TOL`] `GfI A`.
//! - ledger: `|W − stored − D| ≤` [`LEDGER_REL`] `|W| +` [`LEDGER_FLOOR`] at every record of every run.
//! - limit point: the peak reached by load / displacement control within [`STOP_PEAK_TOL`] of σt0 A.
//!
//! Run with `cargo test --release --test path_following -- --nocapture` to see the measured numbers.

mod common;

use common::root;
use czfem::analytical::bar::CohesiveBar;
use czfem::case::Case;
use czfem::cracks::interface_midpoint;
use czfem::model::Model;
use czfem::solver::path::{run_path, Observer, PathOutcome, PathSettings, StepRecord, StepView};
use std::time::Instant;

/// Distance of a computed point from the analytic bar curve, in units of the peak (0.1 %).
const CURVE_TOL: f64 = 1e-3;
/// Dissipated energy at full separation against GfI × area (relative).
const GF_TOL: f64 = 0.01;
/// Energy ledger: relative to the external work, ...
const LEDGER_REL: f64 = 0.01;
/// ... with this absolute floor (J; the records start at W = 0, and the bar's peak energy is 1.6 J).
const LEDGER_FLOOR: f64 = 1e-9;
/// Peak reached by load or displacement control before they stop, relative to the analytic peak.
const STOP_PEAK_TOL: f64 = 0.02;
/// Energy the damping of relaxation steps absorbs in the bar's snap against `W − S − GfI A` (relative; it
/// inherits the crack dissipation's integration error, 5e-3 of GfI A ≈ 1.6e-3 of the damped energy).
const RELAX_ENERGY_TOL: f64 = 5e-3;

// ------------------------------------------------------------------------------------------------------------
// Cases and runs
// ------------------------------------------------------------------------------------------------------------

/// Text of a committed case file.
fn case_text(file: &str) -> String {
    let path = root().join("cases").join(file);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

/// `text` with every `(from, to)` replaced; each `from` must occur exactly once.
fn edited(text: &str, edits: &[(&str, &str)]) -> String {
    let mut out = text.to_string();
    for (from, to) in edits {
        let n = out.matches(from).count();
        assert_eq!(n, 1, "edit `{from}` matches {n} times in the case text");
        out = out.replacen(from, to, 1);
    }
    out
}

/// Parses case text as if it were `cases/<file>` (relative mesh paths resolve as for the committed file).
fn parse(text: &str, file: &str) -> Case {
    let path = root().join("cases").join(file);
    Case::parse(text, &path).unwrap_or_else(|e| panic!("case does not parse: {e}\n{text}"))
}

/// A committed case, edited.
fn case(file: &str, edits: &[(&str, &str)]) -> Case {
    parse(&edited(&case_text(file), edits), file)
}

/// What the observer keeps of every converged step.
#[derive(Default)]
struct Trace {
    records: Vec<StepRecord>,
    /// Bits of everything the committed state consists of (see [`fingerprint`]).
    fingerprints: Vec<Vec<u64>>,
    /// κ of every interface (the larger of its two points) at each step (m).
    kappa: Vec<Vec<f64>>,
    messages: Vec<String>,
}

/// The bits of a converged step: λ, the equation unknowns, node displacements and internal forces, the energies,
/// the cumulative dissipation of every interface, and every point's jump, traction, tangent, dissipation
/// increment, regime and law state (the committed history).
fn fingerprint(view: &StepView<'_>) -> Vec<u64> {
    let s = view.state;
    let mut v = vec![s.lambda.to_bits()];
    v.extend(s.a.iter().map(|x| x.to_bits()));
    v.extend(view.u_full.iter().map(|x| x.to_bits()));
    v.extend(view.f_full.iter().map(|x| x.to_bits()));
    v.extend(view.interface_dissipation.iter().map(|x| x.to_bits()));
    let e = &s.energies;
    v.extend([e.bulk, e.interfaces, e.dissipation].map(f64::to_bits));
    for p in s.points.iter().flatten() {
        let r = &p.response;
        let q = &r.state;
        v.extend(p.jump.iter().map(|x| x.to_bits()));
        v.extend(r.traction.iter().map(|x| x.to_bits()));
        v.extend(r.tangent.iter().map(|x| x.to_bits()));
        v.extend(
            [
                r.dissipation,
                q.u_pn,
                q.u_ps,
                q.u_fc,
                q.d,
                q.kappa,
                q.kappa_n,
                q.kappa_s,
            ]
            .map(f64::to_bits),
        );
        v.push(u64::from(q.open));
        v.push(r.regime as u64);
    }
    v
}

impl Observer for Trace {
    fn step(&mut self, view: &StepView<'_>) -> std::io::Result<()> {
        self.records.push(view.record.clone());
        self.fingerprints.push(fingerprint(view));
        self.kappa.push(
            view.state
                .points
                .iter()
                .map(|p| p[0].response.state.kappa.max(p[1].response.state.kappa))
                .collect(),
        );
        Ok(())
    }

    fn message(&mut self, text: &str) {
        self.messages.push(text.to_string());
    }
}

struct Run {
    tag: String,
    model: Model,
    outcome: PathOutcome,
    trace: Trace,
    wall_s: f64,
}

/// Prepares the model of `case` and runs its path; `run_path` itself must not fail (stops are outcomes).
fn run(tag: &str, case: &Case) -> Run {
    let model = czfem::run::prepare(case, None, None).unwrap_or_else(|e| panic!("{tag}: {e}"));
    let settings = PathSettings {
        control: case.control.clone(),
        stop: case.stop.clone(),
    };
    let mut trace = Trace::default();
    let t0 = Instant::now();
    let outcome = run_path(&model, &settings, &mut trace)
        .unwrap_or_else(|e| panic!("{tag}: run_path returned an error: {e}"));
    let wall_s = t0.elapsed().as_secs_f64();
    let r = Run {
        tag: tag.to_string(),
        model,
        outcome,
        trace,
        wall_s,
    };
    report(&r);
    r
}

/// Prints the statistics of a run (steps, iterations per step, cut-backs, switches, time).
fn report(r: &Run) {
    let o = &r.outcome;
    let steps = o.records.len().saturating_sub(1);
    let its: Vec<usize> = o.records.iter().skip(1).map(|x| x.iterations).collect();
    let max_it = its.iter().copied().max().unwrap_or(0);
    let mean = if steps > 0 {
        o.newton_iterations as f64 / steps as f64
    } else {
        0.0
    };
    let max_imb = o
        .records
        .iter()
        .map(|x| {
            (x.external_work_j - x.stored_j - x.dissipated_j - x.relaxation_j).abs()
                / x.external_work_j.abs().max(1e-300)
        })
        .skip(1)
        .fold(0.0, f64::max);
    println!(
        "[{}] {} steps, {} Newton iterations ({mean:.2} per step, max {max_it}), {} cut-backs, {} accuracy \
         rejections, {} loose steps, switches {:?}, max |W − S − D|/W {max_imb:.2e}, {:.3} s; status: {}",
        r.tag,
        steps,
        o.newton_iterations,
        o.cutbacks,
        o.accuracy_rejections,
        o.loose_steps,
        o.mode_switches,
        r.wall_s,
        o.status()
    );
}

// ------------------------------------------------------------------------------------------------------------
// Checks shared by the tests
// ------------------------------------------------------------------------------------------------------------

/// The records are those the observer saw, numbered 0, 1, 2, … with finite values, iterations ≥ 1 after step 0,
/// and a cumulative dissipation that never decreases (beyond round-off).
fn assert_records_intact(r: &Run) {
    let tag = &r.tag;
    let recs = &r.outcome.records;
    assert!(!recs.is_empty(), "{tag}: no record");
    assert_eq!(
        recs, &r.trace.records,
        "{tag}: outcome records differ from the observed steps"
    );
    for (i, x) in recs.iter().enumerate() {
        assert_eq!(x.step, i, "{tag}: step numbers");
        for v in [
            x.lambda,
            x.load_n,
            x.platen_disp_m,
            x.monitor_m,
            x.dissipated_j,
            x.external_work_j,
            x.stored_j,
            x.step_size,
            x.energy_imbalance_rel,
        ] {
            assert!(v.is_finite(), "{tag}: step {i}: non-finite value in {x:?}");
        }
        if i > 0 {
            assert!(
                x.iterations >= 1,
                "{tag}: step {i}: {} iterations",
                x.iterations
            );
            let prev = recs[i - 1].dissipated_j;
            assert!(
                x.dissipated_j >= prev - 1e-12 * prev.abs().max(1e-9),
                "{tag}: step {i}: dissipation decreased {prev} → {}",
                x.dissipated_j
            );
        }
    }
    let sum: usize = recs.iter().map(|x| x.iterations).sum();
    assert_eq!(sum, r.outcome.newton_iterations, "{tag}: iteration count");
}

/// Ledger at every record: `|W − S − D − R| ≤ LEDGER_REL |W| + LEDGER_FLOOR` (R: the damping work of
/// relaxation steps, 0 without). Returns the largest `|W − S − D − R|/W`.
fn assert_ledger(r: &Run) -> f64 {
    let mut worst: f64 = 0.0;
    for x in &r.outcome.records {
        let w = x.external_work_j;
        let imbalance = (w - x.stored_j - x.dissipated_j - x.relaxation_j).abs();
        assert!(
            imbalance <= LEDGER_REL * w.abs() + LEDGER_FLOOR,
            "{}: step {}: W = {w:.6e} J, stored {:.6e} J, dissipated {:.6e} J: |W − S − D| = {imbalance:.3e} J \
             exceeds {LEDGER_REL} W + {LEDGER_FLOOR:e} J",
            r.tag,
            x.step,
            x.stored_j,
            x.dissipated_j
        );
        if w.abs() > 0.0 {
            worst = worst.max(imbalance / w.abs());
        }
    }
    worst
}

/// The closed-form bar of a bar case ([`CohesiveBar::of_case`]).
fn analytic_bar(case: &Case, model: &Model) -> CohesiveBar {
    CohesiveBar::of_case(case, model).unwrap_or_else(|e| panic!("{e}"))
}

/// Closed-form end force (N) at crack opening `o` (m): elastic `k_n o A` before the peak, else `σt(κ) A` with
/// `o = κ + σt(κ)/k_n` (κ by bisection; monotone because `k_n` exceeds the steepest softening slope).
fn load_at_opening(bar: &CohesiveBar, o: f64) -> f64 {
    let p = bar.params();
    let kn = p.normal_stiffness;
    if o <= p.tensile_strength / kn {
        return kn * o.max(0.0) * p.area;
    }
    let opening = |k: f64| k + bar.strength(k) / kn;
    let (mut a, mut b) = (0.0, o);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if opening(m) < o {
            a = m;
        } else {
            b = m;
        }
    }
    bar.strength(0.5 * (a + b)) * p.area
}

/// Every record on the analytic curve: normalised distance (u, F) and load error at the crack opening, both
/// ≤ CURVE_TOL. Returns the two largest errors.
fn assert_on_curve(r: &Run, bar: &CohesiveBar) -> (f64, f64) {
    let (_, f_peak) = bar.peak();
    let (mut worst_d, mut worst_f): (f64, f64) = (0.0, 0.0);
    for x in &r.outcome.records {
        let d = bar.distance(x.platen_disp_m, x.load_n);
        let df = (x.load_n - load_at_opening(bar, x.monitor_m)).abs() / f_peak;
        assert!(
            d <= CURVE_TOL && df <= CURVE_TOL,
            "{}: step {} ({} control): (u, F) = ({:.6e} m, {:.6e} N), opening {:.6e} m: distance to the analytic \
             curve {d:.3e}, load error at the opening {df:.3e} (tolerance {CURVE_TOL:e} of the peak)",
            r.tag,
            x.step,
            x.control_mode,
            x.platen_disp_m,
            x.load_n,
            x.monitor_m
        );
        worst_d = worst_d.max(d);
        worst_f = worst_f.max(df);
    }
    (worst_d, worst_f)
}

fn max_load(recs: &[StepRecord]) -> f64 {
    recs.iter()
        .map(|x| x.load_n)
        .fold(f64::NEG_INFINITY, f64::max)
}

// ------------------------------------------------------------------------------------------------------------
// 1 + 3. `auto` through (and without) the snap-back, to full separation
// ------------------------------------------------------------------------------------------------------------

/// The bar in `auto` mode traced to full separation (`load_fraction = 1e-4` instead of the case's 0.01, so that
/// the recoverable energy of the crack's secant, ½ σ g ≈ 0.5 % of GfI A at 1 % of the peak, is dissipated too).
fn bar_auto(file: &str, snaps_back: bool) {
    let c = case(file, &[("load_fraction = 0.01 ", "load_fraction = 1e-4 ")]);
    let r = run(&format!("{file}, auto, to separation"), &c);
    let bar = analytic_bar(&c, &r.model);
    assert_eq!(
        bar.snaps_back(),
        snaps_back,
        "{}: the case is not what it claims",
        r.tag
    );
    let o = &r.outcome;
    assert!(o.completed(), "{}: {}", r.tag, o.status());
    assert_eq!(o.status(), "completed");
    assert_records_intact(&r);
    let (d, df) = assert_on_curve(&r, &bar);
    let imb = assert_ledger(&r);

    // Full separation: the load is gone, both interfaces cracked, D = GfI A.
    let last = o.records.last().unwrap();
    let (_, f_peak) = bar.peak();
    assert!(
        last.load_n.abs() <= 1e-4 * f_peak,
        "{}: last load {}",
        r.tag,
        last.load_n
    );
    assert_eq!(last.cracked_interfaces, 2, "{}: not separated", r.tag);
    let gf_a = bar.dissipated_energy();
    let d_err = (last.dissipated_j - gf_a) / gf_a;
    let w_err = (last.external_work_j - gf_a) / gf_a;
    assert!(
        d_err.abs() <= GF_TOL,
        "{}: dissipated {} J vs GfI A = {gf_a} J",
        r.tag,
        last.dissipated_j
    );
    assert!(
        w_err.abs() <= GF_TOL,
        "{}: external work {} J vs GfI A",
        r.tag,
        last.external_work_j
    );

    // The peak: reached, not overshot.
    let peak = max_load(&o.records);
    let peak_err = (peak - f_peak) / f_peak;
    assert!(
        peak_err.abs() <= CURVE_TOL,
        "{}: peak {peak} N vs {f_peak} N",
        r.tag
    );

    // The shape of the path: with snap-back the end displacement decreases after the peak down to the critical
    // opening (u = κ = w at separation, w/u_peak = 0.25 here); without, it never decreases.
    let (u_peak, _) = bar.peak();
    let recs = &o.records;
    let ps = o.peak_step;
    let decreasing = recs[ps..]
        .windows(2)
        .filter(|w| w[1].platen_disp_m < w[0].platen_disp_m)
        .count();
    let u_min_after = recs[ps..]
        .iter()
        .map(|x| x.platen_disp_m)
        .fold(f64::INFINITY, f64::min);
    let w_crit = bar.softening_end().unwrap();
    if snaps_back {
        assert!(
            decreasing >= (recs.len() - ps) / 2,
            "{}: only {decreasing} of {} post-peak steps decrease u",
            r.tag,
            recs.len() - ps
        );
        assert!(
            u_min_after <= 1.01 * w_crit && u_min_after < 0.3 * u_peak,
            "{}: u falls only to {u_min_after:.4e} m after the peak (u_peak {u_peak:.4e}, w {w_crit:.4e})",
            r.tag
        );
    } else {
        for w in recs.windows(2) {
            assert!(
                w[1].platen_disp_m >= w[0].platen_disp_m - 1e-12 * u_peak,
                "{}: u decreases at step {} without snap-back",
                r.tag,
                w[1].step
            );
        }
    }
    println!(
        "[{}] snap-back {snaps_back} (L = {} m, critical {:.4} m): max distance to the curve {d:.2e}, max load \
         error at the opening {df:.2e} (of the peak), peak {peak_err:+.2e}, D − GfI A {d_err:+.2e}, W − GfI A \
         {w_err:+.2e}, max ledger {imb:.2e}, {decreasing} steps with decreasing u, min u after the peak {:.3} u_peak",
        r.tag,
        bar.params().length,
        bar.critical_length(),
        u_min_after / u_peak
    );
}

#[test]
fn auto_traces_the_snap_back_of_the_bar() {
    bar_auto("bar_snapback.toml", true);
}

#[test]
fn auto_traces_the_bar_without_snap_back() {
    bar_auto("bar_no_snapback.toml", false);
}

// ------------------------------------------------------------------------------------------------------------
// 2 + 3. Load and displacement control stop cleanly at the limit point; auto passes it
// ------------------------------------------------------------------------------------------------------------

#[test]
fn load_and_displacement_control_stop_cleanly_at_the_limit_point() {
    for (mode, hint) in [
        ("load", "load control cannot pass a limit point"),
        (
            "displacement",
            "displacement control cannot pass a snap-back",
        ),
    ] {
        let c = case(
            "bar_snapback.toml",
            &[("mode = \"auto\"", &format!("mode = \"{mode}\""))],
        );
        let r = run(&format!("bar_snapback, {mode}"), &c);
        let bar = analytic_bar(&c, &r.model);
        let o = &r.outcome;
        let tag = &r.tag;
        assert!(
            !o.completed(),
            "{tag}: completed through a snap-back under {mode} control?"
        );
        assert!(
            o.status().starts_with("stopped: ")
                && o.status().contains("did not converge")
                && o.status().contains(hint),
            "{tag}: status `{}`",
            o.status()
        );
        assert!(
            o.cutbacks > c.control.max_cutbacks,
            "{tag}: {} cut-backs",
            o.cutbacks
        );
        assert!(
            r.trace
                .messages
                .iter()
                .any(|m| m.contains("failed") && m.contains("cutting")),
            "{tag}: no cut-back message"
        );
        assert_records_intact(&r);
        assert!(
            o.records.len() >= 3,
            "{tag}: stopped before reaching the peak"
        );
        assert!(
            o.records.iter().all(|x| x.control_mode == mode),
            "{tag}: the mode changed"
        );
        let (d, df) = assert_on_curve(&r, &bar);
        let imb = assert_ledger(&r);
        let (_, f_peak) = bar.peak();
        let peak = max_load(&o.records);
        let peak_err = (peak - f_peak) / f_peak;
        assert!(
            peak_err.abs() <= STOP_PEAK_TOL,
            "{tag}: peak {peak} N vs {f_peak} N"
        );
        // it stopped at the peak, not somewhere down the curve
        let last = o.records.last().unwrap();
        assert!(
            (last.load_n - f_peak).abs() <= STOP_PEAK_TOL * f_peak,
            "{tag}: last load {}",
            last.load_n
        );
        println!(
            "[{tag}] stopped after {} steps at load {:.6e} N: peak {peak_err:+.2e} of σt0 A, max distance {d:.2e}, \
             load error at the opening {df:.2e}, max ledger {imb:.2e}",
            o.records.len() - 1,
            last.load_n
        );
    }

    // Displacement control passes the peak of the bar without snap-back (the stop above is the snap-back's).
    displacement_control_passes_the_bar_without_snap_back();
}

/// Relaxation steps (`control.relaxation`) pass the snap-back that stops displacement control: from the
/// peak the bar snaps at the held end displacement to full separation. Closed form of the snap: nothing
/// moves the end, so the work `W` done up to the held displacement goes into the crack, `GfI A`, and the
/// rest is the energy the damping absorbs, `R = W − S_end − GfI A` (S_end = 0 at separation).
#[test]
fn relaxation_passes_the_snap_back_under_displacement_control() {
    let edits = [
        ("mode = \"auto\"", "mode = \"displacement\""),
        (
            "monitor = \"opening\"\n",
            "monitor = \"opening\"\nrelaxation = true\n",
        ),
    ];
    let c = case("bar_snapback.toml", &edits);
    let r = run("bar_snapback, displacement + relaxation", &c);
    let plain = run(
        "bar_snapback, displacement",
        &case("bar_snapback.toml", &edits[..1]),
    );
    let bar = analytic_bar(&c, &r.model);
    let (o, tag) = (&r.outcome, &r.tag);
    assert!(o.completed(), "{tag}: status `{}`", o.status());
    assert_records_intact(&r);
    let ledger = assert_ledger(&r);
    // nothing changes before relaxation is needed: the steps up to the peak are the plain run's
    let first = o.relaxation_steps[0];
    assert_eq!(
        first,
        plain.outcome.records.len(),
        "{tag}: relaxation starts where displacement control stopped"
    );
    assert_same_steps(&r, &plain, 0..first);
    let relaxed = &o.records[first..];
    assert!(
        relaxed.iter().all(|x| x.control_mode == "relaxation"),
        "{tag}: the run ends with the relaxation"
    );
    assert_eq!(
        o.relaxation_steps,
        (first..o.records.len()).collect::<Vec<_>>()
    );
    // the first relaxation step advances the end, the others hold it
    let held = relaxed[0].platen_disp_m;
    assert!(
        held > o.records[first - 1].platen_disp_m,
        "{tag}: no advance"
    );
    for x in &relaxed[1..] {
        assert!(
            (x.platen_disp_m - held).abs() <= 1e-12 * held,
            "{tag}: step {}: end moved from {held:e} m to {:e} m while held",
            x.step,
            x.platen_disp_m
        );
    }
    // the bar snaps to full separation: no load, the crack's energy dissipated, the rest damped
    let (_, f_peak) = bar.peak();
    let end = o.records.last().unwrap();
    assert!(
        end.load_n <= 0.01 * f_peak,
        "{tag}: final load {} N",
        end.load_n
    );
    let gf_a = bar.dissipated_energy();
    let d_err = (end.dissipated_j - gf_a) / gf_a;
    assert!(
        d_err.abs() <= GF_TOL,
        "{tag}: D = {} J vs GfI A = {gf_a} J",
        end.dissipated_j
    );
    let r_expected = end.external_work_j - end.stored_j - gf_a;
    let r_err = (end.relaxation_j - r_expected) / r_expected;
    assert!(
        r_err.abs() <= RELAX_ENERGY_TOL,
        "{tag}: damping absorbed {} J, closed form W − S − GfI A = {r_expected} J",
        end.relaxation_j
    );
    assert_eq!(
        max_load(&o.records[..first]),
        o.records[o.peak_step].load_n,
        "{tag}: the peak is an equilibrium"
    );
    println!(
        "[{tag}] {} relaxation steps from step {first}: end load {:.2e} of the peak, D {d_err:+.2e} of GfI A, \
         damping {:.6e} J ({r_err:+.2e} of the closed form {r_expected:.6e} J), max ledger {ledger:.2e}",
        relaxed.len(),
        end.load_n / f_peak,
        end.relaxation_j
    );
}

fn displacement_control_passes_the_bar_without_snap_back() {
    let c = case(
        "bar_no_snapback.toml",
        &[("mode = \"auto\"", "mode = \"displacement\"")],
    );
    let r = run("bar_no_snapback, displacement", &c);
    let bar = analytic_bar(&c, &r.model);
    assert!(r.outcome.completed(), "{}: {}", r.tag, r.outcome.status());
    assert_records_intact(&r);
    assert_on_curve(&r, &bar);
    assert_ledger(&r);
    let last = r.outcome.records.last().unwrap();
    assert!(
        last.load_n < 0.01 * bar.peak().1,
        "{}: last load {}",
        r.tag,
        last.load_n
    );

    // `auto` on the committed case passes the limit point and the snap-back: the load falls below the stop
    // fraction (1 % of the peak) and the run completes.
    let c = case("bar_snapback.toml", &[]);
    let r = run("bar_snapback, auto (as committed)", &c);
    let bar = analytic_bar(&c, &r.model);
    let o = &r.outcome;
    assert!(
        o.completed() && o.status() == "completed",
        "{}: {}",
        r.tag,
        o.status()
    );
    assert_records_intact(&r);
    assert_on_curve(&r, &bar);
    assert_ledger(&r);
    let f = c.stop.load_fraction.unwrap();
    let peak = max_load(&o.records);
    let last = o.records.last().unwrap();
    assert!(
        o.peak_step < last.step && last.load_n < f * peak,
        "{}: last load {}",
        r.tag,
        last.load_n
    );
    assert!(
        r.trace
            .messages
            .iter()
            .any(|m| m.contains("load fell below")),
        "{}: stop message",
        r.tag
    );
}

// ------------------------------------------------------------------------------------------------------------
// 4. Roll-back of failed and rejected steps, through determinism
// ------------------------------------------------------------------------------------------------------------
//
// The runner (src/solver/path.rs, `Runner::run`) keeps the committed history (law states, λ, unknowns, ledger,
// last increment, peak) apart from the trial state of an attempt and changes it only in `commit`, after a
// converged step that passes the energy-accuracy test. A failed attempt (Newton failure → cut-back) or a
// rejected one (converged, energy imbalance too large → retried smaller) leaves it as it was. The public API
// does not hand out the state between attempts, so these tests prove it through determinism:
// - two identical runs are bit-identical (every committed step, and `path.csv` byte for byte);
// - a run whose first attempt fails (or is rejected) and is cut back equals, bit for bit and at every later step,
//   a run that starts with the step size the first one ended up with. Anything the failed attempts left behind
//   in the committed history, the ledger, the predictor or the step-size logic would show up in some later
//   step (each step's law update starts from the committed point states, its work increment from the ledger).
// - a run with forced cut-backs (max_iterations = 6) reproduces bit for bit every step before its first cut.
// What is *not* proven: roll-back from a softened committed state in the middle of a run to a state equal to
// another run's (the step after the cut cannot be reproduced by another run's settings there); the mid-run cuts
// are checked only for a clean continuation (records intact, ledger).

/// Bitwise equality of the committed steps `range` of two runs (records compared by their `Debug` text, which
/// prints every f64 exactly; fingerprints by bits).
fn assert_same_steps(a: &Run, b: &Run, range: std::ops::Range<usize>) {
    for i in range {
        assert_eq!(
            format!("{:?}", a.outcome.records[i]),
            format!("{:?}", b.outcome.records[i]),
            "{} vs {}: record {i} differs",
            a.tag,
            b.tag
        );
        assert!(
            a.trace.fingerprints[i] == b.trace.fingerprints[i],
            "{} vs {}: committed state of step {i} differs",
            a.tag,
            b.tag
        );
    }
}

#[test]
fn identical_runs_are_bit_identical() {
    for file in ["bar_snapback.toml", "multi_crack.toml"] {
        let c = case(file, &[]);
        let a = run(&format!("{file}, first"), &c);
        let b = run(&format!("{file}, second"), &c);
        assert_eq!(
            a.outcome.records.len(),
            b.outcome.records.len(),
            "{file}: step counts"
        );
        assert_same_steps(&a, &b, 0..a.outcome.records.len());
        assert_eq!(a.outcome.status(), b.outcome.status());
        assert_eq!(a.outcome.newton_iterations, b.outcome.newton_iterations);
        assert_eq!(a.outcome.cutbacks, b.outcome.cutbacks);
    }
    // The written path.csv, byte for byte, from the full `run` (outputs, figures).
    let c = case("multi_crack.toml", &[("vtu_every = 20", "vtu_every = 0")]);
    let csv: Vec<Vec<u8>> = (0..2)
        .map(|_| {
            let dir = tempfile::tempdir().unwrap();
            let options = czfem::run::RunOptions {
                out_dir: Some(dir.path().to_path_buf()),
                quiet: true,
                ..Default::default()
            };
            czfem::run::run(&c, &options).unwrap_or_else(|e| panic!("run: {e}"));
            std::fs::read(dir.path().join("path.csv")).unwrap()
        })
        .collect();
    assert!(csv[0].len() > 1000, "path.csv is short");
    assert!(csv[0] == csv[1], "two runs wrote different path.csv files");
}

/// Largest difference between the records of two runs with the same number of steps, field by field relative
/// to the largest magnitude of that field along the path; also checks that modes and iterations agree.
fn max_record_difference(a: &Run, b: &Run) -> f64 {
    let (ra, rb) = (&a.outcome.records, &b.outcome.records);
    assert_eq!(ra.len(), rb.len(), "{} vs {}: step counts", a.tag, b.tag);
    let fields = |x: &StepRecord| {
        [
            x.lambda,
            x.load_n,
            x.platen_disp_m,
            x.monitor_m,
            x.dissipated_j,
            x.external_work_j,
            x.stored_j,
            x.step_size,
        ]
    };
    let mut scale = [0.0f64; 8];
    for x in ra {
        for (s, v) in scale.iter_mut().zip(fields(x)) {
            *s = s.max(v.abs());
        }
    }
    let mut worst: f64 = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        assert_eq!(
            (x.control_mode, x.iterations, x.cracked_interfaces),
            (y.control_mode, y.iterations, y.cracked_interfaces),
            "{} vs {}: step {}",
            a.tag,
            b.tag,
            x.step
        );
        for ((u, v), s) in fields(x).iter().zip(fields(y)).zip(scale) {
            if s > 0.0 {
                worst = worst.max((u - v).abs() / s);
            }
        }
    }
    worst
}

/// The bar with a first load step of `v` (λ, N) in control mode `mode`. Steps above the peak σt0 A = 4e4 N,
/// where no equilibrium exists, fail; each failure halves the step (exactly, in binary).
fn bar_first_load_step(mode: &str, v: &str) -> Run {
    let c = case(
        "bar_snapback.toml",
        &[(
            "mode = \"auto\"",
            &format!("mode = \"{mode}\"\ninitial_increment = {v}"),
        )],
    );
    run(&format!("bar_snapback, {mode}, first load step {v}"), &c)
}

fn step_one_messages(r: &Run) -> Vec<&str> {
    r.trace
        .messages
        .iter()
        .filter(|m| m.starts_with("step 1:"))
        .map(String::as_str)
        .collect()
}

/// Asserts that step 1 of `r` had `n` failed attempts (printing its messages otherwise).
fn assert_step_one_failures(r: &Run, n: usize) {
    let msgs = step_one_messages(r);
    let failed = msgs.iter().filter(|m| m.contains("failed")).count();
    assert_eq!(failed, n, "{msgs:?}");
}

/// Relative agreement asserted between a run with a rolled-back attempt and the run without it, where the two
/// use different factorisations (Cholesky / LU, see below): the states differ by round-off (≈ 1e-14 at the
/// first step), which the adaptive step sizes amplify (they depend on the ratio of a step's energy imbalance to
/// its allowance, a difference of nearly equal numbers): measured up to 1.4e-10 over the bar's path.
const ROUND_OFF_TOL: f64 = 1e-8;

/// Failed attempts leave no trace. Under load control, first steps of 1.2e5 (two failed attempts: 1.2e5, 6e4)
/// and of 6e4 (one: 6e4) both continue at λ = 3e4 and are bit-identical at every step, including the final cut-
/// backs at the limit point and the status line: the extra failed attempt changed nothing any later step
/// depends on (law history, λ, unknowns, ledger, predictor, step sizes).
///
/// Against a run that starts at 3e4 without failing, the agreement is checked here to round-off
/// ([`ROUND_OFF_TOL`]) in `auto` mode through the whole snap-back; the strict (bit-identical) form is
/// `cut_back_run_equals_the_run_started_with_the_smaller_step`.
#[test]
fn failed_attempts_leave_no_trace() {
    let a = bar_first_load_step("load", "1.2e5");
    let b = bar_first_load_step("load", "6e4");
    assert_step_one_failures(&a, 2);
    assert_step_one_failures(&b, 1);
    assert_eq!(a.outcome.cutbacks, b.outcome.cutbacks + 1);
    assert_eq!(a.outcome.records.len(), b.outcome.records.len());
    assert_same_steps(&a, &b, 0..a.outcome.records.len());
    assert_eq!(a.outcome.status(), b.outcome.status());
    assert!(!a.outcome.completed() && a.outcome.records.len() >= 3);

    let c = bar_first_load_step("auto", "6e4");
    let d = bar_first_load_step("auto", "3e4");
    assert_step_one_failures(&c, 1);
    assert_step_one_failures(&d, 0);
    assert_eq!(c.outcome.cutbacks, d.outcome.cutbacks + 1);
    for r in [&a, &b, &c, &d] {
        assert_eq!(
            r.outcome.records[1].step_size.to_bits(),
            3e4f64.to_bits(),
            "{}",
            r.tag
        );
        assert_records_intact(r);
        assert_ledger(r);
    }
    assert!(c.outcome.completed() && d.outcome.completed());
    let diff = max_record_difference(&c, &d);
    assert!(
        diff <= ROUND_OFF_TOL,
        "{} vs {}: records differ by {diff:e}",
        c.tag,
        d.tag
    );
    println!(
        "[rollback, load] {} steps bit-identical after 2 vs 1 failed attempts (load control); auto with vs \
         without a failed first attempt: {} steps, max relative record difference {diff:.2e}",
        a.outcome.records.len(),
        c.outcome.records.len()
    );
}

/// The strict form of the requirement: a run whose first step failed and was halved equals bit for bit the run
/// that starts with the halved step. A failed attempt above the peak meets a symmetric indefinite (softening)
/// tangent and switches the linear solver from Cholesky to LU for good (`LuSolver::lu_fallback`); the runner
/// saves that switch with each step and restores it on roll-back, which this test proves (it failed by
/// ≈ 1e-14 before).
#[test]
fn cut_back_run_equals_the_run_started_with_the_smaller_step() {
    let c = bar_first_load_step("auto", "6e4");
    let d = bar_first_load_step("auto", "3e4");
    assert_same_steps(
        &c,
        &d,
        0..c.outcome.records.len().min(d.outcome.records.len()),
    );
}

/// The bar without snap-back under displacement control with a first step of `v` (m).
fn bar_first_displacement_step(v: &str) -> (Case, Run) {
    let c = case(
        "bar_no_snapback.toml",
        &[(
            "mode = \"auto\"",
            &format!("mode = \"displacement\"\ninitial_increment = {v}"),
        )],
    );
    let r = run(
        &format!("bar_no_snapback, displacement, first step {v} m"),
        &c,
    );
    (c, r)
}

/// Rejected (converged but inaccurate) attempts leave no trace. A first displacement step of 150 µm lands on
/// the softening branch (the peak is at 80 µm), converges, and is rejected by the energy-accuracy test;
/// the retry at 15 µm starts from the committed virgin state and is accepted.
#[test]
fn rejected_steps_leave_no_trace() {
    let (c, a) = bar_first_displacement_step("1.5e-4");
    let msgs = step_one_messages(&a);
    println!("{msgs:?}");
    assert!(
        msgs.first().is_some_and(|m| m.starts_with(
            "step 1: displacement control, increment 1.500e-4 converged \
                                                     but its energy imbalance"
        )),
        "{}: {msgs:?}",
        a.tag
    );
    let s1 = a.outcome.records[1].step_size;
    let (_, b) = bar_first_displacement_step(&format!("{s1:?}"));
    assert!(
        step_one_messages(&b).is_empty(),
        "{}: {:?}",
        b.tag,
        step_one_messages(&b)
    );
    assert_eq!(b.outcome.records[1].step_size.to_bits(), s1.to_bits());
    assert_eq!(
        a.outcome.cutbacks + a.outcome.accuracy_rejections,
        b.outcome.cutbacks + b.outcome.accuracy_rejections + msgs.len(),
        "the retries of step 1 are the only difference"
    );
    let bar = analytic_bar(&c, &a.model);
    for r in [&a, &b] {
        assert!(r.outcome.completed(), "{}: {}", r.tag, r.outcome.status());
        assert_records_intact(r);
        assert_ledger(r);
        assert_on_curve(r, &bar);
    }
    let diff = max_record_difference(&a, &b);
    let identical =
        (0..a.outcome.records.len()).all(|i| a.trace.fingerprints[i] == b.trace.fingerprints[i]);
    assert!(
        diff <= ROUND_OFF_TOL,
        "{} vs {}: records differ by {diff:e}",
        a.tag,
        b.tag
    );
    println!(
        "[rollback, displacement] first step {s1:.4e} m after {} rejected attempt(s); {} steps, max relative \
         record difference {diff:.2e}, bit-identical: {identical}",
        msgs.len(),
        a.outcome.records.len()
    );
}

/// Forced cut-backs in the middle of the multi-crack run: with max_iterations = 6 a step that needs more
/// iterations fails and is cut (unless it is accepted on the loose tolerance at iteration 6). The steps before the first cut are bit-identical to the default run; the run
/// goes on from the committed state with records intact and the ledger closed.
#[test]
fn forced_cut_backs_keep_the_steps_before_the_cut() {
    let b = run("multi_crack, default", &case("multi_crack.toml", &[]));
    let a = run(
        "multi_crack, max_iterations = 6",
        &case(
            "multi_crack.toml",
            &[("platen = \"end\"", "platen = \"end\"\nmax_iterations = 6")],
        ),
    );
    let k = b
        .outcome
        .records
        .iter()
        .position(|x| x.iterations > 6)
        .expect("the default run has a step of more than 6 iterations");
    let cut = a
        .trace
        .messages
        .iter()
        .find(|m| m.contains("failed"))
        .unwrap_or_else(|| panic!("{}: no failed attempt", a.tag));
    // The first step needing more than 6 iterations either fails there or is accepted on the loose tolerance
    // at iteration 6 (then a later step fails); no failure can come earlier.
    let first_failed: usize = cut
        .strip_prefix("step ")
        .and_then(|r| r.split(':').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{}: unreadable message `{cut}`", a.tag));
    assert!(
        first_failed >= k,
        "{}: first failure `{cut}` before step {k}",
        a.tag
    );
    assert_same_steps(&a, &b, 0..k);
    assert_records_intact(&a);
    assert_ledger(&a);
    assert!(
        a.outcome.records.len() > k + 1,
        "{}: no step after the cut",
        a.tag
    );
    println!(
        "[rollback, mid-run] steps 0..{k} bit-identical; then {} more steps, {} cut-backs, status {}",
        a.outcome.records.len() - k,
        a.outcome.cutbacks,
        a.outcome.status()
    );
}

// ------------------------------------------------------------------------------------------------------------
// 5. Several cracks: the layered block past its peak
// ------------------------------------------------------------------------------------------------------------

#[test]
fn multi_crack_block_is_traced_past_its_peak() {
    let c = case("multi_crack.toml", &[]);
    let r = run("multi_crack", &c);
    let o = &r.outcome;
    let tag = &r.tag;
    assert!(
        o.completed() && o.status() == "completed",
        "{tag}: {}",
        o.status()
    );
    assert_records_intact(&r);
    let imb = assert_ledger(&r);
    let recs = &o.records;
    let peak = max_load(recs);
    let ps = o.peak_step;
    let last = recs.last().unwrap();
    let min_after = recs[ps..]
        .iter()
        .map(|x| x.load_n)
        .fold(f64::INFINITY, f64::min);
    assert!(
        min_after < 0.5 * peak,
        "{tag}: the load falls only to {min_after} N after the peak {peak} N"
    );
    let f = c.stop.load_fraction.unwrap();
    assert!(last.load_n < f * peak, "{tag}: last load {} N", last.load_n);

    // Which plane each interface is on (x = L/5 … 4L/5).
    let length = r.model.mesh.coords.iter().map(|x| x[0]).fold(0.0, f64::max);
    let plane: Vec<usize> = (0..r.model.mesh.interfaces.len())
        .map(|i| (interface_midpoint(&r.model, i)[0] / (length / 5.0)).round() as usize)
        .collect();
    assert!(plane.iter().all(|p| (1..=4).contains(p)));
    let planes_softened = |step: usize| {
        let mut p: Vec<usize> = (0..plane.len())
            .filter(|&i| r.trace.kappa[step][i] > 0.0)
            .map(|i| plane[i])
            .collect();
        p.dedup();
        p.sort();
        p.dedup();
        p
    };
    let at_peak = planes_softened(ps);
    assert!(
        at_peak.len() >= 2,
        "{tag}: cracks on planes {at_peak:?} only at the peak"
    );
    // One plane localises: the one with the largest final κ; all its interfaces soften, at least one cracks.
    let kf = &r.trace.kappa[recs.len() - 1];
    let (imax, _) = kf
        .iter()
        .enumerate()
        .fold((0, 0.0), |b, (i, &k)| if k > b.1 { (i, k) } else { b });
    let loc = plane[imax];
    assert!(
        (0..plane.len())
            .filter(|&i| plane[i] == loc)
            .all(|i| kf[i] > 0.0),
        "{tag}: plane {loc} does not soften across"
    );
    assert!(last.cracked_interfaces >= 1, "{tag}: nothing cracked");
    // The other planes unload: their κ stops growing before the load has fallen to half the peak.
    let half = ps
        + recs[ps..]
            .iter()
            .position(|x| x.load_n < 0.5 * peak)
            .unwrap();
    for i in (0..plane.len()).filter(|&i| plane[i] != loc) {
        assert!(
            kf[i] == r.trace.kappa[half][i],
            "{tag}: interface {i} on plane {} still softens after step {half}: κ {} → {}",
            plane[i],
            r.trace.kappa[half][i],
            kf[i]
        );
    }
    // The path snaps back: the end displacement decreases on part of the post-peak path.
    let decreasing = recs[ps..]
        .windows(2)
        .filter(|w| w[1].platen_disp_m < w[0].platen_disp_m)
        .count();
    assert!(decreasing > 0, "{tag}: no snap-back");
    println!(
        "[{tag}] peak {peak:.5e} N at step {ps} (planes softened there {at_peak:?}), localised on plane {loc}, \
         min load after the peak {:.3} of it, {decreasing} post-peak steps with decreasing u, max ledger {imb:.2e}",
        min_after / peak
    );
}

/// The default dissipation threshold of `auto` control is 1e-3 × G_fI L t of the median GBK interface: checked
/// on the UCS specimen's committed mesh (2745 interfaces of different lengths, taken here from the mesh
/// coordinates, not from the interface frames); a model with elastic interfaces only has none.
#[test]
fn default_dissipation_threshold_is_a_thousandth_of_the_median_interface_fracture_energy() {
    use czfem::solver::path::{default_dissipation_threshold, DISSIPATION_THRESHOLD_FRACTION};
    let c = case("ucs.toml", &[]);
    let model = czfem::run::prepare(&c, None, None).expect("ucs prepares");
    let gf_i = c.materials["sr1"]
        .cohesive
        .as_ref()
        .expect("cohesive law")
        .gf_i;
    let mut energies: Vec<f64> = model
        .mesh
        .interfaces
        .iter()
        .map(|f| {
            let (a, b) = (model.mesh.coords[f.nodes[0]], model.mesh.coords[f.nodes[1]]);
            gf_i * (a[0] - b[0]).hypot(a[1] - b[1]) * model.thickness
        })
        .collect();
    energies.sort_by(f64::total_cmp);
    let expected = DISSIPATION_THRESHOLD_FRACTION * energies[energies.len() / 2];
    let got = default_dissipation_threshold(&model).expect("a GBK model has a threshold");
    println!(
        "{} interfaces, G_fI L t from {:.3e} to {:.3e} J; threshold {got:.6e} J",
        energies.len(),
        energies[0],
        energies[energies.len() - 1]
    );
    assert!(
        (got - expected).abs() <= 1e-12 * expected,
        "{got} against {expected}"
    );

    let elastic = parse(
        &case_text("brazilian_elastic.toml"),
        "brazilian_elastic.toml",
    );
    let elastic_model = czfem::run::prepare(&elastic, None, None).expect("elastic disc prepares");
    assert_eq!(default_dissipation_threshold(&elastic_model), None);
}

/// Known issue 2 of docs/solver.md: the block with 10 % and 20 % strength scatter (seed 7) stops without
/// relaxation steps (the stall rule after shrinking loose steps, "could not be completed by any control
/// mode"). With `relaxation = true` it snaps at the held platen displacement (the block has no monitor) and
/// completes to 5 % of the peak, the damping taking a minor part of the energy (4–5 % measured; limit 10 %)
/// and the ledger, damping included, closed to 1 % at every record.
#[test]
fn relaxation_completes_the_multi_crack_variants_that_stop_without_it() {
    for cov in ["0.1", "0.2"] {
        let scatter = format!("heterogeneity = {{ cov = {cov}, seed = 7 }}");
        let line = "heterogeneity = { cov = 0.3, seed = 4 }";
        let plain = run(
            &format!("multi_crack, cov {cov}"),
            &case("multi_crack.toml", &[(line, &scatter)]),
        );
        assert!(
            !plain.outcome.completed(),
            "multi_crack, cov {cov}: completes without relaxation: known issue 2 is gone, update the docs"
        );
        let edits = [
            (line, scatter.as_str()),
            ("[control]\n", "[control]\nrelaxation = true\n"),
        ];
        let c = case("multi_crack.toml", &edits);
        let r = run(&format!("multi_crack, cov {cov}, relaxation"), &c);
        let (o, tag) = (&r.outcome, &r.tag);
        assert!(o.completed(), "{tag}: {}", o.status());
        assert_records_intact(&r);
        let imb = assert_ledger(&r);
        let first = *o.relaxation_steps.first().expect("relaxation steps");
        assert!(first > o.peak_step, "{tag}: relaxation before the peak");
        assert_same_steps(&r, &plain, 0..first);
        let last = o.records.last().unwrap();
        let peak = o.records[o.peak_step].load_n;
        assert!(last.load_n < c.stop.load_fraction.unwrap() * peak);
        assert!(
            last.relaxation_j < 0.1 * last.dissipated_j,
            "{tag}: damping {} J against {} J dissipated",
            last.relaxation_j,
            last.dissipated_j
        );
        println!(
            "[{tag}] {} relaxation steps from step {first}, end load {:.3} of the peak, damping {:.2e} of the \
             dissipation, max ledger {imb:.2e}",
            o.relaxation_steps.len(),
            last.load_n / peak,
            last.relaxation_j / last.dissipated_j
        );
    }
}

/// The damping of relaxation steps is the elastic stiffness `C = K0`, in the force and in the matrix alike:
/// on the elastic bar (`K_T = K0` at the undeformed state) the damping force of an increment δ equals the
/// change of the internal force, `γ (f_int(δ) − f_int(0))`, to round-off, and the damped response to the
/// reference load is the undamped one divided by `1 + γ` (both to 1e-10).
#[test]
fn relaxation_damping_is_the_elastic_stiffness_in_force_and_matrix() {
    use czfem::solver::newton::{State, StepKind, System};
    let c = case("bar_snapback.toml", &[]);
    let model = czfem::run::prepare(&c, None, None).expect("model");
    let mut system = System::new(&model).expect("system");
    let committed = vec![[czfem::law::gbk::GbkState::default(); 2]; model.mesh.interfaces.len()];
    let mut zero = State::zero(&model);
    let d0 = system
        .reference_response(&committed, &mut zero, StepKind::Implicit)
        .expect("elastic response");
    system.capture_damping();
    // a small elastic increment along the undamped response
    let scale = 1e-3 / d0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut moved = State::zero(&model);
    moved.a = d0.iter().map(|v| v * scale * 1e-6).collect();
    let n = model.dofs.n_eq;
    let internal = |system: &mut System, state: &mut State| {
        system.evaluate(&committed, state, false).expect("evaluate");
        let mut f = vec![0.0; n];
        model.dofs.gather(&system.f_full, &mut f);
        f
    };
    let (f0, f1) = (
        internal(&mut system, &mut zero),
        internal(&mut system, &mut moved),
    );
    let gamma = 0.7;
    let origin_a = vec![0.0; n];
    let kind = StepKind::Relaxed {
        gamma,
        origin: &origin_a,
    };
    let damping = system.damping_force(kind, &moved.a);
    let norm = f1.iter().map(|v| v.abs()).fold(0.0f64, f64::max);
    for e in 0..n {
        let expected = gamma * (f1[e] - f0[e]);
        assert!(
            (damping[e] - expected).abs() <= 1e-10 * gamma * norm,
            "equation {e}: damping force {} N, γ Δf_int {expected} N",
            damping[e]
        );
    }
    let mut origin = State::zero(&model);
    let d1 = system
        .reference_response(&committed, &mut origin, kind)
        .expect("damped response");
    let big = d0.iter().map(|v| v.abs()).fold(0.0f64, f64::max);
    for e in 0..n {
        assert!(
            (d1[e] * (1.0 + gamma) - d0[e]).abs() <= 1e-10 * big,
            "equation {e}: damped {} vs undamped {} / (1 + γ)",
            d1[e],
            d0[e]
        );
    }
}
