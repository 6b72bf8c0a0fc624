//! Footprint box to convex polygon: separating axes (the polygon's edge normals and
//! the box's two axes), then vertex-to-shape distances.

use super::{beyond, overlap, point_outside_box, Contact, ConvexPolygon, OrientedBox};
use crate::geometry::{point_segment_distance, Vec2};

/// Signed distance from the footprint `a` to the polygon `p`, if at most `prediction`.
pub(super) fn contact(a: &OrientedBox, p: &ConvexPolygon, prediction: f64) -> Option<Contact> {
    let vs = &p.vertices;
    let n = vs.len();
    if n == 0 {
        return None;
    }
    // The polygon's edge normals: how far the box lies beyond each edge's line.
    let mut s = f64::NEG_INFINITY;
    let mut axis = Vec2::ZERO; // from the footprint towards the polygon
    let mut box_side = true; // the witness of an overlap is on the footprint
    for (&v, &normal) in vs.iter().zip(&p.normals) {
        let sep = (a.center - v).dot(normal) - a.radius_along(normal);
        if sep > s {
            s = sep;
            axis = -normal;
        }
    }
    // The box's axes: the polygon's projection beyond the box's half extents.
    let (mut lo, mut hi) = (Vec2::splat(f64::INFINITY), Vec2::splat(f64::NEG_INFINITY));
    for &v in vs {
        let q = a.local(v);
        lo = lo.min(q);
        hi = hi.max(q);
    }
    for (j, dir) in [(0usize, a.axis), (1, a.y_axis())] {
        let (l, h, half) = if j == 0 { (lo.x, hi.x, a.half.x) } else { (lo.y, hi.y, a.half.y) };
        for (sep, n) in [(l - half, dir), (-h - half, -dir)] {
            if sep > s {
                s = sep;
                axis = n;
                box_side = false;
            }
        }
    }
    if beyond(s, prediction) {
        return None;
    }
    if s <= 0.0 {
        let witness = if box_side {
            a.support(axis)
        } else {
            // The polygon's vertex deepest into the box along the axis.
            vs.iter().copied().fold(vs[0], |m, v| if v.dot(axis) < m.dot(axis) { v } else { m })
        };
        return Some(overlap(s, axis, witness, box_side));
    }
    // Separated: the closest pair has a vertex of one shape in it.
    let mut best = f64::INFINITY;
    let mut found = (Vec2::ZERO, Vec2::ZERO);
    for &v in vs {
        let (dist, on_a) = point_outside_box(a.local(v), a.half);
        if dist < best {
            best = dist;
            found = (a.world(on_a), v);
        }
    }
    for corner in a.corners() {
        for i in 0..n {
            // Only an edge that faces the corner can hold its closest point.
            if (corner - vs[i]).dot(p.normals[i]) <= 0.0 {
                continue;
            }
            let (dist, on_p) = point_segment_distance(corner, vs[i], vs[(i + 1) % n]);
            if dist < best {
                best = dist;
                found = (corner, on_p);
            }
        }
    }
    if best > prediction {
        return None;
    }
    let (on_footprint, on_solid) = found;
    let gap = on_footprint - on_solid;
    let away = if best > 0.0 { gap / gap.length() } else { -axis };
    let away = if away.is_finite() { away } else { -axis };
    Some(Contact { distance: best, on_footprint, on_solid, away })
}
