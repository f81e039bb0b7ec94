//! Shared helpers of the elastic verification tests: inline cases on generated meshes, a linear solve that
//! keeps the converged fields, exact solutions of homogeneous stress states, reactions and reference CSVs.
//!
//! Units are SI (m, Pa, N). Every helper panics with a message naming what failed: these are test helpers.
#![allow(dead_code)]

use czfem::case::Case;
use czfem::law::elastic::Analysis;
use czfem::mesh::{insert_interfaces, CurveGroup, Mesh, PointGroup};
use czfem::model::{build_model, insert_rule, Model};
use czfem::solver::path::{run_path, Observer, PathOutcome, PathSettings, StepRecord, StepView};
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};

/// The crate root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Parses case text as if it were the file `tests/data/cases/inline.toml` (so relative mesh paths resolve
/// against `tests/data/cases`).
pub fn parse_case(text: &str) -> Case {
    let path = root().join("tests/data/cases/inline.toml");
    Case::parse(text, &path).unwrap_or_else(|e| panic!("inline case does not parse: {e}\n{text}"))
}

/// The model of `case` on the (generated) mesh `mesh`, laced by the case's insertion rule.
pub fn model_on(case: &Case, mesh: &Mesh) -> Model {
    let laced = insert_interfaces(mesh, &insert_rule(&case.interfaces.insert))
        .unwrap_or_else(|e| panic!("lacing failed: {e}"));
    build_model(case, laced).unwrap_or_else(|e| panic!("model failed: {e}"))
}

/// The model of a case that names its own mesh file.
pub fn model_of(case: &Case) -> Model {
    czfem::run::prepare(case, None, None).unwrap_or_else(|e| panic!("prepare failed: {e}"))
}

/// The converged fields of the last step of a run.
pub struct Solution {
    /// Node-DOF displacements (m).
    pub u: Vec<f64>,
    /// Node-DOF internal forces (N); at a fixed DOF this is the reaction.
    pub f: Vec<f64>,
    /// Equation unknowns (m), platen masters included.
    pub a: Vec<f64>,
    pub lambda: f64,
    /// Triangle stresses `(σ_xx, σ_yy, σ_xy)` (Pa).
    pub stresses: Vec<[f64; 3]>,
    /// Local jumps `(u_n, u_s)` (m) of the two points of every interface.
    pub jumps: Vec<[[f64; 2]; 2]>,
    /// Local tractions `(σ, τ)` (Pa) of the two points of every interface.
    pub tractions: Vec<[[f64; 2]; 2]>,
    /// Bulk and interface stored energies (J).
    pub bulk_energy: f64,
    pub interface_energy: f64,
    pub outcome: PathOutcome,
}

#[derive(Default)]
struct Capture {
    last: Option<Captured>,
}

struct Captured {
    u: Vec<f64>,
    f: Vec<f64>,
    a: Vec<f64>,
    lambda: f64,
    stresses: Vec<[f64; 3]>,
    jumps: Vec<[[f64; 2]; 2]>,
    tractions: Vec<[[f64; 2]; 2]>,
    bulk: f64,
    interfaces: f64,
}

impl Observer for Capture {
    fn step(&mut self, view: &StepView<'_>) -> std::io::Result<()> {
        let pts = &view.state.points;
        self.last = Some(Captured {
            u: view.u_full.to_vec(),
            f: view.f_full.to_vec(),
            a: view.state.a.clone(),
            lambda: view.state.lambda,
            stresses: view.system.assembler.stresses(view.model, view.u_full),
            jumps: pts
                .iter()
                .map(|p| [0, 1].map(|k| [p[k].jump[0], p[k].jump[1]]))
                .collect(),
            tractions: pts
                .iter()
                .map(|p| [0, 1].map(|k| [p[k].response.traction[0], p[k].response.traction[1]]))
                .collect(),
            bulk: view.state.energies.bulk,
            interfaces: view.state.energies.interfaces,
        });
        Ok(())
    }
}

/// Runs the path of `model` with the case's control and stop settings and returns the last converged step.
/// Panics unless the run completed.
pub fn solve(model: &Model, case: &Case) -> Solution {
    let settings = PathSettings {
        control: case.control.clone(),
        stop: case.stop.clone(),
    };
    let mut capture = Capture::default();
    let outcome =
        run_path(model, &settings, &mut capture).unwrap_or_else(|e| panic!("run_path failed: {e}"));
    assert!(
        outcome.completed(),
        "run did not complete: {}",
        outcome.status()
    );
    let c = capture
        .last
        .unwrap_or_else(|| panic!("no step was observed"));
    Solution {
        u: c.u,
        f: c.f,
        a: c.a,
        lambda: c.lambda,
        stresses: c.stresses,
        jumps: c.jumps,
        tractions: c.tractions,
        bulk_energy: c.bulk,
        interface_energy: c.interfaces,
        outcome,
    }
}

