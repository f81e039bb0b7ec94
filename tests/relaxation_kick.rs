//! The kick of relaxations that follow one another (`control.relaxation_kick_growth`,
//! `solver::path::relaxation_kick`) and the restart of Newton's iteration after a release of held points
//! (`control.restart_after_release`): their input checks, and that neither changes a path that does not
//! need it.
//!
//! The coarse disc of tests/relaxation.rs (`cases/brazilian.toml` at h = 4 mm, gmsh on PATH) relaxes twice,
//! each time after ordinary steps converged (measured: relaxations from steps 449 and 510), so no relaxation
//! follows another one and the kick never grows: with `relaxation_kick_growth = 2` every step of the path is
//! the same as without, to the bit. The growth itself, the factor through cycles whose damping stayed within
//! `RELAX_KICK_DAMPING_SHARE` of their dissipation and back down after a costly one, is tested on the policy
//! (`a_kick_grows_through_cheap_cycles_and_shrinks_after_a_costly_one` in `solver::path::relax`); the
//! full block disc it was made for is in docs/results_blocks.md ("Past the peak").

use czfem::case::Case;
use std::path::{Path, PathBuf};

mod common;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `cases/verification/mode_i.toml` with `extra` added to its `[control]` table.
fn mode_i_with(extra: &str) -> String {
    let text = std::fs::read_to_string(root().join("cases/verification/mode_i.toml")).unwrap();
    text.replace(
        "\"../../meshes/",
        &format!("\"{}/meshes/", root().display()),
    )
    .replace("[control]\n", &format!("[control]\n{extra}\n"))
}

fn error_of(extra: &str) -> String {
    Case::parse(&mode_i_with(extra), Path::new("c.toml"))
        .expect_err(extra)
        .to_string()
}

#[test]
fn the_kick_growth_and_the_restart_refuse_what_they_cannot_do() {
    for bad in ["0.5", "0.0", "-2", "17", "nan", "inf"] {
        let e = error_of(&format!(
            "relaxation = true\nrelaxation_kick_growth = {bad}"
        ));
        assert!(
            e.contains("control.relaxation_kick_growth") && e.contains("[1, 16]"),
            "{bad}: {e}"
        );
    }
    let e = error_of("relaxation_kick_growth = 2");
    assert!(
        e.contains("control.relaxation_kick_growth") && e.contains("relaxation = true"),
        "{e}"
    );
    let e = error_of("restart_after_release = true");
    assert!(
        e.contains("control.restart_after_release") && e.contains("release_held = true"),
        "{e}"
    );
    let case = Case::parse(
        &mode_i_with(
            "relaxation = true\nrelaxation_kick_growth = 2\nrelease_held = true\nrestart_after_release = true",
        ),
        Path::new("c.toml"),
    )
    .expect("valid keys");
    assert_eq!(case.control.relaxation_kick_growth, 2.0);
    assert!(case.control.restart_after_release);
    // off by default
    let plain = Case::parse(&mode_i_with(""), Path::new("c.toml")).expect("the case");
    assert_eq!(plain.control.relaxation_kick_growth, 1.0);
    assert!(!plain.control.restart_after_release);
}

#[test]
fn a_kick_grows_only_where_a_relaxation_follows_a_relaxation() {
    let run = |grow: bool| {
        if let Err(e) = czfem::mesh::gmsh_version() {
            panic!("this test needs the gmsh command on PATH: {e}");
        }
        let mut case = Case::load(&root().join("cases/brazilian.toml")).expect("brazilian.toml");
        assert!(case.control.relaxation, "cases/brazilian.toml relaxes");
        if grow {
            case.control.relaxation_kick_growth = 2.0;
        }
        let tag = if grow { "grow" } else { "plain" };
        common::run_quiet(&case, Some(4e-3), "relaxation_kick", tag)
    };
    let (plain, grown) = common::without_and_with(run);
    let steps = &plain.summary.relaxation_steps;
    assert!(
        !steps.is_empty(),
        "the coarse disc no longer relaxes: this test needs a run with relaxations"
    );
    // no relaxation directly after another one: within a run of relaxation steps the monitor moves only at
    // the first (a relaxation that followed another would start with its kick inside the run)
    let records = &plain.outcome.records;
    for &k in steps.iter().filter(|k| steps.contains(&(*k - 1))) {
        let (m0, m1) = (records[k - 1].monitor_m, records[k].monitor_m);
        assert!(
            (m1 - m0).abs() <= 1e-9 * m0.abs(),
            "step {k}: a relaxation starts right after another one (monitor {m0:e} → {m1:e} m): this \
             test needs a run without such cycles"
        );
    }
    let starts: Vec<usize> = steps
        .iter()
        .copied()
        .filter(|k| !steps.contains(&(k - 1)))
        .collect();
    eprintln!(
        "{} relaxation steps, relaxations from steps {starts:?}; {} steps",
        steps.len(),
        plain.summary.steps
    );
    assert_eq!(plain.outcome.records, grown.outcome.records);
    assert_eq!(plain.summary.status, grown.summary.status);
}
