//! Rigid platens: the reaction of a loaded platen equals its reference load, the master DOF is the
//! displacement of every tied node copy, a fixed platen reacts the load applied on the other side; inclined
//! and region (rigid-block) platens.
//!
//! Forces in N for the case's thickness. Equilibrium holds to the Newton tolerance (1e-6 of the load by
//! default); these linear problems converge in one iteration to round-off, so the bound used is 1e-9.

mod common;

use common::*;
use czfem::model::{DofSlot, Model};

fn disc_case(insert: &str, force: f64) -> String {
    format!(
        r#"
[mesh]
file = "../../../validation/meshes/disc_h2.msh"

[analysis]
type = "plane_stress"
thickness = 0.025

[materials.rock]
young = 5e9
poisson = 0.25

[materials.rock.cohesive]
law = "elastic"
stiffness = {{ alpha = 50 }}

[regions]
rock = "rock"

[interfaces]
insert = "{insert}"

[[platens]]
name = "jaw"
group = "top_jaw"
direction = "y"
force = {force:e}

[[platens]]
name = "anvil"
group = "bottom_jaw"
direction = "y"
fixed = true

[[supports]]
group = "left"
x = 0.0

[control]
mode = "load"
load_steps = 1
target_load_factor = 1.0
"#
    )
}

/// Sum over a platen's tied node DOFs of `cosine × internal force` (N): the force the platen exerts on the
/// body along its direction.
fn platen_reaction(model: &Model, sol: &Solution, name: &str) -> f64 {
    let p = &model.platens[model
        .platen(name)
        .unwrap_or_else(|| panic!("no platen {name}"))];
    p.node_dofs.iter().map(|&(d, c)| c * sol.f[d]).sum()
}

#[test]
fn disc_jaw_reaction_and_tied_nodes() {
    let force = -1e4;
    for insert in ["none", "all"] {
        let case = parse_case(&disc_case(insert, force));
        let model = model_of(&case);
        let sol = solve(&model, &case);
        assert!((sol.lambda - 1.0).abs() < 1e-12);
        let jaw = &model.platens[model.platen("jaw").unwrap()];
        let master = jaw.master.expect("a loaded platen has a master DOF") as usize;
        let copies = group_nodes(&model, "top_jaw");
        assert_eq!(jaw.node_dofs.len(), copies.len());
        // Every tied copy moves by the master displacement, exactly (one equation).
        for &n in copies {
            assert!(
                matches!(model.dofs.slots[2 * n + 1], DofSlot::Free { eq, .. } if eq as usize == master)
            );
            assert_eq!(sol.u[2 * n + 1], sol.a[master], "copy {n}");
        }
        assert!(sol.a[master] < 0.0, "the jaw moves down");
        // The jaw's u_x stays free (frictionless): the copies spread sideways.
        let ux: Vec<f64> = copies.iter().map(|&n| sol.u[2 * n]).collect();
        assert!(max_abs(ux.iter().copied()) > 0.0);
        // The load platen reacts its reference load; the fixed platen reacts the opposite.
        let top = platen_reaction(&model, &sol, "jaw");
        let bottom = platen_reaction(&model, &sol, "anvil");
        println!(
            "insert = {insert}: jaw {top:.9} N, anvil {bottom:.9} N, jaw displacement {:.6e} m",
            sol.a[master]
        );
        assert!(
            (top - force).abs() < 1e-9 * force.abs(),
            "jaw reaction {top}"
        );
        assert!(
            (bottom + force).abs() < 1e-9 * force.abs(),
            "anvil reaction {bottom}"
        );
        // The fixed platen's copies do not move vertically; the left support reacts (almost) nothing.
        for &n in group_nodes(&model, "bottom_jaw") {
            assert_eq!(sol.u[2 * n + 1], 0.0);
        }
        let left = group_force(&model, &sol, "left", 0);
        assert!(left.abs() < 1e-9 * force.abs(), "left reacts {left} N");
        // The run's load record is the jaw force.
        let last = sol.outcome.records.last().unwrap();
        assert!((last.load_n - force.abs()).abs() < 1e-9 * force.abs());
        assert!((last.platen_disp_m + sol.a[master]).abs() < 1e-15);
    }
}

fn block_case(platen: &str) -> String {
    format!(
        r#"
[mesh]
file = "generated.msh"

[analysis]
type = "plane_strain"
thickness = 0.01

[materials.rock]
young = 2e9
poisson = 0.3

[materials.rock.cohesive]
law = "elastic"
stiffness = {{ alpha = 100 }}

[regions]
block = "rock"

[interfaces]
insert = "all"

[[supports]]
group = "left"
x = 0.0
y = 0.0

{platen}

[control]
mode = "load"
load_steps = 1
target_load_factor = 1.0
"#
    )
}

