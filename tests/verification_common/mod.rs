//! Shared machinery of the FE-level verification tests (`tests/verification_*.rs`): parameter sets, case
//! text generated for one loading of a single interface, meshes, an observer that records every converged
//! step, and the comparisons with the law-point driver.
//!
//! Every case holds the whole left block (a support on the region) and makes the right block rigid (platens on
//! the region), so the state of every interface point is the same: the jump is the rigid motion of the right
//! block and the traction is its resultant force over the interface area. Tolerances: tractions agree to
//! `REL` (1e-6) relative, with a floor of `REL × 1e-3 c0` near zero traction.
#![allow(dead_code)]

use czfem::assembly::PointResult;
use czfem::case::Case;
use czfem::law::gbk::{GbkParams, GbkState, Regime};
use czfem::law::path::{run_law_path, Control, PathPoint, PathTarget};
use czfem::law::softening::Softening;
use czfem::law::spec::CohesiveSpec;
use czfem::mesh::Mesh;
use czfem::model::{build_model, InterfaceLaw, Model};
use czfem::run::lace;
use czfem::solver::control::Constraint;
use czfem::solver::newton::{NewtonSettings, State, System};
use czfem::solver::path::{run_path, Observer, PathSettings, StepRecord, StepView};
use nalgebra::{Matrix2, Vector2};
use std::path::{Path, PathBuf};

/// Relative tolerance of every FE-vs-reference comparison.
pub const REL: f64 = 1e-6;
/// Interface stiffness of the verification cases (Pa/m): α = 50 on a 10 mm element of E = 5 GPa, ν = 0.25
/// rock, given explicitly so that it does not change with the number of interface elements.
pub const KN: f64 = 2.5e13;
pub const KS: f64 = 1.0e13;
/// Element sizes of meshes/single_interface.geo giving 1, 2 and 4 interface elements along the edge.
pub const SIZES: [f64; 3] = [1.0, 0.5, 0.25];

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// SR1 of docs/cohesive_law.md with `shape`.
pub fn sr1(shape: Softening) -> CohesiveSpec {
    CohesiveSpec {
        softening: shape,
        ..CohesiveSpec::sr1()
    }
}

/// Strongly frictional set: φ = 60°, σt0 = 1 MPa, c0 = 4 MPa, GfI = 10 J/m², GfII = 150 J/m² (no cap).
pub fn frictional(shape: Softening) -> CohesiveSpec {
    CohesiveSpec {
        sigma_t0: 1.0e6,
        c0: 4.0e6,
        phi_deg: 60.0,
        gf_i: 10.0,
        gf_ii: 150.0,
        softening: shape,
        ..CohesiveSpec::sr1()
    }
}

/// Capped set: c0 = 2 MPa < μσt0 = tan 30° × 4 MPa, so σt_e = c0/μ from the start.
pub fn capped(shape: Softening) -> CohesiveSpec {
    CohesiveSpec {
        sigma_t0: 4.0e6,
        c0: 2.0e6,
        phi_deg: 30.0,
        gf_i: 20.0,
        gf_ii: 100.0,
        softening: shape,
        ..CohesiveSpec::sr1()
    }
}

/// The nine (set, shape) combinations.
pub fn all_sets() -> Vec<(String, CohesiveSpec)> {
    let mut v = Vec::new();
    for shape in Softening::ALL {
        v.push((format!("SR1/{}", shape.name()), sr1(shape)));
        v.push((format!("frictional/{}", shape.name()), frictional(shape)));
        v.push((format!("capped/{}", shape.name()), capped(shape)));
    }
    v
}

/// The law-point parameters of `spec` at the verification stiffness.
pub fn params(spec: &CohesiveSpec) -> GbkParams {
    GbkParams::new(spec, KN, KS).unwrap_or_else(|e| panic!("{e}"))
}

