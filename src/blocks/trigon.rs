//! Trigon blocks: gmsh's triangulation of the specimen at the block size, its vertices then moved by a
//! seeded jitter so that `[blocks] seed` gives other blocks on any specimen (gmsh's near-regular
//! triangulation of a rectangle does not change with its own seed).
//!
//! The jitter visits the triangulation's vertices in index order, with a ChaCha8 generator seeded by the
//! block seed: an interior vertex moves to a point drawn uniformly in the disc of radius `amplitude` around
//! it, a vertex on a straight stretch of the outline (its two boundary neighbours collinear with it) along
//! that stretch by a uniform distance in `[-amplitude, amplitude]`; corners, vertices on curved stretches
//! and the specimen's physical points and curve ends stay. A move is kept only if every triangle at the
//! vertex stays counter-clockwise with its smallest altitude at least `min_len` (or at least its smallest
//! altitude before the move, if that was below `min_len` already): no block inverts, and no block edge
//! (an altitude is never longer than the edges beside it) becomes shorter than `min_len`. A rejected draw is
//! retried up to [`ATTEMPTS`] times, then the vertex stays. Plain `f64` arithmetic in a fixed order: the
//! same seed gives the same blocks on any machine.

use super::geom::{dist, Pt};
use crate::mesh::gmsh::{mesh_geo_limited, GmshLimits};
use crate::mesh::{Mesh, MeshError};
use rand::{Rng, SeedableRng};
use std::collections::BTreeMap;

/// Draws per vertex before it is left where it is.
pub const ATTEMPTS: usize = 8;

/// What the jitter did.
#[derive(Clone, Debug, PartialEq)]
pub struct Jitter {
    /// The moved vertex coordinates (every vertex of the triangulation, moved or not).
    pub coords: Vec<Pt>,
    /// Interior vertices and boundary vertices moved.
    pub interior_moved: usize,
    pub boundary_moved: usize,
    /// Vertices that no draw could move (every attempt rejected).
    pub kept: usize,
}

/// Smallest altitude of the triangle `a b c`, signed: negative if it is clockwise, 0 if degenerate.
pub fn min_altitude(a: Pt, b: Pt, c: Pt) -> f64 {
    let twice_area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    let longest = dist(a, b).max(dist(b, c)).max(dist(c, a));
    if longest > 0.0 {
        twice_area / longest
    } else {
        0.0
    }
}

/// How a vertex may move.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Freedom {
    Fixed,
    Interior,
    /// Along the straight outline between these two boundary neighbours.
    Slide(usize, usize),
}

/// The freedom of every vertex: interior if it lies on no boundary edge, sliding if its two boundary
/// neighbours are collinear with it (relative cross product below 1e-9) and it is not within `tol` of a
/// `pinned` point, fixed otherwise (and fixed if it is in no triangle).
fn freedoms(tri: &Mesh, pinned: &[Pt], tol: f64) -> Vec<Freedom> {
    let n = tri.coords.len();
    let mut count: BTreeMap<(usize, usize), u32> = BTreeMap::new();
    let mut used = vec![false; n];
    for t in &tri.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            used[a] = true;
        }
    }
    let mut nbrs: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (&(a, b), &c) in &count {
        if c == 1 {
            nbrs[a].push(b);
            nbrs[b].push(a);
        }
    }
    (0..n)
        .map(|v| {
            if !used[v] {
                return Freedom::Fixed;
            }
            match nbrs[v][..] {
                [] => Freedom::Interior,
                [p, q] => {
                    let (x, a, b) = (tri.coords[v], tri.coords[p], tri.coords[q]);
                    let cross = (a[0] - x[0]) * (b[1] - x[1]) - (a[1] - x[1]) * (b[0] - x[0]);
                    let straight = cross.abs() <= 1e-9 * dist(a, x) * dist(b, x);
                    let pin = pinned.iter().any(|&z| dist(z, x) <= tol);
                    if straight && !pin {
                        Freedom::Slide(p, q)
                    } else {
                        Freedom::Fixed
                    }
                }
                _ => Freedom::Fixed,
            }
        })
        .collect()
}

/// A point drawn uniformly in the unit disc by rejection from the square [-1, 1)²: only additions and
/// products, which IEEE arithmetic rounds the same on every machine (a polar draw would need `sin` and
/// `cos`, whose last bit differs between maths libraries).
fn in_unit_disc(rng: &mut impl Rng) -> Pt {
    loop {
        let (u, v) = (rng.gen_range(-1.0f64..1.0), rng.gen_range(-1.0f64..1.0));
        if u * u + v * v < 1.0 {
            return [u, v];
        }
    }
}

