//! Performance benchmark: the elastic Brazilian disc of `meshes/brazilian_disc.geo` with an
//! elastic interface on every inter-element edge (the case of `cases/brazilian_elastic.toml`: α = 50,
//! rigid top jaw, plane stress, 25 mm thick), meshed by gmsh at each size `h`.
//!
//! Per size it reports the counts (triangles, interfaces, equations, stored matrix entries) and the median
//! over `repeats` runs of: the pattern build ([`Assembler::new`]), one assembly (law update at every
//! interface point + `K_T` + `f_int`), the symbolic analysis ([`LuSolver::new`]), one numeric factorisation,
//! one two-column solve; once: the wall time of the whole elastic run (`run_path`: system set-up, predictor
//! and the load step, no output) and the gmsh + lacing time. Times in s.
//!
//! Each size runs in a child process (`std::env::current_exe()` with the hidden first argument
//! [`CHILD_ARG`]) so that the peak resident memory (`VmHWM`) is that of one size. A binary that calls
//! [`run_benchmark`] must therefore start with
//! `if let Some(code) = czfem::bench::child_entry() { return code; }`; [`measure`] is the in-process
//! child side.

use crate::assembly::{Assembler, AssemblyError, PointResult, PointRule};
use crate::case::{Case, CaseError};
use crate::law::gbk::GbkState;
use crate::linsolve::{LuSolver, Method, SolveError};
use crate::mesh::MeshError;
use crate::model::{build_model, insert_rule};
use crate::solver::path::{run_path, PathError, PathSettings};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;
use std::process::{Command, ExitCode};
use std::time::Instant;

/// First argument that turns a binary into a benchmark child: `EXE __czfem-bench-child H REPEATS METHOD`.
pub const CHILD_ARG: &str = "__czfem-bench-child";

/// Prefix of the one stdout line a child writes (followed by the JSON of a [`BenchRow`]).
const ROW_PREFIX: &str = "CZFEM_BENCH_ROW ";

/// The `.geo` of the disc, embedded so the benchmark runs from any folder.
const DISC_GEO: &str = include_str!("../meshes/brazilian_disc.geo");

/// The case: the shipped `cases/brazilian_elastic.toml`, one source for the benchmark and the runs (the
/// benchmark meshes the disc itself at each size; the case's `[mesh]` is not read).
const DISC_CASE: &str = include_str!("../cases/brazilian_elastic.toml");