/// The `[materials.rock.cohesive]` table of `spec` with the explicit verification stiffness.
pub fn cohesive_table(spec: &CohesiveSpec) -> String {
    format!(
        "[materials.rock.cohesive]\nsigma_t0 = {:e}\nc0 = {:e}\nphi_deg = {:e}\nGfI = {:e}\nGfII = {:e}\n\
         softening = \"{}\"\nplastic_fraction = {:e}\nstiffness = {{ kn = {KN:e}, ks = {KS:e} }}\n",
        spec.sigma_t0,
        spec.c0,
        spec.phi_deg,
        spec.gf_i,
        spec.gf_ii,
        spec.softening.name(),
        spec.plastic_fraction
    )
}

/// How the rigid right block is driven.
#[derive(Clone, Debug)]
pub enum Loading {
    /// Mode I: right block held in y, x platen loaded; indirect control of the opening monitor through
    /// `targets` (m).
    Opening { targets: Vec<f64> },
    /// Shear at held normal stress: a constant traction `sigma_n` (Pa) on `right_face` acts on the x platen;
    /// the y platen is displacement-controlled through `targets` (m).
    HeldNormal { sigma_n: f64, targets: Vec<f64> },
    /// Proportional jump at `theta` (rad) from the x axis: one inclined platen `[cos θ, sin θ]`,
    /// displacement-controlled through `targets` (m, along the direction).
    Proportional { theta: f64, targets: Vec<f64> },
    /// Uniaxial load along x: x platen with force `sign` (±1 N) displacement-controlled through `targets`
    /// (raw x displacement, m), y platen free and unloaded.
    Uniaxial { sign: f64, targets: Vec<f64> },
}

impl Loading {
    /// The targets of the controlled quantity.
    pub fn targets(&self) -> &[f64] {
        match self {
            Loading::Opening { targets }
            | Loading::HeldNormal { targets, .. }
            | Loading::Proportional { targets, .. }
            | Loading::Uniaxial { targets, .. } => targets,
        }
    }

    /// The controlled quantity at a step, in the unit of the targets.
    pub fn controlled(&self, r: &StepRecord) -> f64 {
        match self {
            Loading::Opening { .. } => r.monitor_m,
            Loading::Uniaxial { sign, .. } => r.platen_disp_m * sign.signum(),
            _ => r.platen_disp_m,
        }
    }
}

fn list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:e}")).collect();
    format!("[{}]", items.join(", "))
}

/// Case text for one interface of `spec` under `loading` (mesh given separately to [`run_fe`]).
pub fn case_text(spec: &CohesiveSpec, loading: &Loading) -> String {
    let mut s = String::from(
        "name = \"verification\"\n[mesh]\nfile = \"unused.msh\"\n[analysis]\nthickness = 1.0\n\
         [materials.rock]\nyoung = 5e9\npoisson = 0.25\n",
    );
    s += &cohesive_table(spec);
    s += "[regions]\nleft_block = \"rock\"\nright_block = \"rock\"\n\
          [interfaces]\ninsert = { curves = [\"interface\"] }\n\
          [[supports]]\ngroup = \"left_block\"\nx = 0.0\ny = 0.0\n\
          [monitors.opening]\ntype = \"opening\"\ncurve = \"interface\"\n";
    let first = |t: &[f64]| t.first().copied().unwrap_or(1e-9).abs();
    match loading {
        Loading::Opening { targets } => {
            s += "[[supports]]\ngroup = \"right_block\"\ny = 0.0\n\
                  [[platens]]\nname = \"pull\"\ngroup = \"right_block\"\ndirection = \"x\"\nforce = 1.0\n";
            s += &format!(
                "[control]\nmode = \"indirect\"\nmonitor = \"opening\"\nplaten = \"pull\"\ntargets = {}\n\
                 initial_increment = {:e}\n",
                list(targets),
                first(targets)
            );
        }
        Loading::HeldNormal { sigma_n, targets } => {
            s += &format!(
                "[[platens]]\nname = \"normal\"\ngroup = \"right_block\"\ndirection = \"x\"\n\
                 [[platens]]\nname = \"shear\"\ngroup = \"right_block\"\ndirection = \"y\"\nforce = 1.0\n\
                 [[loads]]\ngroup = \"right_face\"\ntype = \"traction\"\nvalue = [{sigma_n:e}, 0.0]\n\
                 scale = \"constant\"\n\
                 [control]\nmode = \"displacement\"\nplaten = \"shear\"\ntargets = {}\n\
                 initial_increment = {:e}\n",
                list(targets),
                first(targets)
            );
        }
        Loading::Proportional { theta, targets } => {
            s += &format!(
                "[[platens]]\nname = \"mixed\"\ngroup = \"right_block\"\ndirection = [{:e}, {:e}]\n\
                 force = 1.0\n[control]\nmode = \"displacement\"\nplaten = \"mixed\"\ntargets = {}\n\
                 initial_increment = {:e}\n",
                theta.cos(),
                theta.sin(),
                list(targets),
                first(targets)
            );
        }
        Loading::Uniaxial { sign, targets } => {
            s += &format!(
                "[[platens]]\nname = \"axial\"\ngroup = \"right_block\"\ndirection = \"x\"\nforce = {sign:e}\n\
                 [[platens]]\nname = \"lateral\"\ngroup = \"right_block\"\ndirection = \"y\"\n\
                 [control]\nmode = \"displacement\"\nplaten = \"axial\"\ntargets = {}\n\
                 initial_increment = {:e}\n",
                list(targets),
                first(targets)
            );
        }
    }
    // optimal_iterations = 2 keeps the adapted step size near the target spacing (steps converge in 1–2
    // iterations here); see docs/verification.md for why it must not grow without bound.
    s += "tolerance = 1e-11\nmax_iterations = 30\noptimal_iterations = 2\nmax_cutbacks = 6\n\
          [stop]\nmax_steps = 100000\n";
    s
}

