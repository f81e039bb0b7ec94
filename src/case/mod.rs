//! The TOML case file: schema (serde) and validation with precise error messages.
//!
//! Units are SI throughout: m, Pa, N, J/m². Paths in a case file are relative to the case file's folder.
//! Every table rejects unknown keys, so a misspelt key is an error naming it, never silently ignored.
//! docs/case_reference.md documents every key; `cases/*.toml` show them in use.

pub mod blocks;

use crate::law::elastic::Analysis;
use crate::law::spec::CohesiveSpec;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Errors in reading or validating a case.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    #[error("cannot read case file {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("{path}: `{key}`: {message}")]
    Invalid {
        path: PathBuf,
        key: String,
        message: String,
    },
}

/// A displacement component.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Component {
    X,
    Y,
}

impl Component {
    /// 0 for x, 1 for y.
    pub fn index(self) -> usize {
        match self {
            Component::X => 0,
            Component::Y => 1,
        }
    }

    /// The other in-plane component.
    pub fn other(self) -> Component {
        match self {
            Component::X => Component::Y,
            Component::Y => Component::X,
        }
    }
}

/// A complete case.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Name used in outputs; defaults to the file stem.
    #[serde(default)]
    pub name: Option<String>,
    /// Free text describing the case.
    #[serde(default)]
    pub description: Option<String>,
    pub mesh: MeshSpec,
    #[serde(default)]
    pub analysis: AnalysisSpec,
    /// Materials by name.
    pub materials: BTreeMap<String, MaterialSpec>,
    /// Material of every physical surface (region name → material name).
    pub regions: BTreeMap<String, String>,
    #[serde(default)]
    pub interfaces: InterfacesSpec,
    #[serde(default)]
    pub supports: Vec<SupportSpec>,
    #[serde(default)]
    pub platens: Vec<PlatenSpec>,
    #[serde(default)]
    pub loads: Vec<LoadSpec>,
    /// Relative-displacement monitors by name.
    #[serde(default)]
    pub monitors: BTreeMap<String, MonitorSpec>,
    #[serde(default)]
    pub control: ControlSpec,
    #[serde(default)]
    pub stop: StopSpec,
    #[serde(default)]
    pub output: OutputSpec,
    /// Case-specific quantities reported in `summary.json`.
    #[serde(default)]
    pub report: ReportSpec,
    /// `[blocks]`: a block structure cut out of the specimen, interfaces on block boundaries (src/blocks/).
    #[serde(default)]
    pub blocks: Option<blocks::BlocksSpec>,
    /// Folder of the case file (set on loading; paths are relative to it).
    #[serde(skip)]
    pub dir: PathBuf,
    /// The case file itself (set on loading).
    #[serde(skip)]
    pub path: PathBuf,
}

/// `[mesh]`: where the mesh comes from.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MeshSpec {
    /// A `.msh` file (MSH 4.1 or 2.2 ASCII) or a `.geo` file meshed with the gmsh command line.
    pub file: PathBuf,
    /// Element size `h` (m) passed to gmsh as `-setnumber h H` (`.geo` only; the `.geo` default otherwise).
    #[serde(default)]
    pub size: Option<f64>,
    /// Random seed passed to gmsh (`.geo` only), for mesh-orientation studies.
    #[serde(default)]
    pub seed: Option<u64>,
    /// Largest number of triangles gmsh may be asked for (`.geo` only; default
    /// [`crate::mesh::gmsh::DEFAULT_MAX_TRIANGLES`]): estimated from the geometry and `h` before meshing,
    /// and refused beyond this bound. `czfem run/check/mesh --max-triangles N` overrides it.
    #[serde(default)]
    pub max_triangles: Option<u64>,
    /// Time limit of one gmsh run (s; `.geo` only; default [`crate::mesh::gmsh::DEFAULT_TIMEOUT_S`]).
    #[serde(default)]
    pub gmsh_timeout: Option<f64>,
}

/// `[analysis]`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSpec {
    /// `"plane_strain"` (default) or `"plane_stress"`.
    #[serde(default, rename = "type")]
    pub kind: Analysis,
    /// Out-of-plane thickness (m); forces and energies are totals for this thickness.
    #[serde(default = "one")]
    pub thickness: f64,
}

impl Default for AnalysisSpec {
    fn default() -> Self {
        AnalysisSpec {
            kind: Analysis::default(),
            thickness: 1.0,
        }
    }
}

fn one() -> f64 {
    1.0
}

/// `[materials.NAME]`: bulk elasticity and, for interfaces, the cohesive law.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Young's modulus E (Pa).
    pub young: f64,
    /// Poisson's ratio ν.
    pub poisson: f64,
    /// The law of interfaces in this material (`[materials.NAME.cohesive]`).
    #[serde(default)]
    pub cohesive: Option<CohesiveSpec>,
    /// `young_heterogeneity = { cov = 0.3, seed = 3 }`: E of every triangle of this material is multiplied by
    /// one lognormal factor of mean 1 and coefficient of variation `cov` (seeded, reproducible; ν unchanged).
    /// The grain-scale stiffness contrast of a real rock: it makes the stress under a uniform load
    /// heterogeneous, with local tension in compression. Interface stiffnesses keep the mean E.
    #[serde(default)]
    pub young_heterogeneity: Option<HeterogeneitySpec>,
}

