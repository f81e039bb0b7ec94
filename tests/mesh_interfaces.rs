//! Interface insertion: invariants on the committed meshes, exact counts on structured meshes, and a
//! proptest on random perturbed, shuffled structured meshes. The checks recompute everything
//! independently (edge counts by sorting, node copies by a brute-force walk around every node).

use czfem::mesh::{
    insert_interfaces, read_msh, CurveGroup, InsertRule, LacedMesh, Mesh, PointGroup,
};
use proptest::prelude::*;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::{BTreeMap, BTreeSet, HashSet};
use std::path::PathBuf;

fn committed(name: &str) -> Mesh {
    read_msh(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(name)).unwrap()
}

fn twice_area(p: [[f64; 2]; 3]) -> f64 {
    (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1])
}

fn sorted(a: usize, b: usize) -> (usize, usize) {
    (a.min(b), a.max(b))
}

/// Edge → triangles, by sorting all triangle edges (independent of the library's hashing).
fn edge_triangles(m: &Mesh) -> BTreeMap<(usize, usize), Vec<usize>> {
    let mut all: Vec<((usize, usize), usize)> = Vec::new();
    for (t, tri) in m.triangles.iter().enumerate() {
        for k in 0..3 {
            all.push((sorted(tri[k], tri[(k + 1) % 3]), t));
        }
    }
    all.sort();
    let mut map: BTreeMap<(usize, usize), Vec<usize>> = BTreeMap::new();
    for (e, t) in all {
        map.entry(e).or_default().push(t);
    }
    map
}

/// The interior edges that must carry an interface under `rule`.
fn expected_cuts(m: &Mesh, rule: &InsertRule) -> BTreeSet<(usize, usize)> {
    let edges = edge_triangles(m);
    let interior = edges.iter().filter(|(_, t)| t.len() == 2);
    match rule {
        InsertRule::All => interior.map(|(e, _)| *e).collect(),
        InsertRule::None => BTreeSet::new(),
        InsertRule::Regions(names) => interior
            .filter(|(_, t)| {
                t.iter()
                    .all(|&t| names.contains(&m.regions[m.triangle_region[t]]))
            })
            .map(|(e, _)| *e)
            .collect(),
        InsertRule::Curves(names) => {
            let on: BTreeSet<(usize, usize)> = m
                .curves
                .iter()
                .filter(|c| names.contains(&c.name))
                .flat_map(|c| c.edges.iter().map(|e| sorted(e[0], e[1])))
                .collect();
            interior
                .map(|(e, _)| *e)
                .filter(|e| on.contains(e))
                .collect()
        }
    }
}

/// For every triangle corner, a label of its copy group, by brute force: the triangles around a node
/// are grouped by walking across shared edges (containing that node) that carry no interface.
fn expected_groups(
    m: &Mesh,
    rule: &InsertRule,
    cuts: &BTreeSet<(usize, usize)>,
) -> Vec<[usize; 3]> {
    let n = m.coords.len();
    let mut around: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (t, tri) in m.triangles.iter().enumerate() {
        for &v in tri {
            around[v].push(t);
        }
    }
    let touched: HashSet<usize> = cuts.iter().flat_map(|&(a, b)| [a, b]).collect();
    let mut label = vec![[usize::MAX; 3]; m.triangles.len()];
    let mut next = 0;
    for (v, ts) in around.iter().enumerate() {
        let mut comp = vec![usize::MAX; ts.len()];
        for s in 0..ts.len() {
            if comp[s] != usize::MAX {
                continue;
            }
            comp[s] = next;
            let mut stack = vec![s];
            while let Some(i) = stack.pop() {
                for j in 0..ts.len() {
                    if comp[j] != usize::MAX {
                        continue;
                    }
                    let joined = match rule {
                        InsertRule::All => false,
                        _ if !touched.contains(&v) => true,
                        _ => {
                            let (a, b) = (m.triangles[ts[i]], m.triangles[ts[j]]);
                            // A shared edge through v: another common node w.
                            a.iter()
                                .any(|&w| w != v && b.contains(&w) && !cuts.contains(&sorted(v, w)))
                        }
                    };
                    if joined {
                        comp[j] = next;
                        stack.push(j);
                    }
                }
            }
            next += 1;
        }
        for (s, &t) in ts.iter().enumerate() {
            let k = m.triangles[t].iter().position(|&w| w == v).unwrap();
            label[t][k] = comp[s];
        }
    }
    label
}