/// Parses generated case text (named `verification.toml` in the repository root for messages).
pub fn parse(text: &str) -> Case {
    Case::parse(text, &root().join("verification.toml"))
        .unwrap_or_else(|e| panic!("{e}\n--- case ---\n{text}"))
}

/// Meshes `geo` at size `h` with gmsh; fails with an install hint when gmsh is missing.
pub fn mesh_geo(geo: &Path, h: f64) -> Mesh {
    czfem::mesh::gmsh::mesh_geo(geo, Some(h), None).unwrap_or_else(|e| {
        panic!(
            "meshing {} at h = {h} failed: {e}\n(the verification tests need gmsh on PATH: `pip install gmsh`)",
            geo.display()
        )
    })
}

/// meshes/single_interface.geo at size `h`.
pub fn single_interface(h: f64) -> Mesh {
    mesh_geo(&root().join("meshes/single_interface.geo"), h)
}

/// meshes/inclined_interface.geo with the interface normal at `theta_deg` from the x axis, at size `h`.
pub fn inclined_interface(theta_deg: f64, h: f64) -> Mesh {
    let geo = root().join("meshes/inclined_interface.geo");
    let text = std::fs::read_to_string(&geo).unwrap_or_else(|e| panic!("{}: {e}", geo.display()));
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("tempdir: {e}"));
    let tmp = dir.path().join("inclined.geo");
    std::fs::write(&tmp, format!("theta = {theta_deg};\n{text}"))
        .unwrap_or_else(|e| panic!("{}: {e}", tmp.display()));
    mesh_geo(&tmp, h)
}

/// One converged FE step.
#[derive(Clone, Debug)]
pub struct FeStep {
    pub record: StepRecord,
    /// All interface points (2 per interface).
    pub points: Vec<PointResult>,
    /// Resultant internal force on the right block (N, global x, y): the interface traction × area.
    pub block_force: [f64; 2],
}

/// A finished FE run.
pub struct FeRun {
    pub model: Model,
    /// `"completed"` or why the run stopped.
    pub status: String,
    pub steps: Vec<FeStep>,
    /// Total interface area (m²).
    pub area: f64,
}

struct Recorder {
    right: Vec<usize>,
    steps: Vec<FeStep>,
    messages: Vec<String>,
}

impl Observer for Recorder {
    fn step(&mut self, view: &StepView<'_>) -> std::io::Result<()> {
        let mut f = [0.0; 2];
        for &n in &self.right {
            f[0] += view.f_full[2 * n];
            f[1] += view.f_full[2 * n + 1];
        }
        self.steps.push(FeStep {
            record: view.record.clone(),
            points: view.state.points.iter().flatten().copied().collect(),
            block_force: f,
        });
        Ok(())
    }