/// Errors of the benchmark.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error("benchmark: invalid {parameter}: {reason}")]
    Invalid {
        parameter: &'static str,
        reason: String,
    },
    #[error("benchmark case: {0}")]
    Case(#[from] CaseError),
    #[error("benchmark mesh at h = {h:e} m: {source}")]
    Mesh { h: f64, source: MeshError },
    #[error("benchmark assembly: {0}")]
    Assembly(#[from] AssemblyError),
    #[error("benchmark linear solver: {0}")]
    Solve(#[from] SolveError),
    #[error("benchmark run: {0}")]
    Path(#[from] PathError),
    #[error("benchmark: {context}: {source}")]
    Io {
        context: String,
        source: std::io::Error,
    },
    #[error("benchmark child for h = {h:e} m failed ({status}): {stderr}")]
    Child {
        h: f64,
        status: String,
        stderr: String,
    },
    #[error("benchmark child for h = {h:e} m: unreadable result: {reason}")]
    ChildOutput { h: f64, reason: String },
}

/// One size of the benchmark. Times in s (medians over `repeats` unless stated), memory in bytes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchRow {
    /// Element size passed to gmsh (m).
    pub h_m: f64,
    pub triangles: usize,
    pub interfaces: usize,
    /// Equations (free DOFs + the jaw's master DOF).
    pub dofs: usize,
    /// Stored entries of `K_T`.
    pub nonzeros: usize,
    pub repeats: usize,
    /// `"cholesky"`, `"frontal_lu"` or `"lu"`: the factorisation used.
    pub factorisation: String,
    /// Stored entries of the Cholesky factor (supernodal storage), when one was analysed.
    pub factor_entries: Option<usize>,
    /// gmsh + reading + interface insertion + model (once).
    pub mesh_s: f64,
    /// [`Assembler::new`]: pattern, entry positions, bulk stiffness.
    pub pattern_s: f64,
    /// Law update at every interface point + `K_T` values + `f_int`.
    pub assembly_s: f64,
    /// [`LuSolver::with_method`]: symbolic analysis (ordering, elimination tree, supernodes, workspace).
    pub symbolic_s: f64,
    /// [`LuSolver::refactorize`] (a numeric factorisation; `factorize` would keep an unchanged one).
    pub numeric_s: f64,
    /// Two-column solve [`LuSolver::solve_in_place`].
    pub solve_s: f64,
    /// The factorisation of the same tangent made unsymmetric (the off-diagonal entries above the diagonal
    /// scaled by up to 1 %, as a softened cohesive tangent is): `"frontal_lu"` or `"lu"`.
    pub unsymmetric_factorisation: String,
    /// Numeric factorisation and two-column solve of that unsymmetric tangent.
    pub unsymmetric_numeric_s: f64,
    pub unsymmetric_solve_s: f64,
    /// Lanes of the multifrontal LU (1: one thread; more: subtrees eliminated side by side on rayon's
    /// threads, then the supernodes above them), and the same numeric factorisation analysed and run in a
    /// one-thread pool (one lane; with `Method::Lu`, faer's LU on one thread).
    pub lanes: usize,
    pub unsymmetric_numeric_one_lane_s: f64,
    /// Flops of one multifrontal factorisation (0 when none was made).
    pub frontal_flops: f64,
    /// The whole elastic run without output (`run_path`: set-up, predictor, load step), once.
    pub run_s: f64,
    /// Peak resident memory of the process (`VmHWM`), when the platform reports it.
    pub peak_memory_bytes: Option<u64>,
}

impl BenchRow {
    /// Assembly time over numeric factorisation time.
    pub fn assembly_over_factorisation(&self) -> f64 {
        self.assembly_s / self.numeric_s
    }
}

/// A table of benchmark rows, `Display`ed as aligned text with the ratio assembly / numeric factorisation.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchTable(pub Vec<BenchRow>);

impl fmt::Display for BenchTable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{:>7} {:>8} {:>8} {:>8} {:>9} {:>8} {:>9} {:>8} {:>8} {:>8} {:>8} {:>10} {:>8} {:>8} {:>5} {:>8} {:>7} {:>8} {:>7} {:>8}",
            "h (mm)",
            "tri",
            "iface",
            "dofs",
            "nnz",
            "factor",
            "pattern",
            "assembly",
            "symbolic",
            "numeric",
            "solve",
            "unsym",
            "num-u",
            "solve-u",
            "lanes",
            "num-u-1",
            "Gflop",
            "run",
            "asm/num",
            "peak MB"
        )?;
        for r in &self.0 {
            writeln!(
                f,
                "{:>7.2} {:>8} {:>8} {:>8} {:>9} {:>8} {:>9.4} {:>8.4} {:>8.4} {:>8.4} {:>8.4} {:>10} {:>8.4} {:>8.4} {:>5} {:>8.4} {:>7.3} {:>8.3} {:>7.3} {:>8}",
                r.h_m * 1e3,
                r.triangles,
                r.interfaces,
                r.dofs,
                r.nonzeros,
                r.factorisation,
                r.pattern_s,
                r.assembly_s,
                r.symbolic_s,
                r.numeric_s,
                r.solve_s,
                r.unsymmetric_factorisation,
                r.unsymmetric_numeric_s,
                r.unsymmetric_solve_s,
                r.lanes,
                r.unsymmetric_numeric_one_lane_s,
                r.frontal_flops * 1e-9,
                r.run_s,
                r.assembly_over_factorisation(),
                r.peak_memory_bytes
                    .map_or("-".to_string(), |b| format!("{:.0}", b as f64 / 1048576.0))
            )?;
        }
        if let Some(r) = self.0.iter().max_by_key(|r| r.dofs) {
            writeln!(
                f,
                "times in s (median of {}); at {} DOFs assembly / numeric factorisation = {:.3}",
                r.repeats,
                r.dofs,
                r.assembly_over_factorisation()
            )?;
        }
        Ok(())
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

fn check_args(h: f64, repeats: usize) -> Result<(), BenchError> {
    if !(h.is_finite() && h > 0.0) {
        return Err(BenchError::Invalid {
            parameter: "size",
            reason: format!("{h} is not a positive element size (m)"),
        });
    }
    if repeats == 0 {
        return Err(BenchError::Invalid {
            parameter: "repeats",
            reason: "must be at least 1".into(),
        });
    }
    Ok(())
}

/// Measures one size in this process (the child side; see the module documentation).
pub fn measure(h: f64, repeats: usize, method: Method) -> Result<BenchRow, BenchError> {
    check_args(h, repeats)?;
    let t0 = Instant::now();
    let dir = tempfile::tempdir().map_err(|source| BenchError::Io {
        context: "creating a temporary folder".into(),
        source,
    })?;
    let geo = dir.path().join("disc.geo");
    std::fs::write(&geo, DISC_GEO).map_err(|source| BenchError::Io {
        context: format!("writing {}", geo.display()),
        source,
    })?;
    let case = Case::parse(DISC_CASE, &dir.path().join("bench.toml"))?;
    let mesh = crate::mesh::gmsh::mesh_geo(&geo, Some(h), None)
        .map_err(|source| BenchError::Mesh { h, source })?;
    let laced = crate::mesh::insert_interfaces(&mesh, &insert_rule(&case.interfaces.insert))
        .map_err(|source| BenchError::Mesh { h, source })?;
    let model = build_model(&case, laced)?;
    let mesh_s = t0.elapsed().as_secs_f64();

    let (mut pattern_t, mut assembly_t, mut symbolic_t) = (vec![], vec![], vec![]);
    let mut assembler = None;
    for _ in 0..repeats {
        let t = Instant::now();
        let a = Assembler::new(&model)?;
        pattern_t.push(t.elapsed().as_secs_f64());
        assembler = Some(a);
    }
    let Some(mut assembler) = assembler else {
        return Err(BenchError::Invalid {
            parameter: "repeats",
            reason: "must be at least 1".into(),
        });
    };
    // A representative displacement: the elastic solution's scale, varied per node so every law update and
    // every entry does real work.
    let n_full = 2 * model.nodes();
    let u: Vec<f64> = (0..n_full)
        .map(|d| 1e-6 * ((d as f64 * 0.618_033_988_75).fract() - 0.5))
        .collect();
    let committed = vec![[GbkState::default(); 2]; model.mesh.interfaces.len()];
    let mut points = vec![[PointResult::default(); 2]; model.mesh.interfaces.len()];
    let mut f_full = vec![0.0; n_full];
    let mut values = vec![0.0; assembler.nnz()];
    for _ in 0..repeats {
        let t = Instant::now();
        assembler.update_points(&model, &committed, &u, &mut points, PointRule::Implicit)?;
        assembler.assemble(&model, &u, &points, &mut f_full, Some(&mut values));
        assembly_t.push(t.elapsed().as_secs_f64());
    }
    let mut lu = None;
    for _ in 0..repeats {
        drop(lu.take());
        let t = Instant::now();
        let s = LuSolver::with_method(assembler.pattern.clone(), method)?;
        symbolic_t.push(t.elapsed().as_secs_f64());
        lu = Some(s);
    }
    let Some(mut lu) = lu else {
        return Err(BenchError::Invalid {
            parameter: "repeats",
            reason: "must be at least 1".into(),
        });
    };
    let n = model.dofs.n_eq;
    let (numeric_t, solve_t) =
        time_factorisations(&mut lu, &values, &model.reference_load, repeats)?;
    let factorisation = lu.factorisation().map_or("none", |f| f.name()).to_string();
    let factor_entries = lu.cholesky_factor_entries();

    // The same tangent made unsymmetric in its values, as softening makes it.
    let pattern = &assembler.pattern;
    let mut unsymmetric = values.clone();
    for c in 0..pattern.n {
        for k in pattern.col_ptr[c] as usize..pattern.col_ptr[c + 1] as usize {
            let r = pattern.row_idx[k] as usize;
            if r < c {
                unsymmetric[k] *= 1.0 + 1e-2 * (((r * 7 + c * 3) % 5) as f64 / 5.0);
            }
        }
    }
    let (unsym_numeric_t, unsym_solve_t) =
        time_factorisations(&mut lu, &unsymmetric, &model.reference_load, repeats)?;
    let unsymmetric_factorisation = lu.factorisation().map_or("none", |f| f.name()).to_string();
    let lanes = lu.frontal_lanes().unwrap_or(1);
    let frontal_flops = lu.frontal_flops().unwrap_or(0.0);
    drop(lu);
    // One lane: the analysis made on a one-thread pool.
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| BenchError::Invalid {
            parameter: "threads",
            reason: format!("no one-thread pool: {e}"),
        })?;
    let (one_lane_t, _) = one_thread.install(|| {
        let mut lu = LuSolver::with_method(assembler.pattern.clone(), method)?;
        time_factorisations(&mut lu, &unsymmetric, &model.reference_load, repeats)
    })?;

    let settings = PathSettings {
        control: case.control.clone(),
        stop: case.stop.clone(),
    };
    let t = Instant::now();
    let outcome = run_path(&model, &settings, &mut crate::run::Silent)?;
    let run_s = t.elapsed().as_secs_f64();
    if !outcome.completed() {
        return Err(BenchError::Invalid {
            parameter: "case",
            reason: format!("the elastic run did not complete: {}", outcome.status()),
        });
    }
    Ok(BenchRow {
        h_m: h,
        triangles: model.mesh.triangles.len(),
        interfaces: model.mesh.interfaces.len(),
        dofs: n,
        nonzeros: assembler.nnz(),
        repeats,
        factorisation,
        factor_entries,
        mesh_s,
        pattern_s: median(pattern_t),
        assembly_s: median(assembly_t),
        symbolic_s: median(symbolic_t),
        numeric_s: median(numeric_t),
        solve_s: median(solve_t),
        unsymmetric_factorisation,
        unsymmetric_numeric_s: median(unsym_numeric_t),
        unsymmetric_solve_s: median(unsym_solve_t),
        lanes,
        unsymmetric_numeric_one_lane_s: median(one_lane_t),
        frontal_flops,
        run_s,
        peak_memory_bytes: crate::output::summary::peak_memory_bytes(),
    })
}