/// Checks every invariant of `laced = insert_interfaces(m, rule)`.
fn check(m: &Mesh, laced: &LacedMesh, rule: &InsertRule) {
    let nt = m.triangles.len();
    let nn = m.coords.len();
    assert_eq!(laced.triangles.len(), nt);
    assert_eq!(laced.triangle_region, m.triangle_region);
    assert_eq!(laced.regions, m.regions);
    assert_eq!(laced.original_nodes, nn);
    assert_eq!(laced.parent_node.len(), laced.coords.len());
    let edges = edge_triangles(m);
    let interior = edges.values().filter(|t| t.len() == 2).count();
    let boundary = edges.values().filter(|t| t.len() == 1).count();
    assert!(edges.values().all(|t| t.len() <= 2));
    assert_eq!(2 * interior + boundary, 3 * nt);
    assert_eq!(laced.interior_edges, interior);

    // Copies: same coordinates as their parent, first copy of node i is i, every copy used.
    for (c, &p) in laced.parent_node.iter().enumerate() {
        assert_eq!(laced.coords[c], m.coords[p]);
        if c < nn {
            assert_eq!(p, c);
        }
    }
    let mut used = vec![false; laced.coords.len()];
    for (t, tri) in laced.triangles.iter().enumerate() {
        for k in 0..3 {
            assert_eq!(laced.parent_node[tri[k]], m.triangles[t][k]);
            used[tri[k]] = true;
        }
        assert!(
            twice_area(tri.map(|c| laced.coords[c])) > 0.0,
            "triangle {t}"
        );
    }
    assert!(used.iter().all(|&u| u));

    // Copies group exactly as the brute-force walk says.
    let cuts = expected_cuts(m, rule);
    let groups = expected_groups(m, rule, &cuts);
    let mut pairs: BTreeMap<usize, usize> = BTreeMap::new();
    for (t, (tri, group)) in laced.triangles.iter().zip(&groups).enumerate() {
        for k in 0..3 {
            let (c, g) = (tri[k], group[k]);
            assert_eq!(*pairs.entry(g).or_insert(c), c, "corner ({t}, {k}) copy");
        }
    }
    assert_eq!(pairs.len(), laced.coords.len(), "one copy per group");

    // Interfaces: exactly the expected edges, oriented, with matching copies.
    let got: BTreeSet<(usize, usize)> = laced
        .interfaces
        .iter()
        .map(|i| sorted(i.parent_edge[0], i.parent_edge[1]))
        .collect();
    assert_eq!(got.len(), laced.interfaces.len(), "one interface per edge");
    assert_eq!(got, cuts);
    for i in &laced.interfaces {
        let [a, b] = i.triangles;
        assert!(a < b);
        let [a1, a2, b1, b2] = i.nodes;
        let (ta, tb) = (laced.triangles[a], laced.triangles[b]);
        let la = i.local_edges[0] as usize;
        let lb = i.local_edges[1] as usize;
        assert_eq!(
            [ta[la], ta[(la + 1) % 3]],
            [a1, a2],
            "a1 → a2 counter-clockwise in A"
        );
        assert_eq!([tb[(lb + 1) % 3], tb[lb]], [b1, b2]);
        assert_eq!(laced.parent_node[a1], laced.parent_node[b1]);
        assert_eq!(laced.parent_node[a2], laced.parent_node[b2]);
        assert_eq!(laced.coords[a1], laced.coords[b1]);
        assert_eq!(laced.coords[a2], laced.coords[b2]);
        assert_eq!(
            i.parent_edge,
            [laced.parent_node[a1], laced.parent_node[a2]]
        );
        let (p1, p2) = (laced.coords[a1], laced.coords[a2]);
        let n = [p2[1] - p1[1], -(p2[0] - p1[0])];
        let mid = [(p1[0] + p2[0]) / 2.0, (p1[1] + p2[1]) / 2.0];
        let side = |t: [usize; 3]| {
            let c = t.map(|v| laced.coords[v]);
            let g = [
                (c[0][0] + c[1][0] + c[2][0]) / 3.0,
                (c[0][1] + c[1][1] + c[2][1]) / 3.0,
            ];
            (g[0] - mid[0]) * n[0] + (g[1] - mid[1]) * n[1]
        };
        assert!(side(tb) > 0.0, "centroid of B on the +n side");
        assert!(side(ta) < 0.0, "centroid of A on the −n side");
    }

    // Boundary groups: all copies of their nodes; curve edges are edges of one triangle.
    assert_eq!(laced.boundary.len(), m.curves.len() + m.points.len());
    let copies = |originals: BTreeSet<usize>| -> Vec<usize> {
        (0..laced.coords.len())
            .filter(|&c| originals.contains(&laced.parent_node[c]))
            .collect()
    };
    for c in &m.curves {
        let g = laced.group(&c.name).unwrap();
        assert!(g.is_curve);
        assert_eq!(g.nodes, copies(c.edges.iter().flatten().copied().collect()));
        assert_eq!(g.edges.len(), c.edges.len());
        for (e, o) in g.edges.iter().zip(&c.edges) {
            assert_eq!([laced.parent_node[e[0]], laced.parent_node[e[1]]], *o);
            let owner = edges[&sorted(o[0], o[1])][0];
            let t = laced.triangles[owner];
            assert!(
                t.contains(&e[0]) && t.contains(&e[1]),
                "segment {o:?} of {}",
                c.name
            );
        }
    }
    for p in &m.points {
        let g = laced.group(&p.name).unwrap();
        assert!(!g.is_curve && g.edges.is_empty());
        assert_eq!(g.nodes, copies(p.nodes.iter().copied().collect()));
    }

    match rule {
        InsertRule::All => {
            assert_eq!(laced.coords.len(), 3 * nt);
            assert_eq!(laced.interfaces.len(), interior);
            assert_eq!(2 * laced.interfaces.len(), 3 * nt - boundary);
        }
        InsertRule::None => {
            assert_eq!(laced.coords, m.coords);
            assert_eq!(laced.triangles, m.triangles);
            assert!(laced.interfaces.is_empty());
        }
        _ => {}
    }
}