    fn message(&mut self, text: &str) {
        self.messages.push(text.to_string());
    }
}

fn model_of(text: &str, mesh: &Mesh) -> (Case, Model, Vec<usize>) {
    let case = parse(text);
    let laced = lace(&case, mesh).unwrap_or_else(|e| panic!("{e}"));
    let model = build_model(&case, laced).unwrap_or_else(|e| panic!("{e}"));
    let r = model
        .mesh
        .region("right_block")
        .unwrap_or_else(|| panic!("no right_block"));
    let mut right: Vec<usize> = model
        .mesh
        .triangles
        .iter()
        .zip(&model.mesh.triangle_region)
        .filter(|(_, &tr)| tr == r)
        .flat_map(|(t, _)| t.iter().copied())
        .collect();
    right.sort_unstable();
    right.dedup();
    (case, model, right)
}

fn area_of(model: &Model) -> f64 {
    model
        .frames
        .iter()
        .map(|f| f.length * model.thickness)
        .sum()
}

/// Builds the model of `text` on `mesh` and runs it with the path-following solver
/// (`czfem::solver::path::run_path`, as `czfem run` does); panics unless the run completed.
pub fn run_fe(text: &str, mesh: &Mesh) -> FeRun {
    let (case, model, right) = model_of(text, mesh);
    let mut rec = Recorder {
        right,
        steps: Vec::new(),
        messages: Vec::new(),
    };
    let settings = PathSettings {
        control: case.control.clone(),
        stop: case.stop.clone(),
    };
    let outcome = run_path(&model, &settings, &mut rec).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        outcome.completed(),
        "FE run did not complete: {}\nsolver messages:\n{}\n--- case ---\n{text}",
        outcome.status(),
        rec.messages.join("\n")
    );
    let area = area_of(&model);
    FeRun {
        model,
        status: outcome.status(),
        steps: rec.steps,
        area,
    }
}