/// Times `repeats` numeric factorisations of `vals` (always refactorised) and two-column solves with the
/// reference load and a fixed second column; returns both lists of times (s).
fn time_factorisations(
    lu: &mut LuSolver,
    vals: &[f64],
    reference_load: &[f64],
    repeats: usize,
) -> Result<(Vec<f64>, Vec<f64>), BenchError> {
    let n = reference_load.len();
    let mut rhs = vec![0.0; 2 * n];
    let (mut numeric, mut solve) = (Vec::new(), Vec::new());
    for _ in 0..repeats {
        let t = Instant::now();
        lu.refactorize(vals)?;
        numeric.push(t.elapsed().as_secs_f64());
        rhs[..n].copy_from_slice(reference_load);
        rhs[n..]
            .iter_mut()
            .enumerate()
            .for_each(|(i, v)| *v = ((i % 7) as f64) - 3.0);
        let t = Instant::now();
        lu.solve_in_place(&mut rhs, 2)?;
        solve.push(t.elapsed().as_secs_f64());
    }
    Ok((numeric, solve))
}

fn method_name(method: Method) -> &'static str {
    match method {
        Method::Auto => "auto",
        Method::Lu => "lu",
    }
}

/// Runs the benchmark at every size in a child process of `std::env::current_exe()` with the default
/// solver ([`Method::Auto`]).
pub fn run_benchmark(sizes: &[f64], repeats: usize) -> Result<Vec<BenchRow>, BenchError> {
    run_benchmark_with(sizes, repeats, Method::Auto)
}