/// The node copies of a boundary group (curve or point).
pub fn group_nodes<'a>(model: &'a Model, name: &str) -> &'a [usize] {
    &model
        .mesh
        .group(name)
        .unwrap_or_else(|| panic!("no group `{name}`"))
        .nodes
}

/// Sum of the internal force component `c` over the copies of a group (N): the reaction of a held group.
pub fn group_force(model: &Model, sol: &Solution, name: &str, c: usize) -> f64 {
    group_nodes(model, name)
        .iter()
        .map(|&n| sol.f[2 * n + c])
        .sum()
}

/// Work-conjugate mean of displacement component `c` over a curve group (m): `∫ u_c ds / ∫ ds` with the
/// linear interpolation of each segment (the average a uniform traction does work on).
pub fn curve_mean(model: &Model, u: &[f64], name: &str, c: usize) -> f64 {
    let g = model
        .mesh
        .group(name)
        .unwrap_or_else(|| panic!("no group `{name}`"));
    let (mut sum, mut len) = (0.0, 0.0);
    for e in &g.edges {
        let (p, q) = (model.mesh.coords[e[0]], model.mesh.coords[e[1]]);
        let l = (q[0] - p[0]).hypot(q[1] - p[1]);
        sum += 0.5 * l * (u[2 * e[0] + c] + u[2 * e[1] + c]);
        len += l;
    }
    sum / len
}

/// Effective plane modulus and Poisson ratio: `ε = σ/E'` and `ν'` for a plane analysis.
pub fn plane_constants(analysis: Analysis, young: f64, poisson: f64) -> (f64, f64) {
    match analysis {
        Analysis::PlaneStress => (young, poisson),
        Analysis::PlaneStrain => (young / (1.0 - poisson * poisson), poisson / (1.0 - poisson)),
    }
}

/// Strain `(ε_xx, ε_yy, γ_xy)` of the homogeneous stress `s = (σ_xx, σ_yy, σ_xy)`.
pub fn strain_of(analysis: Analysis, young: f64, poisson: f64, s: [f64; 3]) -> [f64; 3] {
    let (e, nu) = plane_constants(analysis, young, poisson);
    let g = young / (2.0 * (1.0 + poisson));
    [(s[0] - nu * s[1]) / e, (s[1] - nu * s[0]) / e, s[2] / g]
}

/// A rectangular block `[0, lx] × [0, ly]` of `nx × ny` cells, two triangles per cell.
///
/// `diagonal`: how each cell is split. `jitter` (fraction of the cell size, < 0.25) moves interior nodes
/// randomly (seeded) and boundary nodes along their face, so the triangles are irregular but the faces stay
/// straight. Groups: curves `left`, `right`, `bottom`, `top` (boundary faces, counter-clockwise), points
/// `origin` (0, 0), `bottom_right` (lx, 0), `top_right` (lx, ly), `top_left` (0, ly); one region `block`.
pub fn block(
    nx: usize,
    ny: usize,
    lx: f64,
    ly: f64,
    diagonal: Diagonal,
    jitter: f64,
    seed: u64,
) -> Mesh {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let id = |i: usize, j: usize| j * (nx + 1) + i;
    let (hx, hy) = (lx / nx as f64, ly / ny as f64);
    let mut coords = Vec::with_capacity((nx + 1) * (ny + 1));
    for j in 0..=ny {
        for i in 0..=nx {
            let (mut x, mut y) = (i as f64 * hx, j as f64 * hy);
            if jitter > 0.0 {
                if i > 0 && i < nx {
                    x += rng.gen_range(-jitter..jitter) * hx;
                }
                if j > 0 && j < ny {
                    y += rng.gen_range(-jitter..jitter) * hy;
                }
            }
            coords.push([x, y]);
        }
    }
    let mut triangles = Vec::with_capacity(2 * nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            let anti = match diagonal {
                Diagonal::Anti => true,
                Diagonal::Main => false,
                Diagonal::Alternating => (i + j) % 2 == 0,
            };
            if anti {
                // diagonal from (0, h) to (h, 0)
                triangles.push([a, b, d]);
                triangles.push([b, c, d]);
            } else {
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            }
        }
    }
    let segs =
        |pts: Vec<usize>| -> Vec<[usize; 2]> { pts.windows(2).map(|w| [w[0], w[1]]).collect() };
    let curves = vec![
        CurveGroup {
            name: "bottom".into(),
            edges: segs((0..=nx).map(|i| id(i, 0)).collect()),
        },
        CurveGroup {
            name: "right".into(),
            edges: segs((0..=ny).map(|j| id(nx, j)).collect()),
        },
        CurveGroup {
            name: "top".into(),
            edges: segs((0..=nx).rev().map(|i| id(i, ny)).collect()),
        },
        CurveGroup {
            name: "left".into(),
            edges: segs((0..=ny).rev().map(|j| id(0, j)).collect()),
        },
    ];
    let point = |name: &str, n: usize| PointGroup {
        name: name.into(),
        nodes: vec![n],
    };
    Mesh {
        coords,
        triangle_region: vec![0; triangles.len()],
        triangles,
        regions: vec!["block".into()],
        curves,
        points: vec![
            point("origin", id(0, 0)),
            point("bottom_right", id(nx, 0)),
            point("top_right", id(nx, ny)),
            point("top_left", id(0, ny)),
        ],
    }
}

