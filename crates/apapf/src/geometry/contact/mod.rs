//! Closed-form signed distances from the vehicle footprint (an oriented box) to the
//! obstacle primitives: boxes, discs and convex polygons, and unions of them.
//!
//! The repulsive force (eq. 2) needs, for every obstacle near the car, the signed
//! distance between the footprint and the obstacle and the direction that pushes
//! the car away. parry answers that with GJK (and EPA inside), an iterative method
//! for any convex pair; for the few pairs a planner meets, closed forms do the same
//! in a fixed, small number of operations:
//!
//! - **Separated** convex polygons: the closest pair of points has a vertex of one
//!   polygon in it (two edges can only be closest together when parallel, and then a
//!   vertex is closest too), so the distance is the smallest distance from a vertex
//!   of either shape to the other shape, each a clamp in a box frame or a scan over
//!   a polygon's edges.
//! - **Overlapping** convex polygons: the penetration depth is the smallest overlap
//!   of the projections onto the edge normals of both (separating axis theorem; the
//!   Minkowski difference's edges have exactly those normals), so the signed
//!   distance is the largest separation over those axes.
//! - A disc is a point inflated by its radius.
//!
//! The separating-axis value is a lower bound on the distance in every case, so a
//! pair farther than the query's cutoff is rejected before any vertex is visited.
//!
//! **Error against parry** (the reference): the closed forms are exact up to
//! floating-point rounding, while GJK stops at a relative tolerance, so the two
//! differ by parry's tolerance: distances within `1e-6 (1 + |d|)` m and separated
//! contact directions within `1e-5`, bounded by the property tests below
//! (`*_match_parry`) over random poses, sizes and shapes. Where the direction of
//! a contact is not unique (two overlapping shapes with two equally shallow axes),
//! the closed form takes the first axis in a fixed order; the distance is the same.

mod capsule_solid;
mod cuboid_ball;
mod cuboid_convex_polygon;
mod cuboid_cuboid;

use super::Vec2;
use parry2d_f64::bounding_volume::Aabb;
use parry2d_f64::math::Pose as PPose;
use parry2d_f64::partitioning::Bvh;
use parry2d_f64::shape::SharedShape;

/// An oriented box: centre, unit x axis, half extents along x and y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientedBox {
    pub center: Vec2,
    /// Unit vector of the box's local x axis (its y axis is this turned by +90 degrees).
    pub axis: Vec2,
    pub half: Vec2,
}

impl OrientedBox {
    #[inline]
    fn y_axis(&self) -> Vec2 {
        self.axis.perp()
    }

    /// `p` in the box's frame.
    #[inline]
    fn local(self, p: Vec2) -> Vec2 {
        let d = p - self.center;
        Vec2::new(d.dot(self.axis), d.dot(self.y_axis()))
    }

    /// A local point of the box's frame in world coordinates.
    #[inline]
    fn world(self, q: Vec2) -> Vec2 {
        self.center + self.direction_to_world(q)
    }

    #[inline]
    fn direction_to_world(&self, v: Vec2) -> Vec2 {
        self.axis * v.x + self.y_axis() * v.y
    }

    /// Corners, counter-clockwise from (-x, -y) (as [`crate::geometry::Footprint::corners`]).
    #[inline]
    pub fn corners(&self) -> [Vec2; 4] {
        let (x, y) = (self.axis * self.half.x, self.y_axis() * self.half.y);
        [self.center - x - y, self.center + x - y, self.center + x + y, self.center - x + y]
    }

    /// Half the width of the box's projection onto the unit vector `n`.
    #[inline]
    fn radius_along(&self, n: Vec2) -> f64 {
        self.half.x * n.dot(self.axis).abs() + self.half.y * n.dot(self.y_axis()).abs()
    }

    /// The box's corner farthest along `n`.
    #[inline]
    fn support(&self, n: Vec2) -> Vec2 {
        let sx = if n.dot(self.axis) >= 0.0 { 1.0 } else { -1.0 };
        let sy = if n.dot(self.y_axis()) >= 0.0 { 1.0 } else { -1.0 };
        self.center + self.axis * (sx * self.half.x) + self.y_axis() * (sy * self.half.y)
    }
}

