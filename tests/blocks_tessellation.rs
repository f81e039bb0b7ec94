//! The block structures themselves (src/blocks/): every block a simple polygon inside the specimen, the
//! blocks tiling the specimen, the specimen's groups kept, the same seed giving the same blocks, interfaces
//! exactly on block boundaries, the node count of minimal duplication, heterogeneity per block and per
//! block-boundary segment, and the errors of bad `[blocks]` tables. Needs gmsh (fails without it).

use czfem::blocks::{block_mesh, geom, BlockMesh, BLOCK_CURVE};
use czfem::case::Case;
use czfem::mesh::{insert_interfaces, InsertRule, Mesh};
use czfem::model::{build_model, InterfaceLaw};
use std::collections::BTreeMap;
use std::path::Path;

const W: f64 = 50e-3;
const H: f64 = 100e-3;
const R: f64 = 25e-3;

/// A case on a specimen of meshes/ with a `[blocks]` table (the case path locates the mesh only).
fn case(geo: &str, blocks: &str, h: f64) -> Case {
    let interfaces = format!("[interfaces]\ninsert = {{ curves = [\"{BLOCK_CURVE}\"] }}\n");
    case_with(geo, blocks, h, &interfaces).unwrap()
}

/// As [`case`], with `extra` (an `[interfaces]` table, further materials, …) in place of the interfaces on
/// block boundaries; `[blocks]` is left out when `blocks` is empty.
fn case_with(geo: &str, blocks: &str, h: f64, extra: &str) -> Result<Case, czfem::case::CaseError> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/blocks_test.toml");
    Case::parse(&case_text(geo, blocks, h, extra), &path)
}

/// The text of [`case_with`]'s case, its mesh path relative to cases/.
fn case_text(geo: &str, blocks: &str, h: f64, extra: &str) -> String {
    format!(
        "[mesh]\nfile = \"../meshes/{geo}\"\nsize = {h:e}\n[materials.sr1]\nyoung = 5e9\npoisson = 0.25\n\
         [materials.sr1.cohesive]\nsigma_t0 = 2e6\nc0 = 6e6\nphi_deg = 35\nGfI = 20\nGfII = 200\n\
         [regions]\nrock = \"sr1\"\n{extra}\n\
         [[supports]]\ngroup = \"{}\"\nx = 0.0\ny = 0.0\n{}{blocks}\n",
        if geo.starts_with("ucs") { "bottom" } else { "bottom_jaw" },
        if blocks.is_empty() { "" } else { "[blocks]\n" }
    )
}

fn build(c: &Case) -> BlockMesh {
    block_mesh(c, c.blocks.as_ref().unwrap(), None, None).unwrap()
}

/// Boundary edges (oriented, counter-clockwise) of a set of triangles.
fn boundary_edges(mesh: &Mesh, tris: &[usize]) -> Vec<[usize; 2]> {
    let mut count: BTreeMap<(usize, usize), (usize, usize, u32)> = BTreeMap::new();
    for &t in tris {
        let tri = mesh.triangles[t];
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            count.entry((a.min(b), a.max(b))).or_insert((a, b, 0)).2 += 1;
        }
    }
    count
        .values()
        .filter(|e| e.2 == 1)
        .map(|e| [e.0, e.1])
        .collect()
}

/// The boundary of a set of triangles as one loop, or `None` if it is not a single simple loop (a node
/// with more than two boundary edges, or several loops: a hole or several parts).
fn single_loop(mesh: &Mesh, tris: &[usize]) -> Option<Vec<[f64; 2]>> {
    let edges = boundary_edges(mesh, tris);
    let mut next = BTreeMap::new();
    for e in &edges {
        if next.insert(e[0], e[1]).is_some() {
            return None;
        }
    }
    let start = edges[0][0];
    let mut loop_ = vec![mesh.coords[start]];
    let mut at = next[&start];
    while at != start {
        loop_.push(mesh.coords[at]);
        at = *next.get(&at)?;
        if loop_.len() > edges.len() {
            return None;
        }
    }
    (loop_.len() == edges.len()).then_some(loop_)
}

fn blocks_of(b: &BlockMesh) -> Vec<Vec<usize>> {
    let n = b.triangle_block.iter().max().unwrap() + 1;
    let mut out = vec![Vec::new(); n];
    for (t, &k) in b.triangle_block.iter().enumerate() {
        out[k].push(t);
    }
    out
}

