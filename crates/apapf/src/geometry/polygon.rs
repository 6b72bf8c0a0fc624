//! Simple-polygon validation and convex decomposition (ear clipping, then
//! parry's Hertel-Mehlhorn merge), so non-convex obstacles (a U-shaped wall, a
//! building from an occupancy grid) can be queried as compounds of convex parts.

use super::Vec2;
use crate::error::{Error, Result};

/// Largest polygon accepted; bigger inputs are rejected before any O(n^2) work.
pub const MAX_POLYGON_VERTICES: usize = 100_000;

/// Signed area (positive when counter-clockwise).
pub fn polygon_area(points: &[Vec2]) -> f64 {
    let n = points.len();
    let mut a = 0.0;
    for i in 0..n {
        let p = points[i];
        let q = points[(i + 1) % n];
        a += p.x * q.y - q.x * p.y;
    }
    0.5 * a
}

fn orient(a: Vec2, b: Vec2, c: Vec2) -> f64 {
    (b - a).perp_dot(c - a)
}

fn segments_intersect(p1: Vec2, p2: Vec2, q1: Vec2, q2: Vec2) -> bool {
    let d1 = orient(q1, q2, p1);
    let d2 = orient(q1, q2, p2);
    let d3 = orient(p1, p2, q1);
    let d4 = orient(p1, p2, q2);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        return true;
    }
    let on = |a: Vec2, b: Vec2, p: Vec2, d: f64| {
        d == 0.0 && p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
    };
    on(q1, q2, p1, d1) || on(q1, q2, p2, d2) || on(p1, p2, q1, d3) || on(p1, p2, q2, d4)
}

/// Checks that `points` form a simple polygon: at least 3 finite vertices, no
/// repeated consecutive vertex, non-zero area, no self-intersection.
///
/// Returns the vertices in counter-clockwise order. The self-intersection test is a
/// sweep over x-sorted edges, O(n log n + k) for k overlapping edge pairs.
pub fn validate_polygon(points: &[Vec2]) -> Result<Vec<Vec2>> {
    let n = points.len();
    if n < 3 {
        return Err(Error::argument("points", format!("a polygon needs at least 3 vertices, got {n}")));
    }
    if n > MAX_POLYGON_VERTICES {
        return Err(Error::argument(
            "points",
            format!("polygon has {n} vertices, more than the limit of {MAX_POLYGON_VERTICES}"),
        ));
    }
    for (i, p) in points.iter().enumerate() {
        if !(p.x.is_finite() && p.y.is_finite()) {
            return Err(Error::argument(format!("points[{i}]"), "coordinates must be finite numbers"));
        }
    }
    for i in 0..n {
        if (points[i] - points[(i + 1) % n]).length() < 1e-9 {
            return Err(Error::argument(format!("points[{i}]"), "repeated vertex (degenerate polygon)"));
        }
    }
    let area = polygon_area(points);
    let scale = points.iter().map(|p| p.x.abs().max(p.y.abs())).fold(1.0, f64::max);
    if area.abs() < 1e-9 * scale * scale {
        return Err(Error::argument("points", "polygon has zero area (degenerate)"));
    }
    // Edge sweep: sort edges by min x, test only edges whose x-ranges overlap.
    let mut edges: Vec<(f64, f64, usize)> = (0..n)
        .map(|i| {
            let a = points[i];
            let b = points[(i + 1) % n];
            (a.x.min(b.x), a.x.max(b.x), i)
        })
        .collect();
    edges.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut active: Vec<(f64, usize)> = Vec::new();
    for &(lo, hi, i) in &edges {
        active.retain(|&(h, _)| h >= lo);
        for &(_, j) in &active {
            let adjacent = (i + 1) % n == j || (j + 1) % n == i;
            if adjacent {
                continue;
            }
            if segments_intersect(points[i], points[(i + 1) % n], points[j], points[(j + 1) % n]) {
                return Err(Error::argument(
                    "points",
                    format!("polygon is self-intersecting (edges {} and {} cross)", i.min(j), i.max(j)),
                ));
            }
        }
        active.push((hi, i));
    }
    let mut out = points.to_vec();
    if area < 0.0 {
        out.reverse();
    }
    Ok(out)
}

