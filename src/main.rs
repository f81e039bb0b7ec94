//! `czfem`: the command line, a thin layer over the library (parse, call, print).

// No function over 150 lines (clippy.toml): enforced by CI's `-D warnings`.
#![warn(clippy::too_many_lines)]

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use czfem::case::Case;
use czfem::mesh::{self, InsertRule};
use czfem::run::{self, RunOptions};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "czfem",
    version,
    about = "Implicit FE with cohesive interfaces on every edge, for fracture of soft rock"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum InsertArg {
    All,
    None,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case: mesh, solve along the load path, write summary.json, path.csv, VTU steps and figures.
    Run {
        /// The case file (TOML).
        case: PathBuf,
        /// Output folder (default: the case's [output] dir, else out/<case name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Element size h (m): remesh with gmsh (uses the case's .geo, or the .geo beside its .msh).
        #[arg(long)]
        size: Option<f64>,
        /// gmsh random seed (with a .geo).
        #[arg(long)]
        seed: Option<u64>,
        /// No progress bar and no report.
        #[arg(long)]
        quiet: bool,
        /// Largest estimated triangle count gmsh may be asked for (overrides `[mesh] max_triangles`).
        #[arg(long)]
        max_triangles: Option<u64>,
        /// Write the linear system of the first Newton iteration of step STEP (K, [f̂ | r] and the run's
        /// solution) as Matrix Market files into the output folder (docs/outputs.md).
        #[arg(long, value_name = "STEP")]
        dump_tangent: Option<usize>,
    },
    /// Validate a case without running it (reads the mesh and builds the model).
    Check {
        case: PathBuf,
        /// Largest estimated triangle count gmsh may be asked for (overrides `[mesh] max_triangles`).
        #[arg(long)]
        max_triangles: Option<u64>,
    },
    /// Build the interface-laced mesh of a .geo, .msh or case file, write DIR/mesh.vtu and print counts.
    Mesh {
        /// A .geo (meshed with gmsh), a .msh, or a case file (.toml).
        input: PathBuf,
        #[arg(long)]
        size: Option<f64>,
        #[arg(long)]
        seed: Option<u64>,
        /// Interface insertion (a case file's own rule applies when omitted).
        #[arg(long, value_enum)]
        insert: Option<InsertArg>,
        /// Output folder for mesh.vtu.
        #[arg(long, default_value = "out/mesh")]
        out: PathBuf,
        /// Print the counts as one JSON object.
        #[arg(long)]
        json: bool,
        /// Largest estimated triangle count gmsh may be asked for (overrides `[mesh] max_triangles`).
        #[arg(long)]
        max_triangles: Option<u64>,
    },
    /// Run one point of a case's cohesive law along a prescribed jump / traction path (CSV in, CSV + PNG out).
    LawPath {
        /// The case file whose material is used.
        case: PathBuf,
        /// The path: CSV with a header naming the controlled components (see docs/cohesive_law.md).
        path: PathBuf,
        /// Material name (default: the case's only material with a cohesive law).
        #[arg(long)]
        material: Option<String>,
        /// Interface length (m) that `stiffness = { alpha = … }` needs (k_n = α E / h).
        #[arg(long, default_value_t = 1e-3)]
        length: f64,
        /// Output CSV (the PNG is written beside it).
        #[arg(long, default_value = "out/law_path.csv")]
        out: PathBuf,
    },
    /// Mesh-convergence study: remesh at several sizes and seeds, run each, write convergence.csv/.png.
    Converge {
        case: PathBuf,
        /// Element sizes (m), comma separated, e.g. 2.5e-3,1.5e-3,1e-3,6e-4.
        #[arg(long)]
        sizes: String,
        /// gmsh seeds per size (1..=N).
        #[arg(long, default_value_t = 1)]
        seeds: usize,
        /// Block structures per size and gmsh seed (`[blocks] seed` = 1..=N; a case with `[blocks]`):
        /// h refines inside fixed blocks, the block seed is an axis of its own.
        #[arg(long)]
        block_seeds: Option<usize>,
        /// Runs in parallel (each run also uses rayon for assembly).
        #[arg(long, default_value_t = 1)]
        jobs: usize,
        /// Output folder.
        #[arg(long, default_value = "out/convergence")]
        out: PathBuf,
    },
    /// Run a study file (a base case over axes of parameters) locally or as a Slurm job array; status,
    /// collect and run-one act on its folder (docs/studies.md).
    Study(czfem::study::cli::StudyArgs),
    /// Benchmark the elastic disc (mesh, pattern, assembly, factorisations, solve, memory) at several sizes.
    Bench {
        /// Element sizes (m), comma separated; the default reaches ≈ 1 M DOFs (h = 0.17 mm, 3.7 GB peak).
        #[arg(long, default_value = "2e-3,1e-3,5e-4,2.5e-4,1.7e-4")]
        sizes: String,
        /// Repeats per timed stage (medians are reported).
        #[arg(long, default_value_t = 5)]
        repeats: usize,
    },
}

