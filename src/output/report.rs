//! The short report `czfem run` prints at the end: peak, strength, where cracking started, crack counts,
//! energy balance and time.

use crate::output::summary::Summary;
use std::fmt::Write;
use std::path::Path;

/// Human-readable end-of-run report.
pub fn final_report(s: &Summary, out_dir: &Path) -> String {
    let mut t = String::new();
    let _ = writeln!(t, "{}: {}", s.case, s.status);
    let _ = writeln!(
        t,
        "  mesh        {} triangles, {} interfaces, {} equations, {} nonzeros",
        s.triangles, s.interfaces, s.dofs, s.solver.nonzeros
    );
    let _ = writeln!(
        t,
        "  path        {} steps, {} Newton iterations ({:.1}/step), {} cut-backs",
        s.steps,
        s.newton_iterations,
        s.newton_iterations as f64 / s.steps.max(1) as f64,
        s.cutbacks
    );
    if let (Some(first), Some(last)) = (s.relaxation_steps.first(), s.relaxation_steps.last()) {
        let _ = writeln!(
            t,
            "  relaxation  {} relaxation steps, steps {first}–{last}; their damping absorbed {:.4e} J ({:.1} % of \
             the dissipation)",
            s.relaxation_steps.len(),
            s.relaxation_dissipated_J,
            100.0 * s.relaxation_dissipated_J
                / (s.dissipated_J + s.relaxation_dissipated_J).max(f64::MIN_POSITIVE)
        );
    }
    let _ = writeln!(
        t,
        "  peak load   {:.6e} N at step {}",
        s.peak_load_N, s.peak_step
    );
    if let Some(v) = s.brazilian_strength_Pa {
        let _ = writeln!(t, "  strength    2P/(πDt) = {:.4} MPa", v / 1e6);
    }
    if let Some(v) = s.ucs_Pa {
        let _ = writeln!(t, "  UCS         P/(Wt) = {:.4} MPa", v / 1e6);
    }
    if let Some(v) = s.effective_modulus_Pa {
        let _ = writeln!(t, "  modulus     effective {:.4} GPa", v / 1e9);
    }
    if let (Some(r), Some(lo), Some(hi)) = (
        s.stiffness_ratio_to_continuum,
        s.predicted_stiffness_fraction_min,
        s.predicted_stiffness_fraction_max,
    ) {
        let _ = writeln!(
            t,
            "  compliance  stiffness {:.4} of the continuum (predicted {:.4}–{:.4})",
            r, lo, hi
        );
    }
    if let Some(c) = &s.first_softening {
        let _ = writeln!(
            t,
            "  cracking    first softening at step {} (load {:.4e} N) around ({:.2}, {:.2}) mm",
            c.step,
            c.load_n,
            1e3 * c.position_m[0],
            1e3 * c.position_m[1]
        );
    }
    if let Some(c) = &s.first_full_crack {
        let _ = writeln!(
            t,
            "              first full crack at step {} (load {:.4e} N) around ({:.2}, {:.2}) mm",
            c.step,
            c.load_n,
            1e3 * c.position_m[0],
            1e3 * c.position_m[1]
        );
    }
    let _ = writeln!(
        t,
        "  cracks      peak: {} tension, {} shear ({} softening); end: {} tension, {} shear ({} softening)",
        s.cracked_tension_at_peak,
        s.cracked_shear_at_peak,
        s.softening_at_peak,
        s.cracked_tension_final,
        s.cracked_shear_final,
        s.softening_final
    );
    if let Some(c) = &s.main_crack_final {
        let _ = writeln!(
            t,
            "  main crack  {} fully cracked interfaces, {} = {:.2} … {:.2} mm ({:.0} % of the specimen's {:.2} … {:.2} mm)",
            c.interfaces,
            c.axis,
            1e3 * c.from_m,
            1e3 * c.to_m,
            100.0 * c.span_fraction(),
            1e3 * c.specimen_from_m,
            1e3 * c.specimen_to_m
        );
    }
    if let Some(d) = &s.disc_cracks {
        let r = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.2} R"));
        let _ = writeln!(
            t,
            "  disc        first full crack {} from the centre; main crack up to {} from the loaded diameter, \
             joins the loaded jaw: {}, the opposite jaw: {}",
            r(d.first_full_crack_r),
            r(d.main_crack_offset_r),
            if d.joins_loaded_jaw { "yes" } else { "no" },
            if d.joins_opposite_jaw { "yes" } else { "no" }
        );
    }
    let _ = writeln!(
        t,
        "  energy      W = {:.4e} J, stored {:.4e} J, dissipated {:.4e} J, imbalance {:.2e} (max {:.2e})",
        s.external_work_J, s.stored_J, s.dissipated_J, s.energy_imbalance_rel, s.energy_imbalance_max_rel
    );
    // the share partial refactorisation kept, when the multifrontal LU kept any
    let kept = match s.solver.factor_work_kept {
        k if k > 0.0 => format!(", {:.0} % of its elimination kept", 100.0 * k),
        _ => String::new(),
    };
    let _ = write!(
        t,
        "  time        {:.2} s wall ({:.2} s assembly + law, {:.2} s factorisation{kept}); output in {}",
        s.wall_s,
        s.solver.assembly_s,
        s.solver.factorisation_s,
        out_dir.display()
    );
    for w in &s.warnings {
        let _ = write!(t, "\n  warning     {w}");
    }
    t
}