fn laced(m: &Mesh, rule: &InsertRule) -> LacedMesh {
    let l = insert_interfaces(m, rule).unwrap();
    check(m, &l, rule);
    l
}

/// An `nx × ny` grid on [0, nx·dx] × [0, ny·dy], each cell split by a diagonal. Regions: "left" (x < half)
/// and "right"; curves "bottom", "top", "left_face", "right_face", the vertical line "mid" (if nx is even)
/// and "crack" (the lower half of "mid", if ny is even too); points "origin" and "centre" (if both even).
fn grid(nx: usize, ny: usize, rng: Option<&mut ChaCha8Rng>) -> Mesh {
    let id = |i: usize, j: usize| j * (nx + 1) + i;
    let mut coords: Vec<[f64; 2]> = (0..=ny)
        .flat_map(|j| (0..=nx).map(move |i| [i as f64, j as f64]))
        .collect();
    let mut triangles = Vec::new();
    let mut triangle_region = Vec::new();
    let mut flips = vec![false; nx * ny];
    if let Some(r) = rng {
        for f in &mut flips {
            *f = r.gen_bool(0.5);
        }
        // Perturb interior nodes by up to 0.1 cells per coordinate: every triangle stays positive.
        for j in 1..ny {
            for i in 1..nx {
                let p = &mut coords[id(i, j)];
                p[0] += r.gen_range(-0.1..0.1);
                p[1] += r.gen_range(-0.1..0.1);
            }
        }
    }
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            let region = usize::from(2 * i >= nx);
            let pair = if flips[j * nx + i] {
                [[a, b, d], [b, c, d]]
            } else {
                [[a, b, c], [a, c, d]]
            };
            for t in pair {
                triangles.push(t);
                triangle_region.push(region);
            }
        }
    }
    let mut curves = vec![
        CurveGroup {
            name: "bottom".into(),
            edges: (0..nx).map(|i| [id(i, 0), id(i + 1, 0)]).collect(),
        },
        CurveGroup {
            name: "top".into(),
            edges: (0..nx).map(|i| [id(i + 1, ny), id(i, ny)]).collect(),
        },
        CurveGroup {
            name: "left_face".into(),
            edges: (0..ny).map(|j| [id(0, j + 1), id(0, j)]).collect(),
        },
        CurveGroup {
            name: "right_face".into(),
            edges: (0..ny).map(|j| [id(nx, j), id(nx, j + 1)]).collect(),
        },
    ];
    let mut points = vec![PointGroup {
        name: "origin".into(),
        nodes: vec![id(0, 0)],
    }];
    if nx % 2 == 0 {
        let h = nx / 2;
        // Straighten the mid line so that it stays a line of the grid.
        for j in 0..=ny {
            coords[id(h, j)][0] = h as f64;
        }
        curves.push(CurveGroup {
            name: "mid".into(),
            edges: (0..ny).map(|j| [id(h, j), id(h, j + 1)]).collect(),
        });
        if ny % 2 == 0 {
            curves.push(CurveGroup {
                name: "crack".into(),
                edges: (0..ny / 2).map(|j| [id(h, j), id(h, j + 1)]).collect(),
            });
            points.push(PointGroup {
                name: "centre".into(),
                nodes: vec![id(h, ny / 2)],
            });
        }
    }
    Mesh {
        coords,
        triangles,
        triangle_region,
        regions: vec!["left".into(), "right".into()],
        curves,
        points,
    }
}