/// [`run_benchmark`] with a given solver method (e.g. [`Method::Lu`] to measure what Cholesky gains).
pub fn run_benchmark_with(
    sizes: &[f64],
    repeats: usize,
    method: Method,
) -> Result<Vec<BenchRow>, BenchError> {
    if sizes.is_empty() {
        return Err(BenchError::Invalid {
            parameter: "sizes",
            reason: "give at least one element size".into(),
        });
    }
    let exe = std::env::current_exe().map_err(|source| BenchError::Io {
        context: "locating the current executable".into(),
        source,
    })?;
    sizes
        .iter()
        .map(|&h| {
            check_args(h, repeats)?;
            run_child(&exe, h, repeats, method)
        })
        .collect()
}

fn run_child(exe: &Path, h: f64, repeats: usize, method: Method) -> Result<BenchRow, BenchError> {
    let out = Command::new(exe)
        .arg(CHILD_ARG)
        .arg(format!("{h:e}"))
        .arg(repeats.to_string())
        .arg(method_name(method))
        .output()
        .map_err(|source| BenchError::Io {
            context: format!("starting {}", exe.display()),
            source,
        })?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr);
        let tail: Vec<&str> = stderr.lines().rev().take(10).collect();
        return Err(BenchError::Child {
            h,
            status: out.status.to_string(),
            stderr: tail.into_iter().rev().collect::<Vec<_>>().join("\n"),
        });
    }
    let line = stdout
        .lines()
        .find_map(|l| l.strip_prefix(ROW_PREFIX))
        .ok_or_else(|| BenchError::ChildOutput {
            h,
            reason: format!(
                "no `{}` line in its output (does the binary call czfem::bench::child_entry first?)",
                ROW_PREFIX.trim()
            ),
        })?;
    serde_json::from_str(line).map_err(|e| BenchError::ChildOutput {
        h,
        reason: e.to_string(),
    })
}

