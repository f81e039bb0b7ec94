//! `czfem::study::converge` on a small case: the bar of `meshes/bar.geo` in tension with a cohesive crack
//! across its mid-length (GBK, linear softening), remeshed by gmsh (must be on PATH).
//!
//! Closed form: the stress is uniform, so every crack point reaches σt0 together and the peak load is
//! σt0·H·t = 1e6 × 0.02 × 0.01 = 200 N at every size. Checked: the rows (one per size and seed, ordered),
//! the CSV (header, values equal the rows and each run's own summary.json), the run folders, failure rows
//! (a size refused by the snap-back guard, a case that fails at every size), the figure, parallel workers
//! giving the same rows, and the refusal of unusable study parameters.

use czfem::case::Case;
use czfem::study::{converge, StudyError, StudyRow, CSV_HEADER};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const PEAK_N: f64 = 200.0;

fn require_gmsh() {
    if let Err(e) = czfem::mesh::gmsh_version() {
        panic!(
            "these tests need the gmsh command on PATH (Debian/Ubuntu: apt-get install gmsh; or \
             pip install gmsh): {e}"
        );
    }
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The bar case with the interface `stiffness` (TOML inline table) and an extra support `extra` (TOML, may be
/// empty). Displacement control lands on `peak_at`, the end displacement at the peak (m), then goes on in
/// steps of 10 µm to 1 mm (full separation at 0.8 mm of opening) unless the load falls below 5 % of the peak
/// first.
fn bar_case(dir: &Path, stiffness: &str, peak_at: f64, extra: &str) -> Case {
    let geo = root().join("meshes/bar.geo");
    let targets: Vec<String> = std::iter::once(peak_at)
        .chain(
            (1..=100)
                .map(|k| k as f64 * 1e-5)
                .filter(|&u| u > peak_at + 1e-6),
        )
        .map(|u| format!("{u:e}"))
        .collect();
    let targets = targets.join(", ");
    let text = format!(
        r#"
name = "bar_study"
[mesh]
file = "{geo}"
[analysis]
type = "plane_stress"
thickness = 0.01
[materials.rock]
young = 1e9
poisson = 0.25
[materials.rock.cohesive]
sigma_t0 = 1e6
c0 = 3e6
phi_deg = 30
GfI = 400
GfII = 40000
softening = "linear"
stiffness = {stiffness}
[regions]
left_part = "rock"
right_part = "rock"
[interfaces]
insert = {{ curves = ["crack"] }}
[[supports]]
group = "left_end"
x = 0.0
[[supports]]
group = "origin"
y = 0.0
{extra}
[[platens]]
name = "pull"
group = "right_end"
direction = "x"
force = 1.0
[control]
mode = "displacement"
platen = "pull"
initial_increment = 2e-5
targets = [{targets}]
optimal_iterations = 2
tolerance = 1e-9
[stop]
load_fraction = 0.05
max_steps = 500
[output]
figures = false
"#,
        geo = geo.display()
    );
    let path = dir.join("bar_study.toml");
    std::fs::write(&path, &text).expect("write case");
    Case::parse(&text, &path).expect("case")
}

/// `convergence.csv` as header + rows of fields (RFC 4180 quotes understood).
fn read_csv(path: &Path) -> (String, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).expect("convergence.csv");
    let mut lines = text.lines();
    let header = lines.next().expect("header").to_string();
    let rows = lines
        .map(|l| {
            let mut fields = vec![String::new()];
            let mut quoted = false;
            let mut chars = l.chars().peekable();
            while let Some(c) = chars.next() {
                match (c, quoted) {
                    ('"', true) if chars.peek() == Some(&'"') => {
                        chars.next();
                        fields.last_mut().expect("field").push('"');
                    }
                    ('"', _) => quoted = !quoted,
                    (',', false) => fields.push(String::new()),
                    _ => fields.last_mut().expect("field").push(c),
                }
            }
            fields
        })
        .collect();
    (header, rows)
}

fn num(field: &str) -> Option<f64> {
    if field.is_empty() {
        None
    } else {
        Some(field.parse().expect("number"))
    }
}

/// The position of column `name` in convergence.csv ([`CSV_HEADER`]).
fn col(name: &str) -> usize {
    CSV_HEADER
        .split(',')
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name} in {CSV_HEADER}"))
}