/// The smallest signed altitude of the triangles `tris` with vertex `v` at `at`.
fn star_quality(tri: &Mesh, coords: &[Pt], tris: &[usize], v: usize, at: Pt) -> f64 {
    tris.iter()
        .map(|&t| {
            let p = tri.triangles[t].map(|k| if k == v { at } else { coords[k] });
            min_altitude(p[0], p[1], p[2])
        })
        .fold(f64::INFINITY, f64::min)
}

/// The seeded jitter of the triangulation `tri` (module doc): `amplitude` and `min_len` in m, `pinned` the
/// boundary points that must stay (matched to within `tol`).
pub fn jitter(
    tri: &Mesh,
    pinned: &[Pt],
    tol: f64,
    amplitude: f64,
    min_len: f64,
    seed: u64,
) -> Jitter {
    let mut out = Jitter {
        coords: tri.coords.clone(),
        interior_moved: 0,
        boundary_moved: 0,
        kept: 0,
    };
    if amplitude <= 0.0 {
        return out;
    }
    let mut star: Vec<Vec<usize>> = vec![Vec::new(); tri.coords.len()];
    for (i, t) in tri.triangles.iter().enumerate() {
        for &v in t {
            star[v].push(i);
        }
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    for (v, freedom) in freedoms(tri, pinned, tol).into_iter().enumerate() {
        if freedom == Freedom::Fixed {
            continue;
        }
        let x = out.coords[v];
        let bound = min_len.min(star_quality(tri, &out.coords, &star[v], v, x));
        let mut moved = false;
        for _ in 0..ATTEMPTS {
            let at = match freedom {
                Freedom::Interior => {
                    let [u, v] = in_unit_disc(&mut rng);
                    [x[0] + amplitude * u, x[1] + amplitude * v]
                }
                Freedom::Slide(p, q) => {
                    // on the line through the neighbours as a + s (b − a): a side parallel to an axis
                    // keeps its coordinate exactly
                    let (a, b) = (out.coords[p], out.coords[q]);
                    let len = dist(a, b);
                    let s0 = ((x[0] - a[0]) * (b[0] - a[0]) + (x[1] - a[1]) * (b[1] - a[1]))
                        / (len * len);
                    let s = s0 + amplitude * rng.gen_range(-1.0..1.0) / len;
                    [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]
                }
                Freedom::Fixed => unreachable!("fixed vertices are skipped"),
            };
            let q = star_quality(tri, &out.coords, &star[v], v, at);
            if q > 0.0 && q >= bound {
                out.coords[v] = at;
                moved = true;
                break;
            }
        }
        match (moved, freedom) {
            (false, _) => out.kept += 1,
            (true, Freedom::Interior) => out.interior_moved += 1,
            (true, _) => out.boundary_moved += 1,
        }
    }
    out
}

/// gmsh's triangulation of the specimen `geo` with about `n` triangles (mean area π d²/4), gmsh seed
/// `seed`: an equilateral side of d √(π/√3) to start with, then the side rescaled by the square root of the
/// count ratio (gmsh's triangles come out smaller than equilateral ones of its size), at most three times,
/// until the count is within 5 %.
pub fn calibrated_triangulation(
    geo: &std::path::Path,
    d: f64,
    n: usize,
    seed: u64,
    limits: &GmshLimits,
) -> Result<Mesh, MeshError> {
    let mut side = d * (std::f64::consts::PI / 3f64.sqrt()).sqrt();
    let mut tri = mesh_geo_limited(geo, Some(side), Some(seed), limits)?;
    for _ in 0..3 {
        let ratio = tri.triangles.len() as f64 / n as f64;
        if (ratio - 1.0).abs() <= 0.05 {
            break;
        }
        side *= ratio.sqrt();
        tri = mesh_geo_limited(geo, Some(side), Some(seed), limits)?;
    }
    Ok(tri)
}

/// The interior edges of a triangulation (edges of two triangles) and the points they use, from the
/// vertex coordinates `coords`.
pub fn interior_edges(tri: &Mesh, coords: &[Pt]) -> (Vec<Pt>, Vec<(usize, usize)>) {
    let mut uses: BTreeMap<(usize, usize), u8> = BTreeMap::new();
    for t in &tri.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *uses.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    let mut index: BTreeMap<usize, usize> = BTreeMap::new();
    let mut pts = Vec::new();
    let mut edges = Vec::new();
    for (&(a, b), &n) in &uses {
        if n != 2 {
            continue;
        }
        let mut id = |v: usize| {
            *index.entry(v).or_insert_with(|| {
                pts.push(coords[v]);
                pts.len() - 1
            })
        };
        let (ia, ib) = (id(a), id(b));
        edges.push((ia, ib));
    }
    (pts, edges)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A structured triangulation of the unit square, `n × n` cells each cut along a diagonal.
    fn grid(n: usize) -> Mesh {
        let mut coords = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                coords.push([i as f64 / n as f64, j as f64 / n as f64]);
            }
        }
        let id = |i: usize, j: usize| j * (n + 1) + i;
        let mut triangles = Vec::new();
        for j in 0..n {
            for i in 0..n {
                triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        Mesh {
            coords,
            triangle_region: vec![0; triangles.len()],
            triangles,
            regions: vec!["rock".into()],
            curves: vec![],
            points: vec![],
        }
    }

    #[test]
    fn draws_in_the_unit_disc_are_uniform() {
        // uniform in the disc: E[r²] = 1/2, E[u] = E[v] = 0, a quarter in each quadrant; 200 000 draws give
        // standard errors of 6.5e-4 (r²), 1.1e-3 (u, v) and 9.7e-4 (quadrant shares): 5 of them allowed
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let n = 200_000;
        let (mut r2, mut su, mut sv, mut first) = (0.0, 0.0, 0.0, 0usize);
        for _ in 0..n {
            let [u, v] = in_unit_disc(&mut rng);
            assert!(u * u + v * v < 1.0);
            r2 += u * u + v * v;
            su += u;
            sv += v;
            first += usize::from(u > 0.0 && v > 0.0);
        }
        let nf = n as f64;
        assert!((r2 / nf - 0.5).abs() < 5.0 * 6.5e-4, "{}", r2 / nf);
        assert!((su / nf).abs() < 5.0 * 1.1e-3 && (sv / nf).abs() < 5.0 * 1.1e-3);
        assert!((first as f64 / nf - 0.25).abs() < 5.0 * 9.7e-4, "{first}");
    }

    #[test]
    fn altitude_of_right_triangle_and_orientation() {
        // legs 3 and 4, hypotenuse 5: smallest altitude 12/5
        let h = min_altitude([0.0, 0.0], [4.0, 0.0], [0.0, 3.0]);
        assert!((h - 2.4).abs() < 1e-15, "{h}");
        assert!((min_altitude([0.0, 0.0], [0.0, 3.0], [4.0, 0.0]) + 2.4).abs() < 1e-15);
        assert_eq!(min_altitude([0.0, 0.0], [1.0, 0.0], [2.0, 0.0]), 0.0);
    }

    #[test]
    fn jitter_keeps_the_square_valid_and_depends_on_the_seed() {
        let tri = grid(8);
        let pinned = [[0.5, 0.0]];
        let h = 1.0 / 8.0;
        let a = jitter(&tri, &pinned, 1e-12, 0.3 * h, 0.15 * h, 1);
        assert_eq!(a, jitter(&tri, &pinned, 1e-12, 0.3 * h, 0.15 * h, 1));
        let b = jitter(&tri, &pinned, 1e-12, 0.3 * h, 0.15 * h, 2);
        assert_ne!(a.coords, b.coords);
        // 49 interior vertices, 4 × 7 − 1 sliding boundary vertices
        assert_eq!(a.interior_moved + a.boundary_moved + a.kept, 49 + 27);
        assert!(a.interior_moved > 40 && a.boundary_moved > 20, "{a:?}");
        let mut area = 0.0;
        for t in &tri.triangles {
            let p = t.map(|k| a.coords[k]);
            assert!(min_altitude(p[0], p[1], p[2]) >= 0.15 * h);
            area += 0.5
                * ((p[1][0] - p[0][0]) * (p[2][1] - p[0][1])
                    - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]));
        }
        assert!((area - 1.0).abs() < 1e-12, "{area}");
        for (k, (p, q)) in tri.coords.iter().zip(&a.coords).enumerate() {
            let on = |c: f64| c == 0.0 || c == 1.0;
            // boundary vertices stay on their side exactly, corners and the pinned point stay put
            if on(p[0]) && on(p[1]) || *p == pinned[0] {
                assert_eq!(p, q, "vertex {k}");
            } else if on(p[0]) {
                assert_eq!(p[0], q[0], "vertex {k}");
            } else if on(p[1]) {
                assert_eq!(p[1], q[1], "vertex {k}");
            }
            assert!(dist(*p, *q) <= 0.3 * h * (1.0 + 1e-12));
        }
        assert_eq!(
            jitter(&tri, &pinned, 1e-12, 0.0, 0.15 * h, 1).coords,
            tri.coords
        );
    }

    #[test]
    fn a_large_jitter_is_held_back_by_the_altitude_bound() {
        let tri = grid(6);
        let h = 1.0 / 6.0;
        let j = jitter(&tri, &[], 1e-12, 2.0 * h, 0.3 * h, 5);
        assert!(j.kept > 0, "{j:?}");
        for t in &tri.triangles {
            let p = t.map(|k| j.coords[k]);
            assert!(min_altitude(p[0], p[1], p[2]) >= 0.3 * h);
        }
    }
}