/// Which interior edges get an interface.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum InsertSpec {
    /// `"all"` or `"none"`.
    Keyword(InsertKeyword),
    /// `{ regions = [...] }` or `{ curves = [...] }`.
    Groups(InsertGroups),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum InsertKeyword {
    All,
    None,
}

/// `insert = "all" | "none" | { regions = [...] } | { curves = [...] }`, with a message naming the accepted
/// forms (an untagged enum would only say that no variant matched) and the table's own errors kept.
impl<'de> Deserialize<'de> for InsertSpec {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = InsertSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("\"all\", \"none\", { regions = [...] } or { curves = [...] }")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<InsertSpec, E> {
                match v {
                    "all" => Ok(InsertSpec::Keyword(InsertKeyword::All)),
                    "none" => Ok(InsertSpec::Keyword(InsertKeyword::None)),
                    other => Err(E::custom(format!(
                        "`insert` must be \"all\", \"none\", {{ regions = [...] }} or {{ curves = [...] }}, \
                         got \"{other}\""
                    ))),
                }
            }
            fn visit_map<M: serde::de::MapAccess<'de>>(
                self,
                map: M,
            ) -> Result<InsertSpec, M::Error> {
                InsertGroups::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(InsertSpec::Groups)
            }
        }
        deserializer.deserialize_any(Visitor)
    }
}

#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct InsertGroups {
    /// Interfaces on interior edges whose two triangles both lie in these regions.
    #[serde(default)]
    pub regions: Option<Vec<String>>,
    /// Interfaces only on interior edges of these physical curves.
    #[serde(default)]
    pub curves: Option<Vec<String>>,
}

/// `[interfaces]`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct InterfacesSpec {
    /// Default `"all"`.
    #[serde(default = "insert_all")]
    pub insert: InsertSpec,
    /// Material whose `cohesive` law every interface uses, unless overridden; by default an interface uses the
    /// material of its region (an interface between two regions of different materials needs an override).
    #[serde(default)]
    pub material: Option<String>,
    /// Per-curve or per-region-pair material overrides, applied in order (the last match wins).
    #[serde(default, rename = "override")]
    pub overrides: Vec<InterfaceOverride>,
    /// Random strength scatter per interface.
    #[serde(default)]
    pub heterogeneity: Option<HeterogeneitySpec>,
}

impl Default for InterfacesSpec {
    fn default() -> Self {
        InterfacesSpec {
            insert: insert_all(),
            material: None,
            overrides: Vec::new(),
            heterogeneity: None,
        }
    }
}

fn insert_all() -> InsertSpec {
    InsertSpec::Keyword(InsertKeyword::All)
}

/// `[[interfaces.override]]`: interfaces on a curve, or between two regions, use another material.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct InterfaceOverride {
    /// Interfaces whose parent edge lies on this physical curve.
    #[serde(default)]
    pub curve: Option<String>,
    /// Interfaces between (or inside, if both names are equal) these two regions.
    #[serde(default)]
    pub regions: Option<[String; 2]>,
    /// The material whose `cohesive` law applies.
    pub material: String,
}

/// `heterogeneity = { cov = 0.1, seed = 7 }`: σt0 and c0 of every interface are multiplied by one lognormal
/// factor of mean 1 and coefficient of variation `cov` (seeded, reproducible).
#[derive(Clone, Copy, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct HeterogeneitySpec {
    pub cov: f64,
    #[serde(default)]
    pub seed: u64,
}

/// `[[supports]]`: fixed displacement components of every node (copy) of a group (a physical curve or point, or
/// a region: every node of its triangles). A component key present
/// means "fixed at this value" (m, constant during the run).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SupportSpec {
    pub group: String,
    #[serde(default)]
    pub x: Option<f64>,
    #[serde(default)]
    pub y: Option<f64>,
}

/// Lateral behaviour of a rigid platen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PlatenFriction {
    /// The lateral component is free (no friction).
    #[default]
    Frictionless,
    /// The lateral component is fixed at zero (full adhesion).
    Bonded,
}

/// Direction of a rigid platen.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum PlatenDirection {
    Axis(Component),
    Vector([f64; 2]),
}

impl PlatenDirection {
    /// The axis, for an x/y platen.
    pub fn axis(self) -> Option<Component> {
        match self {
            PlatenDirection::Axis(c) => Some(c),
            PlatenDirection::Vector(_) => None,
        }
    }

    /// Unit direction vector.
    pub fn unit(self) -> Result<[f64; 2], String> {
        match self {
            PlatenDirection::Axis(Component::X) => Ok([1.0, 0.0]),
            PlatenDirection::Axis(Component::Y) => Ok([0.0, 1.0]),
            PlatenDirection::Vector([x, y]) => {
                let n = x.hypot(y);
                if n.is_finite() && n > 0.0 {
                    Ok([x / n, y / n])
                } else {
                    Err(format!(
                        "direction [{x}, {y}] is not a nonzero finite vector"
                    ))
                }
            }
        }
    }
}