/// The CSV row says what the study row says.
fn check_csv_row(fields: &[String], row: &StudyRow) {
    assert_eq!(fields.len(), CSV_HEADER.split(',').count());
    let close = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => (a - b).abs() <= 1e-11 * b.abs().max(1e-300),
        (None, None) => true,
        _ => false,
    };
    assert!(close(num(&fields[col("size_m")]), row.size));
    assert_eq!(num(&fields[col("seed")]), row.seed.map(|v| v as f64));
    assert_eq!(
        num(&fields[col("block_seed")]),
        row.block_seed.map(|v| v as f64)
    );
    assert_eq!(
        num(&fields[col("triangles")]),
        row.triangles.map(|v| v as f64)
    );
    assert_eq!(
        num(&fields[col("interfaces")]),
        row.interfaces.map(|v| v as f64)
    );
    assert_eq!(num(&fields[col("dofs")]), row.dofs.map(|v| v as f64));
    assert!(
        close(num(&fields[col("peak_load_N")]), row.peak_load_n),
        "{fields:?}"
    );
    assert!(close(num(&fields[col("strength_Pa")]), row.strength_pa));
    assert!(close(num(&fields[col("dissipated_J")]), row.dissipated_j));
    assert_eq!(num(&fields[col("steps")]), row.steps.map(|v| v as f64));
    assert_eq!(
        num(&fields[col("newton_iterations")]),
        row.newton_iterations.map(|v| v as f64)
    );
    assert!((num(&fields[col("wall_s")]).expect("wall") - row.wall_s).abs() < 1e-3);
    assert_eq!(fields[col("status")], row.status);
    assert!(close(num(&fields[col("final_load_N")]), row.final_load_n));
    assert_eq!(
        num(&fields[col("cutbacks")]),
        row.cutbacks.map(|v| v as f64)
    );
    assert!(close(
        num(&fields[col("external_work_J")]),
        row.external_work_j
    ));
    assert!(close(num(&fields[col("stored_J")]), row.stored_j));
    assert!(close(
        num(&fields[col("energy_imbalance_rel")]),
        row.energy_imbalance_rel
    ));
    assert_eq!(fields[col("run_dir")], row.run_dir.display().to_string());
}

fn decode(path: &Path) -> image::RgbImage {
    let bytes = std::fs::read(path).expect("png");
    image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
        .expect("decodes")
        .to_rgb8()
}

/// Fraction of non-white pixels.
fn ink(img: &image::RgbImage) -> f64 {
    let dark = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
    dark as f64 / (img.width() * img.height()) as f64
}

