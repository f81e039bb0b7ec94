//! czfem against the FEniCSx reference runs of the elastic Brazilian disc (validation/README.md, runs 1
//! and 2): the same mesh (`validation/meshes/disc_h2.msh`), elements, quadrature and boundary conditions —
//! the top jaw moved by u_y = −1e-5 m (a rigid platen under displacement control), the bottom jaw held at
//! u_y = 0, the point `left` at u_x = 0; plane stress, E = 5 GPa, ν = 0.25, t = 25 mm.
//!
//! 1. `insert = "none"` against continuous P1 (`disc_p1_*`): nodal displacements (matched by coordinates)
//!    to 1e-10 of the largest displacement, cell stresses (matched by centroid) to 1e-9 of the largest
//!    stress, the jaw reaction −399.0657789627 N to 1e-10. Both sides are direct solves of the same
//!    matrix: the FEniCSx MUMPS/PETSc-LU difference is 5e-14 and czfem's own error ~1e-13.
//! 2. `insert = "all"`, elastic interfaces with α = 50 and 1000, against the DG runs
//!    (`disc_dg_alpha*_dofs.csv`): every node copy (matched by node coordinates + owning-cell centroid) to
//!    1e-8 of the largest displacement, reactions to 1e-8. The reference's own forward-error estimate is
//!    2e-12 (α = 50) and 1e-10 (α = 1000).
//! 3. The difference between the two is the artificial compliance of the interfaces: the stiffness ratio
//!    K_laced/K_P1 is compared with the series estimate `1/(1 + √3/α)` and with the first-order prediction
//!    `1/(1 + W_if/W)` where `W_if` is the energy the interfaces would store under the P1 stress field
//!    (edge tractions from the mean stress of the two adjacent cells) and `W` the P1 strain energy.

mod common;

use common::*;
use czfem::model::Model;
use std::collections::HashMap;

const E: f64 = 5e9;
const NU: f64 = 0.25;

fn case_text(insert: &str, alpha: f64) -> String {
    format!(
        r#"
[mesh]
file = "../../../validation/meshes/disc_h2.msh"

[analysis]
type = "plane_stress"
thickness = 0.025

[materials.rock]
young = {E:e}
poisson = {NU}

[materials.rock.cohesive]
law = "elastic"
stiffness = {{ alpha = {alpha:e} }}

[regions]
rock = "rock"

[interfaces]
insert = "{insert}"

[[platens]]
name = "jaw"
group = "top_jaw"
direction = "y"
force = -1.0              # reference direction only: the jaw displacement is prescribed

[[supports]]
group = "bottom_jaw"
y = 0.0

[[supports]]
group = "left"
x = 0.0

[control]
mode = "displacement"
initial_increment = 1e-5

[stop]
displacement_limit = 5e-6   # one step of 1e-5 m
"#
    )
}

fn reference(name: &str) -> std::path::PathBuf {
    root().join("validation/reference").join(name)
}

/// Runs a case; returns the model, the solution and the jaw reaction (N, the y force of the platen on the
/// disc: negative = pushing down, the sign of the reference files).
fn run(insert: &str, alpha: f64) -> (Model, Solution, f64) {
    let case = parse_case(&case_text(insert, alpha));
    let model = model_of(&case);
    let sol = solve(&model, &case);
    assert_eq!(
        sol.outcome.records.len(),
        2,
        "one step: {:?}",
        sol.outcome.status()
    );
    let jaw = &model.platens[model.platen("jaw").expect("jaw platen")];
    let m = jaw.master.expect("master") as usize;
    assert!(
        (sol.a[m] + 1e-5).abs() < 1e-18,
        "jaw displacement {} m",
        sol.a[m]
    );
    let reaction: f64 = jaw.node_dofs.iter().map(|&(d, c)| c * sol.f[d]).sum();
    // The equilibrium of the master equation: reaction = λ × reference force.
    assert!((reaction - sol.lambda * jaw.force).abs() < 1e-9 * reaction.abs());
    (model, sol, reaction)
}

fn key(x: [f64; 2]) -> (u64, u64) {
    (x[0].to_bits(), x[1].to_bits())
}

fn centroid(model: &Model, t: usize) -> [f64; 2] {
    let x = model.triangle_coords(t);
    [
        (x[0][0] + x[1][0] + x[2][0]) / 3.0,
        (x[0][1] + x[1][1] + x[2][1]) / 3.0,
    ]
}