/// Every block is one simple polygon; the blocks' areas (each from its own outline) add up to the area of
/// the mesh's outline. Returns that area.
fn check_blocks_tile(b: &BlockMesh) -> f64 {
    let all: Vec<usize> = (0..b.mesh.triangles.len()).collect();
    let outline = single_loop(&b.mesh, &all).expect("the specimen outline is one loop");
    let total = geom::polygon_area(&outline);
    let mut sum = 0.0;
    for (k, tris) in blocks_of(b).iter().enumerate() {
        let l = single_loop(&b.mesh, tris)
            .unwrap_or_else(|| panic!("block {k} is not one simple loop"));
        assert!(geom::is_simple(&l), "block {k} is not a simple polygon");
        let a = geom::polygon_area(&l);
        assert!(a > 0.0, "block {k} has area {a}");
        sum += a;
    }
    assert!(
        ((sum - total) / total).abs() < 1e-9,
        "blocks {sum} vs specimen outline {total}"
    );
    total
}

/// The polygon (of the generator's own cells, before gmsh cut them) holding every triangle's centroid:
/// one per block, so the cells are an independent record of which block a triangle is in.
fn cell_of_triangles(b: &BlockMesh) -> Vec<usize> {
    b.mesh
        .triangles
        .iter()
        .map(|t| {
            let p = t.map(|n| b.mesh.coords[n]);
            let c = [
                (p[0][0] + p[1][0] + p[2][0]) / 3.0,
                (p[0][1] + p[1][1] + p[2][1]) / 3.0,
            ];
            let hits: Vec<usize> = (0..b.polygons.len())
                .filter(|&k| geom::contains(&b.polygons[k], c))
                .collect();
            assert_eq!(hits.len(), 1, "centroid {c:?} in cells {hits:?}");
            hits[0]
        })
        .collect()
}

/// Interfaces exactly on block boundaries, none inside a block, and the node count of minimal duplication.
fn check_interfaces(b: &BlockMesh) {
    let cell = cell_of_triangles(b);
    // each gmsh block lies in one cell
    for tris in blocks_of(b) {
        assert!(tris.iter().all(|&t| cell[t] == cell[tris[0]]));
    }
    let laced = insert_interfaces(&b.mesh, &InsertRule::Curves(vec![BLOCK_CURVE.into()])).unwrap();
    for f in &laced.interfaces {
        let [ta, tb] = f.triangles;
        assert_ne!(cell[ta], cell[tb], "interface inside a block");
    }
    // every edge between two cells carries an interface
    let mut faces: BTreeMap<(usize, usize), Vec<usize>> = BTreeMap::new();
    for (t, tri) in b.mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            let (p, q) = (tri[k], tri[(k + 1) % 3]);
            faces.entry((p.min(q), p.max(q))).or_default().push(t);
        }
    }
    let between: usize = faces
        .values()
        .filter(|ts| ts.len() == 2 && cell[ts[0]] != cell[ts[1]])
        .count();
    assert_eq!(laced.interfaces.len(), between);
    // minimal duplication: an interior node with k block-boundary edges has max(k, 1) copies, a node on the
    // specimen boundary k + 1
    let mut k_at = vec![0usize; b.mesh.coords.len()];
    let mut on_boundary = vec![false; b.mesh.coords.len()];
    for (&(p, q), ts) in &faces {
        if ts.len() == 2 && cell[ts[0]] != cell[ts[1]] {
            k_at[p] += 1;
            k_at[q] += 1;
        }
        if ts.len() == 1 {
            on_boundary[p] = true;
            on_boundary[q] = true;
        }
    }
    let predicted: usize = (0..k_at.len())
        .map(|n| {
            if on_boundary[n] {
                k_at[n] + 1
            } else {
                k_at[n].max(1)
            }
        })
        .sum();
    assert_eq!(laced.coords.len(), predicted);
}

fn curve_length(mesh: &Mesh, name: &str) -> f64 {
    let c = mesh.curves.iter().find(|c| c.name == name).unwrap();
    c.edges
        .iter()
        .map(|e| geom::dist(mesh.coords[e[0]], mesh.coords[e[1]]))
        .sum()
}

