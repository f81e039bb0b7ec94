//! The `czfem study` command line: start or resume a study, `status`, `collect`, `run-one`. A thin layer:
//! parse, call the study modules, print.

use super::collect::{collect, gather};
use super::expand::plan;
use super::manifest::{open, prepare, Manifest, Prepared};
use super::record::{read_row, run_one, ROW_FILE};
use super::slurm::{self, SlurmOptions};
use super::spec::{key_name, StudySpec};
use super::state::{counts, RunState};
use super::{local, StudyError};
use anyhow::{bail, Result};
use std::path::{Path, PathBuf};

/// `czfem study`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct StudyArgs {
    #[command(subcommand)]
    pub action: Option<Action>,
    #[command(flatten)]
    pub start: StartArgs,
}

/// Where the runs execute.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Executor {
    /// Worker threads on this machine.
    Local,
    /// One Slurm job array (sbatch must be on PATH).
    Slurm,
}

/// `czfem study STUDY.toml [options]`.
#[derive(clap::Args, Debug)]
pub struct StartArgs {
    /// The study file (TOML, see docs/studies.md).
    #[arg(required = true)]
    pub file: Option<PathBuf>,
    /// The study folder (default: out/<study name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[arg(long, value_enum, default_value = "local")]
    pub executor: Executor,
    /// Runs at once: worker threads (local, default 1) or the array's %N throttle (slurm, default none).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// In a folder that holds this study already: run (submit) only the runs that are failed or missing.
    #[arg(long)]
    pub only_missing: bool,
    /// Write the study folder and manifest, run nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Slurm: wait until the array has left the queue, then collect.
    #[arg(long)]
    pub wait: bool,
    /// Slurm --time (e.g. 02:00:00).
    #[arg(long)]
    pub time: Option<String>,
    /// Slurm --mem (e.g. 4G).
    #[arg(long)]
    pub mem: Option<String>,
    /// Slurm --partition.
    #[arg(long)]
    pub partition: Option<String>,
    /// Slurm --account.
    #[arg(long)]
    pub account: Option<String>,
    /// Slurm --cpus-per-task (and the task's RAYON_NUM_THREADS).
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: usize,
    /// A further sbatch option, passed as is (repeatable), e.g. --sbatch-arg=--qos=short.
    #[arg(long = "sbatch-arg", allow_hyphen_values = true)]
    pub sbatch_args: Vec<String>,
}

/// The other `czfem study` commands.
#[derive(clap::Subcommand, Debug)]
pub enum Action {
    /// Done / failed / running / queued / missing of every run of the study in DIR.
    Status { dir: PathBuf },
    /// Every run's record into DIR/study.csv and DIR/study.png; lists failed and missing runs.
    Collect { dir: PathBuf },
    /// Execute run INDEX of MANIFEST (DIR/manifest.json): what every array task calls.
    RunOne {
        manifest: PathBuf,
        index: usize,
        /// Run it again even if it is done.
        #[arg(long)]
        force: bool,
    },
}

/// Runs `czfem study …`.
pub fn run(args: StudyArgs) -> Result<()> {
    match args.action {
        Some(Action::Status { dir }) => status(&dir),
        Some(Action::Collect { dir }) => collect_command(&dir),
        Some(Action::RunOne {
            manifest,
            index,
            force,
        }) => run_one_command(&manifest, index, force),
        None => start(&args.start),
    }
}

fn start(a: &StartArgs) -> Result<()> {
    if a.executor == Executor::Slurm {
        slurm::require_sbatch()?;
    }
    if a.jobs == Some(0) {
        bail!("`--jobs` must be at least 1");
    }
    let file = a.file.as_deref().unwrap_or(Path::new("study.toml"));
    let (spec, text) = StudySpec::load(file)?;
    let plan = plan(&spec)?;
    let axes = spec.axes.iter().map(|x| key_name(&x.key)).collect();
    let manifest = Manifest::of(&spec.name, spec.combine.as_str(), axes, &plan);
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(&spec.name));
    let prepared = prepare(&dir, &manifest, &plan, &text)?;
    let entries = gather(&dir, &manifest);
    let todo: Vec<usize> = entries
        .iter()
        .filter(|e| e.state.needs_run())
        .map(|e| e.run.index)
        .collect();
    println!(
        "study {}: {} runs, manifest {}",
        manifest.name,
        manifest.runs.len(),
        dir.join(super::manifest::MANIFEST).display()
    );
    if todo.is_empty() {
        println!(
            "{}; nothing to do",
            count_line(&entries.iter().map(|e| e.state.clone()).collect::<Vec<_>>())
        );
        return Ok(());
    }
    if prepared == Prepared::Existing && !a.only_missing {
        bail!(
            "{} already holds this study with {} of {} runs not done ({}): add --only-missing to run them",
            dir.display(),
            todo.len(),
            manifest.runs.len(),
            count_line(&entries.iter().map(|e| e.state.clone()).collect::<Vec<_>>())
        );
    }
    if a.dry_run {
        println!("dry run: {} runs to do, nothing started", todo.len());
        return Ok(());
    }
    match a.executor {
        Executor::Local => {
            let jobs = a.jobs.unwrap_or(1);
            let exe =
                std::env::current_exe().map_err(super::io_err("finding the czfem executable"))?;
            let runner = local::Runner::Process(exe);
            local::execute(&dir, &manifest, &todo, jobs, &runner, &|run, row| {
                eprintln!(
                    "run {} {}: {} ({:.1} s)",
                    run.index, run.label, row.status, row.wall_s
                )
            })?;
            finish(&dir, &manifest)
        }
        Executor::Slurm => {
            let options = SlurmOptions {
                throttle: a.jobs,
                time: a.time.clone(),
                mem: a.mem.clone(),
                partition: a.partition.clone(),
                account: a.account.clone(),
                cpus_per_task: a.cpus_per_task,
                extra: a.sbatch_args.clone(),
            };
            let job = slurm::submit(&dir, &manifest, &todo, &options)?;
            println!(
                "submitted Slurm job {} (array {}, script {})",
                job.job_id,
                job.array,
                dir.join(&job.script).display()
            );
            if !a.wait {
                println!(
                    "follow it with: czfem study status {0}; then: czfem study collect {0}",
                    dir.display()
                );
                return Ok(());
            }
            slurm::wait(&job.job_id)?;
            finish(&dir, &manifest)
        }
    }
}