/// The child side for a binary's `main`: if the first argument is [`CHILD_ARG`], measures the size given
/// by the next arguments (`H REPEATS [auto|lu]`), prints the result line and returns the exit code;
/// otherwise returns `None` and the binary goes on as usual.
pub fn child_entry() -> Option<ExitCode> {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) != Some(CHILD_ARG) {
        return None;
    }
    Some(match child_main(&args[2..]) {
        Ok(row) => match serde_json::to_string(&row) {
            Ok(json) => {
                println!("{ROW_PREFIX}{json}");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        },
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    })
}

fn child_main(args: &[String]) -> Result<BenchRow, BenchError> {
    let h: f64 = args
        .first()
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| BenchError::Invalid {
            parameter: "size",
            reason: format!("expected an element size (m), got {:?}", args.first()),
        })?;
    let repeats: usize =
        args.get(1)
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| BenchError::Invalid {
                parameter: "repeats",
                reason: format!("expected a count, got {:?}", args.get(1)),
            })?;
    let method = match args.get(2).map(String::as_str) {
        None | Some("auto") => Method::Auto,
        Some("lu") => Method::Lu,
        Some(other) => {
            return Err(BenchError::Invalid {
                parameter: "method",
                reason: format!("expected `auto` or `lu`, got `{other}`"),
            })
        }
    };
    measure(h, repeats, method)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_even_and_unsorted() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(vec![]).is_nan());
    }

    #[test]
    fn bad_arguments_are_errors() {
        assert!(matches!(
            measure(0.0, 1, Method::Auto),
            Err(BenchError::Invalid {
                parameter: "size",
                ..
            })
        ));
        assert!(matches!(
            measure(1e-3, 0, Method::Auto),
            Err(BenchError::Invalid {
                parameter: "repeats",
                ..
            })
        ));
        assert!(matches!(
            run_benchmark(&[], 1),
            Err(BenchError::Invalid {
                parameter: "sizes",
                ..
            })
        ));
        assert!(child_main(&["x".into(), "1".into()]).is_err());
        assert!(child_main(&["1e-3".into(), "1".into(), "qr".into()]).is_err());
    }

    #[test]
    fn coarse_disc_is_measured_and_displayed() {
        // h = 4 mm: ~400 triangles, well under a second; needs gmsh on PATH.
        let row = measure(4e-3, 1, Method::Auto).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(row.factorisation, "cholesky");
        assert_eq!(row.unsymmetric_factorisation, "frontal_lu");
        assert!(row.triangles > 100 && row.interfaces > row.triangles);
        // Three copies per triangle, two components, minus the held and tied copies, plus the jaw master.
        assert!(row.dofs <= 6 * row.triangles + 1 && row.dofs > 5 * row.triangles);
        assert!(row.nonzeros > 8 * row.dofs);
        for t in [
            row.pattern_s,
            row.assembly_s,
            row.symbolic_s,
            row.numeric_s,
            row.solve_s,
            row.unsymmetric_numeric_s,
            row.unsymmetric_solve_s,
            row.unsymmetric_numeric_one_lane_s,
            row.run_s,
        ] {
            assert!(t > 0.0 && t.is_finite());
        }
        let json = serde_json::to_string(&row).unwrap_or_default();
        let back: BenchRow = serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back, row);
        let text = BenchTable(vec![row.clone()]).to_string();
        assert!(text.contains("assembly / numeric factorisation"), "{text}");
        assert!(text.contains(&row.dofs.to_string()));
        let lu = measure(4e-3, 1, Method::Lu).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(lu.factorisation, "lu");
        assert_eq!(lu.unsymmetric_factorisation, "lu");
        assert_eq!((lu.dofs, lu.nonzeros), (row.dofs, row.nonzeros));
    }
}