/// A platen pushing the right face along an inclined direction: every tied copy moves by `d · master`, the
/// reaction along `d` is the reference force, and the force across `d` is whatever holds the copies on the
/// line (the perpendicular component is held at zero).
#[test]
fn inclined_platen_moves_along_its_direction() {
    let mesh = block(6, 3, 0.06, 0.03, Diagonal::Alternating, 0.2, 7);
    let dir = [3.0, -4.0];
    let force = 2.5e3;
    let platen = format!(
        r#"
[[platens]]
name = "ram"
group = "right"
direction = [{}, {}]
force = {force:e}
"#,
        dir[0], dir[1]
    );
    let case = parse_case(&block_case(&platen));
    let model = model_on(&case, &mesh);
    let sol = solve(&model, &case);
    let ram = &model.platens[model.platen("ram").unwrap()];
    let m = ram.master.unwrap() as usize;
    let unit = [0.6, -0.8];
    assert!(
        (ram.direction[0] - unit[0]).abs() < 1e-15 && (ram.direction[1] - unit[1]).abs() < 1e-15
    );
    for &n in group_nodes(&model, "right") {
        for (c, d) in unit.iter().enumerate() {
            assert!(
                (sol.u[2 * n + c] - d * sol.a[m]).abs() <= 1e-15 * sol.a[m].abs(),
                "copy {n} component {c}: {} vs {}",
                sol.u[2 * n + c],
                d * sol.a[m]
            );
        }
    }
    assert!(sol.a[m] > 0.0, "the ram moves along its force");
    let r = platen_reaction(&model, &sol, "ram");
    assert!(
        (r - force).abs() < 1e-9 * force,
        "reaction along the direction {r}"
    );
    // The clamped left face reacts the whole force of the ram on the block: its part along d (the reference
    // load) and the part across d that keeps the copies on their line.
    let across: f64 = group_nodes(&model, "right")
        .iter()
        .map(|&n| -unit[1] * sol.f[2 * n] + unit[0] * sol.f[2 * n + 1])
        .sum();
    println!("ram: along d {r:.6} N, across d {across:.6} N");
    for c in 0..2 {
        let left = group_force(&model, &sol, "left", c);
        let ram_on_block = r * unit[c] + across * [-unit[1], unit[0]][c];
        assert!(
            (left + ram_on_block).abs() < 1e-9 * force,
            "component {c}: left reacts {left} N, the ram pushes {ram_on_block} N"
        );
    }
}

/// A region as a platen group: every node of the region's triangles moves as one rigid block.
#[test]
fn region_platen_is_a_rigid_block() {
    let case = parse_case(
        r#"
[mesh]
file = "../../../meshes/single_interface.geo"
size = 0.25

[analysis]
type = "plane_stress"
thickness = 0.1

[materials.rock]
young = 1e9
poisson = 0.0   # no Poisson coupling between the pushed block and the x-rigid one: a uniaxial state

[materials.rock.cohesive]
law = "elastic"
stiffness = { kn = 1e10, ks = 4e9 }

[regions]
left_block = "rock"
right_block = "rock"

[interfaces]
insert = { curves = ["interface"] }

[[supports]]
group = "left_face"
x = 0.0
[[supports]]
group = "origin"
y = 0.0

[[platens]]
name = "block"
group = "right_block"
direction = "x"
force = 1e5

[control]
mode = "load"
load_steps = 1
target_load_factor = 1.0
"#,
    );
    let model = model_of(&case);
    let sol = solve(&model, &case);
    let p = &model.platens[model.platen("block").unwrap()];
    let m = p.master.unwrap() as usize;
    let region = model.mesh.region("right_block").unwrap();
    let mut tied = 0;
    for (t, tri) in model.mesh.triangles.iter().enumerate() {
        if model.mesh.triangle_region[t] == region {
            for &n in tri {
                assert_eq!(sol.u[2 * n], sol.a[m]);
                tied += 1;
            }
        }
    }
    assert!(tied > 0);
    // The x-rigid right block loads the interface with σ = F/(H t) and the left block with the same stress:
    // u_master = σ/E·1 m + σ/k_n (exact with ν = 0; with ν > 0 the block, rigid in x but not in y, would
    // resist the left block's lateral contraction).
    let sigma = 1e5 / (1.0 * 0.1);
    let want = sigma / 1e9 + sigma / 1e10;
    assert!(
        (sol.a[m] - want).abs() < 1e-9 * want,
        "{} vs {want}",
        sol.a[m]
    );
    assert!((platen_reaction(&model, &sol, "block") - 1e5).abs() < 1e-9 * 1e5);
}
