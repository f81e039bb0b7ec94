//! The discrete model built from a case and its laced mesh: DOF map with fixed components eliminated, rigid
//! platens (one master DOF per platen), reference and constant loads, monitors, bulk materials and the law
//! of every interface.
//!
//! Node DOF `2 i + c` is component `c` (0 = x, 1 = y) of node copy `i`. Displacements in m, forces in N (totals
//! for the case's thickness), stiffnesses in Pa/m (interfaces) and Pa (bulk).

use crate::case::{
    Case, CaseError, Component, InsertKeyword, InsertSpec, LoadKind, LoadScale, LoadSpec,
    MonitorSpec, PlatenFriction, PlatenSpec, ReportSpec,
};
use crate::element::interface::InterfaceFrame;
use crate::law::elastic::{Analysis, Elastic};
use crate::law::gbk::{
    gbk_held_elastic, gbk_stored_energy, gbk_update, GbkParams, GbkResponse, GbkState,
};
use crate::law::spec::{CohesiveSpec, LawKind};
use crate::law::LawError;
use crate::mesh::{BoundaryGroup, InsertRule, LacedMesh};
use nalgebra::{Matrix2, Vector2};
use rand::SeedableRng;
use rand_distr::{Distribution, LogNormal};
use std::collections::{HashMap, HashSet};

/// Where a node DOF goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DofSlot {
    /// `u = scale · a[eq]`: an unknown (several node DOFs share one equation under a rigid platen; `scale` is
    /// the direction cosine of a platen moving along an inclined direction, 1 otherwise).
    Free { eq: u32, scale: f64 },
    /// A prescribed value (m), constant during the run.
    Fixed(f64),
}

impl DofSlot {
    /// An ordinary unknown.
    pub fn free(eq: u32) -> Self {
        DofSlot::Free { eq, scale: 1.0 }
    }
}

/// Node DOFs → equations.
#[derive(Clone, Debug, PartialEq)]
pub struct DofMap {
    /// Slot of node DOF `2 i + c`.
    pub slots: Vec<DofSlot>,
    /// Number of equations.
    pub n_eq: usize,
    /// One node DOF of every equation (for messages and for reading a master's displacement).
    pub eq_owner: Vec<usize>,
}

impl DofMap {
    /// Full node-DOF displacement vector from the equation unknowns `a`.
    pub fn expand(&self, a: &[f64], full: &mut [f64]) {
        for (u, s) in full.iter_mut().zip(&self.slots) {
            *u = match *s {
                DofSlot::Free { eq, scale } => scale * a[eq as usize],
                DofSlot::Fixed(v) => v,
            };
        }
    }

    /// Sums a node-DOF vector into equations (the transpose of [`Self::expand`] on free DOFs).
    pub fn gather(&self, full: &[f64], eq: &mut [f64]) {
        eq.iter_mut().for_each(|v| *v = 0.0);
        for (f, s) in full.iter().zip(&self.slots) {
            if let DofSlot::Free { eq: e, scale } = *s {
                eq[e as usize] += scale * f;
            }
        }
    }
}

/// A rigid platen: the displacement along `direction` of all node copies of a group tied to a master DOF.
#[derive(Clone, Debug, PartialEq)]
pub struct Platen {
    pub name: String,
    pub group: String,
    /// Unit direction of motion (an axis, or inclined).
    pub direction: [f64; 2],
    /// Master equation, `None` for a fixed platen.
    pub master: Option<u32>,
    /// The tied node DOFs with their direction cosines (`u_dof = cosine · master`).
    pub node_dofs: Vec<(usize, f64)>,
    /// Reference force (N), scaled by λ.
    pub force: f64,
}

/// A linear functional `Σ cᵢ u_i` of node DOFs (m).
#[derive(Clone, Debug, PartialEq)]
pub struct Monitor {
    pub name: String,
    pub terms: Vec<(usize, f64)>,
}

impl Monitor {
    /// Value for the full node-DOF displacement vector.
    pub fn value(&self, full: &[f64]) -> f64 {
        self.terms.iter().map(|&(d, c)| c * full[d]).sum()
    }

    /// The functional restricted to equations, `c` with `value = cᵀ a + constant`.
    pub fn equation_vector(&self, dofs: &DofMap) -> Vec<f64> {
        let mut c = vec![0.0; dofs.n_eq];
        for &(d, w) in &self.terms {
            if let DofSlot::Free { eq, scale } = dofs.slots[d] {
                c[eq as usize] += w * scale;
            }
        }
        c
    }
}

/// The law of one interface (both of its integration points).
#[derive(Clone, Debug, PartialEq)]
pub enum InterfaceLaw {
    /// Linear springs `t = diag(k_n, k_s) u` (Pa/m): the elastic interface of an elastic run.
    Elastic { kn: f64, ks: f64 },
    /// The GBK mixed-mode cohesive law.
    Gbk(Box<GbkParams>),
}