fn point(mesh: &Mesh, name: &str) -> [f64; 2] {
    let p = mesh.points.iter().find(|p| p.name == name).unwrap();
    assert_eq!(p.nodes.len(), 1);
    mesh.coords[p.nodes[0]]
}

#[test]
fn voronoi_blocks_of_the_ucs_specimen() {
    let c = case(
        "ucs_specimen.geo",
        "type = \"voronoi\"\nsize = 5e-3\nseed = 3",
        2.5e-3,
    );
    let b = build(&c);
    // 5000 mm² / (π 25/4 mm²) = 255 cells
    assert!((240..=260).contains(&b.stats.blocks), "{:?}", b.stats);
    let area = check_blocks_tile(&b);
    assert!((area - W * H).abs() / (W * H) < 1e-9, "{area}");
    for p in &b.mesh.coords {
        assert!(p[0] >= -1e-12 && p[0] <= W + 1e-12 && p[1] >= -1e-12 && p[1] <= H + 1e-12);
    }
    check_interfaces(&b);
    // the specimen's groups: lengths, positions and points
    for (name, len) in [("bottom", W), ("top", W), ("left", H), ("right", H)] {
        assert!((curve_length(&b.mesh, name) - len).abs() < 1e-12, "{name}");
    }
    let bottom = b.mesh.curves.iter().find(|c| c.name == "bottom").unwrap();
    assert!(bottom
        .edges
        .iter()
        .flatten()
        .all(|&n| b.mesh.coords[n][1].abs() < 1e-15));
    assert_eq!(point(&b.mesh, "left_mid"), [0.0, H / 2.0]);
    assert_eq!(point(&b.mesh, "right_mid"), [W, H / 2.0]);
    assert_eq!(point(&b.mesh, "bottom_centre"), [W / 2.0, 0.0]);
    // the regularisation leaves no block-boundary segment shorter than a quarter of min_edge · d
    assert!(
        b.stats.shortest_segment > 0.25 * 0.15 * 5e-3,
        "{:?}",
        b.stats
    );
}

#[test]
fn trigon_and_voronoi_blocks_of_the_disc() {
    for blocks in [
        "type = \"trigon\"\nsize = 4e-3\nseed = 2",
        "type = \"voronoi\"\nsize = 4e-3\nseed = 2",
    ] {
        let c = case("brazilian_disc.geo", blocks, 2e-3);
        let b = build(&c);
        // πR² / (π 16/4 mm²) = 156 blocks (Trigon: gmsh's triangle count at the calibrated size, within ±30 %)
        assert!(
            (110..=200).contains(&b.stats.blocks),
            "{blocks}: {:?}",
            b.stats
        );
        // the blocks tile the meshed disc (its outline polygon) to 1e-9; that polygon is inscribed in the
        // circle, below πR² by Σ(θᵢ − sin θᵢ)/(2π) ≤ θ_max²/6 for segments of angles θᵢ
        let area = check_blocks_tile(&b);
        let theta_max = ["free", "top_jaw", "bottom_jaw"]
            .iter()
            .flat_map(|g| {
                b.mesh
                    .curves
                    .iter()
                    .find(|c| c.name == *g)
                    .unwrap()
                    .edges
                    .iter()
            })
            .map(|e| {
                2.0 * (geom::dist(b.mesh.coords[e[0]], b.mesh.coords[e[1]]) / (2.0 * R)).asin()
            })
            .fold(0.0, f64::max);
        let disc = std::f64::consts::PI * R * R;
        assert!(
            area < disc && (disc - area) / disc <= theta_max * theta_max / 6.0,
            "{area} vs {disc} (largest segment angle {theta_max})"
        );
        check_interfaces(&b);
        // the jaws stay on their arcs (|x| ≤ R sin 6°), every boundary node on the circle
        let sin6 = (6f64).to_radians().sin();
        for g in ["top_jaw", "bottom_jaw", "free"] {
            let c = b.mesh.curves.iter().find(|c| c.name == g).unwrap();
            for &v in c.edges.iter().flatten() {
                let p = b.mesh.coords[v];
                assert!((p[0].hypot(p[1]) - R).abs() < 1e-12, "{g} {p:?}");
                let on_jaw = p[0].abs() <= R * sin6 + 1e-12;
                assert!(g == "free" || on_jaw, "{g} {p:?}");
            }
        }
        let jaw = curve_length(&b.mesh, "top_jaw");
        assert!(
            (jaw - 2.0 * R * (6f64).to_radians()).abs() < 1e-3 * jaw,
            "{jaw}"
        );
        assert_eq!(point(&b.mesh, "left"), [-R, 0.0]);
        assert_eq!(point(&b.mesh, "top"), [0.0, R]);
    }
}

