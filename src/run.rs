//! Running a case: mesh → laced mesh → model → path following → outputs.
//!
//! Output folder layout (names are part of the interface, see the README):
//! `summary.json`, `path.csv`, `steps/step_NNNNN.vtu`, `result.pvd`, `load_displacement.png`,
//! `load_monitor.png`, `energy.png`, `cracks_peak.png`, `cracks_final.png` (and `stress_strain.png` for UCS
//! tests); docs/outputs.md describes each.

use crate::case::{Case, CaseError, InsertKeyword, InsertSpec, TestKind};
use crate::mesh::{self, LacedMesh, Mesh, MeshError};
use crate::model::{build_model, insert_rule, InterfaceLaw, Model};
use crate::output;
use crate::output::summary::{peak_memory_bytes, Summary};
use crate::solver::path::{
    run_path, Observer, PathError, PathOutcome, PathSettings, StepControl, StepRecord, StepView,
};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Everything that can stop a run before or while it starts.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Case(#[from] CaseError),
    #[error(transparent)]
    Mesh(#[from] MeshError),
    #[error(transparent)]
    Path(#[from] PathError),
    #[error("{context}: {source}")]
    Io {
        context: String,
        source: std::io::Error,
    },
    /// `--dump-tangent STEP` asked for a step that has no linear system: 0, or one the run never reached.
    #[error("--dump-tangent {step}: {why}")]
    DumpTangent { step: usize, why: String },
}

fn io_context(context: impl Into<String>) -> impl FnOnce(std::io::Error) -> Error {
    let context = context.into();
    move |source| Error::Io { context, source }
}

/// Options of `czfem run` that override the case file.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output folder (default: `[output] dir`, else `out/<case name>`).
    pub out_dir: Option<PathBuf>,
    /// Element size for gmsh (m).
    pub size: Option<f64>,
    /// gmsh random seed.
    pub seed: Option<u64>,
    /// No progress bar and no report on stdout.
    pub quiet: bool,
    /// `--dump-tangent STEP`: write the linear system of the first Newton iteration of step STEP (≥ 1)
    /// as Matrix Market files ([`crate::output::tangent`]).
    pub dump_tangent: Option<usize>,
}

/// `key`'s file must be a regular file (a symlink is followed): the error says what it is instead.
fn input_file(case: &Case, key: &str, path: &Path, hint: &str) -> Result<(), Error> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => Ok(()),
        Ok(m) => Err(case
            .invalid(
                key,
                format!(
                    "{} is {}, not a regular file",
                    path.display(),
                    crate::fsio::kind_of(&m)
                ),
            )
            .into()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(case
            .invalid(key, format!("{} does not exist{hint}", path.display()))
            .into()),
        Err(e) => Err(case
            .invalid(
                key,
                format!(
                    "{} cannot be read: {}",
                    path.display(),
                    crate::fsio::describe(&e)
                ),
            )
            .into()),
    }
}

/// The mesh of a case. `size`/`seed` (command line) override the case; a `.msh` case meshed at another size
/// uses the `.geo` of the same name beside it.
pub fn load_mesh(case: &Case, size: Option<f64>, seed: Option<u64>) -> Result<Mesh, Error> {
    let path = case.mesh_path();
    input_file(
        case,
        "mesh.file",
        &path,
        " (the path is relative to the case file's folder)",
    )?;
    if let Some(blocks) = &case.blocks {
        return Ok(crate::blocks::block_mesh(case, blocks, size, seed)?.mesh);
    }
    let is_geo = path.extension().is_some_and(|e| e == "geo");
    let (size, seed) = (size.or(case.mesh.size), seed.or(case.mesh.seed));
    let limits = case.gmsh_limits();
    if is_geo {
        return Ok(mesh::gmsh::mesh_geo_limited(&path, size, seed, &limits)?);
    }
    if size.is_some() || seed.is_some() {
        let geo = path.with_extension("geo");
        input_file(
            case,
            "mesh.file",
            &geo,
            " (--size/--seed need a .geo to mesh)",
        )?;
        return Ok(mesh::gmsh::mesh_geo_limited(&geo, size, seed, &limits)?);
    }
    Ok(mesh::msh::read_msh(&path)?)
}

/// Builds the laced mesh and the model of a case.
pub fn prepare(case: &Case, size: Option<f64>, seed: Option<u64>) -> Result<Model, Error> {
    let mesh = load_mesh(case, size, seed)?;
    let laced = lace(case, &mesh)?;
    Ok(build_model(case, laced)?)
}

