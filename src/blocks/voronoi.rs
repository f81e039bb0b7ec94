//! Voronoi blocks: Poisson-disk seeds in the specimen, Lloyd relaxation towards a centroidal tessellation,
//! the cells (intersections of bisector half-planes, in a box around the specimen), welded into one planar
//! graph, and that graph regularised so that no block edge is degenerately short.
//!
//! Everything is plain `f64` arithmetic in a fixed order with a seeded ChaCha generator: the same seed gives
//! the same cells on any machine (no hash-map order, no parallel reduction).

use super::geom::{
    clip_half_plane, clip_to_convex, contains, dist, polygon_area, polygon_centroid,
    polygon_distance, Pt,
};
use super::specimen::Specimen;
use rand::{Rng, SeedableRng};

/// A planar graph of blocks: shared vertices and, for every block, its vertex loop (counter-clockwise).
#[derive(Clone, Debug, PartialEq)]
pub struct Cells {
    pub vertices: Vec<Pt>,
    pub cells: Vec<Vec<usize>>,
    /// The generating points, one per cell.
    pub seeds: Vec<Pt>,
    /// Block edges collapsed for being shorter than the minimum edge.
    pub collapsed_edges: usize,
    /// Vertices moved off the specimen boundary.
    pub moved_vertices: usize,
}

impl Cells {
    /// Vertex coordinates of cell `c`.
    pub fn polygon(&self, c: usize) -> Vec<Pt> {
        self.cells[c].iter().map(|&v| self.vertices[v]).collect()
    }

    /// Every edge once, as `(lo, hi)` vertex pairs, sorted.
    pub fn edges(&self) -> Vec<(usize, usize)> {
        let mut e: Vec<(usize, usize)> = self
            .cells
            .iter()
            .flat_map(|c| (0..c.len()).map(move |i| (c[i], c[(i + 1) % c.len()])))
            .map(|(a, b)| (a.min(b), a.max(b)))
            .collect();
        e.sort_unstable();
        e.dedup();
        e
    }
}

/// Number of blocks of mean diameter `d` in area `area`: `area / (π d² / 4)`, rounded.
pub fn block_count(area: f64, d: f64) -> usize {
    (area / (std::f64::consts::PI * d * d / 4.0)).round() as usize
}

/// `n` Poisson-disk points inside the outline: uniform darts, each kept if it is at least `r` from all kept
/// ones. Errors if `n` points do not fit after `200 n` darts.
pub fn poisson_disk(spec: &Specimen, n: usize, r: f64, seed: u64) -> Result<Vec<Pt>, String> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let [x0, y0, x1, y1] = spec.bbox;
    let cols = ((x1 - x0) / r).ceil().max(1.0) as usize;
    let rows = ((y1 - y0) / r).ceil().max(1.0) as usize;
    let mut grid: Vec<Vec<usize>> = vec![Vec::new(); cols * rows];
    let cell = |p: Pt| {
        let i = (((p[0] - x0) / r) as usize).min(cols - 1);
        let j = (((p[1] - y0) / r) as usize).min(rows - 1);
        (i, j)
    };
    let mut pts: Vec<Pt> = Vec::with_capacity(n);
    let mut darts = 0usize;
    while pts.len() < n {
        darts += 1;
        if darts > 200 * n.max(1) {
            return Err(format!(
                "only {} of {n} Poisson-disk seeds fit at spacing {r:.3e} m",
                pts.len()
            ));
        }
        let p = [rng.gen_range(x0..x1), rng.gen_range(y0..y1)];
        if !contains(&spec.outline, p) {
            continue;
        }
        let (i, j) = cell(p);
        let near = (i.saturating_sub(1)..=(i + 1).min(cols - 1))
            .flat_map(|a| (j.saturating_sub(1)..=(j + 1).min(rows - 1)).map(move |b| b * cols + a))
            .any(|g| grid[g].iter().any(|&k| dist(pts[k], p) < r));
        if !near {
            grid[j * cols + i].push(pts.len());
            pts.push(p);
        }
    }
    Ok(pts)
}