/// Builds the model of `text` on `mesh` and steps it through the targets of `loading` with the bordered
/// Newton solver of czfem (`System::iterate`, `Constraint::Linear` on the case's monitor or platen master),
/// exactly one converged step per target (halved into substeps if a step fails). The energy ledger is kept
/// as `run_path` keeps it. This sidesteps the automatic step-size control of `run_path`, which cannot yet
/// be made to visit a dense list of targets one by one (see docs/verification.md).
pub fn run_stepped(text: &str, mesh: &Mesh, loading: &Loading) -> FeRun {
    let (case, model, right) = model_of(text, mesh);
    let ctl = &case.control;
    let n_if = model.mesh.interfaces.len();
    let c: Vec<f64> = match loading {
        Loading::Opening { .. } => {
            let m = model
                .monitor("opening")
                .unwrap_or_else(|| panic!("no opening monitor"));
            model.monitors[m].equation_vector(&model.dofs)
        }
        _ => {
            let name = ctl.platen.clone().unwrap_or_default();
            let p = model
                .platen(&name)
                .unwrap_or_else(|| panic!("no platen `{name}`"));
            let m = model.platens[p]
                .master
                .unwrap_or_else(|| panic!("platen `{name}` is fixed"));
            let mut c = vec![0.0; model.dofs.n_eq];
            c[m as usize] = 1.0;
            c
        }
    };
    let load_platen = model.load_platen;
    let force = load_platen.map_or(1.0, |p| model.platens[p].force);
    let mut system = System::new(&model).unwrap_or_else(|e| panic!("{e}"));
    let mut committed = vec![[GbkState::default(); 2]; n_if];
    let mut state = State::zero(&model);
    let f_ref = model
        .reference_load
        .iter()
        .map(|v| v * v)
        .sum::<f64>()
        .sqrt();
    let settings = |peak: f64| NewtonSettings {
        tolerance: ctl.tolerance,
        force_floor: ctl.force_floor * peak,
        max_iterations: ctl.max_iterations,
        // the verification driver accepts only fully converged steps
        loose_tolerance: ctl.tolerance,
        hold_flipping_points: false,
        capture: false,
        // the verification driver solves every correction with its own tangent
        chord_contraction: 0.0,
    };
    if model.constant_load.iter().any(|v| *v != 0.0) {
        let start = state.clone();
        let s0 = NewtonSettings {
            force_floor: 1e-9 * f_ref,
            ..settings(f_ref)
        };
        system
            .iterate(
                &committed,
                &start,
                &mut state,
                &Constraint::Load { target: 0.0 },
                &s0,
                czfem::solver::newton::StepKind::Implicit,
            )
            .unwrap_or_else(|e| panic!("initial equilibrium: {e}"));
        for (q, p) in committed.iter_mut().zip(&state.points) {
            *q = [p[0].response.state, p[1].response.state];
        }
    } else {
        system
            .evaluate(&committed, &mut state, false)
            .unwrap_or_else(|e| panic!("{e}"));
    }
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut steps = Vec::new();
    let (mut work, mut dissipated, mut peak) = (0.0, 0.0, 0.0f64);
    let mut record = |step: usize,
                      system: &System,
                      state: &State,
                      iterations: usize,
                      size: f64,
                      work: f64,
                      dissipated: f64| {
        let mut f = [0.0; 2];
        for &n in &right {
            f[0] += system.f_full[2 * n];
            f[1] += system.f_full[2 * n + 1];
        }
        let stored = state.energies.bulk + state.energies.interfaces;
        let value = dot(&c, &state.a);
        let denom = f64::max(work, stored + dissipated).max(f64::MIN_POSITIVE);
        steps.push(FeStep {
            record: StepRecord {
                step,
                lambda: state.lambda,
                load_n: state.lambda * force.abs(),
                control_mode: czfem::solver::path::StepControl::Mode(
                    czfem::solver::control::Mode::Displacement,
                ),
                platen_disp_m: value * force.signum(),
                monitor_m: value,
                dissipated_j: dissipated,
                external_work_j: work,
                stored_j: stored,
                iterations,
                step_size: size,
                cracked_interfaces: 0,
                softening_interfaces: 0,
                cracked_tension: 0,
                cracked_shear: 0,
                energy_imbalance_rel: (work - stored - dissipated) / denom,
                relaxation_j: 0.0,
            },
            points: state.points.iter().flatten().copied().collect(),
            block_force: f,
        });
    };
    record(0, &system, &state, 0, 0.0, 0.0, 0.0);
    let mut u_prev = system.u_full.clone();
    let mut f_prev = system.f_full.clone();
    let mut step = 0;
    for &target in loading.targets() {
        let mut total = target - dot(&c, &state.a);
        let mut pieces = 1usize;
        let mut done = 0usize;
        while done < pieces {
            let d = total / pieces as f64;
            let start = state.clone();
            let mut trial = state.clone();
            let s = settings(peak.max(f_ref * start.lambda.abs()));
            match system.iterate(
                &committed,
                &start,
                &mut trial,
                &Constraint::Linear { c: &c, target: d },
                &s,
                czfem::solver::newton::StepKind::Implicit,
            ) {
                Ok(converged) => {
                    let iterations = converged.iterations;
                    for (q, p) in committed.iter_mut().zip(&trial.points) {
                        *q = [p[0].response.state, p[1].response.state];
                    }
                    dissipated += trial.energies.dissipation;
                    work += f_prev
                        .iter()
                        .zip(&system.f_full)
                        .zip(u_prev.iter().zip(&system.u_full))
                        .map(|((f0, f1), (u0, u1))| 0.5 * (f0 + f1) * (u1 - u0))
                        .sum::<f64>();
                    u_prev.copy_from_slice(&system.u_full);
                    f_prev.copy_from_slice(&system.f_full);
                    state = trial;
                    peak = peak.max(f_ref * state.lambda.abs());
                    step += 1;
                    done += 1;
                    record(step, &system, &state, iterations, d.abs(), work, dissipated);
                }
                Err(e) => {
                    assert!(
                        pieces < 64,
                        "step {} towards target {target:e} failed in 64 substeps: {e}\n--- case ---\n{text}",
                        step + 1
                    );
                    // split what is left of this target into twice as many pieces
                    pieces = 2 * (pieces - done);
                    done = 0;
                    total = target - dot(&c, &state.a);
                }
            }
        }
    }
    let area = area_of(&model);
    FeRun {
        model,
        status: "completed".into(),
        steps,
        area,
    }
}