/// Inserts the case's interfaces into `mesh`.
pub fn lace(case: &Case, mesh: &Mesh) -> Result<LacedMesh, Error> {
    Ok(mesh::insert_interfaces(
        mesh,
        &insert_rule(&case.interfaces.insert),
    )?)
}

/// Initial platen displacement per unit load factor of the same mesh and loading without interfaces.
fn continuum_platen_rate(case: &Case, mesh: &Mesh) -> Result<Option<f64>, Error> {
    let mut continuum = case.clone();
    continuum.interfaces.insert = InsertSpec::Keyword(InsertKeyword::None);
    continuum.interfaces.heterogeneity = None;
    continuum.interfaces.overrides.clear();
    let laced = lace(&continuum, mesh)?;
    let model = build_model(&continuum, laced)?;
    let Some(m) = model.load_platen.and_then(|p| model.platens[p].master) else {
        return Ok(None);
    };
    let mut system = crate::solver::newton::System::new(&model).map_err(PathError::from)?;
    let committed = vec![];
    let mut state = crate::solver::newton::State::zero(&model);
    let d_f = system
        .reference_response(
            &committed,
            &mut state,
            crate::solver::newton::StepKind::Implicit,
        )
        .map_err(PathError::from)?;
    Ok(Some(d_f[m as usize]))
}

/// The result of [`run`].
pub struct RunResult {
    pub summary: Summary,
    pub outcome: PathOutcome,
    pub out_dir: PathBuf,
    pub model: Model,
}

/// The output folder of a run: `--out`, else `[output] dir`, else `out/<case name>`.
pub fn output_dir(case: &Case, options: &RunOptions) -> PathBuf {
    options
        .out_dir
        .clone()
        .or_else(|| case.output.dir.clone())
        .unwrap_or_else(|| PathBuf::from("out").join(case.name()))
}

/// Runs a case and writes all outputs into the output folder.
///
/// The folder is first cleared of the files an earlier run listed in its manifest
/// ([`output::manifest`]). `summary.json` always ends with the true status: `completed` or
/// `stopped: <reason>` (set-up failures, solver stops and failed writes of the results included), with the
/// results computed up to there.
pub fn run(case: &Case, options: &RunOptions) -> Result<RunResult, Error> {
    let started = Instant::now();
    if options.dump_tangent == Some(0) {
        return Err(Error::DumpTangent {
            step: 0,
            why: "step 0 is the initial state, solved before the path starts; give a step of 1 or more"
                .into(),
        });
    }
    let out_dir = output_dir(case, options);
    std::fs::create_dir_all(out_dir.join("steps"))
        .map_err(io_context(format!("creating {}", out_dir.display())))?;
    let file_err = |what: &str| {
        let what = what.to_string();
        move |e: crate::fsio::FileError| Error::Io {
            context: what,
            source: e.into_io(),
        }
    };
    let mut manifest = output::manifest::Manifest::start(&out_dir).map_err(file_err(&format!(
        "clearing the earlier run in {}",
        out_dir.display()
    )))?;
    manifest
        .claim(["summary.json"])
        .map_err(file_err("writing the manifest"))?;
    let summary_path = out_dir.join("summary.json");
    let set_up = load_mesh(case, options.size, options.seed)
        .and_then(|mesh| Ok((build_model(case, lace(case, &mesh)?)?, mesh)));
    let (model, mesh) = match set_up {
        Ok(x) => x,
        Err(e) => {
            let summary = Summary {
                case: case.name(),
                czfem_version: env!("CARGO_PKG_VERSION").into(),
                status: format!("stopped: set-up failed: {e}"),
                wall_s: started.elapsed().as_secs_f64(),
                ..Summary::default()
            };
            summary
                .write(&summary_path)
                .map_err(io_context("writing summary.json"))?;
            return Err(e);
        }
    };
    let mut summary = initial_summary(&model);
    summary
        .write(&summary_path)
        .map_err(io_context("writing summary.json"))?;

    if let Some(step) = options.dump_tangent {
        manifest
            .claim(output::tangent::tangent_file_names(step))
            .map_err(file_err("writing the manifest"))?;
    }
    let mut writer =
        output::run_writer::RunWriter::new(&model, case, &out_dir, options.quiet, manifest)
            .map_err(io_context("preparing outputs"))?;
    let settings = PathSettings {
        control: case.control.clone(),
        stop: case.stop.clone(),
    };
    let (result, dumped) = match options.dump_tangent {
        Some(step) => {
            let mut dump = output::tangent::TangentDump {
                inner: &mut writer,
                dir: out_dir.clone(),
                step,
                written: None,
            };
            let result = run_path(&model, &settings, &mut dump);
            (result, dump.written.is_some())
        }
        None => (run_path(&model, &settings, &mut writer), false),
    };
    let outcome = match result {
        Ok(o) => o,
        Err(e) => {
            writer.finish_progress();
            record_steps(&mut summary, writer.records());
            summary.status = format!("stopped: {e}");
            summary.wall_s = started.elapsed().as_secs_f64();
            summary.peak_memory_bytes = peak_memory_bytes();
            summary
                .write(&summary_path)
                .map_err(io_context("writing summary.json"))?;
            return Err(e.into());
        }
    };
    record_steps(&mut summary, &outcome.records);
    record_outcome(&mut summary, &outcome, &writer);
    record_strengths(&mut summary, case, &model, &mesh, &outcome);
    let written = writer.finish(&outcome);
    summary.main_crack_final = writer.main_crack_final();
    if case.report.test == TestKind::Brazilian {
        let first = outcome.first_full_crack.as_ref().map(|c| c.position_m);
        summary.disc_cracks = writer.disc_cracks_final(first);
    }
    if let Err(e) = &written {
        summary.status = format!(
            "stopped: writing the results failed: {e} (the computation: {})",
            outcome.status()
        );
    }
    summary.wall_s = started.elapsed().as_secs_f64();
    summary.peak_memory_bytes = peak_memory_bytes();
    summary
        .write(&summary_path)
        .map_err(io_context("writing summary.json"))?;
    written.map_err(io_context("writing results"))?;
    if let (Some(step), false) = (options.dump_tangent, dumped) {
        return Err(Error::DumpTangent {
            step,
            why: format!(
                "the run ended at step {} ({}) without reaching step {step}: no linear system written \
                 (the run's other results are)",
                outcome.records.len().saturating_sub(1),
                outcome.status()
            ),
        });
    }
    Ok(RunResult {
        summary,
        outcome,
        out_dir,
        model,
    })
}