/// The Voronoi cell of every seed inside `frame` (a convex counter-clockwise polygon containing the seeds):
/// the frame clipped by the bisector half-plane of every nearer seed. Seeds are visited ring by ring of a
/// uniform grid; once the rings done cover twice the cell's radius, no further seed can cut the cell.
pub fn voronoi_cells(seeds: &[Pt], frame: &[Pt]) -> Vec<Vec<Pt>> {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [-f64::INFINITY; 2]);
    for p in seeds {
        for c in 0..2 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(f64::MIN_POSITIVE);
    let step = span / (seeds.len() as f64).sqrt().max(1.0);
    let cols = ((hi[0] - lo[0]) / step) as usize + 1;
    let rows = ((hi[1] - lo[1]) / step) as usize + 1;
    let mut grid: Vec<Vec<usize>> = vec![Vec::new(); cols * rows];
    let at = |p: Pt| {
        let i = (((p[0] - lo[0]) / step) as usize).min(cols - 1);
        let j = (((p[1] - lo[1]) / step) as usize).min(rows - 1);
        (i as i64, j as i64)
    };
    for (k, &p) in seeds.iter().enumerate() {
        let (i, j) = at(p);
        grid[j as usize * cols + i as usize].push(k);
    }
    seeds
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            let mut cell = frame.to_vec();
            let (ci, cj) = at(p);
            for ring in 0i64.. {
                let reach = cell.iter().map(|&v| dist(v, p)).fold(0.0, f64::max);
                // every seed within (ring − 1) · step has been used
                if (ring - 1) as f64 * step > 2.0 * reach || ring as usize > cols + rows {
                    break;
                }
                for gj in cj - ring..=cj + ring {
                    for gi in ci - ring..=ci + ring {
                        let on_ring = (gi - ci).abs() == ring || (gj - cj).abs() == ring;
                        if !on_ring || gi < 0 || gj < 0 || gi >= cols as i64 || gj >= rows as i64 {
                            continue;
                        }
                        for &j in &grid[gj as usize * cols + gi as usize] {
                            if j == i {
                                continue;
                            }
                            let q = seeds[j];
                            let n = [q[0] - p[0], q[1] - p[1]];
                            let c = 0.5 * (n[0] * (p[0] + q[0]) + n[1] * (p[1] + q[1]));
                            cell = clip_half_plane(&cell, n, c);
                        }
                    }
                }
            }
            cell
        })
        .collect()
}

/// The box around the specimen in which cells are built (the specimen's bounding box grown by `margin`).
pub fn frame(spec: &Specimen, margin: f64) -> Vec<Pt> {
    let [x0, y0, x1, y1] = spec.bbox;
    vec![
        [x0 - margin, y0 - margin],
        [x1 + margin, y0 - margin],
        [x1 + margin, y1 + margin],
        [x0 - margin, y1 + margin],
    ]
}

/// `iterations` Lloyd steps: every seed moves to the centroid of its cell clipped to the specimen.
pub fn lloyd(spec: &Specimen, seeds: &mut [Pt], frame: &[Pt], iterations: usize) {
    for _ in 0..iterations {
        let cells = voronoi_cells(seeds, frame);
        for (s, cell) in seeds.iter_mut().zip(&cells) {
            // the (possibly non-convex) specimen clipped to the convex cell
            let part = clip_to_convex(&spec.outline, cell);
            if part.len() >= 3 && polygon_area(&part) > 0.0 {
                *s = polygon_centroid(&part);
            }
        }
    }
}

/// Welds the separately computed cells into one graph: vertices closer than `tol` become one.
pub fn weld(cells: &[Vec<Pt>], seeds: &[Pt], tol: f64) -> Cells {
    let all: Vec<Pt> = cells.iter().flatten().copied().collect();
    let mut order: Vec<usize> = (0..all.len()).collect();
    order.sort_by(|&a, &b| all[a][0].total_cmp(&all[b][0]).then(a.cmp(&b)));
    let mut rep: Vec<usize> = (0..all.len()).collect();
    for (k, &a) in order.iter().enumerate() {
        if rep[a] != a {
            continue;
        }
        for &b in &order[k + 1..] {
            if all[b][0] - all[a][0] > tol {
                break;
            }
            if rep[b] == b && dist(all[a], all[b]) <= tol {
                rep[b] = a;
            }
        }
    }
    let mut index = vec![usize::MAX; all.len()];
    let mut vertices = Vec::new();
    for i in 0..all.len() {
        if rep[i] == i {
            index[i] = vertices.len();
            vertices.push(all[i]);
        }
    }
    let mut k = 0;
    let cells = cells
        .iter()
        .map(|c| {
            let loop_: Vec<usize> = c
                .iter()
                .map(|_| {
                    let v = index[rep[k]];
                    k += 1;
                    v
                })
                .collect();
            dedup_loop(loop_)
        })
        .collect();
    Cells {
        vertices,
        cells,
        seeds: seeds.to_vec(),
        collapsed_edges: 0,
        moved_vertices: 0,
    }
}