/// `[[platens]]`: a rigid platen tying one displacement component of every node of a group to one master DOF.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PlatenSpec {
    /// Name used by `control.platen` and in outputs; defaults to the group name.
    #[serde(default)]
    pub name: Option<String>,
    /// A physical curve or point, or a region (all nodes of its triangles: a rigid block).
    pub group: String,
    /// `"x"` or `"y"` (that component is tied, the other is free or bonded), or `[dx, dy]`: every node moves
    /// along this direction by the master displacement (the perpendicular component is held at zero).
    pub direction: PlatenDirection,
    /// Reference force (N, for the case's thickness) on the master DOF, scaled by the load factor λ.
    #[serde(default)]
    pub force: f64,
    /// A fixed platen does not move; its reaction is reported.
    #[serde(default)]
    pub fixed: bool,
    /// `"frictionless"` (default) or `"bonded"`.
    #[serde(default)]
    pub friction: PlatenFriction,
}

/// How a load varies during the run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LoadScale {
    /// Multiplied by the load factor λ (part of the reference load f̂).
    #[default]
    Lambda,
    /// Applied in full from the start (e.g. a confining pressure).
    Constant,
}

/// Kinds of load on a group.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LoadKind {
    /// A force (N, total for the case's thickness) on a point group, shared equally by the node copies.
    Point,
    /// A traction vector (Pa) on a curve group.
    Traction,
    /// A pressure (Pa, positive pushes into the body) normal to a curve group.
    Pressure,
}

/// `[[loads]]`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LoadSpec {
    pub group: String,
    #[serde(rename = "type")]
    pub kind: LoadKind,
    /// `[fx, fy]` for point (N) and traction (Pa) loads.
    #[serde(default)]
    pub value: Option<[f64; 2]>,
    /// Pressure (Pa) for pressure loads.
    #[serde(default)]
    pub pressure: Option<f64>,
    #[serde(default)]
    pub scale: LoadScale,
}

/// `[monitors.NAME]`: a linear functional of the displacements (m).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, tag = "type", rename_all = "lowercase")]
pub enum MonitorSpec {
    /// Mean `component` displacement of group `plus` minus that of group `minus` (e.g. lateral expansion).
    Relative {
        plus: String,
        minus: String,
        component: Component,
    },
    /// Mean `component` displacement of a group.
    Displacement { group: String, component: Component },
    /// Mean normal opening of the interfaces on a physical curve.
    Opening { curve: String },
}

/// Path-following constraint.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ControlMode {
    /// Load control while elastic, indirect displacement at the first softening, dissipation control once
    /// steps dissipate; falls back when dissipation stalls.
    #[default]
    Auto,
    /// Prescribed increments of the load factor λ.
    Load,
    /// Prescribed increments of a platen's displacement.
    Displacement,
    /// Prescribed increments of a monitor (indirect displacement / arc-length on a relative displacement).
    Indirect,
    /// Prescribed increments of dissipated energy.
    Dissipation,
}