/// Distance from a local point `q` outside the box `[-half, half]` (0 inside) and the
/// closest point of the box.
#[inline]
fn point_outside_box(q: Vec2, half: Vec2) -> (f64, Vec2) {
    let e = (q.abs() - half).max(Vec2::ZERO);
    (e.length(), q.clamp(-half, half))
}

/// Whether a distance (or a lower bound on it) `d` is beyond the `prediction`, or
/// not a number: no contact is reported then.
#[inline]
fn beyond(d: f64, prediction: f64) -> bool {
    !matches!(d.partial_cmp(&prediction), Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal))
}

/// A disc: centre and radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    pub center: Vec2,
    pub radius: f64,
}

/// A convex polygon in world coordinates: counter-clockwise vertices and the outward
/// unit normal of edge `i` (from vertex `i` to vertex `i + 1`).
#[derive(Clone, Debug, PartialEq)]
pub struct ConvexPolygon {
    pub vertices: Vec<Vec2>,
    pub normals: Vec<Vec2>,
}

/// An obstacle as the closed forms see it.
#[derive(Clone, Debug)]
pub enum Solid {
    Box(OrientedBox),
    Disc(Disc),
    Polygon(ConvexPolygon),
    /// A non-convex polygon or a compound: its convex parts, and parry's index over
    /// them (so a building of many parts answers from the few near the car).
    Union {
        parts: Vec<Solid>,
        index: Bvh,
    },
}

/// The nearest-point relation between the footprint and one solid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Signed distance: negative when overlapping, by the penetration depth.
    pub distance: f64,
    /// Closest point on the footprint (when overlapping: a point of the deepest feature).
    pub on_footprint: Vec2,
    /// Closest point on the solid (when overlapping: its partner on the other shape).
    pub on_solid: Vec2,
    /// Unit vector from the solid towards the footprint: the direction that separates
    /// them fastest.
    pub away: Vec2,
}

/// A [`Contact`]'s distance and direction alone (see [`Solid::separation`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Separation {
    /// Signed distance: negative when overlapping, by the penetration depth.
    pub distance: f64,
    /// Unit vector from the solid towards the footprint.
    pub away: Vec2,
}

impl Solid {
    /// The solid of a parry shape placed at `pose`: a ball, a cuboid, a convex polygon
    /// or a compound of those. `None` for any other shape.
    pub fn from_parry(pose: &PPose, shape: &SharedShape) -> Option<Solid> {
        if let Some(b) = shape.as_ball() {
            return Some(Solid::Disc(Disc { center: pose.translation, radius: b.radius }));
        }
        if let Some(c) = shape.as_cuboid() {
            let axis = Vec2::new(pose.rotation.re, pose.rotation.im);
            return Some(Solid::Box(OrientedBox { center: pose.translation, axis, half: c.half_extents }));
        }
        if let Some(p) = shape.as_convex_polygon() {
            let mut vertices: Vec<Vec2> = p.points().iter().map(|&v| pose.transform_point(v)).collect();
            vertices.dedup_by(|b, a| (*b - *a).length_squared() == 0.0);
            if vertices.len() > 1 && vertices[0] == vertices[vertices.len() - 1] {
                vertices.pop();
            }
            if vertices.len() < 3 {
                return None;
            }
            // The outward normals from the vertices themselves: parry keeps a normal per
            // hull edge, which can disagree with the edges once a nearly collinear
            // vertex is dropped, and the separating axes must be the edges' own.
            let n = vertices.len();
            let normals = (0..n)
                .map(|i| {
                    let e = vertices[(i + 1) % n] - vertices[i];
                    Vec2::new(e.y, -e.x).normalize()
                })
                .collect();
            return Some(Solid::Polygon(ConvexPolygon { vertices, normals }));
        }
        if let Some(c) = shape.as_compound() {
            let mut parts = Vec::with_capacity(c.shapes().len());
            let mut leaves: Vec<Aabb> = Vec::with_capacity(c.shapes().len());
            for (local, part) in c.shapes() {
                let place = *pose * *local;
                if part.as_compound().is_some() {
                    return None;
                }
                parts.push(Solid::from_parry(&place, part)?);
                leaves.push(part.compute_aabb(&place));
            }
            let index = Bvh::from_leaves(parry2d_f64::partitioning::BvhBuildStrategy::default(), &leaves);
            return Some(Solid::Union { parts, index });
        }
        None
    }