/// The summary of a run that has not started stepping.
fn initial_summary(model: &Model) -> Summary {
    let mut summary = Summary {
        case: model.name.clone(),
        czfem_version: env!("CARGO_PKG_VERSION").into(),
        status: "running".into(),
        triangles: model.mesh.triangles.len(),
        interfaces: model.mesh.interfaces.len(),
        nodes: model.nodes(),
        dofs: model.dofs.n_eq,
        warnings: model.warnings.clone(),
        ..Summary::default()
    };
    if let Some(s) = &model.stiffness_report {
        summary.interface_alpha_min = Some(s.alpha_min);
        summary.interface_alpha_max = Some(s.alpha_max);
        summary.predicted_stiffness_fraction_min = Some(s.predicted_stiffness_fraction_min);
        summary.predicted_stiffness_fraction_max = Some(s.predicted_stiffness_fraction_max);
    }
    summary
}

/// The values of the summary that the step records give (all of them, or those so far when the path
/// stopped with an error): steps, peak, energies, crack counts at the end.
fn record_steps(summary: &mut Summary, records: &[StepRecord]) {
    let Some(last) = records.last() else {
        return;
    };
    let (peak_step, peak) = records
        .iter()
        .enumerate()
        .fold((0, &records[0]), |(k, p), (i, r)| {
            if r.load_n > p.load_n {
                (i, r)
            } else {
                (k, p)
            }
        });
    summary.steps = records.len().saturating_sub(1);
    summary.relaxation_dissipated_J = last.relaxation_j;
    summary.peak_load_N = peak.load_n;
    summary.peak_step = peak_step;
    summary.dissipated_J = last.dissipated_j;
    summary.external_work_J = last.external_work_j;
    summary.stored_J = last.stored_j;
    summary.energy_imbalance_rel = last.energy_imbalance_rel;
    summary.energy_imbalance_max_rel = records
        .iter()
        .skip(1)
        .map(|r| r.energy_imbalance_rel.abs())
        .fold(0.0, f64::max);
    summary.cracked_tension_final = last.cracked_tension;
    summary.cracked_shear_final = last.cracked_shear;
    summary.softening_final = last.softening_interfaces;
}