/// `[control]`: the solver and the path-following strategy.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ControlSpec {
    #[serde(default)]
    pub mode: ControlMode,
    /// The platen whose force is the reported load and whose displacement `displacement` mode controls;
    /// default: the first platen with a nonzero force.
    #[serde(default)]
    pub platen: Option<String>,
    /// The monitor used by `indirect` (and `auto`) mode.
    #[serde(default)]
    pub monitor: Option<String>,
    /// Values of the controlled quantity (monitor or platen displacement, m) to visit in order, e.g. for
    /// unload–reload cycles (`indirect` and `displacement` modes); the run completes at the last one.
    #[serde(default)]
    pub targets: Option<Vec<f64>>,
    /// Number of load steps to reach `target_load_factor` in load mode (first step size `1/steps`).
    #[serde(default)]
    pub load_steps: Option<usize>,
    /// Final load factor in load mode (stop when reached).
    #[serde(default)]
    pub target_load_factor: Option<f64>,
    /// First increment in the mode's own unit (λ, m, or J); default: chosen from an elastic predictor.
    #[serde(default)]
    pub initial_increment: Option<f64>,
    /// Relative force tolerance of Newton's method.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Secondary relative tolerance: a step whose iterations stagnate below it is accepted (and counted in
    /// `summary.json` as `loosely_converged_steps`).
    #[serde(default = "default_loose_tolerance")]
    pub loose_tolerance: f64,
    /// Force floor as a fraction of the running peak reaction (absolute floor of the residual test).
    #[serde(default = "default_force_floor")]
    pub force_floor: f64,
    #[serde(default = "default_max_iterations")]
    pub max_iterations: usize,
    /// Iterations per step the step-size rule aims at.
    #[serde(default = "default_optimal_iterations")]
    pub optimal_iterations: usize,
    /// Number of successive halvings of a failed step before the run stops.
    #[serde(default = "default_max_cutbacks")]
    pub max_cutbacks: usize,
    /// Dissipation per step (J) above which auto mode switches to dissipation control, and below which it
    /// hands back to displacement-type control; default 1e-3 × G_fI L t of the median GBK interface
    /// (`solver::path::default_dissipation_threshold`).
    #[serde(default)]
    pub dissipation_threshold: Option<f64>,
    /// Accuracy of the energy ledger: a step is rejected and retried smaller when its imbalance
    /// `ΔW − ΔS − ΔD` exceeds this fraction of `max(ΔD, D/50)` (the implicit update integrates dissipation to
    /// first order; this bounds the accumulated imbalance to about this fraction of the dissipated energy).
    #[serde(default = "default_energy_tolerance")]
    pub energy_tolerance: f64,
    /// Relaxation steps: when Newton's method fails at a step (6 attempts), hold the control quantity and
    /// relax the structure to the next equilibrium by damped pseudo-time steps, the energy the damping
    /// absorbs booked in the ledger (`solver::path::RELAX_AFTER_ATTEMPTS`).
    #[serde(default)]
    pub relaxation: bool,
    /// The removed key `rescue` (IMPL-EX rescue steps), kept only to refuse it with a message that says
    /// what replaces it ([`Case::validate`]); never written.
    #[serde(default, skip_serializing)]
    pub rescue: Option<toml::Value>,
    /// The last step of a relaxation, whose out-of-balance force is below `loose_tolerance` of the load, is
    /// an equilibrium: marked `relaxed` in path.csv and counted for the peak (default: every relaxation
    /// step is `relaxation` and none is a peak).
    #[serde(default)]
    pub relaxed_equilibria: bool,
    /// A point held elastic that overshoots its strength surface at convergence is released and the
    /// iteration goes on, instead of failing the step (`solver::held`).
    #[serde(default)]
    pub release_held: bool,
    /// After a held point is released (`release_held`), Newton's iteration starts afresh: its
    /// stagnation test forgets the residuals before the release, and it gets `max_iterations` more
    /// iterations (twice `max_iterations` at most in all).
    #[serde(default)]
    pub restart_after_release: bool,
    /// Factor on the kick of a relaxation that follows a relaxation (the ordinary step between them
    /// failed), as long as the last relaxation's damping work stayed below
    /// `solver::path::RELAX_KICK_DAMPING_SHARE` of what it dissipated; 1 (the default): every kick is the
    /// mode's cut-back size. ≥ 1.
    #[serde(default = "default_kick_growth")]
    pub relaxation_kick_growth: f64,
    /// Out-of-balance force (relative to the load) below which a relaxation has reached its equilibrium;
    /// default `loose_tolerance`.
    #[serde(default)]
    pub relaxation_tolerance: Option<f64>,
    /// Chord corrections (`solver::chord`): a Newton correction reuses the last factorisation when the
    /// previous one, a full step, cut the merit `rel + |g|/scale(g)` to at most this fraction; 0 (the
    /// default) factorises at every correction. In [0, 1).
    #[serde(default)]
    pub chord_contraction: f64,
}

impl ControlSpec {
    /// The out-of-balance force, relative to the load, that ends a relaxation (`relaxation_tolerance`, else
    /// `loose_tolerance`).
    pub fn relaxation_end(&self) -> f64 {
        self.relaxation_tolerance.unwrap_or(self.loose_tolerance)
    }
}

fn default_kick_growth() -> f64 {
    1.0
}

fn default_tolerance() -> f64 {
    1e-6
}
fn default_loose_tolerance() -> f64 {
    1e-4
}
fn default_force_floor() -> f64 {
    1e-3
}
fn default_max_iterations() -> usize {
    25
}
fn default_optimal_iterations() -> usize {
    5
}
fn default_max_cutbacks() -> usize {
    10
}
fn default_energy_tolerance() -> f64 {
    4e-3
}

impl Default for ControlSpec {
    fn default() -> Self {
        ControlSpec {
            mode: ControlMode::Auto,
            platen: None,
            monitor: None,
            targets: None,
            load_steps: None,
            target_load_factor: None,
            initial_increment: None,
            tolerance: default_tolerance(),
            loose_tolerance: default_loose_tolerance(),
            force_floor: default_force_floor(),
            max_iterations: default_max_iterations(),
            optimal_iterations: default_optimal_iterations(),
            max_cutbacks: default_max_cutbacks(),
            dissipation_threshold: None,
            energy_tolerance: default_energy_tolerance(),
            relaxation: false,
            rescue: None,
            relaxed_equilibria: false,
            release_held: false,
            restart_after_release: false,
            relaxation_kick_growth: default_kick_growth(),
            relaxation_tolerance: None,
            chord_contraction: 0.0,
        }
    }
}

/// `[stop]`: when a run ends.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StopSpec {
    /// Stop once the load has fallen below this fraction of the peak (after the peak).
    #[serde(default)]
    pub load_fraction: Option<f64>,
    /// Stop when |monitor| exceeds this value (m).
    #[serde(default)]
    pub monitor_limit: Option<f64>,
    /// Stop when |platen displacement| exceeds this value (m).
    #[serde(default)]
    pub displacement_limit: Option<f64>,
    /// Stop once the main crack (`cracks::main_crack`: connected fully cracked interfaces, along the
    /// loading platen's axis) spans at least this fraction of the specimen, in (0, 1]: the specimen has
    /// split. Needs `control.platen`.
    #[serde(default)]
    pub crack_span: Option<f64>,
    /// Maximum number of converged steps.
    #[serde(default = "default_max_steps")]
    pub max_steps: usize,
}