impl InterfaceLaw {
    /// Stress update at one point from the committed state and the current jump `(u_n, u_s)`.
    pub fn update(
        &self,
        committed: &GbkState,
        jump: Vector2<f64>,
    ) -> Result<GbkResponse, LawError> {
        match self {
            InterfaceLaw::Gbk(p) => gbk_update(p, committed, jump),
            &InterfaceLaw::Elastic { kn, ks } => {
                let tangent = Matrix2::new(kn, 0.0, 0.0, ks);
                Ok(GbkResponse {
                    traction: tangent * jump,
                    tangent,
                    state: *committed,
                    dissipation: 0.0,
                    regime: crate::law::gbk::Regime::Elastic,
                    // a linear interface has one branch
                    branch: crate::law::gbk::TrialBranch::Stiff,
                })
            }
        }
    }

    /// The elastic branch at `jump` whatever the yield value, with the trial's yield value (Pa, > 0 is an
    /// overshoot; 0 for the elastic law): a point held elastic by the Newton iteration.
    pub fn held_elastic(
        &self,
        committed: &GbkState,
        jump: Vector2<f64>,
    ) -> Result<(GbkResponse, f64), LawError> {
        match self {
            InterfaceLaw::Gbk(p) => gbk_held_elastic(p, committed, jump),
            InterfaceLaw::Elastic { .. } => Ok((self.update(committed, jump)?, 0.0)),
        }
    }

    /// Stored energy density (J/m²) at `jump` with state `state`.
    pub fn stored_energy(&self, state: &GbkState, jump: Vector2<f64>) -> f64 {
        match self {
            InterfaceLaw::Gbk(p) => gbk_stored_energy(p, state, jump),
            &InterfaceLaw::Elastic { kn, ks } => {
                0.5 * (kn * jump[0] * jump[0] + ks * jump[1] * jump[1])
            }
        }
    }

    /// Normal and shear elastic stiffness (Pa/m).
    pub fn stiffness(&self) -> (f64, f64) {
        match self {
            InterfaceLaw::Gbk(p) => (p.kn(), p.ks()),
            &InterfaceLaw::Elastic { kn, ks } => (kn, ks),
        }
    }
}

/// Interface stiffness relative to the bulk, `k_n h / E`, and the stiffness fraction an all-edge mesh keeps.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct StiffnessReport {
    pub alpha_min: f64,
    pub alpha_max: f64,
    /// `1 / (1 + √3 / α)` at `alpha_min` (the stiffest prediction is at `alpha_max`).
    pub predicted_stiffness_fraction_min: f64,
    pub predicted_stiffness_fraction_max: f64,
}

/// The discrete model.
#[derive(Clone, Debug)]
pub struct Model {
    pub name: String,
    pub mesh: LacedMesh,
    pub analysis: Analysis,
    /// Out-of-plane thickness (m).
    pub thickness: f64,
    /// Bulk materials (name, constants).
    pub materials: Vec<(String, Elastic)>,
    /// Material of every triangle (index into `materials`).
    pub triangle_material: Vec<usize>,
    /// Factor on the Young's modulus of every triangle (1 unless its material has `young_heterogeneity`).
    pub triangle_young_factor: Vec<f64>,
    /// Reference frame of every interface.
    pub frames: Vec<InterfaceFrame>,
    /// Law of every interface.
    pub laws: Vec<InterfaceLaw>,
    pub dofs: DofMap,
    /// Reference load f̂ on the equations (N), scaled by λ.
    pub reference_load: Vec<f64>,
    /// Constant load on the equations (N).
    pub constant_load: Vec<f64>,
    pub platens: Vec<Platen>,
    pub monitors: Vec<Monitor>,
    /// Index of the platen whose force is "the load" (`control.platen`, else the first loaded platen).
    pub load_platen: Option<usize>,
    pub stiffness_report: Option<StiffnessReport>,
    /// Non-fatal remarks (e.g. a cohesive cap active from the start).
    pub warnings: Vec<String>,
}

impl Model {
    /// Number of node copies.
    pub fn nodes(&self) -> usize {
        self.mesh.coords.len()
    }

    /// Index of the platen called `name`.
    pub fn platen(&self, name: &str) -> Option<usize> {
        self.platens.iter().position(|p| p.name == name)
    }

    /// Index of the monitor called `name`.
    pub fn monitor(&self, name: &str) -> Option<usize> {
        self.monitors.iter().position(|m| m.name == name)
    }

    /// Node coordinates of triangle `t`.
    pub fn triangle_coords(&self, t: usize) -> [[f64; 2]; 3] {
        self.mesh.triangles[t].map(|n| self.mesh.coords[n])
    }

    /// Specimen width (disc diameter or UCS width) and height (m), from `[report]` or the mesh's bounding box.
    pub fn specimen_size(&self, report: &ReportSpec) -> (f64, f64) {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for x in &self.mesh.coords {
            for c in 0..2 {
                lo[c] = lo[c].min(x[c]);
                hi[c] = hi[c].max(x[c]);
            }
        }
        (
            report.specimen_width.unwrap_or(hi[0] - lo[0]),
            report.specimen_height.unwrap_or(hi[1] - lo[1]),
        )
    }
}

/// The insertion rule of a case.
pub fn insert_rule(spec: &InsertSpec) -> InsertRule {
    match spec {
        InsertSpec::Keyword(InsertKeyword::All) => InsertRule::All,
        InsertSpec::Keyword(InsertKeyword::None) => InsertRule::None,
        InsertSpec::Groups(g) => match (&g.regions, &g.curves) {
            (Some(r), _) => InsertRule::Regions(r.clone()),
            (None, Some(c)) => InsertRule::Curves(c.clone()),
            (None, None) => InsertRule::None,
        },
    }
}

