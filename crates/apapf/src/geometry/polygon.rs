//! Simple-polygon validation and convex decomposition (ear clipping, then
//! parry's Hertel-Mehlhorn merge), so non-convex obstacles (a U-shaped wall, a
//! building from an occupancy grid) can be queried as compounds of convex parts.
//! Polygons with holes (the off-road area around a road network) are decomposed
//! the same way after each hole is joined to the outer ring by a bridge edge.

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
                let p = points[j];
                // A bridged ring visits a bridge's ends twice; those copies are corners, not inside.
                if j == ia || j == ib || j == ic || p == a || p == b || p == c {
                    return false;
                }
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

/// Splits a polygon with holes into convex pieces that cover it exactly.
///
/// # Arguments
/// * `outer` - the outer ring, either orientation, a simple polygon.
/// * `holes` - rings strictly inside `outer`, disjoint from each other, each simple.
///
/// # Returns
/// Counter-clockwise convex polygons whose areas add up to the area of `outer`
/// minus the holes. Each hole, rightmost first, is joined to the outer ring by a
/// bridge from its rightmost vertex to the nearest vertex it sees, the bridged ring is ear-clipped,
/// and the triangles are merged while convex (Hertel-Mehlhorn: at most four times the
/// fewest pieces).
///
/// # Errors
/// [`Error::Invalid`] naming `outer` or `holes[i]` when a ring is not a simple
/// polygon, a hole has a vertex outside the outer ring, or the rings overlap (the
/// pieces would not cover the area).
///
/// # Example
/// ```
/// use apapf::geometry::{convex_parts_with_holes, polygon_area, vec2};
/// let square = |c: f64, r: f64| vec![vec2(c - r, c - r), vec2(c + r, c - r), vec2(c + r, c + r), vec2(c - r, c + r)];
/// let parts = convex_parts_with_holes(&square(5.0, 5.0), &[square(5.0, 2.0)]).unwrap();
/// let area: f64 = parts.iter().map(|p| polygon_area(p)).sum();
/// assert!((area - (100.0 - 16.0)).abs() < 1e-9);
/// ```
pub fn convex_parts_with_holes(outer: &[Vec2], holes: &[Vec<Vec2>]) -> Result<Vec<Vec<Vec2>>> {
    let outer = validate_polygon(outer).map_err(|e| e.in_field("outer"))?;
    if holes.is_empty() {
        return Ok(convex_parts(&outer));
    }
    let mut rings = Vec::with_capacity(holes.len());
    let mut expected = polygon_area(&outer);
    for (i, hole) in holes.iter().enumerate() {
        let mut ring = validate_polygon(hole).map_err(|e| e.in_field(&format!("holes[{i}]")))?;
        if let Some(p) = ring.iter().find(|p| !inside(&outer, **p)) {
            return Err(Error::argument(
                format!("holes[{i}]"),
                format!("vertex ({}, {}) is not inside the outer ring", p.x, p.y),
            ));
        }
        expected -= polygon_area(&ring);
        ring.reverse(); // holes run clockwise in the bridged ring
        rings.push(ring);
    }
    let total = outer.len() + rings.iter().map(Vec::len).sum::<usize>();
    if total > MAX_POLYGON_VERTICES {
        return Err(Error::argument(
            "holes",
            format!("outer ring and holes have {total} vertices, more than the limit of {MAX_POLYGON_VERTICES}"),
        ));
    }
    // Joined one at a time, rightmost first; the holes not joined yet block bridges.
    let rightmost = |r: &[Vec2]| r.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
    rings.sort_by(|a, b| rightmost(b).total_cmp(&rightmost(a)));
    let mut ring = outer;
    for (k, hole) in rings.iter().enumerate() {
        ring = bridge(&ring, hole, &rings[k + 1..]).ok_or_else(|| {
            Error::argument(
                "holes",
                format!("a hole (the {k}th from the right) overlaps the outer ring or another hole"),
            )
        })?;
    }
    // Triangles on both sides of a bridge share its two vertices: one index per
    // distinct point lets the merge cross bridges.
    let mut unique: Vec<Vec2> = Vec::with_capacity(ring.len());
    let mut index_of = std::collections::HashMap::new();
    let mut remap = Vec::with_capacity(ring.len());
    for p in &ring {
        let key = (p.x.to_bits(), p.y.to_bits());
        let i = *index_of.entry(key).or_insert_with(|| {
            unique.push(*p);
            unique.len() as u32 - 1
        });
        remap.push(i);
    }
    let tris: Vec<[u32; 3]> = triangulate(&ring)
        .into_iter()
        .map(|t| t.map(|i| remap[i as usize]))
        .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
        .collect();
    let parts = parry2d_f64::transformation::hertel_mehlhorn(&unique, &tris);
    let covered: f64 = parts.iter().map(|p| polygon_area(p)).sum();
    let scale = unique.iter().map(|p| p.x.abs().max(p.y.abs())).fold(1.0, f64::max);
    if (covered - expected).abs() > 1e-9 * scale * scale + 1e-6 * expected.abs() {
        return Err(Error::argument(
            "holes",
            format!("the holes overlap each other or the outer ring (pieces cover {covered}, the area is {expected})"),
        ));
    }
    Ok(parts)
}