    /// Signed distance and direction from the footprint `fp` to this solid, if the
    /// distance is at most `prediction` (which may be negative: only contacts at
    /// least that deep).
    pub fn contact(&self, fp: &OrientedBox, prediction: f64) -> Option<Contact> {
        match self {
            Solid::Box(b) => cuboid_cuboid::contact(fp, b, prediction),
            Solid::Disc(d) => cuboid_ball::contact(fp, d, prediction),
            Solid::Polygon(p) => cuboid_convex_polygon::contact(fp, p, prediction),
            Solid::Union { parts, index } => {
                // The footprint's bounding box, widened by the prediction: parts beyond
                // it are farther than the prediction (the distance between two sets is
                // at least the gap between their bounding boxes).
                let r = fp.half.x * fp.axis.x.abs() + fp.half.y * fp.axis.y.abs();
                let s = fp.half.x * fp.axis.y.abs() + fp.half.y * fp.axis.x.abs();
                let reach = Vec2::new(r, s) + Vec2::splat(prediction.max(0.0));
                let query = Aabb::new(fp.center - reach, fp.center + reach);
                let mut best: Option<Contact> = None;
                for i in index.intersect_aabb(&query) {
                    if let Some(c) = parts[i as usize].contact(fp, prediction) {
                        if best.is_none_or(|b| c.distance < b.distance) {
                            best = Some(c);
                        }
                    }
                }
                best
            }
        }
    }
}

impl Solid {
    /// [`Solid::contact`]'s distance and direction, without the witness points: the
    /// repulsive force needs no more. Boxes (most obstacles) have a leaner closed form
    /// that skips the world points and, where a corner lies across a face, the square
    /// roots: the same distance and the direction within rounding
    /// (`cuboid_cuboid::tests::separation_is_the_contacts`).
    #[inline]
    pub fn separation(&self, fp: &OrientedBox, prediction: f64) -> Option<Separation> {
        match self {
            Solid::Box(b) => cuboid_cuboid::separation(fp, b, prediction),
            _ => self.contact(fp, prediction).map(|c| Separation { distance: c.distance, away: c.away }),
        }
    }
}

/// The overlapping case's result from the deepest axis: `n` is the unit axis from
/// the footprint towards the solid, `depth_point` the solid's point deepest in the
/// footprint (or the footprint's deepest in the solid, `footprint_side`).
#[inline]
fn overlap(distance: f64, n: Vec2, witness: Vec2, witness_on_footprint: bool) -> Contact {
    // Move the witness across the overlap to its partner on the other shape's face.
    let (on_footprint, on_solid) =
        if witness_on_footprint { (witness, witness + n * distance) } else { (witness - n * distance, witness) };
    Contact { distance, on_footprint, on_solid, away: -n }
}

#[cfg(test)]
mod tests {
    use super::*;
    use parry2d_f64::query;
    use parry2d_f64::shape::Cuboid;
    use proptest::prelude::*;

    /// Distance tolerance against parry's GJK/EPA.
    fn tolerance(d: f64) -> f64 {
        1e-6 * (1.0 + d.abs())
    }

    fn footprint(x: f64, y: f64, theta: f64, hx: f64, hy: f64) -> (OrientedBox, PPose, Cuboid) {
        let place = PPose::new(Vec2::new(x, y), theta);
        let b = OrientedBox {
            center: place.translation,
            axis: Vec2::new(theta.cos(), theta.sin()),
            half: Vec2::new(hx, hy),
        };
        (b, place, Cuboid::new(Vec2::new(hx, hy)))
    }

    /// parry's EPA stops at its own tolerance inside deep overlaps: ~1e-5 relative.
    fn overlap_tolerance(d: f64) -> f64 {
        1e-4 * (1.0 + d.abs())
    }