/// Builds the model of `case` on the laced mesh `mesh`.
pub fn build_model(case: &Case, mesh: LacedMesh) -> Result<Model, CaseError> {
    let materials = bulk_materials(case);
    let triangle_material = triangle_materials(case, &mesh, &materials)?;
    let mut triangle_young_factor = young_factors(case, &materials, &triangle_material)?;

    // Interface laws.
    let mut warnings = Vec::new();
    let frames: Vec<InterfaceFrame> = mesh
        .interfaces
        .iter()
        .map(|i| InterfaceFrame::new(mesh.coords[i.nodes[0]], mesh.coords[i.nodes[1]]))
        .collect();
    let mut laws = interface_laws(
        case,
        &mesh,
        &triangle_material,
        &materials,
        &frames,
        &mut warnings,
    )?;
    block_heterogeneity(case, &mesh, &mut triangle_young_factor, &mut laws)?;
    let stiffness_report = stiffness_report(&laws, &frames, &mesh, &triangle_material, &materials);

    // DOFs: supports, then platens, then free numbering.
    let mut slots = Slots::new(mesh.coords.len());
    fix_supports(case, &mesh, &mut slots)?;
    let platens = case
        .platens
        .iter()
        .enumerate()
        .map(|(i, p)| tie_platen(case, &mesh, i, p, &mut slots))
        .collect::<Result<Vec<_>, _>>()?;
    let dofs = slots.number_free(&mesh, &platens);

    let (reference_load, constant_load) = loads(case, &mesh, &dofs, &platens)?;
    let monitors = monitors(case, &mesh, &frames)?;
    let load_platen = match &case.control.platen {
        Some(n) => platens.iter().position(|p| &p.name == n),
        None => platens.iter().position(|p| p.force != 0.0),
    };
    let model = Model {
        name: case.name(),
        mesh,
        analysis: case.analysis.kind,
        thickness: case.analysis.thickness,
        materials,
        triangle_material,
        triangle_young_factor,
        frames,
        laws,
        dofs,
        reference_load,
        constant_load,
        platens,
        monitors,
        load_platen,
        stiffness_report,
        warnings,
    };
    check_restraints(&model).map_err(|m| case.invalid("supports", m))?;
    Ok(model)
}

/// Bulk materials (name, constants) of the case.
fn bulk_materials(case: &Case) -> Vec<(String, Elastic)> {
    case.materials
        .iter()
        .map(|(n, m)| {
            (
                n.clone(),
                Elastic {
                    young: m.young,
                    poisson: m.poisson,
                },
            )
        })
        .collect()
}

/// The material of every triangle (index into `materials`), from the case's `[regions]`.
fn triangle_materials(
    case: &Case,
    mesh: &LacedMesh,
    materials: &[(String, Elastic)],
) -> Result<Vec<usize>, CaseError> {
    let material_index = |name: &str| materials.iter().position(|(n, _)| n == name);
    let mut region_material = Vec::with_capacity(mesh.regions.len());
    for region in &mesh.regions {
        let mat = case.regions.get(region).ok_or_else(|| {
            case.invalid(
                "regions",
                format!("region `{region}` of the mesh has no material; add `{region} = \"MATERIAL\"` to [regions]"),
            )
        })?;
        region_material
            .push(material_index(mat).ok_or_else(|| case.invalid("regions", "unknown material"))?);
    }
    for region in case.regions.keys() {
        if mesh.region(region).is_none() {
            return Err(case.invalid(
                format!("regions.{region}"),
                format!(
                    "the mesh has no physical surface `{region}`; regions: {:?}",
                    mesh.regions
                ),
            ));
        }
    }
    Ok(mesh
        .triangle_region
        .iter()
        .map(|&r| region_material[r])
        .collect())
}

/// The boundary group called `name` (a physical curve or point), or an error naming the case key.
fn group<'m>(
    case: &Case,
    mesh: &'m LacedMesh,
    key: &str,
    name: &str,
) -> Result<&'m BoundaryGroup, CaseError> {
    mesh.group(name).ok_or_else(|| {
        let known: Vec<&str> = mesh.boundary.iter().map(|g| g.name.as_str()).collect();
        case.invalid(
            key,
            format!("the mesh has no physical group `{name}`; groups: {known:?}"),
        )
    })
}

/// A node group: a physical curve or point (every copy), or a region (every copy in its triangles).
fn nodes_of(case: &Case, mesh: &LacedMesh, key: &str, name: &str) -> Result<Vec<usize>, CaseError> {
    if let Some(g) = mesh.group(name) {
        return Ok(g.nodes.clone());
    }
    if let Some(r) = mesh.region(name) {
        let mut nodes: Vec<usize> = mesh
            .triangles
            .iter()
            .zip(&mesh.triangle_region)
            .filter(|(_, &tr)| tr == r)
            .flat_map(|(t, _)| t.iter().copied())
            .collect();
        nodes.sort_unstable();
        nodes.dedup();
        return Ok(nodes);
    }
    group(case, mesh, key, name).map(|g| g.nodes.clone())
}