/// Even-odd point-in-polygon test; points on the boundary count as outside.
fn inside(ring: &[Vec2], p: Vec2) -> bool {
    let n = ring.len();
    let mut odd = false;
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        if orient(a, b, p) == 0.0 && segments_intersect(a, b, p, p) {
            return false;
        }
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            odd = !odd;
        }
    }
    odd
}

/// True if the direction from `p` to `q` enters the polygon's interior at vertex `p`
/// (neighbours `prev`, `next` along a ring with the interior on the left; O'Rourke,
/// "Computational Geometry in C", InCone).
fn in_cone(prev: Vec2, p: Vec2, next: Vec2, q: Vec2) -> bool {
    if orient(p, next, prev) >= 0.0 {
        orient(p, q, prev) > 0.0 && orient(q, p, next) > 0.0
    } else {
        !(orient(p, q, next) >= 0.0 && orient(q, p, prev) >= 0.0)
    }
}

/// True if the open segment `a`-`b` crosses or touches no edge of `rings`, edges at
/// `a` or `b` aside.
fn clear_segment(a: Vec2, b: Vec2, rings: &[&[Vec2]]) -> bool {
    rings.iter().all(|r| {
        (0..r.len()).all(|i| {
            let (c, d) = (r[i], r[(i + 1) % r.len()]);
            c == a || c == b || d == a || d == b || !segments_intersect(a, b, c, d)
        })
    })
}