    /// An overlap's signed distance by the separating axes, from the vertices alone:
    /// the largest gap between the two projections over every edge normal of both
    /// (the reference where parry's EPA is the less exact side). `None` for discs.
    fn separating_axes_distance(fp: &OrientedBox, solid: &Solid) -> Option<f64> {
        fn normals(v: &[Vec2]) -> Vec<Vec2> {
            (0..v.len()).map(|i| (v[(i + 1) % v.len()] - v[i]).perp().normalize()).collect()
        }
        let vertices = |s: &Solid| match s {
            Solid::Box(b) => Some(b.corners().to_vec()),
            Solid::Polygon(p) => Some(p.vertices.clone()),
            _ => None,
        };
        match solid {
            Solid::Union { parts, .. } => parts
                .iter()
                .map(|p| separating_axes_distance(fp, p))
                .try_fold(f64::INFINITY, |m, d| d.map(|d| m.min(d))),
            _ => {
                let (a, b) = (fp.corners().to_vec(), vertices(solid)?);
                let gap = |n: Vec2| {
                    let span = |v: &[Vec2]| {
                        v.iter()
                            .map(|p| p.dot(n))
                            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)))
                    };
                    let ((alo, ahi), (blo, bhi)) = (span(&a), span(&b));
                    (blo - ahi).max(alo - bhi)
                };
                Some(normals(&a).into_iter().chain(normals(&b)).map(gap).fold(f64::NEG_INFINITY, f64::max))
            }
        }
    }

    /// Compares the closed form with parry's `query::contact` for one pair.
    fn check(fp: (OrientedBox, PPose, Cuboid), pose: PPose, shape: SharedShape, prediction: f64) {
        let (b, place, cuboid) = fp;
        let solid = Solid::from_parry(&pose, &shape).expect("a supported shape");
        let ours = solid.contact(&b, prediction);
        // parry panics on a composite with a negative prediction: ask with 0, filter.
        let theirs = if prediction < 0.0 && shape.as_composite_shape().is_some() {
            query::contact(&place, &cuboid, &pose, shape.as_ref(), 0.0).unwrap().filter(|c| c.dist <= prediction)
        } else {
            query::contact(&place, &cuboid, &pose, shape.as_ref(), prediction).unwrap()
        };
        match (ours, theirs) {
            (Some(o), Some(t)) => {
                // In a deep overlap parry's EPA may be the inexact side: then the
                // vertex-only separating-axes value is the reference.
                let exact = (o.distance - t.dist).abs() <= tolerance(t.dist)
                    || (t.dist < 0.0
                        && (o.distance - t.dist).abs() <= overlap_tolerance(t.dist)
                        && separating_axes_distance(&b, &solid)
                            .is_some_and(|d| (o.distance - d).abs() <= 1e-9 * (1.0 + d.abs())));
                assert!(exact, "distance {} vs parry {}", o.distance, t.dist);
                if t.dist > 1e-3 {
                    let away = -t.normal1;
                    assert!(
                        (o.away - away).length() <= 1e-5,
                        "direction {:?} vs parry {:?} at {}",
                        o.away,
                        away,
                        t.dist
                    );
                    assert!(
                        (o.on_footprint - t.point1).length() <= 1e-4
                            || (o.on_solid - t.point2).length() <= 1e-4
                            || ((o.on_footprint - o.on_solid).length() - t.dist).abs() <= tolerance(t.dist),
                        "witness points"
                    );
                }
                assert!((o.away.length() - 1.0).abs() < 1e-9);
            }
            // Either side may drop a pair right at the prediction.
            (Some(o), None) => assert!(o.distance >= prediction - tolerance(prediction), "parry found none: {o:?}"),
            (None, Some(t)) => assert!(t.dist >= prediction - tolerance(prediction), "we found none, parry {}", t.dist),
            (None, None) => {}
        }
    }

    /// The convex hull of `points` (None when they are degenerate).
    pub(super) fn convex(points: &[(f64, f64)]) -> Option<SharedShape> {
        SharedShape::convex_hull(&points.iter().map(|&(x, y)| Vec2::new(x, y)).collect::<Vec<_>>())
    }

    /// A compound of the proptest parts `(x, y, angle, size x, size y, kind)`: kind 0 a
    /// box, 1 a disc, else a triangle.
    pub(super) fn compound(parts: &[(f64, f64, f64, f64, f64, u8)]) -> SharedShape {
        let shapes: Vec<(PPose, SharedShape)> = parts
            .iter()
            .map(|&(px, py, a, sx, sy, kind)| {
                let place = PPose::new(Vec2::new(px, py), a);
                let s = match kind {
                    0 => SharedShape::cuboid(sx, sy),
                    1 => SharedShape::ball(sx),
                    _ => convex(&[(0.0, 0.0), (sx, 0.0), (0.3 * sx, sy)]).expect("a triangle"),
                };
                (place, s)
            })
            .collect();
        SharedShape::compound(shapes)
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

        #[test]
        fn box_distances_match_parry(
            x in -8.0f64..8.0, y in -8.0f64..8.0, th in -4.0f64..4.0,
            hx in 0.1f64..4.0, hy in 0.1f64..3.0,
            bth in -4.0f64..4.0, bx in 0.05f64..5.0, by in 0.05f64..5.0,
            prediction in -1.0f64..12.0,
        ) {
            let pose = PPose::new(Vec2::new(1.0, -2.0), bth);
            check(footprint(x, y, th, hx, hy), pose, SharedShape::cuboid(bx, by), prediction);
        }

        #[test]
        fn disc_distances_match_parry(
            x in -8.0f64..8.0, y in -8.0f64..8.0, th in -4.0f64..4.0,
            hx in 0.1f64..4.0, hy in 0.1f64..3.0, r in 0.05f64..5.0, prediction in -1.0f64..12.0,
        ) {
            check(footprint(x, y, th, hx, hy), PPose::new(Vec2::new(-0.5, 0.7), 0.0), SharedShape::ball(r), prediction);
        }

        #[test]
        fn convex_polygon_distances_match_parry(
            x in -8.0f64..8.0, y in -8.0f64..8.0, th in -4.0f64..4.0,
            hx in 0.1f64..4.0, hy in 0.1f64..3.0,
            pts in proptest::collection::vec((-4.0f64..4.0, -4.0f64..4.0), 3..9),
            prediction in -1.0f64..12.0,
        ) {
            if let Some(shape) = convex(&pts) {
                check(footprint(x, y, th, hx, hy), PPose::IDENTITY, shape, prediction);
            }
        }

        #[test]
        fn compound_distances_match_parry(
            x in -10.0f64..10.0, y in -10.0f64..10.0, th in -4.0f64..4.0,
            parts in proptest::collection::vec((-6.0f64..6.0, -6.0f64..6.0, -2.0f64..2.0, 0.1f64..2.0, 0.1f64..2.0, 0u8..3), 1..6),
            prediction in -1.0f64..12.0,
        ) {
            check(footprint(x, y, th, 2.5, 1.25), PPose::IDENTITY, compound(&parts), prediction);
        }
    }

    /// parry's hull of these points drops a nearly collinear vertex but its normals did
    /// not follow, so a box deep inside took a wrong axis (4e-5 m off in depth).
    #[test]
    fn regression_polygon_normals_are_its_own_edges() {
        let fp = footprint(0.0, -0.6733680835401454, 0.0, 0.1, 0.1);
        let pts = [
            (-3.022640671065381, -1.249499727176312),
            (0.0, 3.21293099816535),
            (-3.5255213792006015, -1.0852279104474445),
            (3.833657118241069, -3.489069189397534),
        ];
        let solid = Solid::from_parry(&PPose::IDENTITY, &convex(&pts).expect("a hull")).expect("a polygon");
        let ours = solid.contact(&fp.0, 0.0).expect("overlapping").distance;
        let reference = separating_axes_distance(&fp.0, &solid).expect("convex");
        assert!((ours - reference).abs() <= 1e-12, "{ours} vs {reference}");
        check(fp, PPose::IDENTITY, convex(&pts).expect("a hull"), 0.0);
    }

    #[test]
    fn touching_and_nested_cases() {
        let fp = footprint(0.0, 0.0, 0.0, 2.0, 1.0);
        // Face to face, 0.5 m apart; edge on edge; corner on corner; deep inside.
        for (x, y, a) in
            [(5.0, 0.0, 0.0), (4.0, 0.0, 0.0), (4.0, 3.0, 0.0), (3.0, 2.0, 0.785), (0.0, 0.0, 0.3), (0.2, 0.1, 0.0)]
        {
            check(fp, PPose::new(Vec2::new(x, y), a), SharedShape::cuboid(2.0, 1.0), 10.0);
        }
        // The disc's centre inside the footprint.
        check(fp, PPose::new(Vec2::new(0.5, 0.2), 0.0), SharedShape::ball(0.3), 10.0);
    }
}