/// Node DOFs while they are being assigned: the slot of each (if any yet), the case key that set it, and the
/// number of equations handed out.
struct Slots {
    slot: Vec<Option<DofSlot>>,
    origin: Vec<Option<String>>,
    n_eq: u32,
}

impl Slots {
    fn new(n_nodes: usize) -> Self {
        Slots {
            slot: vec![None; 2 * n_nodes],
            origin: vec![None; 2 * n_nodes],
            n_eq: 0,
        }
    }

    /// Numbers the DOFs no support or platen took (after the platens' master equations); nodes no element
    /// uses carry no stiffness and are held.
    fn number_free(self, mesh: &LacedMesh, platens: &[Platen]) -> DofMap {
        let Slots { slot, mut n_eq, .. } = self;
        let mut used = vec![false; mesh.coords.len()];
        for t in &mesh.triangles {
            for &n in t {
                used[n] = true;
            }
        }
        let mut eq_owner = vec![usize::MAX; n_eq as usize];
        for p in platens {
            if let Some(m) = p.master {
                eq_owner[m as usize] = p.node_dofs.first().map_or(0, |d| d.0);
            }
        }
        let slots: Vec<DofSlot> = slot
            .into_iter()
            .enumerate()
            .map(|(d, s)| match s {
                Some(s) => s,
                None if !used[d / 2] => DofSlot::Fixed(0.0),
                None => {
                    n_eq += 1;
                    eq_owner.push(d);
                    DofSlot::free(n_eq - 1)
                }
            })
            .collect();
        DofMap {
            slots,
            n_eq: n_eq as usize,
            eq_owner,
        }
    }
}

/// Fixes the components the `[[supports]]` prescribe; two supports may fix a DOF only to the same value.
fn fix_supports(case: &Case, mesh: &LacedMesh, slots: &mut Slots) -> Result<(), CaseError> {
    for (i, s) in case.supports.iter().enumerate() {
        let key = format!("supports[{i}]");
        let nodes = nodes_of(case, mesh, &format!("{key}.group"), &s.group)?;
        for (c, v) in [(0, s.x), (1, s.y)] {
            let Some(v) = v else { continue };
            for &n in &nodes {
                let d = 2 * n + c;
                match slots.slot[d] {
                    Some(DofSlot::Fixed(old)) if old != v => {
                        return Err(case.invalid(
                            &key,
                            format!(
                                "node at {:?} is fixed to {old} m by {} and to {v} m here",
                                mesh.coords[n],
                                slots.origin[d].as_deref().unwrap_or("another support")
                            ),
                        ))
                    }
                    _ => {
                        slots.slot[d] = Some(DofSlot::Fixed(v));
                        slots.origin[d] = Some(key.clone());
                    }
                }
            }
        }
    }
    Ok(())
}

/// Ties the nodes of platen `i` to its master equation (none when the platen is fixed), holding the lateral
/// DOFs of a bonded platen.
fn tie_platen(
    case: &Case,
    mesh: &LacedMesh,
    i: usize,
    p: &PlatenSpec,
    slots: &mut Slots,
) -> Result<Platen, CaseError> {
    let key = format!("platens[{i}]");
    let nodes = nodes_of(case, mesh, &format!("{key}.group"), &p.group)?;
    if nodes.is_empty() {
        return Err(case.invalid(&key, format!("group `{}` has no nodes", p.group)));
    }
    let direction = p
        .direction
        .unit()
        .map_err(|m| case.invalid(format!("{key}.direction"), m))?;
    let axis = p.direction.axis();
    if axis.is_none() && (p.fixed || p.friction == PlatenFriction::Bonded) {
        return Err(case.invalid(
            &key,
            "an inclined platen (direction = [dx, dy]) moves its nodes along the direction only; \
             `fixed` and `friction` apply to x/y platens",
        ));
    }
    let master = if p.fixed {
        None
    } else {
        slots.n_eq += 1;
        Some(slots.n_eq - 1)
    };
    let mut node_dofs = Vec::with_capacity(2 * nodes.len());
    for &n in &nodes {
        for c in 0..2 {
            let scale = direction[c];
            let tied = match axis {
                Some(a) => a.index() == c,
                None => true,
            };
            let d = 2 * n + c;
            if !tied {
                if p.friction == PlatenFriction::Bonded {
                    match slots.slot[d] {
                        None | Some(DofSlot::Fixed(0.0)) => {
                            slots.slot[d] = Some(DofSlot::Fixed(0.0))
                        }
                        _ => {
                            return Err(case.invalid(
                                &key,
                                format!(
                                    "bonded platen: lateral DOF of node at {:?} is already tied",
                                    mesh.coords[n]
                                ),
                            ))
                        }
                    }
                    slots.origin[d] = Some(key.clone());
                }
                continue;
            }
            if slots.slot[d].is_some() {
                return Err(case.invalid(
                    &key,
                    format!(
                        "u_{} of the node at {:?} is already constrained by {}; a node cannot be both",
                        ["x", "y"][c],
                        mesh.coords[n],
                        slots.origin[d].as_deref().unwrap_or("another constraint")
                    ),
                ));
            }
            slots.slot[d] =
                Some(master.map_or(DofSlot::Fixed(0.0), |eq| DofSlot::Free { eq, scale }));
            slots.origin[d] = Some(key.clone());
            if scale != 0.0 {
                node_dofs.push((d, scale));
            }
        }
    }
    Ok(Platen {
        name: p.name.clone().unwrap_or_else(|| p.group.clone()),
        group: p.group.clone(),
        direction,
        master,
        node_dofs,
        force: p.force,
    })
}

