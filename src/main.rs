//! `czfem`: the command line, a thin layer over the library (parse, call, print).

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
    },
    /// Validate a case without running it (reads the mesh and builds the model).
    Check { case: PathBuf },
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
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn dispatch(command: Command) -> Result<()> {
    match command {
        Command::Run {
            case,
            out,
            size,
            seed,
            quiet,
        } => {
            let c = Case::load(&case)?;
            let result = run::run(
                &c,
                &RunOptions {
                    out_dir: out,
                    size,
                    seed,
                    quiet,
                },
            )?;
            if !quiet {
                println!("{}", czfem::output::report::final_report(&result));
            }
            if !result.outcome.completed {
                bail!("run {}: {}", result.summary.case, result.summary.status);
            }
            Ok(())
        }
        Command::Check { case } => {
            let c = Case::load(&case)?;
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
        } => mesh_command(&input, size, seed, insert, &out, json),
    }
}

fn mesh_command(
    input: &Path,
    size: Option<f64>,
    seed: Option<u64>,
    insert: Option<InsertArg>,
    out: &Path,
    json: bool,
) -> Result<()> {
    let ext = input.extension().and_then(|e| e.to_str()).unwrap_or("");
    let (raw, case_rule) = match ext {
        "geo" => (mesh::gmsh::mesh_geo(input, size, seed)?, None),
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
            let c = Case::load(input)?;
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