/// Ear-clipping triangulation of a simple counter-clockwise polygon.
fn triangulate(points: &[Vec2]) -> Vec<[u32; 3]> {
    let n = points.len();
    let mut idx: Vec<usize> = (0..n).collect();
    let mut tris = Vec::with_capacity(n.saturating_sub(2));
    let mut guard = 0usize;
    while idx.len() > 3 && guard < 4 * n * n + 16 {
        guard += 1;
        let m = idx.len();
        let mut clipped = false;
        for k in 0..m {
            let ia = idx[(k + m - 1) % m];
            let ib = idx[k];
            let ic = idx[(k + 1) % m];
            let (a, b, c) = (points[ia], points[ib], points[ic]);
            if orient(a, b, c) <= 0.0 {
                continue; // reflex or collinear
            }
            let contains = idx.iter().any(|&j| {
                if j == ia || j == ib || j == ic {
                    return false;
                }
                let p = points[j];
                orient(a, b, p) >= 0.0 && orient(b, c, p) >= 0.0 && orient(c, a, p) >= 0.0
            });
            if contains {
                continue;
            }
            tris.push([ia as u32, ib as u32, ic as u32]);
            idx.remove(k);
            clipped = true;
            break;
        }
        if !clipped {
            // Only collinear runs remain: drop the middle vertex of one.
            let m = idx.len();
            if let Some(k) = (0..m)
                .find(|&k| orient(points[idx[(k + m - 1) % m]], points[idx[k]], points[idx[(k + 1) % m]]).abs() < 1e-12)
            {
                idx.remove(k);
            } else {
                break;
            }
        }
    }
    if idx.len() == 3 && orient(points[idx[0]], points[idx[1]], points[idx[2]]) > 0.0 {
        tris.push([idx[0] as u32, idx[1] as u32, idx[2] as u32]);
    }
    tris
}

fn is_convex(points: &[Vec2]) -> bool {
    let n = points.len();
    (0..n).all(|i| orient(points[i], points[(i + 1) % n], points[(i + 2) % n]) >= -1e-12)
}

/// Splits a validated counter-clockwise simple polygon into convex pieces.
pub(crate) fn convex_parts(points: &[Vec2]) -> Vec<Vec<Vec2>> {
    if is_convex(points) {
        return vec![points.to_vec()];
    }
    let tris = triangulate(points);
    parry2d_f64::transformation::hertel_mehlhorn(points, &tris)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2;

    fn u_shape() -> Vec<Vec2> {
        vec![
            vec2(0.0, 0.0),
            vec2(3.0, 0.0),
            vec2(3.0, 3.0),
            vec2(2.0, 3.0),
            vec2(2.0, 1.0),
            vec2(1.0, 1.0),
            vec2(1.0, 3.0),
            vec2(0.0, 3.0),
        ]
    }

    #[test]
    fn rejects_bowtie_and_degenerate() {
        let bowtie = [vec2(0.0, 0.0), vec2(2.0, 2.0), vec2(2.0, 0.0), vec2(0.0, 1.0)];
        let e = validate_polygon(&bowtie).unwrap_err().to_string();
        assert!(e.contains("self-intersecting"), "{e}");
        let line = [vec2(0.0, 0.0), vec2(1.0, 0.0), vec2(2.0, 0.0)];
        assert!(validate_polygon(&line).unwrap_err().to_string().contains("zero area"));
        let two = [vec2(0.0, 0.0), vec2(1.0, 0.0)];
        assert!(validate_polygon(&two).is_err());
        let nan = [vec2(0.0, 0.0), vec2(f64::NAN, 0.0), vec2(0.0, 1.0)];
        assert!(validate_polygon(&nan).unwrap_err().to_string().contains("finite"));
    }

    #[test]
    fn clockwise_input_is_reoriented() {
        let mut cw = u_shape();
        cw.reverse();
        let ccw = validate_polygon(&cw).unwrap();
        assert!(polygon_area(&ccw) > 0.0);
    }

    #[test]
    fn convex_parts_cover_the_area() {
        let p = validate_polygon(&u_shape()).unwrap();
        let parts = convex_parts(&p);
        assert!(parts.len() >= 3);
        let total: f64 = parts.iter().map(|q| polygon_area(q)).sum();
        assert!((total - polygon_area(&p)).abs() < 1e-9, "{total}");
        for q in &parts {
            assert!(is_convex(q));
        }
    }
}