/// The reference load f̂ (scaled by λ) and the constant load on the equations (N), from the `[[loads]]` and
/// the platens' forces.
fn loads(
    case: &Case,
    mesh: &LacedMesh,
    dofs: &DofMap,
    platens: &[Platen],
) -> Result<(Vec<f64>, Vec<f64>), CaseError> {
    let n_nodes = mesh.coords.len();
    let mut reference_full = vec![0.0; 2 * n_nodes];
    let mut constant_full = vec![0.0; 2 * n_nodes];
    // Third corner of the triangle owning each boundary edge (keyed by the sorted copy pair), built on the
    // first distributed load.
    let mut edge_third: Option<HashMap<(usize, usize), usize>> = None;
    for (i, l) in case.loads.iter().enumerate() {
        let key = format!("loads[{i}]");
        let g = group(case, mesh, &format!("{key}.group"), &l.group)?;
        let target = match l.scale {
            LoadScale::Lambda => &mut reference_full,
            LoadScale::Constant => &mut constant_full,
        };
        match l.kind {
            LoadKind::Point => {
                if g.is_curve {
                    return Err(case.invalid(
                        &key,
                        format!("a point load needs a point group; `{}` is a curve", l.group),
                    ));
                }
                let v = l.value.unwrap_or_default();
                let share = 1.0 / g.nodes.len().max(1) as f64;
                for &n in &g.nodes {
                    target[2 * n] += v[0] * share;
                    target[2 * n + 1] += v[1] * share;
                }
            }
            LoadKind::Traction | LoadKind::Pressure => {
                if !g.is_curve || g.edges.is_empty() {
                    return Err(case.invalid(
                        &key,
                        format!(
                            "a distributed load needs a curve group; `{}` has no edges",
                            l.group
                        ),
                    ));
                }
                let third_of = edge_third.get_or_insert_with(|| {
                    let mut m = HashMap::with_capacity(3 * mesh.triangles.len());
                    for tri in &mesh.triangles {
                        for k in 0..3 {
                            let (a, b) = (tri[k], tri[(k + 1) % 3]);
                            m.insert(edge_key([a, b]), tri[(k + 2) % 3]);
                        }
                    }
                    m
                });
                distribute(case, mesh, &key, l, g, third_of, target)?;
            }
        }
    }
    let mut reference_load = vec![0.0; dofs.n_eq];
    let mut constant_load = vec![0.0; dofs.n_eq];
    dofs.gather(&reference_full, &mut reference_load);
    dofs.gather(&constant_full, &mut constant_load);
    for p in platens {
        if let Some(m) = p.master {
            reference_load[m as usize] += p.force;
        }
    }
    Ok((reference_load, constant_load))
}

/// Adds a traction or pressure on the edges of curve group `g` to the node forces `target` (lumped, half of
/// each edge's force to each end).
fn distribute(
    case: &Case,
    mesh: &LacedMesh,
    key: &str,
    l: &LoadSpec,
    g: &BoundaryGroup,
    third_of: &HashMap<(usize, usize), usize>,
    target: &mut [f64],
) -> Result<(), CaseError> {
    let thickness = case.analysis.thickness;
    for e in &g.edges {
        let (p, q) = (mesh.coords[e[0]], mesh.coords[e[1]]);
        let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
        let len = dx.hypot(dy);
        let f = match l.kind {
            LoadKind::Pressure => {
                // Outward normal: away from the third corner of the triangle owning the edge
                // (any other triangle at the edge's first node may have its other corners on
                // the same straight boundary, which decides nothing).
                let Some(&third) = third_of.get(&edge_key(*e)) else {
                    return Err(case.invalid(key, "edge of the group is not an edge of a triangle"));
                };
                let c = mesh.coords[third];
                let mut nrm = [dy / len, -dx / len];
                if (c[0] - p[0]) * nrm[0] + (c[1] - p[1]) * nrm[1] > 0.0 {
                    nrm = [-nrm[0], -nrm[1]];
                }
                let p_ = l.pressure.unwrap_or_default();
                [-p_ * nrm[0], -p_ * nrm[1]]
            }
            _ => l.value.unwrap_or_default(),
        };
        for &n in e {
            target[2 * n] += 0.5 * f[0] * len * thickness;
            target[2 * n + 1] += 0.5 * f[1] * len * thickness;
        }
    }
    Ok(())
}