fn close(a: [f64; 2], b: [f64; 2]) -> bool {
    (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12
}

/// The energy (J) the interfaces of `laced` would store under the cell stresses of the continuous solution
/// (first order in 1/α): edge traction from the mean stress of the two cells, `½ L t (t_n²/k_n + t_s²/k_s)`.
fn first_order_interface_energy(laced: &Model, p1_stress_at: &dyn Fn([f64; 2]) -> [f64; 3]) -> f64 {
    let mut w = 0.0;
    for (i, f) in laced.mesh.interfaces.iter().enumerate() {
        let frame = &laced.frames[i];
        let (kn, ks) = laced.laws[i].stiffness();
        let sa = p1_stress_at(centroid(laced, f.triangles[0]));
        let sb = p1_stress_at(centroid(laced, f.triangles[1]));
        let s = [0, 1, 2].map(|c| 0.5 * (sa[c] + sb[c]));
        let n = frame.normal;
        let t = [s[0] * n[0] + s[2] * n[1], s[2] * n[0] + s[1] * n[1]];
        let tn = t[0] * n[0] + t[1] * n[1];
        let ts = t[0] * frame.tangent[0] + t[1] * frame.tangent[1];
        w += 0.5 * frame.length * laced.thickness * (tn * tn / kn + ts * ts / ks);
    }
    w
}

#[test]
fn continuous_disc_matches_p1() {
    let (model, sol, reaction) = run("none", 50.0);
    // Nodes by coordinates (the reference prints 17 significant digits: exact round trip).
    let (h, rows) = read_csv(&reference("disc_p1_nodes.csv"));
    let (cx, cy, cux, cuy) = (
        column(&h, "x"),
        column(&h, "y"),
        column(&h, "ux"),
        column(&h, "uy"),
    );
    assert_eq!(rows.len(), model.nodes(), "node count");
    let index: HashMap<(u64, u64), usize> = model
        .mesh
        .coords
        .iter()
        .enumerate()
        .map(|(i, x)| (key(*x), i))
        .collect();
    let umax = max_abs(rows.iter().flat_map(|r| [r[cux], r[cuy]]));
    let mut worst: f64 = 0.0;
    for r in &rows {
        let n = *index
            .get(&key([r[cx], r[cy]]))
            .unwrap_or_else(|| panic!("no czfem node at ({}, {})", r[cx], r[cy]));
        worst = worst
            .max((sol.u[2 * n] - r[cux]).abs())
            .max((sol.u[2 * n + 1] - r[cuy]).abs());
    }
    println!(
        "P1 nodal displacements: max difference {:.3e} of max |u| = {umax:.6e} m",
        worst / umax
    );
    assert!(
        worst < 1e-10 * umax,
        "nodal displacement difference {worst:e} m"
    );

    // Cells by centroid.
    let (h, cells) = read_csv(&reference("disc_p1_cells.csv"));
    let (ccx, ccy) = (column(&h, "cx"), column(&h, "cy"));
    let comps = [
        column(&h, "sigma_xx"),
        column(&h, "sigma_yy"),
        column(&h, "sigma_xy"),
    ];
    assert_eq!(cells.len(), model.mesh.triangles.len());
    let smax = max_abs(cells.iter().flat_map(|r| comps.map(|c| r[c])));
    let centroids: Vec<[f64; 2]> = (0..model.mesh.triangles.len())
        .map(|t| centroid(&model, t))
        .collect();
    let mut worst: f64 = 0.0;
    for r in &cells {
        let t = centroids
            .iter()
            .position(|c| close(*c, [r[ccx], r[ccy]]))
            .unwrap_or_else(|| panic!("no czfem cell with centroid ({}, {})", r[ccx], r[ccy]));
        for (k, &c) in comps.iter().enumerate() {
            worst = worst.max((sol.stresses[t][k] - r[c]).abs());
        }
    }
    println!(
        "P1 cell stresses: max difference {:.3e} of max |σ| = {smax:.6e} Pa",
        worst / smax
    );
    assert!(worst < 1e-9 * smax, "cell stress difference {worst:e} Pa");

    let want = json_number(&reference("disc_p1_summary.json"), &["reaction_top_jaw_N"]);
    assert!((want + 399.0657789627).abs() < 1e-9);
    println!(
        "P1 reaction: czfem {reaction:.10} N, FEniCSx {want:.10} N (relative {:.1e})",
        (reaction - want).abs() / want.abs()
    );
    assert!(
        (reaction - want).abs() < 1e-10 * want.abs(),
        "{reaction} vs {want}"
    );
    let energy = json_number(&reference("disc_p1_summary.json"), &["strain_energy_J"]);
    println!(
        "P1 strain energy: relative difference {:.1e}",
        (sol.bulk_energy - energy).abs() / energy
    );
    assert!((sol.bulk_energy - energy).abs() < 1e-10 * energy);
}

#[test]
fn laced_disc_matches_dg_and_shows_the_artificial_compliance() {
    let (p1_model, p1_sol, p1_reaction) = run("none", 50.0);
    let p1_centroids: Vec<[f64; 2]> = (0..p1_model.mesh.triangles.len())
        .map(|t| centroid(&p1_model, t))
        .collect();
    let p1_stress_at = |c: [f64; 2]| -> [f64; 3] {
        let t = p1_centroids
            .iter()
            .position(|x| close(*x, c))
            .unwrap_or_else(|| panic!("no P1 cell at {c:?}"));
        p1_sol.stresses[t]
    };
    for alpha in [50.0, 1000.0] {
        let (model, sol, reaction) = run("all", alpha);
        let file = format!("disc_dg_alpha{alpha:.0}_dofs.csv");
        let (h, rows) = read_csv(&reference(&file));
        let cols = ["x", "y", "cx", "cy", "ux", "uy"].map(|c| column(&h, c));
        assert_eq!(rows.len(), model.nodes(), "{file}: copy count");
        // Owning triangle of every copy (each copy belongs to exactly one triangle under insert = "all").
        let mut owner = vec![usize::MAX; model.nodes()];
        for (t, tri) in model.mesh.triangles.iter().enumerate() {
            for &n in tri {
                owner[n] = t;
            }
        }
        let mut by_node: HashMap<(u64, u64), Vec<usize>> = HashMap::new();
        for (n, x) in model.mesh.coords.iter().enumerate() {
            by_node.entry(key(*x)).or_default().push(n);
        }
        let umax = max_abs(rows.iter().flat_map(|r| [r[cols[4]], r[cols[5]]]));
        let mut seen = vec![false; model.nodes()];
        let mut worst: f64 = 0.0;
        for r in &rows {
            let copies = by_node
                .get(&key([r[cols[0]], r[cols[1]]]))
                .unwrap_or_else(|| {
                    panic!("{file}: no czfem node at ({}, {})", r[cols[0]], r[cols[1]])
                });
            let n = *copies
                .iter()
                .find(|&&n| close(centroid(&model, owner[n]), [r[cols[2]], r[cols[3]]]))
                .unwrap_or_else(|| {
                    panic!(
                        "{file}: no copy in the cell at ({}, {})",
                        r[cols[2]], r[cols[3]]
                    )
                });
            assert!(!seen[n], "{file}: copy {n} matched twice");
            seen[n] = true;
            worst = worst
                .max((sol.u[2 * n] - r[cols[4]]).abs())
                .max((sol.u[2 * n + 1] - r[cols[5]]).abs());
        }
        let summary = reference(&format!("disc_dg_alpha{alpha:.0}_summary.json"));
        let want = json_number(&summary, &["reaction_top_jaw_N"]);
        let if_energy = json_number(&summary, &["energy_interface_J"]);
        println!(
            "α = {alpha}: copies max difference {:.3e} of max |u|; reaction czfem {reaction:.10} N, FEniCSx \
             {want:.10} N (relative {:.1e}); interface energy relative difference {:.1e}",
            worst / umax,
            (reaction - want).abs() / want.abs(),
            (sol.interface_energy - if_energy).abs() / if_energy
        );
        assert!(
            worst < 1e-8 * umax,
            "α = {alpha}: copy displacement difference {worst:e} m"
        );
        assert!(
            (reaction - want).abs() < 1e-8 * want.abs(),
            "α = {alpha}: {reaction} vs {want}"
        );
        assert!((sol.interface_energy - if_energy).abs() < 1e-8 * if_energy);

        // 3. The artificial compliance.
        let ratio = reaction / p1_reaction;
        let model_md = 1.0 / (1.0 + 3f64.sqrt() / alpha);
        let w_if = first_order_interface_energy(&model, &p1_stress_at);
        let first_order = 1.0 / (1.0 + w_if / p1_sol.bulk_energy);
        let fenicsx_ratio =
            want / json_number(&reference("disc_p1_summary.json"), &["reaction_top_jaw_N"]);
        println!(
            "α = {alpha}: K_laced/K_P1 = {ratio:.8} (compliance ×α = {:.4}); FEniCSx {fenicsx_ratio:.8}; \
             first-order prediction {first_order:.8} (×α = {:.4}); series estimate 1/(1+√3/α) = {model_md:.8}",
            (1.0 / ratio - 1.0) * alpha,
            (1.0 / first_order - 1.0) * alpha
        );
        assert!((ratio - fenicsx_ratio).abs() < 2e-8);
        // The interfaces store the energy the P1 field puts into them, to first order in 1/α: the
        // compliances agree to within 2 % (measured 0.6 % at α = 50, 0.7 % at α = 1000: the P1 edge
        // tractions are averages of constant cell stresses; the O(1/α²) relaxation is smaller).
        let (c_measured, c_predicted) = (1.0 / ratio - 1.0, 1.0 / first_order - 1.0);
        assert!(
            (c_measured - c_predicted).abs() < 0.02 * c_predicted,
            "α = {alpha}: compliance {c_measured} vs first order {c_predicted}"
        );
        // the series estimate (k_s treated like k_n) underestimates the compliance of this mesh.
        assert!(ratio < model_md && c_measured < 1.5 * (1.0 / model_md - 1.0));
    }
}