#[test]
fn every_run_is_a_row_of_the_csv_and_the_figure() {
    require_gmsh();
    let dir = tempfile::tempdir().expect("tempdir");
    // k_n = 1e13 Pa/m at every size: the peak is at 1e6 × (0.2/1e9 + 1e-13) m.
    let case = bar_case(
        dir.path(),
        "{ kn = 1e13, ks = 1e13 }",
        1e6 * (0.2 / 1e9 + 1e-13),
        "",
    );
    let out = dir.path().join("study");
    let rows = converge(&case, &[0.005, 0.01], 2, 1, &out).expect("study");
    // Ordered by decreasing size, then seed.
    let order: Vec<(Option<f64>, Option<u64>)> = rows.iter().map(|r| (r.size, r.seed)).collect();
    let expected = [(0.01, 1), (0.01, 2), (0.005, 1), (0.005, 2)];
    assert_eq!(order, expected.map(|(h, s)| (Some(h), Some(s))));
    for r in &rows {
        assert_eq!(r.status, "completed", "{r:?}");
        let peak = r.peak_load_n.expect("peak");
        assert!(
            (peak / PEAK_N - 1.0).abs() < 1e-6,
            "peak {peak} N at h = {:?}",
            r.size
        );
        assert!(r.past_peak() && r.completed());
        assert_eq!(r.strength_pa, None, "no [report] test: no strength");
        // The crack is H = 0.02 m high: 2 interfaces at h = 10 mm, 4 at 5 mm; 2 × 10 × 2 cells per half.
        let (tris, ifaces) = if r.size == Some(0.01) {
            (80, 2)
        } else {
            (320, 4)
        };
        assert_eq!((r.triangles, r.interfaces), (Some(tris), Some(ifaces)));
        // Structured mesh: the seed changes nothing.
        let twin = rows
            .iter()
            .find(|o| o.size == r.size && o.seed != r.seed)
            .expect("other seed");
        assert_eq!(r.peak_load_n, twin.peak_load_n);
        // The run's own outputs, in a folder named relative to the study folder.
        assert!(
            r.run_dir.is_relative() && r.run_dir.starts_with("runs"),
            "{r:?}"
        );
        let run_dir = out.join(&r.run_dir);
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(run_dir.join("summary.json")).expect("summary.json"),
        )
        .expect("json");
        assert_eq!(summary["peak_load_N"].as_f64(), r.peak_load_n);
        assert_eq!(summary["dissipated_J"].as_f64(), r.dissipated_j);
        assert_eq!(summary["triangles"].as_u64(), r.triangles.map(|v| v as u64));
        assert!(run_dir.join("path.csv").is_file());
        // Dissipated energy: most of GfI·H·t = 0.08 J once the load is below 5 %, and the energy balance
        // W − stored to the ledger's first-order step error (10 µm of 800 µm per step).
        let d = r.dissipated_j.expect("dissipated");
        let balance = summary["external_work_J"].as_f64().expect("W")
            - summary["stored_J"].as_f64().expect("stored");
        assert_eq!(summary["external_work_J"].as_f64(), r.external_work_j);
        assert_eq!(summary["stored_J"].as_f64(), r.stored_j);
        assert!(d > 0.9 * 0.08 && d < 0.08, "dissipated {d} J");
        assert!(
            (d / balance - 1.0).abs() < 0.03,
            "dissipated {d} J, balance {balance} J"
        );
    }
    let (header, fields) = read_csv(&out.join("convergence.csv"));
    assert_eq!(header, CSV_HEADER);
    assert_eq!(fields.len(), rows.len());
    for (f, r) in fields.iter().zip(&rows) {
        check_csv_row(f, r);
    }
    let png = decode(&out.join("convergence.png"));
    assert_eq!(png.dimensions(), (1200, 800));
    assert!(ink(&png) > 0.01, "figure has content");

    // Two workers: the same rows in the same order (times and folders aside).
    let out2 = dir.path().join("study2");
    let rows2 = converge(&case, &[0.01, 0.005], 2, 2, &out2).expect("study");
    assert_eq!(rows2.len(), rows.len());
    for (a, b) in rows.iter().zip(&rows2) {
        let strip = |r: &StudyRow| StudyRow {
            wall_s: 0.0,
            ..r.clone()
        };
        assert_eq!(strip(a), strip(b));
    }
}

#[test]
fn failed_runs_are_rows_with_their_reason() {
    require_gmsh();
    let dir = tempfile::tempdir().expect("tempdir");
    // α = 0.01: k_n = αE/h = 1e9 Pa/m at h = 10 mm is below the snap-back guard 1.15 σt0²/(2 GfI) =
    // 1.44e9 Pa/m, so that size is refused; at 5 mm k_n = 2e9 Pa/m passes.
    let case = bar_case(
        dir.path(),
        "{ alpha = 0.01 }",
        1e6 * (0.2 / 1e9 + 1.0 / 2e9),
        "",
    );
    let out = dir.path().join("mixed");
    let rows = converge(&case, &[0.01, 0.005], 1, 1, &out).expect("a failed run is not fatal");
    assert_eq!(rows.len(), 2);
    let (coarse, fine) = (&rows[0], &rows[1]);
    println!("h = {:?} m: {}", coarse.size, coarse.status);
    assert!(coarse.status.starts_with("failed: "), "{}", coarse.status);
    assert!(
        coarse.status.contains("kn") || coarse.status.contains("snap"),
        "the reason is given: {}",
        coarse.status
    );
    assert_eq!(coarse.peak_load_n, None);
    assert!(!coarse.status.contains('\n'));
    assert_eq!(fine.status, "completed");
    assert!((fine.peak_load_n.expect("peak") / PEAK_N - 1.0).abs() < 1e-6);
    let (_, fields) = read_csv(&out.join("convergence.csv"));
    assert_eq!(fields.len(), 2);
    check_csv_row(&fields[0], coarse);
    check_csv_row(&fields[1], fine);
    assert!(
        fields[0][col("peak_load_N")].is_empty(),
        "no peak load for the failed run"
    );
    assert!(ink(&decode(&out.join("convergence.png"))) > 0.01);

    // A case that fails at every size: every row says why, no figure (a stale one is removed).
    let broken = bar_case(
        dir.path(),
        "{ alpha = 50 }",
        2e-4,
        "[[supports]]\ngroup = \"nowhere\"\ny = 0.0\n",
    );
    let out = dir.path().join("broken");
    std::fs::create_dir_all(&out).expect("dir");
    std::fs::write(out.join("convergence.png"), b"stale").expect("stale figure");
    let rows = converge(&broken, &[0.01, 0.005], 2, 2, &out).expect("not fatal");
    assert_eq!(rows.len(), 4);
    for r in &rows {
        assert!(
            r.status.starts_with("failed: ") && r.status.contains("nowhere"),
            "{}",
            r.status
        );
        assert_eq!(r.steps, None);
    }
    let (_, fields) = read_csv(&out.join("convergence.csv"));
    assert_eq!(fields.len(), 4);
    for (f, r) in fields.iter().zip(&rows) {
        check_csv_row(f, r);
    }
    assert!(!out.join("convergence.png").exists());
}