/// The `[monitors]` as node-DOF terms.
fn monitors(
    case: &Case,
    mesh: &LacedMesh,
    frames: &[InterfaceFrame],
) -> Result<Vec<Monitor>, CaseError> {
    let mut monitors = Vec::new();
    for (name, m) in &case.monitors {
        let key = format!("monitors.{name}");
        let mean = |g: &str, c: Component, sign: f64| -> Result<Vec<(usize, f64)>, CaseError> {
            let nodes = nodes_of(case, mesh, &key, g)?;
            let w = sign / nodes.len().max(1) as f64;
            Ok(nodes.iter().map(|&n| (2 * n + c.index(), w)).collect())
        };
        let terms = match m {
            MonitorSpec::Relative {
                plus,
                minus,
                component,
            } => {
                let mut t = mean(plus, *component, 1.0)?;
                t.extend(mean(minus, *component, -1.0)?);
                t
            }
            MonitorSpec::Displacement { group, component } => mean(group, *component, 1.0)?,
            MonitorSpec::Opening { curve } => opening_terms(case, &key, mesh, frames, curve)?,
        };
        monitors.push(Monitor {
            name: name.clone(),
            terms,
        });
    }
    Ok(monitors)
}

/// Mean normal opening of the interfaces on a curve, as node-DOF terms.
fn opening_terms(
    case: &Case,
    key: &str,
    mesh: &LacedMesh,
    frames: &[InterfaceFrame],
    curve: &str,
) -> Result<Vec<(usize, f64)>, CaseError> {
    let edges = curve_edge_set(mesh, curve)
        .ok_or_else(|| case.invalid(key, format!("the mesh has no physical curve `{curve}`")))?;
    let on: Vec<usize> = (0..mesh.interfaces.len())
        .filter(|&i| edges.contains(&edge_key(mesh.interfaces[i].parent_edge)))
        .collect();
    if on.is_empty() {
        return Err(case.invalid(key, format!("no interface lies on curve `{curve}`")));
    }
    let w = 1.0 / (2 * on.len()) as f64;
    let mut terms = Vec::with_capacity(8 * on.len());
    for i in on {
        let f = &frames[i];
        let nodes = mesh.interfaces[i].nodes;
        for k in 0..2 {
            for c in 0..2 {
                terms.push((2 * nodes[2 + k] + c, w * f.normal[c]));
                terms.push((2 * nodes[k] + c, -w * f.normal[c]));
            }
        }
    }
    Ok(terms)
}

fn edge_key(e: [usize; 2]) -> (usize, usize) {
    (e[0].min(e[1]), e[0].max(e[1]))
}

/// The original-node edges of a physical curve.
fn curve_edge_set(mesh: &LacedMesh, curve: &str) -> Option<HashSet<(usize, usize)>> {
    let g = mesh.group(curve).filter(|g| g.is_curve)?;
    Some(
        g.edges
            .iter()
            .map(|e| edge_key([mesh.parent_node[e[0]], mesh.parent_node[e[1]]]))
            .collect(),
    )
}

fn interface_laws(
    case: &Case,
    mesh: &LacedMesh,
    triangle_material: &[usize],
    materials: &[(String, Elastic)],
    frames: &[InterfaceFrame],
    warnings: &mut Vec<String>,
) -> Result<Vec<InterfaceLaw>, CaseError> {
    if mesh.interfaces.is_empty() {
        return Ok(Vec::new());
    }
    let index = |name: &str| materials.iter().position(|(n, _)| n == name).unwrap_or(0);
    let default = case.interfaces.material.as_deref().map(index);
    // Overrides resolved to sets.
    enum Target {
        Curve(HashSet<(usize, usize)>),
        Regions(usize, usize),
    }
    let mut overrides = Vec::new();
    for (i, o) in case.interfaces.overrides.iter().enumerate() {
        let key = format!("interfaces.override[{i}]");
        let target = match (&o.curve, &o.regions) {
            (Some(c), _) => Target::Curve(curve_edge_set(mesh, c).ok_or_else(|| {
                case.invalid(&key, format!("the mesh has no physical curve `{c}`"))
            })?),
            (None, Some([a, b])) => {
                let r = |n: &str| {
                    mesh.region(n)
                        .ok_or_else(|| case.invalid(&key, format!("the mesh has no region `{n}`")))
                };
                let (a, b) = (r(a)?, r(b)?);
                Target::Regions(a.min(b), a.max(b))
            }
            (None, None) => continue,
        };
        overrides.push((target, index(&o.material)));
    }
    let mut checked: HashMap<usize, ()> = HashMap::new();
    let mut laws = Vec::with_capacity(mesh.interfaces.len());
    for (i, iface) in mesh.interfaces.iter().enumerate() {
        let [ta, tb] = iface.triangles;
        let (ma, mb) = (triangle_material[ta], triangle_material[tb]);
        let mut mat = default.or(if ma == mb { Some(ma) } else { None });
        let (ra, rb) = (mesh.triangle_region[ta], mesh.triangle_region[tb]);
        for (target, m) in &overrides {
            let hit = match target {
                Target::Curve(set) => set.contains(&edge_key(iface.parent_edge)),
                Target::Regions(a, b) => (ra.min(rb), ra.max(rb)) == (*a, *b),
            };
            if hit {
                mat = Some(*m);
            }
        }
        let Some(m) = mat else {
            return Err(case.invalid(
                "interfaces",
                format!(
                    "interfaces between regions `{}` and `{}` have different materials; set [interfaces] material \
                     or add [[interfaces.override]] regions = [\"{}\", \"{}\"], material = \"…\"",
                    mesh.regions[ra], mesh.regions[rb], mesh.regions[ra], mesh.regions[rb]
                ),
            ));
        };
        let (name, elastic) = &materials[m];
        let spec: &CohesiveSpec = case.materials[name].cohesive.as_ref().ok_or_else(|| {
            case.invalid(
                format!("materials.{name}"),
                format!("interfaces use material `{name}`, which has no [materials.{name}.cohesive] table"),
            )
        })?;
        let key = format!("materials.{name}.cohesive");
        let (kn, ks) = spec
            .stiffness
            .resolve(
                spec,
                elastic.young,
                elastic.shear_modulus(),
                frames[i].length,
            )
            .map_err(|e| case.invalid(format!("{key}.stiffness"), e.to_string()))?;
        let law = match spec.law {
            LawKind::Elastic => InterfaceLaw::Elastic { kn, ks },
            LawKind::Gbk => {
                let p = GbkParams::new(spec, kn, ks).map_err(|e| {
                    case.invalid(
                        &key,
                        format!("{e} (interface {i}, length {:.3e} m)", frames[i].length),
                    )
                })?;
                if checked.insert(m, ()).is_none() {
                    if let Ok(w) = spec.validate() {
                        warnings.extend(w.into_iter().map(|w| format!("{key}: {w}")));
                    }
                }
                InterfaceLaw::Gbk(Box::new(p))
            }
        };
        laws.push(law);
    }
    if let Some(h) = &case.interfaces.heterogeneity {
        if h.cov > 0.0 {
            let dist = unit_mean_lognormal(h.cov)
                .map_err(|e| case.invalid("interfaces.heterogeneity", e.to_string()))?;
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(h.seed);
            for (i, law) in laws.iter_mut().enumerate() {
                let factor = dist.sample(&mut rng);
                if let InterfaceLaw::Gbk(p) = law {
                    **p = p.scaled(factor).map_err(|e| {
                        case.invalid(
                            "interfaces.heterogeneity",
                            format!("interface {i}, factor {factor:.3}: {e}"),
                        )
                    })?;
                }
            }
        }
    }
    Ok(laws)
}