/// Collects, prints the result and fails when a run is not done.
fn finish(dir: &Path, manifest: &Manifest) -> Result<()> {
    let c = collect(dir, manifest)?;
    print_collected(dir, &c);
    let not_done = c
        .entries
        .iter()
        .filter(|e| !matches!(e.state, RunState::Done(_)))
        .count();
    if not_done > 0 {
        bail!(
            "study {}: {not_done} of {} runs not done (listed above; rerun with --only-missing)",
            manifest.name,
            manifest.runs.len()
        );
    }
    Ok(())
}

fn count_line(states: &[RunState]) -> String {
    counts(states)
        .iter()
        .filter(|(_, n)| *n > 0)
        .map(|(w, n)| format!("{n} {w}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The runs that are not done, one line each with the path of their log.
fn list_not_done(dir: &Path, entries: &[super::collect::Entry]) {
    for e in entries
        .iter()
        .filter(|e| !matches!(e.state, RunState::Done(_)))
    {
        println!(
            "  run {:>4} {:<8} {}: {}  (log {})",
            e.run.index,
            e.state.word(),
            e.run.label,
            e.state.detail(),
            dir.join(e.run.log()).display()
        );
    }
}

fn print_collected(dir: &Path, c: &super::collect::Collected) {
    let states: Vec<RunState> = c.entries.iter().map(|e| e.state.clone()).collect();
    match &c.figure {
        Some(f) => println!(
            "wrote {} and {} ({})",
            c.csv.display(),
            f.display(),
            count_line(&states)
        ),
        None => println!(
            "wrote {} ({}; no figure: no run passed its peak or completed)",
            c.csv.display(),
            count_line(&states)
        ),
    }
    list_not_done(dir, &c.entries);
}

fn status(dir: &Path) -> Result<()> {
    let (dir, manifest) = open(dir)?;
    let entries = gather(&dir, &manifest);
    let states: Vec<RunState> = entries.iter().map(|e| e.state.clone()).collect();
    println!(
        "study {}: {} runs: {}",
        manifest.name,
        manifest.runs.len(),
        count_line(&states)
    );
    for job in slurm::read_jobs(&dir) {
        println!(
            "  Slurm job {} (array {}, {})",
            job.job_id,
            job.array,
            job.script.display()
        );
    }
    list_not_done(&dir, &entries);
    Ok(())
}

fn collect_command(dir: &Path) -> Result<()> {
    let (dir, manifest) = open(dir)?;
    let c = collect(&dir, &manifest)?;
    print_collected(&dir, &c);
    Ok(())
}

fn run_one_command(manifest_path: &Path, index: usize, force: bool) -> Result<()> {
    let (dir, manifest) = open(manifest_path)?;
    let run = manifest.run(index).ok_or_else(|| StudyError::Folder {
        dir: dir.clone(),
        message: format!(
            "the manifest has no run {index} (it has runs 0 to {})",
            manifest.runs.len().saturating_sub(1)
        ),
    })?;
    if !force {
        if let Some(row) = read_row(&dir, run).filter(|r| r.done()) {
            println!(
                "run {index} is done ({}; {}): nothing to do (--force runs it again)",
                row.status,
                run.dir.join(ROW_FILE).display()
            );
            return Ok(());
        }
    }
    let row = run_one(&dir, &manifest, index, &mut |line| println!("{line}"))?;
    if !row.done() {
        bail!("run {index}: {}", row.status);
    }
    Ok(())
}