/// Renumbers nodes and triangles randomly and rotates the corners of each triangle (orientation kept).
fn shuffle(m: &Mesh, rng: &mut ChaCha8Rng) -> Mesh {
    let mut perm: Vec<usize> = (0..m.coords.len()).collect();
    perm.shuffle(rng);
    let mut coords = vec![[0.0; 2]; m.coords.len()];
    for (old, &new) in perm.iter().enumerate() {
        coords[new] = m.coords[old];
    }
    let mut order: Vec<usize> = (0..m.triangles.len()).collect();
    order.shuffle(rng);
    let triangles = order
        .iter()
        .map(|&t| {
            let mut tri = m.triangles[t].map(|v| perm[v]);
            tri.rotate_left(rng.gen_range(0..3));
            tri
        })
        .collect();
    Mesh {
        coords,
        triangles,
        triangle_region: order.iter().map(|&t| m.triangle_region[t]).collect(),
        regions: m.regions.clone(),
        curves: m
            .curves
            .iter()
            .map(|c| CurveGroup {
                name: c.name.clone(),
                edges: c.edges.iter().map(|e| e.map(|v| perm[v])).collect(),
            })
            .collect(),
        points: m
            .points
            .iter()
            .map(|p| PointGroup {
                name: p.name.clone(),
                nodes: p.nodes.iter().map(|&v| perm[v]).collect(),
            })
            .collect(),
    }
}

fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

#[test]
fn structured_square_counts() {
    for n in [1, 2, 3, 4, 8, 10] {
        let m = grid(n, n, None);
        let t = 2 * n * n;
        let all = laced(&m, &InsertRule::All);
        assert_eq!(all.triangles.len(), t);
        assert_eq!(all.interior_edges, 3 * n * n - 2 * n, "n = {n}");
        assert_eq!(all.interfaces.len(), 3 * n * n - 2 * n);
        assert_eq!(all.coords.len(), 6 * n * n);
        assert_eq!(all.original_nodes, (n + 1) * (n + 1));
        assert_eq!(all.group("bottom").unwrap().edges.len(), n);
        let none = laced(&m, &InsertRule::None);
        assert_eq!(none.coords.len(), (n + 1) * (n + 1));
        if n % 2 == 0 {
            let mid = laced(&m, &InsertRule::Curves(names(&["mid"])));
            assert_eq!(mid.interfaces.len(), n);
            assert_eq!(mid.coords.len(), (n + 1) * (n + 1) + n + 1);
            assert_eq!(mid.group("mid").unwrap().nodes.len(), 2 * (n + 1));
            let crack = laced(&m, &InsertRule::Curves(names(&["crack"])));
            assert_eq!(crack.interfaces.len(), n / 2);
            // The tip (the centre) is not duplicated.
            assert_eq!(crack.coords.len(), (n + 1) * (n + 1) + n / 2);
            assert_eq!(crack.group("centre").unwrap().nodes.len(), 1);
            assert_eq!(crack.group("crack").unwrap().nodes.len(), 2 * (n / 2) + 1);
            // Interfaces inside the left half only: an (n/2) × n block.
            let left = laced(&m, &InsertRule::Regions(names(&["left"])));
            let (a, b) = (n / 2, n);
            assert_eq!(left.interfaces.len(), 3 * a * b - a - b);
            let both = laced(&m, &InsertRule::Regions(names(&["left", "right"])));
            assert_eq!(both.interfaces.len(), all.interfaces.len());
            assert_eq!(both.coords.len(), all.coords.len());
        }
    }
}