/// Applies `[blocks] young_heterogeneity` (per block, multiplying the per-triangle factors) and
/// `strength_heterogeneity` (per block-boundary segment) of `case` to a model being built.
fn block_heterogeneity(
    case: &Case,
    mesh: &LacedMesh,
    young_factor: &mut [f64],
    laws: &mut [InterfaceLaw],
) -> Result<(), CaseError> {
    let Some(spec) = &case.blocks else {
        return Ok(());
    };
    if let Some(h) = spec.young_heterogeneity.filter(|h| h.cov > 0.0) {
        let key = "blocks.young_heterogeneity";
        let dist = unit_mean_lognormal(h.cov).map_err(|e| case.invalid(key, e.to_string()))?;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(h.seed);
        let blocks = crate::blocks::hetero::triangle_blocks(mesh);
        let n = blocks.iter().max().map_or(0, |&b| b + 1);
        let factor: Vec<f64> = (0..n).map(|_| dist.sample(&mut rng)).collect();
        for (f, &b) in young_factor.iter_mut().zip(&blocks) {
            *f *= factor[b];
        }
    }
    if let Some(h) = spec.strength_heterogeneity.filter(|h| h.cov > 0.0) {
        let key = "blocks.strength_heterogeneity";
        let dist = unit_mean_lognormal(h.cov).map_err(|e| case.invalid(key, e.to_string()))?;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(h.seed);
        let segs = crate::blocks::hetero::laced_segments(mesh);
        let factor: Vec<f64> = (0..segs.count).map(|_| dist.sample(&mut rng)).collect();
        for (i, (f, law)) in mesh.interfaces.iter().zip(laws.iter_mut()).enumerate() {
            let e = f.parent_edge;
            let Some(&s) = segs.of_edge.get(&(e[0].min(e[1]), e[0].max(e[1]))) else {
                continue;
            };
            if let InterfaceLaw::Gbk(p) = law {
                **p = p.scaled(factor[s]).map_err(|e| {
                    case.invalid(key, format!("interface {i}, factor {:.3}: {e}", factor[s]))
                })?;
            }
        }
    }
    Ok(())
}

/// A lognormal sampler of mean 1 and coefficient of variation `cov` > 0.
fn unit_mean_lognormal(cov: f64) -> Result<LogNormal<f64>, rand_distr::NormalError> {
    let s2 = (1.0 + cov * cov).ln();
    LogNormal::new(-0.5 * s2, s2.sqrt())
}

/// Per-triangle factors on E: one seeded lognormal draw per triangle of every material with
/// `young_heterogeneity`, in triangle order (so a material's draws do not depend on other materials).
fn young_factors(
    case: &Case,
    materials: &[(String, Elastic)],
    triangle_material: &[usize],
) -> Result<Vec<f64>, CaseError> {
    let mut factors = vec![1.0; triangle_material.len()];
    for (m, (name, _)) in materials.iter().enumerate() {
        let Some(h) = case.materials[name].young_heterogeneity else {
            continue;
        };
        if h.cov == 0.0 {
            continue;
        }
        let key = format!("materials.{name}.young_heterogeneity");
        let dist = unit_mean_lognormal(h.cov).map_err(|e| case.invalid(&key, e.to_string()))?;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(h.seed);
        for (f, _) in factors
            .iter_mut()
            .zip(triangle_material)
            .filter(|(_, &tm)| tm == m)
        {
            *f = dist.sample(&mut rng);
        }
    }
    Ok(factors)
}