/// A vertex loop without consecutive repeats (cyclically).
fn dedup_loop(mut l: Vec<usize>) -> Vec<usize> {
    l.dedup();
    while l.len() > 1 && l.first() == l.last() {
        l.pop();
    }
    l
}

/// Collapses every edge shorter than `min_len` to its midpoint, shortest first (ties by vertex index), until
/// none is left; cells that shrink below three vertices are dropped (their neighbours close over them).
pub fn collapse_short_edges(g: &mut Cells, min_len: f64) {
    loop {
        let shortest = g
            .edges()
            .into_iter()
            .map(|(a, b)| (dist(g.vertices[a], g.vertices[b]), a, b))
            .filter(|e| e.0 < min_len)
            .min_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2).cmp(&(y.1, y.2))));
        let Some((_, a, b)) = shortest else { break };
        let (pa, pb) = (g.vertices[a], g.vertices[b]);
        g.vertices[a] = [0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1])];
        for c in g.cells.iter_mut() {
            let l: Vec<usize> = c.iter().map(|&v| if v == b { a } else { v }).collect();
            *c = dedup_loop(l);
        }
        g.collapsed_edges += 1;
    }
    let keep: Vec<bool> = g.cells.iter().map(|c| c.len() >= 3).collect();
    let mut i = 0;
    g.seeds.retain(|_| {
        i += 1;
        keep[i - 1]
    });
    g.cells.retain(|c| c.len() >= 3);
}

/// Moves every vertex closer than `clearance` to the specimen outline (inside or outside) out of the
/// specimen, to `clearance` outside it along the outward normal at the nearest outline point: a block
/// vertex just inside the boundary would leave a block edge of about that length between it and the
/// boundary, one just outside two block-edge ends that close together on it.
pub fn clear_boundary(g: &mut Cells, spec: &Specimen, clearance: f64) {
    for v in g.vertices.iter_mut() {
        let mut moved = false;
        for _ in 0..3 {
            let (d, q) = polygon_distance(&spec.outline, *v);
            let inside = contains(&spec.outline, *v);
            if d >= clearance * (1.0 - 1e-9) {
                break;
            }
            // outward unit normal: from the vertex to its nearest outline point if inside, away if outside
            let (mut nx, mut ny) = (q[0] - v[0], q[1] - v[1]);
            if !inside {
                (nx, ny) = (-nx, -ny);
            }
            let len = nx.hypot(ny);
            if len == 0.0 {
                let n = outline_normal(&spec.outline, q);
                (nx, ny) = (n[0], n[1]);
            } else {
                (nx, ny) = (nx / len, ny / len);
            }
            *v = [q[0] + clearance * nx, q[1] + clearance * ny];
            moved = true;
        }
        g.moved_vertices += usize::from(moved);
    }
}

/// Outward unit normal of the counter-clockwise outline at its segment nearest to `q`.
fn outline_normal(outline: &[Pt], q: Pt) -> Pt {
    let n = outline.len();
    let i = (0..n)
        .min_by(|&i, &j| {
            let di = super::geom::segment_distance(q, outline[i], outline[(i + 1) % n]).0;
            let dj = super::geom::segment_distance(q, outline[j], outline[(j + 1) % n]).0;
            di.total_cmp(&dj)
        })
        .unwrap_or(0);
    let (a, b) = (outline[i], outline[(i + 1) % n]);
    let (tx, ty) = (b[0] - a[0], b[1] - a[1]);
    let l = tx.hypot(ty).max(f64::MIN_POSITIVE);
    [ty / l, -tx / l]
}

