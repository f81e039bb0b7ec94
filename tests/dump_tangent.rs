//! `czfem run CASE --dump-tangent STEP` (`czfem::output::tangent`): the linear system of the first Newton
//! iteration of a step, written as Matrix Market files through sprs, read back with sprs's reader.
//!
//! Checked on the cohesive bar (`cases/bar_snapback.toml`, one interface, a few hundred equations):
//! - the files have the model's equation count (`K` n × n, `[f̂ | r]` and `[d_f | d_r]` n × 2), `f̂` is the
//!   platen's 1 N reference force;
//! - the run's solution solves the written system: `‖K x − b‖∞ ≤ 1e-12 (‖K‖∞ ‖x‖∞ + ‖b‖∞)` for both
//!   columns (a backward error at round-off, as a pivoted LU gives);
//! - at step 1 (the undeformed state, where Newton starts from the committed state), `d_f` at the loaded
//!   platen equals the initial tangent rate the run reports (`PathOutcome::initial_platen_rate`, from its
//!   own factorisation of the same matrix) to 1e-12;
//! - at a later step (indirect control, secant predictor) the residual column is not zero;
//! - a step the run never reaches, step 0 and a value that is no number are refused with an `error:` and a
//!   non-zero exit, the run's other results written in the first case.

use czfem::case::Case;
use czfem::run::{run, RunOptions, RunResult};
use sprs::{CsMat, TriMat};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn out_dir(tag: &str) -> PathBuf {
    root().join("target/test-output/dump_tangent").join(tag)
}

fn bar() -> Case {
    Case::load(&root().join("cases/bar_snapback.toml")).expect("bar_snapback.toml loads")
}

fn run_dumping(tag: &str, step: usize) -> RunResult {
    let options = RunOptions {
        out_dir: Some(out_dir(tag)),
        quiet: true,
        dump_tangent: Some(step),
        ..Default::default()
    };
    run(&bar(), &options).unwrap_or_else(|e| panic!("{tag}: {e}"))
}

fn read(dir: &Path, step: usize, what: &str) -> CsMat<f64> {
    let path = dir.join(format!("tangent_step_{step:05}_{what}.mtx"));
    let m: TriMat<f64> =
        sprs::io::read_matrix_market(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    m.to_csc()
}

/// Column `c` of an n × 2 matrix, dense.
fn column(m: &CsMat<f64>, c: usize) -> Vec<f64> {
    (0..m.rows())
        .map(|i| m.get(i, c).copied().unwrap_or(0.0))
        .collect()
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// The written system of `step` and checks that the solution solves it; returns (f̂, r, d_f, d_r).
fn checked_system(r: &RunResult, step: usize) -> [Vec<f64>; 4] {
    let n = r.model.dofs.n_eq;
    let k = read(&r.out_dir, step, "K");
    let rhs = read(&r.out_dir, step, "rhs");
    let sol = read(&r.out_dir, step, "solution");
    assert_eq!(k.shape(), (n, n));
    assert_eq!((rhs.shape(), sol.shape()), ((n, 2), (n, 2)));
    // ‖K‖∞: the largest absolute row sum
    let mut rows = vec![0.0; n];
    for (v, (i, _)) in k.iter() {
        rows[i] += v.abs();
    }
    let k_norm = max_abs(&rows);
    let mut columns = Vec::new();
    for c in 0..2 {
        let (b, x) = (column(&rhs, c), column(&sol, c));
        let mut kx = vec![0.0; n];
        for (v, (i, j)) in k.iter() {
            kx[i] += v * x[j];
        }
        let residual: Vec<f64> = kx.iter().zip(&b).map(|(a, b)| a - b).collect();
        let bound = 1e-12 * (k_norm * max_abs(&x) + max_abs(&b));
        assert!(
            max_abs(&residual) <= bound,
            "step {step}, column {c}: |K x − b| = {:.3e} > {bound:.3e}",
            max_abs(&residual)
        );
        columns.push((b, x));
    }
    let [(f, df), (res, dr)] = [columns.remove(0), columns.remove(0)];
    [f, res, df, dr]
}

#[test]
fn the_dumped_system_of_the_first_step_is_the_run_s_initial_tangent() {
    let r = run_dumping("step1", 1);
    assert!(r.outcome.completed(), "{}", r.outcome.status());
    let [f, _, df, _] = checked_system(&r, 1);
    let master = r.model.platens[r.model.load_platen.expect("a loaded platen")]
        .master
        .expect("the platen has a master equation") as usize;
    assert!((f.iter().sum::<f64>() - 1.0).abs() < 1e-12 && (f[master] - 1.0).abs() < 1e-12);
    let rate = r.outcome.initial_platen_rate.expect("a platen rate");
    assert!(
        (df[master] - rate).abs() <= 1e-12 * rate.abs(),
        "d_f at the platen {:e} vs the initial rate {rate:e}",
        df[master]
    );
}

#[test]
fn a_later_step_s_system_carries_its_residual_and_is_solved_by_the_run_s_solution() {
    let r = run_dumping("step40", 40);
    assert!(r.outcome.records.len() > 40);
    let [_, res, _, dr] = checked_system(&r, 40);
    assert!(
        max_abs(&res) > 0.0 && max_abs(&dr) > 0.0,
        "a zero residual column"
    );
}

fn czfem(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_czfem"))
        .args(args)
        .output()
        .expect("czfem runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_step_never_reached_zero_and_a_bad_value_are_refused() {
    let case = root().join("cases/bar_snapback.toml");
    let case = case.to_str().expect("utf-8 path");
    let dir = out_dir("never");
    let dir_s = dir.to_str().expect("utf-8 path");
    let (ok, err) = czfem(&[
        "run",
        case,
        "--out",
        dir_s,
        "--quiet",
        "--dump-tangent",
        "100000",
    ]);
    assert!(!ok, "a step beyond the run succeeded");
    assert!(
        err.starts_with("error:")
            && err.contains("--dump-tangent 100000")
            && err.contains("without reaching step 100000"),
        "{err}"
    );
    // the run's own results are written
    let summary = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    assert!(summary.contains("\"status\": \"completed\""), "{summary}");
    assert!(!dir.join("tangent_step_100000_K.mtx").exists());
    let (ok, err) = czfem(&["run", case, "--out", dir_s, "--dump-tangent", "0"]);
    assert!(
        !ok && err.starts_with("error:") && err.contains("step 0 is the initial state"),
        "{err}"
    );
    let (ok, err) = czfem(&["run", case, "--out", dir_s, "--dump-tangent", "two"]);
    assert!(!ok && err.contains("invalid value 'two'"), "{err}");
}