fn stiffness_report(
    laws: &[InterfaceLaw],
    frames: &[InterfaceFrame],
    mesh: &LacedMesh,
    triangle_material: &[usize],
    materials: &[(String, Elastic)],
) -> Option<StiffnessReport> {
    if laws.is_empty() {
        return None;
    }
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for (i, law) in laws.iter().enumerate() {
        let e = materials[triangle_material[mesh.interfaces[i].triangles[0]]]
            .1
            .young;
        let alpha = law.stiffness().0 * frames[i].length / e;
        lo = lo.min(alpha);
        hi = hi.max(alpha);
    }
    let keep = |a: f64| 1.0 / (1.0 + 3f64.sqrt() / a);
    Some(StiffnessReport {
        alpha_min: lo,
        alpha_max: hi,
        predicted_stiffness_fraction_min: keep(lo),
        predicted_stiffness_fraction_max: keep(hi),
    })
}

/// Every connected part of the model must be held against rigid-body motion: its fixed DOFs must remove the
/// two translations and the rotation (rank 3 of the rigid-motion constraint rows).
fn check_restraints(model: &Model) -> Result<(), String> {
    let n = model.nodes();
    let mut uf = crate::mesh::union_find::UnionFind::new(n);
    for t in &model.mesh.triangles {
        uf.union(t[0], t[1]);
        uf.union(t[1], t[2]);
    }
    for (i, f) in model.mesh.interfaces.iter().enumerate() {
        let (kn, ks) = model.laws[i].stiffness();
        if kn > 0.0 && ks > 0.0 {
            uf.union(f.nodes[0], f.nodes[2]);
            uf.union(f.nodes[1], f.nodes[3]);
        }
    }
    /// A part: its nodes' bounding box, its regions and the orthonormal basis of its rigid-motion
    /// constraints.
    #[derive(Default)]
    struct Part {
        size: usize,
        lo: [f64; 2],
        hi: [f64; 2],
        regions: std::collections::BTreeSet<usize>,
        basis: Vec<[f64; 3]>,
    }
    let mut used = vec![false; n];
    for t in &model.mesh.triangles {
        for &v in t {
            used[v] = true;
        }
    }
    let mut parts: HashMap<usize, Part> = HashMap::new();
    for node in (0..n).filter(|&v| used[v]) {
        let x = model.mesh.coords[node];
        let p = parts.entry(uf.find(node)).or_insert_with(|| Part {
            lo: x,
            hi: x,
            ..Part::default()
        });
        p.size += 1;
        for c in 0..2 {
            p.lo[c] = p.lo[c].min(x[c]);
            p.hi[c] = p.hi[c].max(x[c]);
        }
    }
    for node in (0..n).filter(|&v| used[v]) {
        let x = model.mesh.coords[node];
        let Some(p) = parts.get_mut(&uf.find(node)) else {
            continue;
        };
        if p.basis.len() == 3 {
            continue;
        }
        let scale = (p.hi[0] - p.lo[0])
            .max(p.hi[1] - p.lo[1])
            .max(f64::MIN_POSITIVE);
        let (rx, ry) = ((x[0] - p.lo[0]) / scale, (x[1] - p.lo[1]) / scale);
        // Rigid motion (tx, ty, θ) about the box corner: u_x = tx − θ ry, u_y = ty + θ rx.
        let rows = [[1.0, 0.0, -ry], [0.0, 1.0, rx]];
        for (c, row) in rows.iter().enumerate() {
            if !matches!(model.dofs.slots[2 * node + c], DofSlot::Fixed(_)) {
                continue;
            }
            let mut v = *row;
            for b in &p.basis {
                let d = v[0] * b[0] + v[1] * b[1] + v[2] * b[2];
                (0..3).for_each(|k| v[k] -= d * b[k]);
            }
            let norm = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if norm > 1e-8 && p.basis.len() < 3 {
                p.basis.push(v.map(|c| c / norm));
            }
        }
    }
    for (t, tri) in model.mesh.triangles.iter().enumerate() {
        if let Some(p) = parts.get_mut(&uf.find(tri[0])) {
            p.regions.insert(model.mesh.triangle_region[t]);
        }
    }
    let mut problems: Vec<String> = parts
        .values()
        .filter(|p| p.basis.len() < 3)
        .map(|p| {
            let names: Vec<String> = p
                .regions
                .iter()
                .filter_map(|&r| model.mesh.regions.get(r))
                .map(|r| format!("`{r}`"))
                .collect();
            format!(
                "the part of {} nodes (region {}) in x ∈ [{:.4}, {:.4}], y ∈ [{:.4}, {:.4}] m has {} \
                 rigid-body mode(s) not held",
                p.size,
                names.join(", "),
                p.lo[0],
                p.hi[0],
                p.lo[1],
                p.hi[1],
                3 - p.basis.len()
            )
        })
        .collect();
    if problems.is_empty() {
        Ok(())
    } else {
        problems.sort();
        Err(format!(
            "the model can move as a rigid body: {}; add supports",
            problems.join("; ")
        ))
    }
}