/// The jittered Trigon blocks (`[blocks] jitter`, default 0.3 d) of the rectangle and the disc, seed
/// against seed and against the unjittered triangulation (`jitter = 0`).
#[test]
fn jittered_trigon_blocks_depend_on_their_seed() {
    for (geo, d, h) in [
        ("ucs_specimen.geo", 5e-3f64, 2.5e-3),
        ("brazilian_disc.geo", 4e-3, 2e-3),
    ] {
        let trigon = |seed: u64, jitter: &str| {
            build(&case(
                geo,
                &format!("type = \"trigon\"\nsize = {d:e}\nseed = {seed}\n{jitter}"),
                h,
            ))
        };
        let (a, again, b) = (trigon(1, ""), trigon(1, ""), trigon(2, ""));
        let plain = trigon(1, "jitter = 0.0");
        // same seed, same blocks and mesh; another seed, other blocks
        assert_eq!(a.polygons, again.polygons, "{geo}");
        assert_eq!(a.mesh, again.mesh, "{geo}");
        assert_ne!(a.polygons, b.polygons, "{geo}");
        assert_eq!(plain.stats.jittered_vertices, 0);
        for x in [&a, &b] {
            // most vertices move (every interior one, and those on the rectangle's straight sides but its
            // corners and group points), and the triangulation keeps its triangles
            assert!(
                x.stats.jittered_vertices > plain.polygons.len() / 3,
                "{geo}: {:?}",
                x.stats
            );
            assert_eq!(x.polygons.len(), plain.polygons.len());
            assert_eq!(x.stats.blocks, plain.stats.blocks);
            // simple blocks that tile the specimen, interfaces on their boundaries only
            let area = check_blocks_tile(x);
            check_interfaces(x);
            // no block-boundary segment below min_edge · d (gmsh's own triangulation is above it)
            let bound = (0.15 * d).min(plain.stats.shortest_segment);
            assert!(
                x.stats.shortest_segment >= bound * (1.0 - 1e-9),
                "{geo}: {:?} against {bound}",
                x.stats
            );
            if geo.starts_with("ucs") {
                assert!((area - W * H).abs() / (W * H) < 1e-9, "{area}");
                for p in &x.mesh.coords {
                    assert!(
                        p[0] >= -1e-12 && p[0] <= W + 1e-12 && p[1] >= -1e-12 && p[1] <= H + 1e-12
                    );
                }
                for (name, len) in [("bottom", W), ("top", W), ("left", H), ("right", H)] {
                    assert!((curve_length(&x.mesh, name) - len).abs() < 1e-12, "{name}");
                }
                assert_eq!(point(&x.mesh, "left_mid"), [0.0, H / 2.0]);
                assert_eq!(point(&x.mesh, "right_mid"), [W, H / 2.0]);
                assert_eq!(point(&x.mesh, "bottom_centre"), [W / 2.0, 0.0]);
            } else {
                for g in ["top_jaw", "bottom_jaw", "free"] {
                    let c = x.mesh.curves.iter().find(|c| c.name == g).unwrap();
                    for &v in c.edges.iter().flatten() {
                        let p = x.mesh.coords[v];
                        assert!((p[0].hypot(p[1]) - R).abs() < 1e-12, "{g} {p:?}");
                    }
                }
                for p in &x.mesh.coords {
                    assert!(p[0].hypot(p[1]) <= R * (1.0 + 1e-12), "{p:?}");
                }
                let jaw = curve_length(&x.mesh, "top_jaw");
                assert!(
                    (jaw - 2.0 * R * (6f64).to_radians()).abs() < 1e-3 * jaw,
                    "{jaw}"
                );
                assert_eq!(point(&x.mesh, "left"), [-R, 0.0]);
                assert_eq!(point(&x.mesh, "top"), [0.0, R]);
            }
        }
        // the jitter moves a vertex by at most 0.3 d: match every block triangle to its unjittered one
        for (p, q) in a.polygons.iter().zip(&plain.polygons) {
            for (u, v) in p.iter().zip(q) {
                assert!(geom::dist(*u, *v) <= 0.3 * d * (1.0 + 1e-12), "{geo}");
            }
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_blocks_and_size_refines_inside_them() {
    let c = case(
        "brazilian_disc.geo",
        "type = \"voronoi\"\nsize = 5e-3\nseed = 11",
        2.5e-3,
    );
    let (a, b) = (build(&c), build(&c));
    assert_eq!(a.polygons, b.polygons);
    assert_eq!(a.mesh, b.mesh);
    let other = case(
        "brazilian_disc.geo",
        "type = \"voronoi\"\nsize = 5e-3\nseed = 12",
        2.5e-3,
    );
    assert_ne!(build(&other).polygons, a.polygons);
    // a finer h inside the same blocks: same cells, same block count, more triangles
    let fine = block_mesh(&c, c.blocks.as_ref().unwrap(), Some(1.25e-3), None).unwrap();
    assert_eq!(fine.polygons, a.polygons);
    assert_eq!(fine.stats.blocks, a.stats.blocks);
    assert!(fine.mesh.triangles.len() > 2 * a.mesh.triangles.len());
    check_interfaces(&fine);
}

#[test]
fn heterogeneity_per_block_and_per_segment() {
    let c = case(
        "ucs_specimen.geo",
        "type = \"voronoi\"\nsize = 8e-3\nseed = 1\nyoung_heterogeneity = { cov = 0.3, seed = 4 }\n\
         strength_heterogeneity = { cov = 0.2, seed = 5 }",
        4e-3,
    );
    let b = build(&c);
    let laced = insert_interfaces(&b.mesh, &InsertRule::Curves(vec![BLOCK_CURVE.into()])).unwrap();
    let model = build_model(&c, laced).unwrap();
    let mut per_block: BTreeMap<usize, f64> = BTreeMap::new();
    for (t, &k) in b.triangle_block.iter().enumerate() {
        let f = model.triangle_young_factor[t];
        assert_eq!(
            *per_block.entry(k).or_insert(f),
            f,
            "E varies inside block {k}"
        );
    }
    let factors: Vec<f64> = per_block.values().copied().collect();
    let mean = factors.iter().sum::<f64>() / factors.len() as f64;
    let cov = (factors.iter().map(|f| (f - mean).powi(2)).sum::<f64>() / factors.len() as f64)
        .sqrt()
        / mean;
    // ~120 draws of a lognormal of mean 1, CoV 0.3: mean within 4 standard errors, CoV within ±0.1
    assert!(
        (mean - 1.0).abs() < 4.0 * 0.3 / (factors.len() as f64).sqrt(),
        "{mean}"
    );
    assert!((cov - 0.3).abs() < 0.1, "{cov}");
    // strengths: one factor per segment, equal along it, and several segments differ
    let segs = czfem::blocks::hetero::laced_segments(&model.mesh);
    let mut per_seg: BTreeMap<usize, f64> = BTreeMap::new();
    for (i, f) in model.mesh.interfaces.iter().enumerate() {
        let e = f.parent_edge;
        let s = segs.of_edge[&(e[0].min(e[1]), e[0].max(e[1]))];
        let InterfaceLaw::Gbk(p) = &model.laws[i] else {
            panic!("not GBK")
        };
        let ratio = p.sigma_t0() / 2e6;
        assert!((p.c0() / 6e6 - ratio).abs() < 1e-12);
        let r0 = *per_seg.entry(s).or_insert(ratio);
        assert!((r0 - ratio).abs() < 1e-12, "segment {s}: {r0} vs {ratio}");
    }
    assert_eq!(per_seg.len(), segs.count);
    assert!(
        segs.count > model.mesh.interfaces.len() / 4,
        "segments span several interfaces at h = d/2"
    );
    let distinct = per_seg
        .values()
        .filter(|&&r| (r - 1.0).abs() > 0.05)
        .count();
    assert!(distinct > segs.count / 2);
}

#[test]
fn bad_blocks_tables_give_clear_errors() {
    let parse = |blocks: &str| {
        let text = format!(
            "[mesh]\nfile = \"../meshes/ucs_specimen.geo\"\n[materials.m]\nyoung = 1e9\npoisson = 0.2\n\
             [regions]\nrock = \"m\"\n[blocks]\n{blocks}\n"
        );
        Case::parse(
            &text,
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/x.toml"),
        )
    };
    let msg = |blocks: &str| parse(blocks).unwrap_err().to_string();
    assert!(msg("type = \"hexagon\"\nsize = 1e-3")
        .contains("unknown block type \"hexagon\": expected \"voronoi\" or \"trigon\""));
    assert!(msg("type = \"voronoi\"\nsize = -1e-3")
        .contains("`blocks.size`: must be a positive block diameter"));
    assert!(msg("type = \"voronoi\"\nsize = 1e-3\nmin_edge = 0.9").contains("`blocks.min_edge`"));
    assert!(msg("type = \"voronoi\"\nsize = 1e-3\ncolour = 1").contains("unknown field `colour`"));
    for bad in ["-0.1", "0.6", "nan"] {
        let e = msg(&format!("type = \"trigon\"\nsize = 1e-3\njitter = {bad}"));
        assert!(e.contains("`blocks.jitter`: must lie in [0, 0.5]"), "{e}");
    }
    let e = msg("type = \"voronoi\"\nsize = 1e-3\njitter = 0.2");
    assert!(
        e.contains("`blocks.jitter`: applies to type = \"trigon\" only"),
        "{e}"
    );
    assert!(parse("type = \"voronoi\"\nsize = 1e-3\njitter = 0.0").is_ok());
    // needing the specimen: larger than it, and an element size above the block size
    let big = case("ucs_specimen.geo", "type = \"voronoi\"\nsize = 0.05", 1e-2);
    let e = block_mesh(&big, big.blocks.as_ref().unwrap(), None, None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`blocks.size`") && e.contains("at least 4 are needed"),
        "{e}"
    );
    let coarse = case("ucs_specimen.geo", "type = \"voronoi\"\nsize = 5e-3", 6e-3);
    let e = block_mesh(&coarse, coarse.blocks.as_ref().unwrap(), None, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("exceeds the block size"), "{e}");
    // through the command line: `error:` and a non-zero exit, no panic
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("big.toml");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/ucs_blocks.toml"),
    )
    .unwrap()
    .replace(
        "../meshes/",
        &format!("{}/meshes/", env!("CARGO_MANIFEST_DIR")),
    )
    .replace("size = 2.5e-3 ", "size = 0.06 ");
    std::fs::write(&file, text).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_czfem"))
        .args(["check", file.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.starts_with("error:") && err.contains("at least 4"),
        "{err}"
    );
    assert!(!err.contains("panicked"));
}

/// A second interface population inside the blocks (a stronger crack population) with the existing keys:
/// `insert = "all"`, the inner law as `[interfaces] material`, and an override giving the block boundaries
/// their own law.
const INNER: &str = "[materials.inner]\nyoung = 5e9\npoisson = 0.25\n[materials.inner.cohesive]\n\
    sigma_t0 = 4e6\nc0 = 12e6\nphi_deg = 35\nGfI = 40\nGfII = 400\n\
    [interfaces]\ninsert = \"all\"\nmaterial = \"inner\"\n\
    [[interfaces.override]]\ncurve = \"block_boundaries\"\nmaterial = \"sr1\"\n";

#[test]
fn a_second_interface_material_inside_the_blocks() {
    let blocks = "type = \"voronoi\"\nsize = 8e-3\nseed = 1\nyoung_heterogeneity = { cov = 0.3, seed = 4 }\n\
                  strength_heterogeneity = { cov = 0.2, seed = 5 }";
    let c = case_with("ucs_specimen.geo", blocks, 4e-3, INNER).unwrap();
    let b = build(&c);
    let cell = cell_of_triangles(&b);
    let laced = insert_interfaces(&b.mesh, &InsertRule::All).unwrap();
    // all-edge insertion: every triangle owns its three nodes, one interface on every interior edge
    assert_eq!(laced.coords.len(), 3 * b.mesh.triangles.len());
    assert_eq!(laced.interfaces.len(), laced.interior_edges);
    let model = build_model(&c, laced).unwrap();
    // the same blocks with interfaces on block boundaries only: the reference of the boundary population,
    // per-segment strength factors included
    let bc = case("ucs_specimen.geo", blocks, 4e-3);
    let bl = insert_interfaces(&b.mesh, &InsertRule::Curves(vec![BLOCK_CURVE.into()])).unwrap();
    let bm = build_model(&bc, bl).unwrap();
    let mut boundary_law: BTreeMap<(usize, usize), (f64, f64)> = BTreeMap::new();
    for (f, law) in bm.mesh.interfaces.iter().zip(&bm.laws) {
        let InterfaceLaw::Gbk(p) = law else {
            panic!("not GBK")
        };
        let e = f.parent_edge;
        boundary_law.insert((e[0].min(e[1]), e[0].max(e[1])), (p.sigma_t0(), p.c0()));
    }
    let (mut n_boundary, mut n_inner) = (0, 0);
    for (f, law) in model.mesh.interfaces.iter().zip(&model.laws) {
        let InterfaceLaw::Gbk(p) = law else {
            panic!("not GBK")
        };
        let e = f.parent_edge;
        let key = (e[0].min(e[1]), e[0].max(e[1]));
        // the generator's cells decide independently which side of a block boundary a triangle is on
        if cell[f.triangles[0]] != cell[f.triangles[1]] {
            let (s, c0) = boundary_law[&key];
            assert_eq!(
                (p.sigma_t0(), p.c0()),
                (s, c0),
                "boundary interface {key:?}"
            );
            assert_eq!((p.gf_i(), p.gf_ii()), (20.0, 200.0));
            n_boundary += 1;
        } else {
            assert!(!boundary_law.contains_key(&key), "{key:?}");
            assert_eq!(
                (p.sigma_t0(), p.c0()),
                (4e6, 12e6),
                "inner interface {key:?}"
            );
            assert_eq!((p.gf_i(), p.gf_ii()), (40.0, 400.0));
            n_inner += 1;
        }
    }
    assert_eq!(n_boundary, bm.mesh.interfaces.len());
    assert_eq!(n_boundary + n_inner, model.mesh.interfaces.len());
    assert!(
        n_inner > n_boundary,
        "{n_inner} inner, {n_boundary} boundary"
    );
    // the boundary strengths do scatter per segment, and E per block is the same as without the inner
    // interfaces (the blocks are found through them)
    let scattered = boundary_law
        .values()
        .filter(|v| (v.0 / 2e6 - 1.0).abs() > 0.05)
        .count();
    assert!(scattered > n_boundary / 2, "{scattered} of {n_boundary}");
    assert_eq!(model.triangle_young_factor, bm.triangle_young_factor);
    let blocks_found = czfem::blocks::hetero::triangle_blocks(&model.mesh);
    for (t, &k) in blocks_found.iter().enumerate() {
        assert_eq!(
            cell[t],
            cell[blocks_found.iter().position(|&j| j == k).unwrap()]
        );
    }
    assert_eq!(
        blocks_found.iter().max().unwrap() + 1,
        b.stats.blocks,
        "one block per cell"
    );
}

#[test]
fn the_inner_material_recipe_gives_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    let check = |blocks: &str, extra: &str| {
        let file = dir.path().join("inner.toml");
        let text = case_text("ucs_specimen.geo", blocks, 8e-3, extra)
            .replace("../meshes/", &format!("{root}/meshes/"));
        std::fs::write(&file, text).unwrap();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_czfem"))
            .args(["check", file.to_str().unwrap()])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        assert!(
            !out.status.success() && err.starts_with("error:") && !err.contains("panicked"),
            "{err}"
        );
        err
    };
    let blocks = "type = \"voronoi\"\nsize = 1.6e-2\nseed = 1";
    let e = check(
        blocks,
        &INNER.replace("material = \"inner\"", "material = \"innr\""),
    );
    assert!(
        e.contains("`interfaces.material`: unknown material `innr`"),
        "{e}"
    );
    let no_law = INNER.replace("[materials.inner.cohesive]", "[materials.other.cohesive]");
    let no_law = no_law.replace(
        "[interfaces]",
        "[materials.other]\nyoung = 5e9\npoisson = 0.25\n[interfaces]",
    );
    let e = check(blocks, &no_law);
    assert!(
        e.contains("material `inner`, which has no [materials.inner.cohesive] table"),
        "{e}"
    );
    // without [blocks] there is no block-boundary curve to override
    let e = check("", INNER);
    assert!(
        e.contains("`interfaces.override[0]`")
            && e.contains("no physical curve `block_boundaries`"),
        "{e}"
    );
}