#[test]
fn unusable_study_parameters_are_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let case = bar_case(dir.path(), "{ alpha = 50 }", 2e-4, "");
    let out = dir.path().join("x");
    for (sizes, seeds, jobs, word) in [
        (vec![], 1, 1, "sizes"),
        (vec![0.01, -0.01], 1, 1, "sizes"),
        (vec![0.01, 0.01], 1, 1, "sizes"),
        (vec![f64::NAN], 1, 1, "sizes"),
        (vec![0.01], 0, 1, "seeds"),
        (vec![0.01], 1, 0, "jobs"),
        // Counts beyond the study limit are refused before anything is allocated (issue 21).
        (vec![0.01], 4294967296, 1, "limit of 10000 runs"),
        (vec![0.01, 0.02], usize::MAX, 1, "limit of 10000 runs"),
    ] {
        let e = converge(&case, &sizes, seeds, jobs, &out).expect_err("refused");
        assert!(matches!(e, StudyError::Invalid { .. }), "{e}");
        assert!(e.to_string().contains(word), "{e}");
    }
    // A .msh case without a .geo beside it cannot be remeshed.
    let text = std::fs::read_to_string(root().join("cases/tpb_fenicsx.toml")).expect("case");
    let tpb = Case::parse(&text, &root().join("cases/tpb_fenicsx.toml")).expect("case");
    let e = converge(&tpb, &[0.01], 1, 1, &out).expect_err("no .geo");
    assert!(matches!(e, StudyError::Case { .. }), "{e}");
    assert!(e.to_string().contains("tpb_h2p5.geo"), "{e}");
    assert!(!out.exists(), "nothing written");
}

/// Every `study_row.json` under `dir/runs`, by folder name.
fn records(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir.join("runs"))
        .expect("runs")
        .filter_map(|e| {
            let e = e.expect("entry");
            let bytes = std::fs::read(e.path().join("study_row.json")).ok()?;
            Some((e.file_name().to_string_lossy().into_owned(), bytes))
        })
        .collect()
}

#[test]
fn folders_never_collide_and_reruns_do_only_what_is_not_done() {
    require_gmsh();
    let dir = tempfile::tempdir().expect("tempdir");
    let case = bar_case(
        dir.path(),
        "{ kn = 1e13, ks = 1e13 }",
        1e6 * (0.2 / 1e9 + 1e-13),
        "",
    );
    let out = dir.path().join("close");
    // Sizes equal to the folder label's precision (issue 21): one folder each, both kept.
    let sizes = [0.01, 0.0100000001];
    let rows = converge(&case, &sizes, 1, 2, &out).expect("study");
    assert_eq!(rows.len(), 2);
    assert_ne!(rows[0].run_dir, rows[1].run_dir);
    assert_eq!(rows[0].size, Some(0.0100000001), "decreasing size");
    for r in &rows {
        assert_eq!(r.status, "completed", "{r:?}");
        assert!(out.join(&r.run_dir).join("summary.json").is_file());
    }
    let first = records(&out);
    assert_eq!(first.len(), 2);

    // A finished study rerun does nothing: the same rows (wall times included, read from the records).
    let again = converge(&case, &sizes, 1, 2, &out).expect("rerun");
    assert_eq!(again, rows);
    assert_eq!(records(&out), first);

    // A run that lost its record (killed before it finished) is the only one run again.
    let lost = out.join(&rows[1].run_dir).join("study_row.json");
    std::fs::remove_file(&lost).expect("remove");
    let resumed = converge(&case, &sizes, 1, 1, &out).expect("resume");
    assert_eq!(resumed[0], rows[0], "the done run is not rerun");
    assert_eq!(resumed[1].peak_load_n, rows[1].peak_load_n);
    assert!(lost.is_file());

    // Another study into the same folder is refused, and nothing of the old one changes.
    let e = converge(&case, &[0.01], 1, 1, &out).expect_err("another study");
    assert!(matches!(e, StudyError::Folder { .. }), "{e}");
    assert!(e.to_string().contains("another study"), "{e}");
    let (_, fields) = read_csv(&out.join("convergence.csv"));
    assert_eq!(fields.len(), 2);
}

