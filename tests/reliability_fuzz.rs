//! Fuzz-style layer: the shipped single-interface verification cases (`cases/verification/*.toml`) with one
//! numeric value replaced by a hostile one (0, −0, ±1e±300, ±∞, NaN, subnormals, ×10, ×0.1, sign flips;
//! for integers 0, −1, 2³², i64::MAX). Every mutated case must either be refused with a message, or run to
//! a true end: `completed` with an energy imbalance within 1 % (the ledger rule of docs/verification.md),
//! or `stopped: <reason>`; and `summary.json` must say the same as the run. The runs are in-process and
//! capped at 2000 steps (a cap stops a run with its own status, it does not hide one).

use czfem::case::Case;
use czfem::run::{run, RunOptions};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::path::{Path, PathBuf};

/// Steps a mutated run may take (the shipped cases need at most 703).
const MAX_STEPS: usize = 2000;
/// Largest accepted |energy imbalance| of a completed run, relative.
const IMBALANCE: f64 = 1e-2;

fn cases() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("cases/verification");
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

/// Paths (table keys and array indices) of every numeric value of a TOML document.
fn numeric_leaves(v: &toml::Value, at: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match v {
        toml::Value::Integer(_) | toml::Value::Float(_) => out.push(at.clone()),
        toml::Value::Table(t) => {
            for (k, x) in t {
                at.push(k.clone());
                numeric_leaves(x, at, out);
                at.pop();
            }
        }
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                at.push(i.to_string());
                numeric_leaves(x, at, out);
                at.pop();
            }
        }
        _ => {}
    }
}

fn leaf<'a>(v: &'a mut toml::Value, path: &[String]) -> &'a mut toml::Value {
    path.iter().fold(v, |v, k| match v {
        toml::Value::Table(t) => t.get_mut(k).unwrap(),
        toml::Value::Array(a) => &mut a[k.parse::<usize>().unwrap()],
        _ => unreachable!(),
    })
}

const FLOATS: [f64; 12] = [
    0.0,
    -0.0,
    1e300,
    -1e300,
    1e-300,
    -1e-300,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    5e-324,
    -5e-324,
    2.2e-308,
];

/// The replacement number `choice` for the value `old`.
fn hostile(old: &toml::Value, choice: usize) -> toml::Value {
    let x = match old {
        toml::Value::Integer(i) => *i as f64,
        toml::Value::Float(f) => *f,
        _ => unreachable!(),
    };
    if let toml::Value::Integer(i) = old {
        let ints = [0, -1, 1 << 32, i64::MAX, i.saturating_mul(10)];
        if choice % 2 == 0 {
            return toml::Value::Integer(ints[choice / 2 % ints.len()]);
        }
    }
    match choice % 15 {
        12 => toml::Value::Float(10.0 * x),
        13 => toml::Value::Float(0.1 * x),
        14 => toml::Value::Float(-x),
        k => toml::Value::Float(FLOATS[k]),
    }
}

/// Checks the property for one mutated case; `Err` describes a violation.
fn check(path: &Path, leaf_path: &[String], new: &toml::Value) -> Result<(), String> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut doc: toml::Value = toml::from_str(&text).unwrap();
    *leaf(&mut doc, leaf_path) = new.clone();
    let mutated = toml::to_string(&doc).unwrap();
    let what = format!(
        "{} with {} = {}",
        path.file_name().unwrap().to_string_lossy(),
        leaf_path.join("."),
        shown(new)
    );
    let mut case = match Case::parse(&mutated, path) {
        Ok(c) => c,
        Err(e) if !e.to_string().is_empty() => return Ok(()),
        Err(_) => return Err(format!("{what}: refused without a message")),
    };
    case.stop.max_steps = case.stop.max_steps.min(MAX_STEPS);
    case.output.figures = false;
    let dir = tempfile::tempdir().unwrap();
    let options = RunOptions {
        out_dir: Some(dir.path().to_path_buf()),
        quiet: true,
        dump_tangent: None,
        ..RunOptions::default()
    };
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run(&case, &options)))
        .map_err(|_| format!("{what}: panicked"))?;
    let on_disk = std::fs::read_to_string(dir.path().join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["status"].as_str().map(str::to_string));
    match result {
        Err(e) => {
            let message = e.to_string();
            if message.is_empty() {
                return Err(format!("{what}: failed without a message"));
            }
            match on_disk {
                Some(s) if s.starts_with("stopped: ") => Ok(()),
                None => Ok(()),
                Some(s) => Err(format!(
                    "{what}: failed ({message}) but summary.json says {s:?}"
                )),
            }
        }
        Ok(r) => {
            let s = &r.summary;
            if on_disk.as_deref() != Some(s.status.as_str()) {
                return Err(format!(
                    "{what}: summary.json {on_disk:?}, run {:?}",
                    s.status
                ));
            }
            if r.outcome.completed() {
                let ok = s.status == "completed" && s.energy_imbalance_max_rel <= IMBALANCE;
                if !ok {
                    return Err(format!(
                        "{what}: {} with energy imbalance {:e}",
                        s.status, s.energy_imbalance_max_rel
                    ));
                }
                Ok(())
            } else if s.status.starts_with("stopped: ") {
                Ok(())
            } else {
                Err(format!("{what}: not completed, status {:?}", s.status))
            }
        }
    }
}

/// A number as the report shows it.
fn shown(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) => format!("{f:e}"),
        other => other.to_string(),
    }
}

/// Mutated cases per run; `CZFEM_FUZZ_CASES=N` runs more (the draws are deterministic, so a run of N
/// includes the cases of every smaller run).
fn case_count() -> usize {
    std::env::var("CZFEM_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64)
}

#[test]
fn mutated_verification_cases_fail_cleanly_or_complete_correctly() {
    let files = cases();
    assert!(files.len() >= 10, "{files:?}");
    let leaves: Vec<Vec<Vec<String>>> = files
        .iter()
        .map(|p| {
            let doc: toml::Value = toml::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
            let mut out = Vec::new();
            numeric_leaves(&doc, &mut Vec::new(), &mut out);
            out
        })
        .collect();
    let mut runner = TestRunner::new_with_rng(
        Config::default(),
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    );
    let strategy = (0..files.len(), any::<prop::sample::Index>(), 0usize..30);
    // every draw is checked and every violation listed (no shrinking: the draws are single values)
    let mut failures = std::collections::BTreeSet::new();
    for _ in 0..case_count() {
        let (f, leaf_index, choice) = strategy.new_tree(&mut runner).unwrap().current();
        let path_in_doc = &leaves[f][leaf_index.index(leaves[f].len())];
        let text = std::fs::read_to_string(&files[f]).unwrap();
        let mut doc: toml::Value = toml::from_str(&text).unwrap();
        let new = hostile(leaf(&mut doc, path_in_doc), choice);
        if let Err(e) = check(&files[f], path_in_doc, &new) {
            failures.insert(e);
        }
    }
    assert!(
        failures.is_empty(),
        "{} violations:\n{}",
        failures.len(),
        failures.into_iter().collect::<Vec<_>>().join("\n")
    );
}