/// The step at which each target of `loading` was reached, in order; panics if one was skipped.
pub fn target_steps(fe: &FeRun, loading: &Loading) -> Vec<usize> {
    let mut out = Vec::new();
    let mut from = 0;
    for &t in loading.targets() {
        let tol = 1e-9 * t.abs().max(1e-12);
        let Some(i) = (from..fe.steps.len())
            .find(|&i| (loading.controlled(&fe.steps[i].record) - t).abs() <= tol)
        else {
            panic!(
                "target {t:e} (after step {from}) was never reached: the path skipped it (status {})",
                fe.status
            );
        };
        out.push(i);
        from = i + 1;
    }
    out
}

/// One point of the uniform FE state at a step.
#[derive(Clone, Copy, Debug)]
pub struct Uniform {
    pub jump: Vector2<f64>,
    pub traction: Vector2<f64>,
    pub state: GbkState,
    pub regime: Regime,
    /// The traction from the right block's resultant force, in the interface frame (Pa).
    pub block_traction: Vector2<f64>,
    pub record_step: usize,
}

impl FeRun {
    /// The law of the (single) interface material.
    pub fn params(&self) -> GbkParams {
        match self.model.laws.first() {
            Some(InterfaceLaw::Gbk(p)) => (**p).clone(),
            other => panic!("expected a GBK interface, got {other:?}"),
        }
    }

    /// The number of interface elements.
    pub fn interfaces(&self) -> usize {
        self.model.mesh.interfaces.len()
    }

    /// The rotation to the interface frame; checks that all interfaces share it (a straight edge).
    pub fn rotation(&self) -> Matrix2<f64> {
        let r = self.model.frames[0].rotation();
        for f in &self.model.frames {
            assert!(
                (f.rotation() - r).amax() < 1e-12,
                "interfaces of one straight edge have different frames"
            );
        }
        r
    }

    /// The state of every step, after checking that all points agree (jump, traction, κ, u_pn, u_ps) to
    /// 1e-12 of their scales and that the point traction equals the block's resultant traction to [`REL`].
    pub fn uniform(&self) -> Vec<Uniform> {
        let p = self.params();
        let r = self.rotation();
        let t_scale = p.c0();
        let u_scale = p.c0() / p.ks() + p.gf_ii() / p.c0();
        self.steps
            .iter()
            .map(|s| {
                let first = s.points[0];
                for q in &s.points {
                    let dt = (q.response.traction - first.response.traction).amax();
                    let du = (q.jump - first.jump).amax();
                    let (a, b) = (&q.response.state, &first.response.state);
                    let dk = (a.kappa - b.kappa)
                        .abs()
                        .max((a.u_pn - b.u_pn).abs())
                        .max((a.u_ps - b.u_ps).abs());
                    assert!(
                        dt <= 1e-12 * t_scale && du <= 1e-12 * u_scale && dk <= 1e-12 * u_scale,
                        "step {}: interface points differ (traction {dt:e} Pa, jump {du:e} m, state {dk:e} m)",
                        s.record.step
                    );
                }
                let g = Vector2::new(s.block_force[0], s.block_force[1]) / self.area;
                let block = r * g;
                let t = first.response.traction;
                for c in 0..2 {
                    assert!(
                        close(block[c], t[c], t_scale),
                        "step {}: block traction {} vs point traction {} (component {c})",
                        s.record.step,
                        block[c],
                        t[c]
                    );
                }
                Uniform {
                    jump: first.jump,
                    traction: t,
                    state: first.response.state,
                    regime: first.response.regime,
                    block_traction: block,
                    record_step: s.record.step,
                }
            })
            .collect()
    }
}

/// `|a − b| ≤ REL · max(|b|, 1e-3 scale)`.
pub fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= REL * b.abs().max(1e-3 * scale)
}