#[test]
fn brazilian_disc_invariants() {
    let m = committed("meshes/brazilian_disc.msh");
    let all = laced(&m, &InsertRule::All);
    assert_eq!(all.coords.len(), 3 * m.triangles.len());
    // Euler for a disc (one boundary loop): V − E + F = 1.
    let e = all.interior_edges + (3 * m.triangles.len() - 2 * all.interior_edges);
    assert_eq!(m.coords.len() + m.triangles.len(), e + 1);
    laced(&m, &InsertRule::None);
    let rock = laced(&m, &InsertRule::Regions(names(&["rock"])));
    assert_eq!(rock.interfaces.len(), all.interfaces.len());
    // A loaded arc has one copy per triangle corner on it.
    let arc: HashSet<usize> = m
        .curves
        .iter()
        .find(|c| c.name == "top_jaw")
        .unwrap()
        .edges
        .iter()
        .flatten()
        .copied()
        .collect();
    let corners = m
        .triangles
        .iter()
        .flatten()
        .filter(|v| arc.contains(v))
        .count();
    assert_eq!(all.group("top_jaw").unwrap().nodes.len(), corners);
    assert!(corners > 2 * arc.len());
}

#[test]
fn ucs_specimen_invariants() {
    let m = committed("meshes/ucs_specimen.msh");
    let all = laced(&m, &InsertRule::All);
    let boundary = 3 * m.triangles.len() - 2 * all.interior_edges;
    // The boundary is the rectangle perimeter: its segments are the four curves.
    let sides: usize = ["bottom", "top", "left", "right"]
        .iter()
        .map(|g| all.group(g).unwrap().edges.len())
        .sum();
    assert_eq!(boundary, sides);
    laced(&m, &InsertRule::None);
    // The "top" platen curve as a (boundary) crack path: no interface.
    let top = laced(&m, &InsertRule::Curves(names(&["top"])));
    assert!(top.interfaces.is_empty());
}

#[test]
fn single_interface_curves_rule() {
    for (file, n) in [
        ("meshes/single_interface.msh", 1),
        ("tests/data/single_interface_h0.5.msh", 2),
        ("tests/data/single_interface_h0.25.msh", 4),
    ] {
        let m = committed(file);
        assert_eq!(m.triangles.len(), 4 * n * n);
        let l = laced(&m, &InsertRule::Curves(names(&["interface"])));
        assert_eq!(l.interfaces.len(), n, "{file}");
        assert_eq!(
            l.group("interface").unwrap().nodes.len(),
            2 * (n + 1),
            "{file}"
        );
        assert_eq!(l.coords.len(), m.coords.len() + n + 1);
        for i in &l.interfaces {
            // Side A is the left block (its triangles come first), normal +x.
            assert_eq!(l.regions[l.triangle_region[i.triangles[0]]], "left_block");
            let (p1, p2) = (l.coords[i.nodes[0]], l.coords[i.nodes[1]]);
            assert!(
                p1[0] == 1.0 && p2[0] == 1.0 && p2[1] > p1[1],
                "a1 → a2 runs up: n = +x"
            );
        }
        // Interfaces inside the left block only: the interface line stays continuous.
        let left = laced(&m, &InsertRule::Regions(names(&["left_block"])));
        assert_eq!(left.interfaces.len(), 3 * n * n - 2 * n);
        laced(&m, &InsertRule::All);
        laced(
            &m,
            &InsertRule::Regions(names(&["left_block", "right_block"])),
        );
    }
}

#[test]
fn shuffled_grid_all_rules() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let m = grid(6, 4, Some(&mut rng));
    let s = shuffle(&m, &mut rng);
    for rule in [
        InsertRule::All,
        InsertRule::None,
        InsertRule::Regions(names(&["right"])),
        InsertRule::Curves(names(&["mid"])),
        InsertRule::Curves(names(&["crack", "bottom"])),
    ] {
        let a = laced(&m, &rule);
        let b = laced(&s, &rule);
        assert_eq!(a.coords.len(), b.coords.len(), "{rule:?}");
        assert_eq!(a.interfaces.len(), b.interfaces.len(), "{rule:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn invariants_on_random_meshes(nx in 1usize..9, ny in 1usize..9, seed in any::<u64>(), pick in 0usize..6) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let m = shuffle(&grid(nx, ny, Some(&mut rng)), &mut rng);
        let curve_names: Vec<String> = m.curves.iter().map(|c| c.name.clone()).collect();
        let random_curves: Vec<String> = curve_names
            .iter()
            .filter(|_| rng.gen_bool(0.5))
            .cloned()
            .collect();
        let rule = match pick {
            0 => InsertRule::All,
            1 => InsertRule::None,
            2 => InsertRule::Regions(names(&["left"])),
            3 => InsertRule::Regions(names(&["right", "left"])),
            4 => InsertRule::Curves(random_curves),
            _ => InsertRule::Curves(curve_names.iter().filter(|n| *n == "mid" || *n == "crack").cloned().collect()),
        };
        let l = insert_interfaces(&m, &rule).unwrap();
        check(&m, &l, &rule);
    }
}
