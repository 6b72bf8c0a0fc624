//! A disc swept along a segment (a capsule) against the obstacle primitives: does it
//! touch them? This is the edge test of every tree planner (RRT, RRT-Connect, RRT*),
//! asked thousands of times per search, so it is a closed form instead of GJK.
//!
//! The capsule `{a + t (b - a)} ⊕ disc(r)` touches a convex solid exactly when the
//! distance from the segment to the solid is at most `r`. That distance is 0 if the
//! segment enters the solid (an end inside, or the segment clipped by the solid's
//! half-planes is not empty); otherwise the two are disjoint convex sets, whose
//! closest pair contains a vertex of one of them: an end of the segment, or a corner
//! of the solid.

use super::{ConvexPolygon, Disc, OrientedBox, Solid};
use crate::geometry::Vec2;

/// Distance from `p` to the segment `a`-`b` (a point when `a == b`).
#[inline]
fn point_segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 { ((p - a).dot(ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    (p - (a + ab * t)).length()
}

/// Whether the segment `a`-`b` (in the box's frame) meets the box `[-half, half]`:
/// slab clipping of the segment's parameter range.
#[inline]
fn segment_meets_box(a: Vec2, b: Vec2, half: Vec2) -> bool {
    let d = b - a;
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for (p, v, h) in [(a.x, d.x, half.x), (a.y, d.y, half.y)] {
        if v == 0.0 {
            if p.abs() > h {
                return false;
            }
        } else {
            let (t0, t1) = ((-h - p) / v, (h - p) / v);
            let (t0, t1) = if t0 <= t1 { (t0, t1) } else { (t1, t0) };
            lo = lo.max(t0);
            hi = hi.min(t1);
            if lo > hi {
                return false;
            }
        }
    }
    true
}

fn box_distance(b: &OrientedBox, a: Vec2, c: Vec2) -> f64 {
    let (la, lc) = (b.local(a), b.local(c));
    if segment_meets_box(la, lc, b.half) {
        return 0.0;
    }
    let outside = |q: Vec2| (q.abs() - b.half).max(Vec2::ZERO).length();
    let h = b.half;
    let corners = [Vec2::new(-h.x, -h.y), Vec2::new(h.x, -h.y), Vec2::new(h.x, h.y), Vec2::new(-h.x, h.y)];
    corners.iter().fold(outside(la).min(outside(lc)), |m, &k| m.min(point_segment_distance(k, la, lc)))
}

fn polygon_distance(p: &ConvexPolygon, a: Vec2, b: Vec2) -> f64 {
    // Clip the segment by every edge's inner half-plane `n · (x - v) <= 0`.
    let d = b - a;
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let mut enters = true;
    for (v, n) in p.vertices.iter().zip(&p.normals) {
        let (s, rate) = (n.dot(a - *v), n.dot(d));
        if rate == 0.0 {
            if s > 0.0 {
                enters = false;
                break;
            }
        } else {
            let t = -s / rate;
            if rate > 0.0 {
                hi = hi.min(t);
            } else {
                lo = lo.max(t);
            }
            if lo > hi {
                enters = false;
                break;
            }
        }
    }
    if enters {
        return 0.0;
    }
    let n = p.vertices.len();
    let to_boundary = |q: Vec2| {
        (0..n).map(|i| point_segment_distance(q, p.vertices[i], p.vertices[(i + 1) % n])).fold(f64::INFINITY, f64::min)
    };
    let from_vertices = p.vertices.iter().map(|&v| point_segment_distance(v, a, b)).fold(f64::INFINITY, f64::min);
    to_boundary(a).min(to_boundary(b)).min(from_vertices)
}

impl Solid {
    /// Whether a disc of `radius` swept along the segment `a`-`b` touches this solid
    /// (distance from the segment at most `radius`). Exact up to rounding.
    pub fn touches_capsule(&self, a: Vec2, b: Vec2, radius: f64) -> bool {
        match self {
            Solid::Disc(Disc { center, radius: r }) => point_segment_distance(*center, a, b) <= radius + r,
            Solid::Box(bx) => box_distance(bx, a, b) <= radius,
            Solid::Polygon(p) => polygon_distance(p, a, b) <= radius,
            Solid::Union { parts, index } => {
                let reach = Vec2::splat(radius.max(0.0));
                let query = parry2d_f64::bounding_volume::Aabb::new(a.min(b) - reach, a.max(b) + reach);
                let touched = index.intersect_aabb(&query).any(|i| parts[i as usize].touches_capsule(a, b, radius));
                touched
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{compound, convex};
    use super::*;
    use parry2d_f64::math::Pose as PPose;
    use parry2d_f64::query;
    use parry2d_f64::shape::{Capsule, SharedShape};
    use proptest::prelude::*;

    /// Exact distance from the segment to the shape by parry (GJK), for reference.
    fn parry_distance(a: Vec2, b: Vec2, pose: &PPose, shape: &SharedShape) -> f64 {
        let seg = Capsule::new(a, b, 0.0);
        query::distance(&PPose::IDENTITY, &seg, pose, shape.as_ref()).unwrap().distance
    }

    /// Ours against parry: the same answer wherever the distance is not within
    /// parry's GJK tolerance of the radius.
    fn check(a: Vec2, b: Vec2, r: f64, pose: PPose, shape: SharedShape) {
        let solid = Solid::from_parry(&pose, &shape).expect("a supported shape");
        let reference = parry_distance(a, b, &pose, &shape);
        if (reference - r).abs() <= 1e-6 * (1.0 + r) {
            return;
        }
        assert_eq!(
            solid.touches_capsule(a, b, r),
            reference <= r,
            "segment {a:?}-{b:?} radius {r} at parry distance {reference}"
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

        #[test]
        fn box_capsules_match_parry(
            ax in -8.0f64..8.0, ay in -8.0f64..8.0, bx in -8.0f64..8.0, by in -8.0f64..8.0, r in 0.0f64..3.0,
            th in -4.0f64..4.0, hx in 0.05f64..4.0, hy in 0.05f64..4.0,
        ) {
            check(Vec2::new(ax, ay), Vec2::new(bx, by), r, PPose::new(Vec2::new(0.5, -1.0), th), SharedShape::cuboid(hx, hy));
        }

        #[test]
        fn disc_capsules_match_parry(
            ax in -8.0f64..8.0, ay in -8.0f64..8.0, bx in -8.0f64..8.0, by in -8.0f64..8.0, r in 0.0f64..3.0,
            rad in 0.05f64..4.0,
        ) {
            check(Vec2::new(ax, ay), Vec2::new(bx, by), r, PPose::new(Vec2::new(-0.5, 0.7), 0.0), SharedShape::ball(rad));
        }

        #[test]
        fn polygon_capsules_match_parry(
            ax in -8.0f64..8.0, ay in -8.0f64..8.0, bx in -8.0f64..8.0, by in -8.0f64..8.0, r in 0.0f64..3.0,
            pts in proptest::collection::vec((-4.0f64..4.0, -4.0f64..4.0), 3..9),
        ) {
            if let Some(shape) = convex(&pts) {
                check(Vec2::new(ax, ay), Vec2::new(bx, by), r, PPose::IDENTITY, shape);
            }
        }

        #[test]
        fn compound_capsules_match_parry(
            ax in -10.0f64..10.0, ay in -10.0f64..10.0, bx in -10.0f64..10.0, by in -10.0f64..10.0, r in 0.0f64..3.0,
            parts in proptest::collection::vec((-6.0f64..6.0, -6.0f64..6.0, -2.0f64..2.0, 0.1f64..2.0, 0.1f64..2.0, 0u8..3), 1..6),
        ) {
            check(Vec2::new(ax, ay), Vec2::new(bx, by), r, PPose::IDENTITY, compound(&parts));
        }
    }

    #[test]
    fn segments_through_grazing_and_inside() {
        let pose = PPose::IDENTITY;
        let cube = SharedShape::cuboid(1.0, 1.0);
        // Straight through; along a face at the radius; wholly inside; a point segment;
        // past a corner diagonally.
        for (a, b, r) in [
            (Vec2::new(-3.0, 0.0), Vec2::new(3.0, 0.0), 0.0),
            (Vec2::new(-3.0, 1.5), Vec2::new(3.0, 1.5), 0.4),
            (Vec2::new(-3.0, 1.5), Vec2::new(3.0, 1.5), 0.6),
            (Vec2::new(-0.2, 0.1), Vec2::new(0.3, -0.4), 0.0),
            (Vec2::new(2.0, 2.0), Vec2::new(2.0, 2.0), 1.0),
            (Vec2::new(2.0, 2.0), Vec2::new(2.0, 2.0), 1.5),
            (Vec2::new(3.0, 0.0), Vec2::new(0.0, 3.0), 0.2),
        ] {
            check(a, b, r, pose, cube.clone());
        }
    }
}