/// Joins the clockwise `hole` into the counter-clockwise `ring` by a bridge from the
/// hole's rightmost vertex `m` to the nearest ring vertex `p` that `m` sees (the
/// segment crosses no edge of the ring, the hole or the `others` not joined yet, and
/// enters the interior at both ends). The ring then runs ..., p, m, (around the hole),
/// m, p, ... Holes joined before appear in `ring` with their bridges, their vertices
/// visited twice; the test at `p` is made at the right visit. `None` when no vertex is
/// visible (the hole is not inside the ring).
fn bridge(ring: &[Vec2], hole: &[Vec2], others: &[Vec<Vec2>]) -> Option<Vec<Vec2>> {
    let h = hole.len();
    let im = (0..h).max_by(|&a, &b| hole[a].x.total_cmp(&hole[b].x).then(hole[b].y.total_cmp(&hole[a].y)))?;
    let m = hole[im];
    let (m_prev, m_next) = (hole[(im + h - 1) % h], hole[(im + 1) % h]);
    let n = ring.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| (ring[a] - m).length().total_cmp(&(ring[b] - m).length()));
    let mut blockers: Vec<&[Vec2]> = vec![ring, hole];
    blockers.extend(others.iter().map(Vec::as_slice));
    let ip = order.into_iter().find(|&j| {
        let p = ring[j];
        p != m
            && in_cone(ring[(j + n - 1) % n], p, ring[(j + 1) % n], m)
            && in_cone(m_prev, m, m_next, p)
            && clear_segment(m, p, &blockers)
    })?;
    let mut out = Vec::with_capacity(n + h + 2);
    out.extend_from_slice(&ring[..=ip]);
    out.extend(hole[im..].iter().chain(&hole[..=im]));
    out.extend_from_slice(&ring[ip..]);
    Some(out)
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

    fn square(cx: f64, cy: f64, r: f64) -> Vec<Vec2> {
        vec![vec2(cx - r, cy - r), vec2(cx + r, cy - r), vec2(cx + r, cy + r), vec2(cx - r, cy + r)]
    }

    fn assert_cover(parts: &[Vec<Vec2>], area: f64) {
        let total: f64 = parts.iter().map(|q| polygon_area(q)).sum();
        assert!((total - area).abs() < 1e-9, "{total} vs {area}");
        for q in parts {
            assert!(polygon_area(q) > 0.0 && is_convex(q), "{q:?}");
        }
    }

    #[test]
    fn convex_parts_with_holes_cover_a_square_ring() {
        let parts = convex_parts_with_holes(&square(5.0, 5.0, 5.0), &[square(5.0, 5.0, 2.0)]).unwrap();
        assert_cover(&parts, 100.0 - 16.0);
        assert!(parts.len() <= 8, "merged, not one part per triangle: {}", parts.len());
        // No piece covers the hole's centre.
        let centre = vec2(5.0, 5.0);
        assert!(parts.iter().all(|q| !inside(q, centre)));
    }

    #[test]
    fn convex_parts_with_several_holes_and_a_u_shaped_hole() {
        let mut u = u_shape();
        for p in &mut u {
            *p = vec2(p.x * 2.0 + 10.0, p.y * 2.0 + 2.0);
        }
        let holes = vec![square(3.0, 3.0, 1.0), square(3.0, 8.0, 1.0), u.clone(), square(17.0, 17.0, 1.5)];
        let outer = square(10.0, 10.0, 10.0);
        let area = 400.0 - 4.0 - 4.0 - polygon_area(&validate_polygon(&u).unwrap()) - 9.0;
        assert_cover(&convex_parts_with_holes(&outer, &holes).unwrap(), area);
        // Clockwise rings are accepted too.
        let cw: Vec<Vec<Vec2>> = holes.iter().map(|h| h.iter().rev().copied().collect()).collect();
        assert_cover(&convex_parts_with_holes(&outer, &cw).unwrap(), area);
        // A hole left of another at the same height: its bridge runs to the first hole.
        let row = vec![square(4.0, 10.0, 1.0), square(10.0, 10.0, 1.0), square(16.0, 10.0, 1.0)];
        assert_cover(&convex_parts_with_holes(&outer, &row).unwrap(), 400.0 - 12.0);
    }

    proptest::proptest! {
        /// Random disjoint holes (one jittered, rotated quadrilateral per cell of a 4 x 4
        /// grid, some cells empty): the pieces are convex and cover exactly the area.
        #[test]
        fn convex_parts_with_random_holes_cover_the_area(
            cells in proptest::collection::vec((proptest::bool::ANY, 0.2f64..0.8, 0.2f64..0.8, 0.5f64..1.5, 0.0f64..1.5), 16)
        ) {
            let mut holes = Vec::new();
            for (k, &(used, fx, fy, r, turn)) in cells.iter().enumerate() {
                if !used {
                    continue;
                }
                let (cx, cy) = (5.0 * (k % 4) as f64 + 5.0 * fx, 5.0 * (k / 4) as f64 + 5.0 * fy);
                let r = r.min(5.0 * fx.min(fy).min(1.0 - fx).min(1.0 - fy) * 0.9);
                let hole: Vec<Vec2> = (0..4)
                    .map(|i| {
                        let a = turn + i as f64 * std::f64::consts::FRAC_PI_2;
                        vec2(cx + r * a.cos(), cy + r * a.sin())
                    })
                    .collect();
                holes.push(hole);
            }
            let outer = square(10.0, 10.0, 10.0);
            let area = 400.0 - holes.iter().map(|h| polygon_area(h)).sum::<f64>();
            let parts = convex_parts_with_holes(&outer, &holes).unwrap();
            let total: f64 = parts.iter().map(|q| polygon_area(q)).sum();
            proptest::prop_assert!((total - area).abs() < 1e-6, "{} vs {}", total, area);
            for q in &parts {
                proptest::prop_assert!(polygon_area(q) > 0.0 && is_convex(q));
            }
        }
    }

    #[test]
    fn convex_parts_with_holes_reject_bad_rings() {
        let outer = square(5.0, 5.0, 5.0);
        let e = convex_parts_with_holes(&outer, &[square(9.0, 5.0, 2.0)]).unwrap_err().to_string();
        assert!(e.contains("holes[0]") && e.contains("not inside"), "{e}");
        let bowtie = vec![vec2(1.0, 1.0), vec2(3.0, 3.0), vec2(3.0, 1.0), vec2(1.0, 2.0)];
        let e = convex_parts_with_holes(&outer, &[bowtie]).unwrap_err().to_string();
        assert!(e.contains("holes[0]") && e.contains("self-intersecting"), "{e}");
        let e = convex_parts_with_holes(&outer[..2], &[]).unwrap_err().to_string();
        assert!(e.contains("outer"), "{e}");
        let e = convex_parts_with_holes(&outer, &[square(4.0, 4.0, 2.0), square(6.0, 6.0, 2.0)]).unwrap_err();
        assert!(e.to_string().contains("overlap"), "{e}");
        // Without holes it is the simple-polygon decomposition.
        assert_cover(&convex_parts_with_holes(&u_shape(), &[]).unwrap(), 7.0);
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