fn default_max_steps() -> usize {
    2000
}

impl Default for StopSpec {
    fn default() -> Self {
        StopSpec {
            load_fraction: None,
            monitor_limit: None,
            displacement_limit: None,
            crack_span: None,
            max_steps: default_max_steps(),
        }
    }
}

/// VTU encoding.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum VtuEncoding {
    /// Raw binary appended data (smallest, fastest).
    #[default]
    Binary,
    Base64,
    Ascii,
}

/// `[output]`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Output folder (relative to the current directory); default `out/<case name>`. `--out` overrides.
    #[serde(default)]
    pub dir: Option<PathBuf>,
    /// Write a VTU every this many steps (the first, the peak and the last step are always written); 0: only
    /// those.
    #[serde(default = "default_vtu_every")]
    pub vtu_every: usize,
    #[serde(default)]
    pub encoding: VtuEncoding,
    /// Write the PNG figures.
    #[serde(default = "yes")]
    pub figures: bool,
}

fn default_vtu_every() -> usize {
    10
}
fn yes() -> bool {
    true
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            dir: None,
            vtu_every: default_vtu_every(),
            encoding: VtuEncoding::Binary,
            figures: true,
        }
    }
}

/// Kind of laboratory test, for the case-specific values of `summary.json`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TestKind {
    #[default]
    None,
    /// Brazilian disc: `brazilian_strength_Pa = 2 P_max / (π D t)`.
    Brazilian,
    /// Uniaxial compression: `ucs_Pa = P_max / (W t)`.
    Ucs,
}

/// `[report]`: what the case-specific summary values refer to.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ReportSpec {
    #[serde(default)]
    pub test: TestKind,
    /// Disc diameter D or specimen width W (m); default: measured from the mesh.
    #[serde(default)]
    pub specimen_width: Option<f64>,
    /// Specimen height (m) for the axial strain of a UCS test; default: measured from the mesh.
    #[serde(default)]
    pub specimen_height: Option<f64>,
}

impl Case {
    /// The bounds of meshing a case's `.geo` (`[mesh] max_triangles`, `gmsh_timeout`).
    pub fn gmsh_limits(&self) -> crate::mesh::gmsh::GmshLimits {
        let d = crate::mesh::gmsh::GmshLimits::default();
        crate::mesh::gmsh::GmshLimits {
            max_triangles: self.mesh.max_triangles.unwrap_or(d.max_triangles),
            timeout_s: self.mesh.gmsh_timeout.unwrap_or(d.timeout_s),
        }
    }

    /// Reads and validates a case file.
    pub fn load(path: &Path) -> Result<Case, CaseError> {
        let text = crate::fsio::read_text_bounded(path, crate::fsio::MAX_TEXT_BYTES, "a case file")
            .map_err(|e| CaseError::Io {
                path: path.into(),
                source: e.into_io(),
            })?;
        Case::parse(&text, path)
    }