/// How [`block`] splits its cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Diagonal {
    /// From the cell's top-left to its bottom-right corner: the block's `origin` and `top_right` corners
    /// belong to one triangle each.
    Anti,
    /// From bottom-left to top-right.
    Main,
    /// Alternating like a chequerboard.
    Alternating,
}

/// Largest absolute value of a slice.
pub fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Reads the data rows of a CSV with `#` comment lines and one header row: `(header, rows)`.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let mut lines = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty());
    let header: Vec<String> = lines
        .next()
        .unwrap_or_else(|| panic!("{}: no header", path.display()))
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let rows = lines
        .enumerate()
        .map(|(i, l)| {
            let row: Vec<f64> = l
                .split(',')
                .map(|s| {
                    s.trim().parse().unwrap_or_else(|_| {
                        panic!("{}: row {i}: `{s}` is not a number", path.display())
                    })
                })
                .collect();
            assert_eq!(row.len(), header.len(), "{}: row {i}", path.display());
            row
        })
        .collect();
    (header, rows)
}

/// Column index of `name` in a CSV header.
pub fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column `{name}` in {header:?}"))
}

/// A number from a JSON file by key path (`["a", "b"]` → `json.a.b`).
pub fn json_number(path: &Path, keys: &[&str]) -> f64 {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let v: serde_json::Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: bad JSON: {e}", path.display()));
    let mut cur = &v;
    for k in keys {
        cur = cur
            .get(k)
            .unwrap_or_else(|| panic!("{}: no key `{k}`", path.display()));
    }
    cur.as_f64()
        .unwrap_or_else(|| panic!("{}: {keys:?} is not a number", path.display()))
}

/// Runs `case` as `czfem run CASE [--size SIZE] --quiet` does (with a size, gmsh remeshes its `.geo` at
/// `size`, m; without, the case's own mesh) into `CARGO_TARGET_TMPDIR/<group>/<tag>`, cleared first, on a
/// one-thread rayon pool, so that several runs of one test binary can go side by side. Panics naming `tag`
/// if the run fails.
pub fn run_quiet(case: &Case, size: Option<f64>, group: &str, tag: &str) -> czfem::run::RunResult {
    let out_dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(group)
        .join(tag);
    if out_dir.exists() {
        std::fs::remove_dir_all(&out_dir)
            .unwrap_or_else(|e| panic!("cannot clear {}: {e}", out_dir.display()));
    }
    let options = czfem::run::RunOptions {
        out_dir: Some(out_dir),
        size,
        seed: None,
        quiet: true,
        dump_tangent: None,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("rayon pool");
    pool.install(|| czfem::run::run(case, &options))
        .unwrap_or_else(|e| panic!("{tag} (size {size:?} m) did not run: {e}"))
}

/// The largest |relative energy imbalance| over `records` and the step where it occurs ((0, 0) when empty).
pub fn largest_energy_imbalance(records: &[StepRecord]) -> (f64, usize) {
    records
        .iter()
        .map(|rec| (rec.energy_imbalance_rel.abs(), rec.step))
        .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a })
}