/// The regularised Voronoi block graph of the specimen for mean block diameter `d`.
pub fn voronoi_blocks(
    spec: &Specimen,
    d: f64,
    seed: u64,
    lloyd_iterations: usize,
    min_edge: f64,
) -> Result<Cells, String> {
    let n = block_count(spec.area, d);
    // Poisson-disk spacing 0.6 d: a random close packing of discs of diameter r holds ≈ 0.55 of the area,
    // and N discs of diameter 0.6 d cover 0.36 of it, so the darts always find room.
    let mut seeds = poisson_disk(spec, n, 0.6 * d, seed)?;
    let frame = frame(spec, 2.0 * d);
    lloyd(spec, &mut seeds, &frame, lloyd_iterations);
    let cells = voronoi_cells(&seeds, &frame);
    let mut g = weld(&cells, &seeds, 1e-9 * d);
    let min_len = min_edge * d;
    if min_len > 0.0 {
        collapse_short_edges(&mut g, min_len);
        clear_boundary(&mut g, spec, min_len);
        // moving vertices off the boundary can shorten edges near it again
        collapse_short_edges(&mut g, min_len);
    }
    Ok(g)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square_specimen(w: f64) -> Specimen {
        Specimen {
            outline: vec![[0.0, 0.0], [w, 0.0], [w, w], [0.0, w]],
            area: w * w,
            bbox: [0.0, 0.0, w, w],
            regions: vec![],
            curves: vec![],
            points: vec![],
        }
    }

    #[test]
    fn cells_are_the_nearest_seed_regions_and_tile_the_frame() {
        let spec = square_specimen(1.0);
        let seeds = poisson_disk(&spec, 40, 0.08, 3).unwrap();
        let fr = frame(&spec, 0.0);
        let cells = voronoi_cells(&seeds, &fr);
        let total: f64 = cells.iter().map(|c| polygon_area(c)).sum();
        assert!((total - 1.0).abs() < 1e-12, "{total}");
        // every cell vertex is at least as near to its own seed as to any other (to round-off)
        for (i, c) in cells.iter().enumerate() {
            for &v in c {
                let own = dist(v, seeds[i]);
                for s in &seeds {
                    assert!(own <= dist(v, *s) + 1e-12);
                }
            }
        }
    }

    #[test]
    fn poisson_disk_keeps_its_spacing_and_is_reproducible() {
        let spec = square_specimen(1.0);
        let a = poisson_disk(&spec, 50, 0.08, 9).unwrap();
        assert_eq!(a, poisson_disk(&spec, 50, 0.08, 9).unwrap());
        assert_ne!(a, poisson_disk(&spec, 50, 0.08, 10).unwrap());
        for i in 0..a.len() {
            for j in 0..i {
                assert!(dist(a[i], a[j]) >= 0.08);
            }
        }
        assert!(poisson_disk(&spec, 500, 0.2, 1).is_err());
    }

    #[test]
    fn lloyd_makes_cells_more_uniform() {
        let spec = square_specimen(1.0);
        let fr = frame(&spec, 0.0);
        let spread = |s: &[Pt]| {
            let a: Vec<f64> = voronoi_cells(s, &fr)
                .iter()
                .map(|c| polygon_area(c))
                .collect();
            let m = a.iter().sum::<f64>() / a.len() as f64;
            (a.iter().map(|x| (x - m).powi(2)).sum::<f64>() / a.len() as f64).sqrt() / m
        };
        let mut s = poisson_disk(&spec, 60, 0.05, 4).unwrap();
        let before = spread(&s);
        lloyd(&spec, &mut s, &fr, 20);
        let after = spread(&s);
        assert!(after < 0.5 * before, "{before} → {after}");
    }

    #[test]
    fn regularised_graph_has_no_short_edges() {
        let spec = square_specimen(1.0);
        let g = voronoi_blocks(&spec, 0.1, 5, 5, 0.2).unwrap();
        for (a, b) in g.edges() {
            assert!(dist(g.vertices[a], g.vertices[b]) >= 0.02 - 1e-15);
        }
        let total: f64 = (0..g.cells.len())
            .map(|c| polygon_area(&g.polygon(c)))
            .sum();
        // the graph tiles its (deformed) frame: cell areas add up to the area the frame encloses
        assert!(total > 1.0);
        for c in 0..g.cells.len() {
            assert!(super::super::geom::is_simple(&g.polygon(c)), "cell {c}");
        }
    }
}