fn main() -> ExitCode {
    // the benchmark measures every size in a child process of this binary (clean peak memory)
    if let Some(code) = czfem::bench::child_entry() {
        return code;
    }
    let cli = Cli::parse();
    match dispatch(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", error_text(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes joined by ": ", each cause printed once: a cause whose text the message so
/// far already contains (an OS error that its wrapper quotes) is left out.
fn error_text(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

/// Loads a case and applies `--max-triangles`.
fn load_case(path: &Path, max_triangles: Option<u64>) -> Result<Case> {
    let mut c = Case::load(path)?;
    if max_triangles.is_some() {
        c.mesh.max_triangles = max_triangles;
    }
    Ok(c)
}

fn dispatch(command: Command) -> Result<()> {
    match command {
        Command::Run {
            case,
            out,
            size,
            seed,
            quiet,
            max_triangles,
            dump_tangent,
        } => {
            let c = load_case(&case, max_triangles)?;
            let result = run::run(
                &c,
                &RunOptions {
                    out_dir: out,
                    size,
                    seed,
                    quiet,
                    dump_tangent,
                },
            )?;
            if !quiet {
                println!(
                    "{}",
                    czfem::output::report::final_report(&result.summary, &result.out_dir)
                );
            }
            if !result.outcome.completed() {
                bail!("run {}: {}", result.summary.case, result.summary.status);
            }
            Ok(())
        }
        Command::Check {
            case,
            max_triangles,
        } => {
            let c = load_case(&case, max_triangles)?;
            let model = run::prepare(&c, None, None)?;
            println!(
                "{}: ok — {} triangles, {} interfaces, {} equations, {} platens, {} monitors",
                case.display(),
                model.mesh.triangles.len(),
                model.mesh.interfaces.len(),
                model.dofs.n_eq,
                model.platens.len(),
                model.monitors.len()
            );
            for w in &model.warnings {
                println!("warning: {w}");
            }
            Ok(())
        }
        Command::Mesh {
            input,
            size,
            seed,
            insert,
            out,
            json,
            max_triangles,
        } => mesh_command(&input, size, seed, insert, &out, json, max_triangles),
        Command::LawPath {
            case,
            path,
            material,
            length,
            out,
        } => {
            let c = Case::load(&case)?;
            if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir)
                    .with_context(|| format!("creating {}", dir.display()))?;
            }
            czfem::law_path_cli::check_output(&c, &path, &out)?;
            let s = czfem::law_path_cli::law_path(&c, material.as_deref(), length, &path, &out)?;
            println!(
                "material {}: k_n = {:.4e} Pa/m, k_s = {:.4e} Pa/m; {} points; peak σ = {:.4e} Pa, peak |τ| = {:.4e} Pa; \
                 work {:.6e} J/m², dissipated {:.6e} J/m², final κ = {:.4e} m",
                s.material, s.kn, s.ks, s.points, s.peak_sigma, s.peak_tau, s.work, s.dissipated, s.kappa
            );
            println!("wrote {} and {}", out.display(), s.figure.display());
            Ok(())
        }
        Command::Converge {
            case,
            sizes,
            seeds,
            block_seeds,
            jobs,
            out,
        } => {
            let c = Case::load(&case)?;
            let sizes = czfem::study::parse_sizes(&sizes)?;
            let runner = czfem::study::Runner::Process(std::env::current_exe()?);
            let progress = |r: &czfem::study::StudyRow| {
                let (size, seed) = (r.size.unwrap_or(f64::NAN), r.seed.unwrap_or(0));
                let blocks = r
                    .block_seed
                    .map_or(String::new(), |b| format!(", block seed {b}"));
                eprintln!(
                    "h = {size:.3e} m, seed {seed}{blocks}: {} ({:.1} s)",
                    r.status, r.wall_s
                );
            };
            let rows = czfem::study::converge_with(
                &c,
                &sizes,
                seeds,
                block_seeds,
                jobs,
                &out,
                &runner,
                &progress,
            )?;
            println!("{}", czfem::study::summary_table(&rows));
            // The figure is not written when no run counts (none passed its peak or completed).
            if out.join("convergence.png").is_file() {
                println!(
                    "wrote {}/convergence.csv and convergence.png",
                    out.display()
                );
            } else {
                println!(
                    "wrote {}/convergence.csv (no convergence.png: no run passed its peak or completed)",
                    out.display()
                );
            }
            Ok(())
        }
        Command::Study(args) => czfem::study::cli::run(args),
        Command::Bench { sizes, repeats } => {
            // the size parser is the study's, whose messages name `converge`
            let sizes = czfem::study::parse_sizes(&sizes).map_err(|e| {
                let text = e.to_string();
                anyhow::anyhow!("bench: {}", text.trim_start_matches("converge: "))
            })?;
            let rows = czfem::bench::run_benchmark(&sizes, repeats)?;
            println!("{}", czfem::bench::BenchTable(rows));
            Ok(())
        }
    }
}

fn mesh_command(
    input: &Path,
    size: Option<f64>,
    seed: Option<u64>,
    insert: Option<InsertArg>,
    out: &Path,
    json: bool,
    max_triangles: Option<u64>,
) -> Result<()> {
    let ext = input.extension().and_then(|e| e.to_str()).unwrap_or("");
    let mut limits = mesh::gmsh::GmshLimits::default();
    if let Some(n) = max_triangles {
        limits.max_triangles = n;
    }
    let (raw, case_rule) = match ext {
        "geo" => (
            mesh::gmsh::mesh_geo_limited(input, size, seed, &limits)?,
            None,
        ),
        "msh" => {
            if size.is_some() || seed.is_some() {
                bail!(
                    "--size and --seed apply to .geo files; {} is already meshed",
                    input.display()
                );
            }
            (mesh::msh::read_msh(input)?, None)
        }
        "toml" => {
            let c = load_case(input, max_triangles)?;
            let rule = czfem::model::insert_rule(&c.interfaces.insert);
            (run::load_mesh(&c, size, seed)?, Some(rule))
        }
        _ => bail!("{}: expected a .geo, .msh or .toml file", input.display()),
    };
    let rule = match insert {
        Some(InsertArg::All) => InsertRule::All,
        Some(InsertArg::None) => InsertRule::None,
        None => case_rule.unwrap_or(InsertRule::All),
    };
    let started = std::time::Instant::now();
    let laced = mesh::insert_interfaces(&raw, &rule)?;
    let insert_s = started.elapsed().as_secs_f64();
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let path = out.join("mesh.vtu");
    czfem::output::vtu::write_mesh_vtu(&path, &laced)
        .with_context(|| format!("writing {}", path.display()))?;
    let report = mesh::report::mesh_report(&laced);
    if json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!("{report}");
        println!(
            "wrote {} (interface insertion {:.3} s)",
            path.display(),
            insert_s
        );
    }
    Ok(())
}