/// `cases/brazilian.toml` remeshed by gmsh (which must be on PATH; the test fails otherwise) at `size` (m),
/// with `control.relaxation` as given, run by [`run_quiet`] into `group/tag`.
pub fn coarse_disc(size: f64, relaxation: bool, group: &str, tag: &str) -> czfem::run::RunResult {
    if let Err(e) = czfem::mesh::gmsh_version() {
        panic!("this test needs the gmsh command on PATH: {e}");
    }
    let mut case = Case::load(&root().join("cases/brazilian.toml")).expect("brazilian.toml loads");
    case.control.relaxation = relaxation;
    run_quiet(&case, Some(size), group, tag)
}

/// `run(false)` and `run(true)` side by side on two threads: a feature's run against the same run without it.
pub fn without_and_with<T: Send>(run: impl Fn(bool) -> T + Sync) -> (T, T) {
    std::thread::scope(|s| {
        let a = s.spawn(|| run(false));
        let b = s.spawn(|| run(true));
        (a.join().expect("run"), b.join().expect("run"))
    })
}

/// Cell array `name` (one component, Float64) of a raw-appended VTU written by czfem: every cell, triangles
/// first, then the interface quads in interface order.
pub fn vtu_cell_array(path: &Path, name: &str) -> Vec<f64> {
    let (values, element, header) = vtu_raw_array(path, name);
    assert!(
        element.contains("type=\"Float64\"") && element.contains("NumberOfComponents=\"1\""),
        "{}: `{name}` is not a one-component Float64 array: {element}",
        path.display()
    );
    let cells = xml_number(&header, "NumberOfCells")
        .unwrap_or_else(|| panic!("{}: no NumberOfCells", path.display()));
    assert_eq!(values.len(), cells, "{}: `{name}` values", path.display());
    values
}

/// Field data array `name` (Float64 or Int32, as f64) of a raw-appended VTU written by czfem.
pub fn vtu_field_array(path: &Path, name: &str) -> Vec<f64> {
    let (values, element, header) = vtu_raw_array(path, name);
    let field_data = header
        .split("<FieldData>")
        .nth(1)
        .and_then(|r| r.split("</FieldData>").next())
        .unwrap_or_else(|| panic!("{}: no FieldData", path.display()));
    assert!(
        field_data.contains(&element),
        "{}: `{name}` is not field data",
        path.display()
    );
    assert_eq!(xml_number(&element, "NumberOfTuples"), Some(values.len()));
    values
}

/// The whole-number value of the first `key="…"` attribute in `text`.
fn xml_number(text: &str, key: &str) -> Option<usize> {
    text.split(&format!("{key}=\""))
        .nth(1)?
        .split('"')
        .next()?
        .parse()
        .ok()
}

/// The values (as f64) of the data array `name` of a raw-appended VTU, its XML element and the XML header.
fn vtu_raw_array(path: &Path, name: &str) -> (Vec<f64>, String, String) {
    let bytes =
        std::fs::read(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let find = |hay: &[u8], needle: &[u8], from: usize| {
        hay[from..]
            .windows(needle.len())
            .position(|w| w == needle)
            .map(|p| p + from)
    };
    let appended = find(&bytes, b"<AppendedData encoding=\"raw\">", 0)
        .unwrap_or_else(|| panic!("{}: no raw appended data", path.display()));
    let header = std::str::from_utf8(&bytes[..appended]).expect("XML header is UTF-8");
    let element = header
        .lines()
        .find(|l| l.contains(&format!("Name=\"{name}\"")))
        .unwrap_or_else(|| panic!("{}: no array `{name}`", path.display()));
    let offset = xml_number(element, "offset")
        .unwrap_or_else(|| panic!("{}: no offset in {element}", path.display()));
    let underscore = find(&bytes, b"_", appended).expect("appended data marker") + 1;
    let start = underscore + offset;
    let len = u64::from_le_bytes(bytes[start..start + 8].try_into().unwrap()) as usize;
    let data = &bytes[start + 8..start + 8 + len];
    let values = if element.contains("type=\"Float64\"") {
        data.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    } else if element.contains("type=\"Int32\"") {
        data.chunks_exact(4)
            .map(|c| f64::from(i32::from_le_bytes(c.try_into().unwrap())))
            .collect()
    } else {
        panic!(
            "{}: `{name}` is neither Float64 nor Int32: {element}",
            path.display()
        )
    };
    (values, element.to_string(), header.to_string())
}