/// The law-point driver along the FE's own jumps (one substep per FE step), aligned with `fe`: a step 0
/// that is not the virgin state (a held normal stress applied first) is reached in one elastic step.
pub fn replay(p: &GbkParams, fe: &[Uniform]) -> Vec<PathPoint> {
    let virgin = fe.first().is_none_or(|u| u.jump == Vector2::zeros());
    let from = usize::from(virgin);
    let t: Vec<PathTarget> = fe[from..]
        .iter()
        .map(|u| PathTarget::new(Control::Jump(u.jump.x), Control::Jump(u.jump.y), 1))
        .collect();
    let pts = run_law_path(p, &t).unwrap_or_else(|e| panic!("{e}"));
    pts[1 - from..].to_vec()
}

/// Asserts that the FE tractions, κ, plastic jumps and dissipation equal the law-point points step by step.
pub fn assert_matches_law(tag: &str, p: &GbkParams, fe: &[Uniform], law: &[PathPoint]) {
    assert_eq!(fe.len(), law.len(), "{tag}: step counts");
    let u_scale = p.c0() / p.ks() + p.gf_ii() / p.c0();
    for (f, l) in fe.iter().zip(law) {
        for c in 0..2 {
            assert!(
                close(f.traction[c], l.traction[c], p.c0()),
                "{tag}: step {}: FE traction {:?} vs law point {:?}",
                f.record_step,
                f.traction,
                l.traction
            );
            assert!(
                close(f.jump[c], l.jump[c], u_scale),
                "{tag}: step {}: FE jump {:?} vs law point {:?}",
                f.record_step,
                f.jump,
                l.jump
            );
        }
        assert!(
            close(f.state.kappa, l.state.kappa, u_scale)
                && close(f.state.u_pn, l.state.u_pn, u_scale)
                && close(f.state.u_ps, l.state.u_ps, u_scale),
            "{tag}: step {}: FE state {:?} vs law point {:?}",
            f.record_step,
            f.state,
            l.state
        );
    }
}

/// `n` values from `a` (excluded) to `b` (included), evenly spaced.
pub fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (1..=n).map(|k| a + (b - a) * k as f64 / n as f64).collect()
}

/// κ at which σt_e has ended, just short of it for finite laws (the solver cannot step past the end of a
/// law on a rigid block, see docs/verification.md); where σt = e^{-14} σt0 for the exponential.
pub fn tension_end(p: &GbkParams) -> f64 {
    let s = p.softening();
    // the law rounds the last 1e-3 of the tensile curve: its end is `GbkParams::tension_end`
    let e = p.tension_end().min(s.end(p.c0(), p.gf_ii()));
    if e.is_finite() {
        e * (1.0 - 1e-7)
    } else {
        14.0 * p.gf_i() / p.sigma_t0()
    }
}

/// κ values in (0, `end`] along a softening curve `f(κ)` (Pa) so that every step's first-order dissipation
/// error `½ |Δf| Δκ` stays below `e` (J/m²), with steps no longer than `end / 400`.
pub fn softening_grid(f: impl Fn(f64) -> f64, end: f64, e: f64) -> Vec<f64> {
    let d_max = end / 400.0;
    let mut v = Vec::new();
    let mut k = 0.0;
    while k < end {
        let dk = 1e-3 * d_max;
        let slope = ((f(k + dk) - f(k)) / dk).abs();
        let mut d = if slope > 0.0 {
            (2.0 * e / slope).sqrt().min(d_max)
        } else {
            d_max
        };
        // shrink where the slope steepens within the step (a bilinear knee)
        while 0.5 * (f(k) - f(k + d)).abs() * d > e && d > 1e-6 * d_max {
            d *= 0.7;
        }
        k = (k + d).min(end);
        v.push(k);
    }
    v
}

/// κ at which the cohesion law has ended (as [`tension_end`]; e^{-18} c0 for the exponential, so that the
/// residual is reached to 1e-7 c0).
pub fn cohesion_end(p: &GbkParams) -> f64 {
    let e = p.softening().end(p.c0(), p.gf_ii());
    if e.is_finite() {
        e * (1.0 - 1e-7)
    } else {
        18.0 * p.gf_ii() / p.c0()
    }
}

/// Relative difference.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}