    /// Parses and validates case text; `path` locates relative paths and names the file in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Case, CaseError> {
        let mut case: Case = toml::from_str(text).map_err(|e| CaseError::Parse {
            path: path.into(),
            message: e.to_string(),
        })?;
        case.path = path.to_path_buf();
        case.dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        case.validate()?;
        Ok(case)
    }

    /// The case name: `name` or the file stem.
    pub fn name(&self) -> String {
        self.name.clone().unwrap_or_else(|| {
            self.path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "case".into())
        })
    }

    /// The mesh file resolved against the case folder.
    pub fn mesh_path(&self) -> PathBuf {
        self.dir.join(&self.mesh.file)
    }

    /// An error about `key` in this case file.
    pub fn invalid(&self, key: impl Into<String>, message: impl Into<String>) -> CaseError {
        CaseError::Invalid {
            path: self.path.clone(),
            key: key.into(),
            message: message.into(),
        }
    }

    /// Checks everything that does not need the mesh; group names are checked when the model is built.
    fn validate(&self) -> Result<(), CaseError> {
        self.validate_name()?;
        self.validate_mesh()?;
        self.validate_materials()?;
        self.validate_interfaces()?;
        self.validate_supports()?;
        let platens = self.validate_platens()?;
        self.validate_loads()?;
        self.validate_control(&platens)?;
        self.validate_stop()?;
        self.validate_report()
    }

    /// `key` must be a positive finite number.
    fn positive(&self, key: &str, v: f64) -> Result<(), CaseError> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(self.invalid(key, format!("must be a positive number, got {v}")))
        }
    }

    /// The name becomes the folder `out/<name>`: it must be a plain file name, so that nothing is written
    /// outside `out/`.
    fn validate_name(&self) -> Result<(), CaseError> {
        let name = self.name();
        if let Err(reason) = plain_file_name(&name) {
            return Err(self.invalid("name", format!("{name:?} {reason}")));
        }
        Ok(())
    }

    fn validate_mesh(&self) -> Result<(), CaseError> {
        self.positive("analysis.thickness", self.analysis.thickness)?;
        if let Some(h) = self.mesh.size {
            self.positive("mesh.size", h)?;
        }
        if let Some(t) = self.mesh.gmsh_timeout {
            self.positive("mesh.gmsh_timeout", t)?;
        }
        if self.mesh.max_triangles == Some(0) {
            return Err(self.invalid("mesh.max_triangles", "must be at least 1"));
        }
        let ext = self
            .mesh
            .file
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("");
        if !matches!(ext, "msh" | "geo") {
            return Err(self.invalid(
                "mesh.file",
                format!("expected a .msh or .geo file, got {:?}", self.mesh.file),
            ));
        }
        if ext == "msh" && (self.mesh.size.is_some() || self.mesh.seed.is_some()) {
            return Err(self.invalid(
                "mesh.size",
                "`size` and `seed` apply to .geo files only (a .msh is read as is)",
            ));
        }
        Ok(())
    }

    fn validate_materials(&self) -> Result<(), CaseError> {
        if self.materials.is_empty() {
            return Err(self.invalid("materials", "no material defined"));
        }
        for (name, m) in &self.materials {
            self.positive(&format!("materials.{name}.young"), m.young)?;
            if !(m.poisson > -1.0 && m.poisson < 0.5) {
                return Err(self.invalid(
                    format!("materials.{name}.poisson"),
                    format!("must lie in (−1, 0.5), got {}", m.poisson),
                ));
            }
            if let Some(c) = &m.cohesive {
                let key = format!("materials.{name}.cohesive");
                c.validate()
                    .map_err(|e| self.invalid(&key, e.to_string()))?;
                resolvable_friction(c).map_err(|e| self.invalid(format!("{key}.phi_deg"), e))?;
            }
        }
        if self.regions.is_empty() {
            return Err(self.invalid("regions", "no region is given a material"));
        }
        for (region, mat) in &self.regions {
            self.material_exists(&format!("regions.{region}"), mat)?;
        }
        Ok(())
    }

    fn validate_interfaces(&self) -> Result<(), CaseError> {
        if let Some(m) = &self.interfaces.material {
            self.material_exists("interfaces.material", m)?;
        }
        for (i, o) in self.interfaces.overrides.iter().enumerate() {
            let key = format!("interfaces.override[{i}]");
            self.material_exists(&key, &o.material)?;
            if o.curve.is_some() == o.regions.is_some() {
                return Err(self.invalid(key, "give exactly one of `curve` or `regions`"));
            }
        }
        if let InsertSpec::Groups(g) = &self.interfaces.insert {
            if g.regions.is_some() == g.curves.is_some() {
                return Err(self.invalid(
                    "interfaces.insert",
                    "give exactly one of `regions` or `curves`",
                ));
            }
        }
        let scatters = self
            .materials
            .iter()
            .filter_map(|(n, m)| {
                m.young_heterogeneity
                    .map(|h| (format!("materials.{n}.young_heterogeneity.cov"), h))
            })
            .chain(
                self.interfaces
                    .heterogeneity
                    .map(|h| ("interfaces.heterogeneity.cov".to_string(), h)),
            );
        for (key, h) in scatters {
            if !(h.cov.is_finite() && (0.0..=2.0).contains(&h.cov)) {
                return Err(self.invalid(key, format!("must lie in [0, 2], got {}", h.cov)));
            }
        }
        Ok(())
    }

    fn validate_supports(&self) -> Result<(), CaseError> {
        for (i, s) in self.supports.iter().enumerate() {
            if s.x.is_none() && s.y.is_none() {
                return Err(self.invalid(
                    format!("supports[{i}]"),
                    "fixes nothing: give `x = 0.0` and/or `y = 0.0`",
                ));
            }
            for v in [s.x, s.y].into_iter().flatten() {
                if !v.is_finite() {
                    return Err(
                        self.invalid(format!("supports[{i}]"), "prescribed value is not finite")
                    );
                }
            }
        }
        Ok(())
    }

    /// Checks the platens and returns their names.
    fn validate_platens(&self) -> Result<Vec<String>, CaseError> {
        let mut names = Vec::new();
        for (i, p) in self.platens.iter().enumerate() {
            let name = p.name.clone().unwrap_or_else(|| p.group.clone());
            if names.contains(&name) {
                return Err(self.invalid(
                    format!("platens[{i}].name"),
                    format!("platen `{name}` defined twice"),
                ));
            }
            if !p.force.is_finite() {
                return Err(self.invalid(format!("platens[{i}].force"), "not finite"));
            }
            if p.fixed && p.force != 0.0 {
                return Err(self.invalid(
                    format!("platens[{i}]"),
                    "a fixed platen cannot carry a force",
                ));
            }
            names.push(name);
        }
        Ok(names)
    }

    fn validate_loads(&self) -> Result<(), CaseError> {
        for (i, l) in self.loads.iter().enumerate() {
            let key = format!("loads[{i}]");
            match l.kind {
                LoadKind::Point | LoadKind::Traction => {
                    let v = l
                        .value
                        .ok_or_else(|| self.invalid(&key, "needs `value = [fx, fy]`"))?;
                    if l.pressure.is_some() || !v.iter().all(|c| c.is_finite()) {
                        return Err(self
                            .invalid(&key, "needs a finite `value = [fx, fy]` and no `pressure`"));
                    }
                }
                LoadKind::Pressure => {
                    let p = l
                        .pressure
                        .ok_or_else(|| self.invalid(&key, "needs `pressure = p` (Pa)"))?;
                    if l.value.is_some() || !p.is_finite() {
                        return Err(self.invalid(&key, "needs a finite `pressure` and no `value`"));
                    }
                }
            }
        }
        Ok(())
    }

    fn validate_control(&self, platens: &[String]) -> Result<(), CaseError> {
        if let Some(p) = &self.control.platen {
            if !platens.contains(p) {
                return Err(self.invalid(
                    "control.platen",
                    format!("no platen `{p}`; platens: {platens:?}"),
                ));
            }
        }
        if let Some(m) = &self.control.monitor {
            if !self.monitors.contains_key(m) {
                let known: Vec<_> = self.monitors.keys().collect();
                return Err(self.invalid(
                    "control.monitor",
                    format!("no monitor `{m}`; monitors: {known:?}"),
                ));
            }
        }
        self.validate_tolerances()?;
        let c = &self.control;
        if c.rescue.is_some() {
            return Err(self.invalid(
                "control.rescue",
                "rescue (IMPL-EX) steps were removed: remove the key; `relaxation = true` passes the \
                 states where Newton's method fails without their first-order error",
            ));
        }
        if let Some(v) = c.initial_increment {
            if !(v.is_finite() && v != 0.0) {
                return Err(self.invalid("control.initial_increment", "must be finite and nonzero"));
            }
        }
        if let Some(t) = &c.targets {
            if !matches!(c.mode, ControlMode::Indirect | ControlMode::Displacement) {
                return Err(self.invalid(
                    "control.targets",
                    "targets need mode = \"indirect\" or \"displacement\"",
                ));
            }
            if t.is_empty() || !t.iter().all(|v| v.is_finite()) {
                return Err(self.invalid(
                    "control.targets",
                    "give a non-empty list of finite values (m)",
                ));
            }
        }
        if c.load_steps == Some(0) {
            return Err(self.invalid("control.load_steps", "must be at least 1"));
        }
        let needs_monitor = matches!(c.mode, ControlMode::Indirect);
        if needs_monitor && c.monitor.is_none() {
            return Err(self.invalid("control.monitor", "indirect control needs a monitor"));
        }
        Ok(())
    }

    /// The tolerances and iteration counts of `[control]`.
    fn validate_tolerances(&self) -> Result<(), CaseError> {
        let c = &self.control;
        if !(c.tolerance > 0.0 && c.tolerance < 1.0) {
            return Err(self.invalid(
                "control.tolerance",
                format!("must lie in (0, 1), got {}", c.tolerance),
            ));
        }
        if !(c.loose_tolerance > 0.0 && c.loose_tolerance < 1.0) {
            return Err(self.invalid(
                "control.loose_tolerance",
                format!("must lie in (0, 1), got {}", c.loose_tolerance),
            ));
        }
        if !(c.force_floor >= 0.0 && c.force_floor < 1.0) {
            return Err(self.invalid(
                "control.force_floor",
                format!("must lie in [0, 1), got {}", c.force_floor),
            ));
        }
        if c.max_iterations < 2
            || c.optimal_iterations < 1
            || c.optimal_iterations > c.max_iterations
        {
            return Err(self.invalid(
                "control.max_iterations",
                "need max_iterations ≥ 2 and 1 ≤ optimal_iterations ≤ max_iterations",
            ));
        }
        if !(c.energy_tolerance > 0.0 && c.energy_tolerance <= 1.0) {
            return Err(self.invalid(
                "control.energy_tolerance",
                format!("must lie in (0, 1], got {}", c.energy_tolerance),
            ));
        }
        if let Some(t) = c.relaxation_tolerance {
            if !(t >= c.tolerance && t <= c.loose_tolerance) {
                return Err(self.invalid(
                    "control.relaxation_tolerance",
                    format!(
                        "must lie in [tolerance, loose_tolerance] = [{:e}, {:e}], got {t}",
                        c.tolerance, c.loose_tolerance
                    ),
                ));
            }
        }
        if !(c.chord_contraction >= 0.0 && c.chord_contraction < 1.0) {
            return Err(self.invalid(
                "control.chord_contraction",
                format!(
                    "must lie in [0, 1) (0: a factorisation at every correction), got {}",
                    c.chord_contraction
                ),
            ));
        }
        if !(c.relaxation_kick_growth >= 1.0 && c.relaxation_kick_growth <= 16.0) {
            return Err(self.invalid(
                "control.relaxation_kick_growth",
                format!(
                    "must lie in [1, 16] (1: no growth), got {}",
                    c.relaxation_kick_growth
                ),
            ));
        }
        if c.relaxation_kick_growth > 1.0 && !c.relaxation {
            return Err(self.invalid(
                "control.relaxation_kick_growth",
                "grows the kick of relaxations, so it needs `relaxation = true`",
            ));
        }
        if c.restart_after_release && !c.release_held {
            return Err(self.invalid(
                "control.restart_after_release",
                "restarts Newton's iteration after a release of held points, so it needs `release_held = true`",
            ));
        }
        if c.relaxed_equilibria && !c.relaxation {
            return Err(self.invalid(
                "control.relaxed_equilibria",
                "marks the end of a relaxation as an equilibrium, so it needs `relaxation = true`",
            ));
        }
        Ok(())
    }

    fn validate_stop(&self) -> Result<(), CaseError> {
        if let Some(f) = self.stop.load_fraction {
            if !(0.0..1.0).contains(&f) {
                return Err(
                    self.invalid("stop.load_fraction", format!("must lie in [0, 1), got {f}"))
                );
            }
        }
        if let Some(f) = self.stop.crack_span {
            if !(f > 0.0 && f <= 1.0) {
                return Err(self.invalid("stop.crack_span", format!("must lie in (0, 1], got {f}")));
            }
            if self.control.platen.is_none() {
                return Err(self.invalid(
                    "stop.crack_span",
                    "is measured along the loading platen's axis: set control.platen",
                ));
            }
        }
        if self.stop.max_steps == 0 {
            return Err(self.invalid("stop.max_steps", "must be at least 1"));
        }
        if let Some(b) = &self.blocks {
            b.validate()
                .map_err(|(key, message)| self.invalid(key, message))?;
        }
        Ok(())
    }

    /// `[report]`: the specimen sizes divide the strengths and the axes of the figures.
    fn validate_report(&self) -> Result<(), CaseError> {
        if let Some(w) = self.report.specimen_width {
            self.positive("report.specimen_width", w)?;
        }
        if let Some(h) = self.report.specimen_height {
            self.positive("report.specimen_height", h)?;
        }
        Ok(())
    }

    fn material_exists(&self, key: &str, name: &str) -> Result<(), CaseError> {
        if self.materials.contains_key(name) {
            Ok(())
        } else {
            let known: Vec<_> = self.materials.keys().collect();
            Err(self.invalid(
                key,
                format!("unknown material `{name}`; materials: {known:?}"),
            ))
        }
    }
}