/// The values of the summary that the path's outcome and the solver statistics give.
fn record_outcome(
    summary: &mut Summary,
    outcome: &PathOutcome,
    writer: &output::run_writer::RunWriter<'_>,
) {
    let records = &outcome.records;
    let last = records.last().cloned().unwrap_or_else(records_fallback);
    let peak = records
        .get(outcome.peak_step)
        .cloned()
        .unwrap_or_else(|| last.clone());
    summary.status = outcome.status();
    summary.newton_iterations = outcome.newton_iterations;
    summary.cutbacks = outcome.cutbacks;
    summary.accuracy_rejections = outcome.accuracy_rejections;
    summary.loosely_converged_steps = outcome.loose_steps;
    summary.held_elastic_steps = outcome.held_steps;
    summary.held_elastic_points = outcome.held_points;
    summary.relaxation_steps = outcome.relaxation_steps.clone();
    summary.accuracy_unresolved_steps = outcome.accuracy_unresolved_steps.clone();
    summary.solver = writer.stats.clone();
    summary.peak_load_N = peak.load_n;
    summary.peak_step = outcome.peak_step;
    summary.cracked_tension_at_peak = outcome.counts_at_peak.0;
    summary.cracked_shear_at_peak = outcome.counts_at_peak.1;
    summary.softening_at_peak = outcome.counts_at_peak.2;
    (
        summary.softening_tension_at_peak,
        summary.softening_shear_at_peak,
    ) = writer.softening_split_at_peak();
    summary.first_softening = outcome.first_softening.clone();
    summary.first_full_crack = outcome.first_full_crack.clone();
    summary.mode_switches = outcome
        .mode_switches
        .iter()
        .map(|(s, a, b)| (*s, (*a).to_string(), (*b).to_string()))
        .collect();
}

/// Initial stiffness and the case-specific strengths (`[report] test`).
fn record_strengths(
    summary: &mut Summary,
    case: &Case,
    model: &Model,
    mesh: &Mesh,
    outcome: &PathOutcome,
) {
    if let (Some(rate), Some(p)) = (outcome.initial_platen_rate, model.load_platen) {
        let force = model.platens[p].force.abs();
        if rate != 0.0 {
            summary.initial_stiffness_N_per_m = Some(force / rate.abs());
        }
        if !model.mesh.interfaces.is_empty() {
            if let Ok(Some(r0)) = continuum_platen_rate(case, mesh) {
                summary.stiffness_ratio_to_continuum = Some(r0.abs() / rate.abs());
            }
        }
    }
    let (width, height) = model.specimen_size(&case.report);
    let thickness = model.thickness;
    let young = model.materials.first().map_or(0.0, |m| m.1.young);
    match case.report.test {
        TestKind::Brazilian => {
            summary.brazilian_strength_Pa =
                Some(2.0 * summary.peak_load_N / (std::f64::consts::PI * width * thickness));
            summary.effective_modulus_Pa = summary.stiffness_ratio_to_continuum.map(|r| r * young);
        }
        TestKind::Ucs => {
            summary.ucs_Pa = Some(summary.peak_load_N / (width * thickness));
            if let Some(k) = summary.initial_stiffness_N_per_m {
                summary.effective_modulus_Pa = Some(k * height / (width * thickness));
            }
        }
        TestKind::None => {}
    }
}

fn records_fallback() -> StepRecord {
    StepRecord {
        step: 0,
        lambda: 0.0,
        load_n: 0.0,
        control_mode: StepControl::Mode(crate::solver::control::Mode::Load),
        platen_disp_m: 0.0,
        monitor_m: 0.0,
        dissipated_j: 0.0,
        external_work_j: 0.0,
        stored_j: 0.0,
        iterations: 0,
        step_size: 0.0,
        cracked_interfaces: 0,
        softening_interfaces: 0,
        cracked_tension: 0,
        cracked_shear: 0,
        energy_imbalance_rel: 0.0,
        relaxation_j: 0.0,
    }
}

/// Whether any interface of the model has a cohesive (GBK) law.
pub fn has_cohesive(model: &Model) -> bool {
    model.laws.iter().any(|l| matches!(l, InterfaceLaw::Gbk(_)))
}

/// Reads a case file.
pub fn load_case(path: &Path) -> Result<Case, Error> {
    Ok(Case::load(path)?)
}

/// A no-op observer (for tests and benchmarks that need no output).
pub struct Silent;

impl Observer for Silent {
    fn step(&mut self, _view: &StepView<'_>) -> std::io::Result<()> {
        Ok(())
    }
}