/// A block case (the UCS specimen of meshes/ucs_specimen.geo cut into Voronoi blocks of d = 25 mm,
/// interfaces on the block boundaries) loaded elastically to 2 MPa under load control.
fn block_case(dir: &Path) -> Case {
    let geo = root().join("meshes/ucs_specimen.geo");
    let text = format!(
        r#"
name = "block_study"
[mesh]
file = "{geo}"
size = 12.5e-3
[analysis]
type = "plane_strain"
thickness = 1.0
[materials.sr1]
young = 5e9
poisson = 0.25
[materials.sr1.cohesive]
sigma_t0 = 2e6
c0 = 6e6
phi_deg = 35
GfI = 20
GfII = 200
[regions]
rock = "sr1"
[blocks]
type = "voronoi"
size = 25e-3
seed = 1
[interfaces]
insert = {{ curves = ["block_boundaries"] }}
[[platens]]
name = "top_platen"
group = "top"
direction = "y"
force = -1.0
friction = "bonded"
[[platens]]
name = "bottom_platen"
group = "bottom"
direction = "y"
fixed = true
friction = "bonded"
[control]
mode = "load"
target_load_factor = 1e5
load_steps = 2
"#,
        geo = geo.display()
    );
    let path = dir.join("block_study.toml");
    std::fs::write(&path, &text).expect("write case");
    Case::parse(&text, &path).expect("block case")
}

#[test]
fn a_block_seed_axis_reseeds_the_blocks_at_every_size() {
    require_gmsh();
    let dir = tempfile::tempdir().expect("tempdir");
    let case = block_case(dir.path());
    let out = dir.path().join("study");
    let rows = czfem::study::converge_with(
        &case,
        &[8e-3, 12.5e-3],
        1,
        Some(2),
        1,
        &out,
        &czfem::study::Runner::InProcess,
        &|_| {},
    )
    .expect("study");
    // sizes decreasing, then gmsh seed, then block seed; every run elastic to the target load
    let keys: Vec<(f64, Option<u64>, Option<u64>)> = rows
        .iter()
        .map(|r| (r.size.unwrap(), r.seed, r.block_seed))
        .collect();
    assert_eq!(
        keys,
        vec![
            (12.5e-3, Some(1), Some(1)),
            (12.5e-3, Some(1), Some(2)),
            (8e-3, Some(1), Some(1)),
            (8e-3, Some(1), Some(2)),
        ]
    );
    for r in &rows {
        assert_eq!(r.status, "completed", "{r:?}");
        let peak = r.peak_load_n.unwrap();
        assert!((peak - 1e5).abs() <= 1e-9 * 1e5, "{peak}");
    }
    let interfaces: Vec<usize> = rows.iter().map(|r| r.interfaces.unwrap()).collect();
    // another block seed, another block structure (another set of block-boundary interfaces) …
    assert_ne!(interfaces[0], interfaces[1], "{interfaces:?}");
    assert_ne!(interfaces[2], interfaces[3], "{interfaces:?}");
    // … and a finer h, more interfaces on the same block boundaries
    assert!(interfaces[2] > interfaces[0] && interfaces[3] > interfaces[1]);
    // the CSV carries the block seed
    let csv = std::fs::read_to_string(out.join("convergence.csv")).expect("csv");
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "block_seed")
        .expect("column");
    let seeds: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(col).unwrap())
        .collect();
    assert_eq!(seeds, ["1", "2", "1", "2"]);
    // refused: no block seed, and a case without blocks
    let e = czfem::study::converge_with(
        &case,
        &[8e-3],
        1,
        Some(0),
        1,
        &dir.path().join("x"),
        &czfem::study::Runner::InProcess,
        &|_| {},
    )
    .expect_err("refused");
    assert!(e.to_string().contains("block seed"), "{e}");
    let bar = bar_case(dir.path(), "{ alpha = 50 }", 2e-4, "");
    let e = czfem::study::converge_with(
        &bar,
        &[0.01],
        1,
        Some(2),
        1,
        &dir.path().join("y"),
        &czfem::study::Runner::InProcess,
        &|_| {},
    )
    .expect_err("refused");
    assert!(e.to_string().contains("no [blocks] table"), "{e}");
}