/// Why `name` is not a plain file name (one path component, not `.` or `..`, no separator), if it is not.
pub fn plain_file_name(name: &str) -> Result<(), &'static str> {
    if name.is_empty() {
        return Err("is empty");
    }
    if name == "." || name == ".." {
        return Err("is not a file name (`.` and `..` name folders)");
    }
    if name.contains(['/', '\\']) {
        return Err("must be a plain file name: no `/` or `\\` (the outputs go to out/<name>)");
    }
    if name.contains('\0') || name.chars().any(char::is_control) {
        return Err("must not contain control characters");
    }
    if name.len() > 200 {
        return Err("is longer than 200 bytes");
    }
    Ok(())
}

/// Largest relative error of the tensile strength the yield check may leave (see [`resolvable_friction`]).
pub const MAX_STRENGTH_ERROR: f64 = 1e-3;

/// The friction coefficient must let the elastic check see a tensile overstress. On the tensile side at
/// τ = 0 the strength function of the GBK law is `F = μ (σ − σt_e)`, and a trial state is elastic while
/// `F ≤ tol_F = yield_tolerance · c0`; the tensile strength the law enforces is therefore
/// `σt_e + tol_F / μ`. This is refused unless `tol_F / (μ σt_e) ≤` [`MAX_STRENGTH_ERROR`] (with the default
/// tolerance 1e-10 and c0 = 3 σt0: φ ≥ 1.7e-5°). With φ = 1e-9° the error is 17 σt0.
pub fn resolvable_friction(c: &CohesiveSpec) -> Result<(), String> {
    if c.law != crate::law::spec::LawKind::Gbk {
        return Ok(());
    }
    let mu = c.mu();
    let tol_f = c
        .yield_tolerance
        .unwrap_or(crate::law::spec::DEFAULT_YIELD_TOLERANCE)
        * c.c0;
    let sigma_te = c.sigma_t0.min(c.c0 / mu);
    let error = tol_f / (mu * sigma_te);
    if error.is_finite() && error <= MAX_STRENGTH_ERROR {
        return Ok(());
    }
    let mu_min = tol_f / (MAX_STRENGTH_ERROR * c.sigma_t0);
    Err(format!(
        "φ = {}° is too small to be resolved: the yield check (tolerance {tol_f:.3e} Pa) would let the tensile \
         strength exceed σt0 by {:.3e} σt0; φ must be at least {:.3e}° (tan φ ≥ yield tolerance × c0 / \
         ({MAX_STRENGTH_ERROR} σt0))",
        c.phi_deg,
        error,
        mu_min.atan().to_degrees()
    ))
}
