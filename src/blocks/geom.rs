//! Plane geometry of the block generator: polygons as vertex lists (counter-clockwise), half-plane
//! clipping, point location and distances. Units: m.

/// A point (m).
pub type Pt = [f64; 2];

/// Signed area (m², positive counter-clockwise) of a polygon.
pub fn polygon_area(p: &[Pt]) -> f64 {
    let n = p.len();
    (0..n)
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % n]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum::<f64>()
        * 0.5
}

/// Centroid of a polygon of nonzero area.
pub fn polygon_centroid(p: &[Pt]) -> Pt {
    let n = p.len();
    let (mut cx, mut cy, mut a2) = (0.0, 0.0, 0.0);
    // About the first vertex, to keep the cross products well conditioned.
    let o = p[0];
    for i in 0..n {
        let a = [p[i][0] - o[0], p[i][1] - o[1]];
        let b = [p[(i + 1) % n][0] - o[0], p[(i + 1) % n][1] - o[1]];
        let w = a[0] * b[1] - a[1] * b[0];
        a2 += w;
        cx += (a[0] + b[0]) * w;
        cy += (a[1] + b[1]) * w;
    }
    [o[0] + cx / (3.0 * a2), o[1] + cy / (3.0 * a2)]
}

/// The part of polygon `poly` where `n · x ≤ c` (Sutherland–Hodgman against one half-plane).
pub fn clip_half_plane(poly: &[Pt], n: Pt, c: f64) -> Vec<Pt> {
    let side = |p: Pt| n[0] * p[0] + n[1] * p[1] - c;
    let mut out = Vec::with_capacity(poly.len() + 1);
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let (sa, sb) = (side(a), side(b));
        if sa <= 0.0 {
            out.push(a);
        }
        if (sa < 0.0 && sb > 0.0) || (sa > 0.0 && sb < 0.0) {
            let t = sa / (sa - sb);
            out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
        }
    }
    out
}

/// The part of polygon `subject` (any simple polygon) inside the convex counter-clockwise polygon `clip`.
pub fn clip_to_convex(subject: &[Pt], clip: &[Pt]) -> Vec<Pt> {
    let mut out = subject.to_vec();
    for i in 0..clip.len() {
        if out.is_empty() {
            break;
        }
        let (a, b) = (clip[i], clip[(i + 1) % clip.len()]);
        // inside = left of a → b: the outward normal is (dy, −dx)
        let n = [b[1] - a[1], a[0] - b[0]];
        out = clip_half_plane(&out, n, n[0] * a[0] + n[1] * a[1]);
    }
    out
}

/// Whether `p` lies inside polygon `poly` (even–odd rule).
pub fn contains(poly: &[Pt], p: Pt) -> bool {
    let mut inside = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// Distance from `p` to segment `a b` and the nearest point.
pub fn segment_distance(p: Pt, a: Pt, b: Pt) -> (f64, Pt) {
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q = [a[0] + t * d[0], a[1] + t * d[1]];
    ((p[0] - q[0]).hypot(p[1] - q[1]), q)
}

/// Distance from `p` to the closed polygon `poly` and the nearest point on it.
pub fn polygon_distance(poly: &[Pt], p: Pt) -> (f64, Pt) {
    let n = poly.len();
    (0..n)
        .map(|i| segment_distance(p, poly[i], poly[(i + 1) % n]))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap_or((f64::INFINITY, p))
}

/// Distance between two points.
pub fn dist(a: Pt, b: Pt) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Whether two segments `a b` and `c d` cross or touch at a point that is not a shared end.
fn segments_meet(a: Pt, b: Pt, c: Pt, d: Pt) -> bool {
    let orient =
        |p: Pt, q: Pt, r: Pt| (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]);
    let (o1, o2, o3, o4) = (
        orient(a, b, c),
        orient(a, b, d),
        orient(c, d, a),
        orient(c, d, b),
    );
    o1 * o2 < 0.0 && o3 * o4 < 0.0
}

/// Whether a polygon is simple: at least three distinct vertices, nonzero area, no two non-adjacent edges
/// crossing, no repeated vertex.
pub fn is_simple(p: &[Pt]) -> bool {
    let n = p.len();
    if n < 3 || polygon_area(p).abs() <= 0.0 {
        return false;
    }
    for i in 0..n {
        for j in i + 1..n {
            if p[i] == p[j] {
                return false;
            }
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            if !adjacent && segments_meet(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n]) {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    const SQUARE: [Pt; 4] = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]];

    #[test]
    fn area_centroid_of_square_and_triangle() {
        assert_eq!(polygon_area(&SQUARE), 4.0);
        assert_eq!(polygon_centroid(&SQUARE), [1.0, 1.0]);
        let t = [[0.0, 0.0], [3.0, 0.0], [0.0, 3.0]];
        assert_eq!(polygon_area(&t), 4.5);
        let c = polygon_centroid(&t);
        assert!((c[0] - 1.0).abs() < 1e-15 && (c[1] - 1.0).abs() < 1e-15);
    }

    #[test]
    fn half_plane_clip_halves_the_square() {
        let half = clip_half_plane(&SQUARE, [1.0, 0.0], 1.0);
        assert_eq!(polygon_area(&half), 2.0);
        let tri = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        // a diamond clipped to the unit triangle is the triangle
        let big = [[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]];
        assert!((polygon_area(&clip_to_convex(&big, &tri)) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn point_location_and_distance() {
        assert!(contains(&SQUARE, [1.0, 1.5]));
        assert!(!contains(&SQUARE, [2.5, 1.0]));
        let (d, q) = polygon_distance(&SQUARE, [1.0, 2.5]);
        assert!((d - 0.5).abs() < 1e-15 && q == [1.0, 2.0]);
    }

    #[test]
    fn simple_polygons() {
        assert!(is_simple(&SQUARE));
        let bow = [[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 2.0]];
        assert!(!is_simple(&bow));
        assert!(!is_simple(&[[0.0, 0.0], [1.0, 0.0]]));
    }
}
