use super::{MovingObstacle, Obstacle, ObstacleId};
use crate::error::{Error, Result};
use crate::geometry::contact::{OrientedBox, Solid};
use crate::geometry::{Footprint, Pose, Vec2};
use parry2d_f64::bounding_volume::Aabb;
use parry2d_f64::math::Pose as PPose;
use parry2d_f64::partitioning::{Bvh, BvhBuildStrategy};
use parry2d_f64::query;
use parry2d_f64::shape::{Cuboid, SharedShape};
use serde::{Deserialize, Serialize};

/// Axis-aligned world limits in metres. Leaving them counts as a collision.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    pub min: [f64; 2],
    pub max: [f64; 2],
}

impl Bounds {
    pub fn new(min_x: f64, min_y: f64, max_x: f64, max_y: f64) -> Self {
        Bounds { min: [min_x, min_y], max: [max_x, max_y] }
    }

    pub fn validate(&self) -> Result<()> {
        for (name, v) in
            [("min[0]", self.min[0]), ("min[1]", self.min[1]), ("max[0]", self.max[0]), ("max[1]", self.max[1])]
        {
            crate::error::require_finite(name, v)?;
        }
        if self.max[0] <= self.min[0] || self.max[1] <= self.min[1] {
            return Err(Error::argument("max", "bounds must have max > min on both axes"));
        }
        Ok(())
    }

    pub fn width(&self) -> f64 {
        self.max[0] - self.min[0]
    }

    pub fn height(&self) -> f64 {
        self.max[1] - self.min[1]
    }

    pub fn contains(&self, p: Vec2) -> bool {
        p.x >= self.min[0] && p.x <= self.max[0] && p.y >= self.min[1] && p.y <= self.max[1]
    }

    /// Signed distance from `p` to the boundary (positive inside).
    pub fn inner_distance(&self, p: Vec2) -> f64 {
        (p.x - self.min[0]).min(self.max[0] - p.x).min(p.y - self.min[1]).min(self.max[1] - p.y)
    }
}

/// Nearest-point relation between the footprint and one obstacle.
#[derive(Clone, Copy, Debug)]
pub struct Proximity {
    /// Index of the obstacle in [`World::obstacles`].
    pub index: usize,
    /// Signed distance (negative when overlapping, by the penetration depth).
    pub distance: f64,
    /// Closest point on the footprint.
    pub on_footprint: Vec2,
    /// Closest point on the obstacle.
    pub on_obstacle: Vec2,
    /// Unit vector pointing from the obstacle towards the footprint.
    pub away: Vec2,
}

#[derive(Clone)]
struct Collider {
    pose: PPose,
    shape: SharedShape,
    aabb: Aabb,
    /// The shape for the closed-form footprint distances (every shape a scenario can
    /// hold has one; parry's `query::contact` answers if not).
    solid: Option<Solid>,
}

/// How much larger (relative) than one query the square of a [`Neighbourhood`] is:
/// with the field's 10 m cutoff and the paper car, it is searched again every ~3 m.
const NEIGHBOURHOOD_SLACK: f64 = 0.25;

/// Obstacles near a place, kept between the neighbour queries of one rollout (see
/// [`World::for_each_near_in`]). Belongs to one world: a fresh one for another.
#[derive(Clone, Debug, Default)]
pub struct Neighbourhood {
    center: Vec2,
    half: f64,
    candidates: Vec<u32>,
    searched: bool,
}

/// Bounds plus obstacles, with the spatial index used by all queries.
///
/// Cloning is cheap (parry shapes are reference counted) so a planner can take a
/// snapshot of the world while another thread edits its own copy.
#[derive(Clone)]
pub struct World {
    bounds: Bounds,
    obstacles: Vec<Obstacle>,
    colliders: Vec<Collider>,
    bvh: Bvh,
    next_id: u64,
    /// Obstacles on trajectories in time; the static queries above ignore them.
    moving: Vec<MovingObstacle>,
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World").field("bounds", &self.bounds).field("obstacles", &self.obstacles.len()).finish()
    }
}

impl World {
    /// Builds a world, validating bounds, every shape, and id uniqueness.
    pub fn new(bounds: Bounds, obstacles: Vec<Obstacle>) -> Result<Self> {
        bounds.validate().map_err(|e| e.in_field("bounds"))?;
        let mut seen = std::collections::HashSet::new();
        let mut colliders = Vec::with_capacity(obstacles.len());
        for (i, o) in obstacles.iter().enumerate() {
            if !seen.insert(o.id) {
                return Err(Error::argument(format!("obstacles[{i}].id"), format!("duplicate obstacle id {}", o.id)));
            }
            o.shape.validate().map_err(|e| e.in_field(&format!("obstacles[{i}]")))?;
            colliders.push(Self::collider(o).map_err(|e| e.in_field(&format!("obstacles[{i}]")))?);
        }
        let next_id = obstacles.iter().map(|o| o.id.0 + 1).max().unwrap_or(0);
        let mut w = World { bounds, obstacles, colliders, bvh: Bvh::new(), next_id, moving: Vec::new() };
        w.rebuild_index();
        Ok(w)
    }

    fn collider(o: &Obstacle) -> Result<Collider> {
        let (pose, shape) = o.shape.to_parry()?;
        let aabb = shape.compute_aabb(&pose);
        let solid = Solid::from_parry(&pose, &shape);
        Ok(Collider { pose, shape, aabb, solid })
    }

    fn rebuild_index(&mut self) {
        let leaves: Vec<Aabb> = self.colliders.iter().map(|c| c.aabb).collect();
        self.bvh = Bvh::from_leaves(BvhBuildStrategy::default(), &leaves);
    }

    pub fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The obstacles that move in time.
    pub fn moving(&self) -> &[MovingObstacle] {
        &self.moving
    }

    /// Replaces the moving obstacles; their ids must differ from each other and from
    /// the static obstacles' (a weight or an event names one of them).
    pub fn set_moving(&mut self, moving: Vec<MovingObstacle>) -> Result<()> {
        let mut seen: std::collections::HashSet<ObstacleId> = self.obstacles.iter().map(|o| o.id).collect();
        for (i, m) in moving.iter().enumerate() {
            if !seen.insert(m.id) {
                return Err(Error::argument(format!("moving[{i}].id"), format!("duplicate obstacle id {}", m.id)));
            }
        }
        self.next_id = moving.iter().map(|m| m.id.0 + 1).fold(self.next_id, u64::max);
        self.moving = moving;
        Ok(())
    }

    /// The moving obstacles that exist at time `t`, as static obstacles where they are
    /// then (for pictures, exports and the viewer).
    pub fn moving_at(&self, t: f64) -> Vec<Obstacle> {
        self.moving.iter().filter_map(|m| m.shape_at(t).map(|shape| Obstacle { id: m.id, shape })).collect()
    }

    /// True if the footprint at `pose` comes within `margin` of a moving obstacle at
    /// time `t` (static obstacles are [`World::collides`]'s).
    pub fn moving_collides(&self, fp: &Footprint, pose: &Pose, t: f64, margin: f64) -> bool {
        self.moving.iter().any(|m| m.overlaps(fp, pose, t, margin))
    }

    /// Index of the obstacle with `id`, if present.
    pub fn index_of(&self, id: ObstacleId) -> Option<usize> {
        self.obstacles.iter().position(|o| o.id == id)
    }

    /// An id no obstacle uses yet.
    pub fn fresh_id(&self) -> ObstacleId {
        ObstacleId(self.next_id)
    }

    /// Adds an obstacle (its id must be new).
    pub fn add(&mut self, obstacle: Obstacle) -> Result<()> {
        if self.index_of(obstacle.id).is_some() || self.moving.iter().any(|m| m.id == obstacle.id) {
            return Err(Error::argument("id", format!("obstacle id {} already exists", obstacle.id)));
        }
        obstacle.shape.validate()?;
        let c = Self::collider(&obstacle)?;
        self.next_id = self.next_id.max(obstacle.id.0 + 1);
        self.obstacles.push(obstacle);
        self.colliders.push(c);
        self.rebuild_index();
        Ok(())
    }

    /// Removes the obstacle with `id`; returns it.
    pub fn remove(&mut self, id: ObstacleId) -> Result<Obstacle> {
        let i = self.index_of(id).ok_or_else(|| Error::argument("id", format!("no obstacle with id {id}")))?;
        self.colliders.remove(i);
        let o = self.obstacles.remove(i);
        self.rebuild_index();
        Ok(o)
    }

    /// Replaces the shape of obstacle `id` (a move or a resize).
    pub fn set_shape(&mut self, id: ObstacleId, shape: crate::geometry::Shape) -> Result<()> {
        let i = self.index_of(id).ok_or_else(|| Error::argument("id", format!("no obstacle with id {id}")))?;
        shape.validate()?;
        let o = Obstacle { id, shape };
        let c = Self::collider(&o)?;
        self.obstacles[i] = o;
        self.colliders[i] = c;
        self.rebuild_index();
        Ok(())
    }

    fn query_aabb(&self, fp: &Footprint, pose: &Pose, margin: f64) -> Aabb {
        let c = fp.center(pose);
        let r = fp.bounding_radius() + margin;
        Aabb::new(c - Vec2::splat(r), c + Vec2::splat(r))
    }

    /// True if the footprint at `pose` overlaps an obstacle or leaves the bounds.
    pub fn collides(&self, fp: &Footprint, pose: &Pose) -> bool {
        if !pose.is_finite() {
            return true;
        }
        if fp.corners(pose).iter().any(|&c| !self.bounds.contains(c)) {
            return true;
        }
        let place = fp.placement(pose);
        let aabb = self.query_aabb(fp, pose, 0.0);
        let hit = self.bvh.intersect_aabb(&aabb).any(|i| {
            let c = &self.colliders[i as usize];
            query::intersection_test(&place, fp.shape(), &c.pose, c.shape.as_ref())
                .map(|r| r.intersecting)
                .unwrap_or(true)
        });
        hit
    }

    /// True if the disc of `radius` at `p` overlaps an obstacle or leaves the bounds.
    /// Used by prior-path planners that model the vehicle by its width.
    pub fn disc_collides(&self, p: Vec2, radius: f64) -> bool {
        if !(p.x.is_finite() && p.y.is_finite()) || self.bounds.inner_distance(p) < radius {
            return true;
        }
        self.capsule_collides(p, p, radius)
    }

    /// True if a disc of `radius` swept along the segment `a`-`b` hits anything.
    /// Checked as a capsule, exactly.
    pub fn segment_collides(&self, a: Vec2, b: Vec2, radius: f64) -> bool {
        if !(a.x.is_finite() && a.y.is_finite() && b.x.is_finite() && b.y.is_finite()) {
            return true;
        }
        if self.bounds.inner_distance(a) < radius || self.bounds.inner_distance(b) < radius {
            return true;
        }
        self.capsule_collides(a, b, radius)
    }

    /// The obstacle test of [`Self::segment_collides`] and [`Self::disc_collides`]: the
    /// closed form of [`Solid::touches_capsule`], parry's GJK for a shape without one.
    fn capsule_collides(&self, a: Vec2, b: Vec2, radius: f64) -> bool {
        let r = Vec2::splat(radius);
        let aabb = Aabb::new(a.min(b) - r, a.max(b) + r);
        let hit = self.bvh.intersect_aabb(&aabb).any(|i| {
            let c = &self.colliders[i as usize];
            match &c.solid {
                Some(solid) => solid.touches_capsule(a, b, radius),
                None => {
                    let capsule = parry2d_f64::shape::Capsule::new(a, b, radius.max(1e-9));
                    query::intersection_test(&PPose::IDENTITY, &capsule, &c.pose, c.shape.as_ref())
                        .map(|r| r.intersecting)
                        .unwrap_or(true)
                }
            }
        });
        hit
    }

    /// Distance from `origin` along the unit direction `dir` to the first obstacle the
    /// ray hits within `max_distance` (an origin inside an obstacle hits at 0), not
    /// counting obstacle `skip`; `None` if it hits none. The bounds do not stop rays.
    pub fn ray_hit(&self, origin: Vec2, dir: Vec2, max_distance: f64, skip: Option<ObstacleId>) -> Option<f64> {
        let end = origin + dir * max_distance;
        let aabb = Aabb::new(origin.min(end), origin.max(end));
        let ray = query::Ray::new(origin, dir);
        self.bvh
            .intersect_aabb(&aabb)
            .filter(|&i| Some(self.obstacles[i as usize].id) != skip)
            .filter_map(|i| {
                let c = &self.colliders[i as usize];
                c.shape.cast_ray(&c.pose, &ray, max_distance, true)
            })
            .min_by(f64::total_cmp)
    }

    /// Calls `f` for every obstacle within `radius` of the footprint at `pose`, with
    /// the signed distance and closest points (paper eq. 2's `s_ob_i`, measured from
    /// the footprint rather than a point).
    ///
    /// Distances are the closed forms of [`crate::geometry::contact`] (within 1e-6 m
    /// of parry's GJK, which they replace here for speed).
    pub fn for_each_near(&self, fp: &Footprint, pose: &Pose, radius: f64, mut f: impl FnMut(Proximity)) {
        let aabb = self.query_aabb(fp, pose, radius);
        let rect = fp.oriented_box(pose);
        for i in self.bvh.intersect_aabb(&aabb) {
            if let Some(p) = self.proximity(i as usize, &rect, radius) {
                f(p);
            }
        }
    }

    /// As [`World::for_each_near`], with the index search shared by nearby queries:
    /// `hood` keeps the obstacles whose bounding boxes meet a square somewhat larger
    /// than one query needs, and is searched again only when a footprint leaves it.
    /// Obstacles are visited in index order, so the result (and a force summed over
    /// it) does not depend on what `hood` held before: every obstacle within `radius`
    /// is a candidate, and the candidates beyond it fail the distance test.
    pub fn for_each_near_in(
        &self,
        hood: &mut Neighbourhood,
        fp: &Footprint,
        pose: &Pose,
        radius: f64,
        f: impl FnMut(Proximity),
    ) {
        self.for_each_near_box(hood, &fp.oriented_box(pose), radius, f)
    }

    /// As [`World::for_each_near_in`] for the footprint rectangle `rect` itself (the
    /// force field has it at hand, with its heading's sine and cosine).
    pub fn for_each_near_box(
        &self,
        hood: &mut Neighbourhood,
        rect: &OrientedBox,
        radius: f64,
        mut f: impl FnMut(Proximity),
    ) {
        self.for_each_candidate(hood, rect, radius, |i| {
            if let Some(p) = self.proximity(i, rect, radius) {
                f(p);
            }
        });
    }

    /// As [`World::for_each_near_box`] with each obstacle's index, signed distance and
    /// unit direction away from it only ([`Solid::separation`]): the repulsive force
    /// (eq. 2) needs no witness points. The same obstacles, distances within rounding
    /// of [`World::for_each_near_box`]'s (`separations_are_the_proximities`).
    pub fn for_each_separation_box(
        &self,
        hood: &mut Neighbourhood,
        rect: &OrientedBox,
        radius: f64,
        mut f: impl FnMut(usize, f64, Vec2),
    ) {
        self.for_each_candidate(hood, rect, radius, |i| match &self.colliders[i].solid {
            Some(solid) => {
                if let Some(p) = solid.separation(rect, radius) {
                    f(i, p.distance, p.away);
                }
            }
            None => {
                if let Some(p) = self.proximity(i, rect, radius) {
                    f(i, p.distance, p.away);
                }
            }
        });
    }

    /// The obstacles [`World::for_each_near_box`] measures, in index order.
    #[inline(always)]
    fn for_each_candidate(&self, hood: &mut Neighbourhood, rect: &OrientedBox, radius: f64, mut f: impl FnMut(usize)) {
        let c = rect.center;
        // The footprint's bounding radius, as `Footprint::bounding_radius` computes it.
        let need = rect.half.length() + radius.max(0.0);
        let off = (c - hood.center).abs().max_element();
        let inside =
            matches!((off + need).partial_cmp(&hood.half), Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal));
        if !hood.searched || !inside {
            let half = need * (1.0 + NEIGHBOURHOOD_SLACK);
            hood.center = c;
            hood.half = half;
            hood.candidates.clear();
            hood.candidates.extend(self.bvh.intersect_aabb(&Aabb::new(c - Vec2::splat(half), c + Vec2::splat(half))));
            hood.candidates.sort_unstable();
            hood.searched = true;
        }
        let (lo, hi) = (c - Vec2::splat(need), c + Vec2::splat(need));
        // The footprint lies within `rect.half.length()` of its centre and an obstacle
        // within its bounding box, so a box farther than `need` from the centre holds
        // no obstacle within `radius`: the contact would be rejected, at ten times the
        // cost. The margin keeps every pair the contact could accept by rounding.
        let reach2 = need * need * (1.0 + 1e-9);
        for &i in &hood.candidates {
            // The index's own test for this query's square: cheaper than a distance.
            let b = &self.colliders[i as usize].aabb;
            if b.mins.x > hi.x || b.mins.y > hi.y || b.maxs.x < lo.x || b.maxs.y < lo.y {
                continue;
            }
            let gap = (b.mins - c).max(c - b.maxs).max(Vec2::ZERO);
            if gap.length_squared() > reach2 {
                continue;
            }
            f(i as usize);
        }
    }

    /// The proximity of obstacle `i` to the footprint rectangle `rect`, if within `radius`.
    #[inline]
    fn proximity(&self, i: usize, rect: &OrientedBox, radius: f64) -> Option<Proximity> {
        let c = &self.colliders[i];
        if let Some(solid) = &c.solid {
            let ct = solid.contact(rect, radius)?;
            return Some(Proximity {
                index: i,
                distance: ct.distance,
                on_footprint: ct.on_footprint,
                on_obstacle: ct.on_solid,
                away: ct.away,
            });
        }
        let place = PPose {
            rotation: parry2d_f64::math::Rotation::from_cos_sin_unchecked(rect.axis.x, rect.axis.y),
            translation: rect.center,
        };
        let fp_shape = Cuboid::new(rect.half);
        let fp = &fp_shape;
        // parry panics on a composite shape (a non-convex polygon) with a negative
        // prediction, which `clearance` passes for a footprint already outside the
        // bounds: ask with 0 and keep only contacts that deep.
        let ct = if radius < 0.0 && c.shape.as_composite_shape().is_some() {
            query::contact(&place, fp, &c.pose, c.shape.as_ref(), 0.0).ok().flatten().filter(|ct| ct.dist <= radius)
        } else {
            query::contact(&place, fp, &c.pose, c.shape.as_ref(), radius).ok().flatten()
        }?;
        let away = -ct.normal1;
        let away = if away.is_finite() && away.length_squared() > 0.0 { away } else { Vec2::new(1.0, 0.0) };
        Some(Proximity { index: i, distance: ct.dist, on_footprint: ct.point1, on_obstacle: ct.point2, away })
    }

    /// Signed clearance of the footprint at `pose`: distance to the nearest obstacle or
    /// bound edge, negative when overlapping; capped at `max_distance`.
    ///
    /// Searches a small radius first and widens only when nothing is that close,
    /// since most queries (streets, corridors) find a wall within a few metres.
    pub fn clearance(&self, fp: &Footprint, pose: &Pose, max_distance: f64) -> f64 {
        let mut best = max_distance;
        for c in fp.corners(pose) {
            best = best.min(self.bounds.inner_distance(c));
        }
        let mut radius = (0.25 * max_distance).max(fp.width).min(max_distance);
        loop {
            let r = radius.min(best);
            self.for_each_near(fp, pose, r, |p| best = best.min(p.distance));
            if best <= r || r >= max_distance {
                return best;
            }
            radius *= 2.0;
        }
    }

    /// Signed distance from a point to the nearest obstacle (negative inside), capped.
    pub fn point_clearance(&self, p: Vec2, max_distance: f64) -> f64 {
        let mut best = max_distance.min(self.bounds.inner_distance(p));
        let aabb = Aabb::new(p - Vec2::splat(max_distance), p + Vec2::splat(max_distance));
        for i in self.bvh.intersect_aabb(&aabb) {
            let c = &self.colliders[i as usize];
            // Solid projection tells inside from outside; the boundary projection
            // gives the depth when inside (a solid projection would return p itself).
            let solid = query::PointQuery::project_point(c.shape.as_ref(), &c.pose, p, true);
            let d = if solid.is_inside {
                let boundary = query::PointQuery::project_point(c.shape.as_ref(), &c.pose, p, false);
                let depth = (boundary.point - p).length();
                // At a ball's exact centre parry's boundary projection is NaN (no
                // direction), which `min` would ignore: the point is still inside.
                if depth.is_finite() {
                    -depth
                } else {
                    0.0
                }
            } else {
                (solid.point - p).length()
            };
            best = best.min(d);
        }
        best
    }

    /// Fraction of the bounds' area covered by obstacles (shapes may not overlap for
    /// this to be exact; built-in scenarios guarantee that).
    pub fn coverage(&self) -> f64 {
        let a: f64 = self.obstacles.iter().map(|o| o.shape.area()).sum();
        a / (self.bounds.width() * self.bounds.height())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{vec2, Shape};

    fn world() -> World {
        World::new(
            Bounds::new(0.0, 0.0, 100.0, 100.0),
            vec![
                Obstacle::new(1, Shape::Rectangle { center: [50.0, 50.0], size: [10.0, 10.0], angle: 0.0 }),
                Obstacle::new(2, Shape::Circle { center: [20.0, 80.0], radius: 3.0 }),
            ],
        )
        .unwrap()
    }

    #[test]
    fn collision_and_clearance_agree() {
        let w = world();
        let fp = Footprint::new(4.0, 2.0, 0.0);
        let free = Pose::new(30.0, 50.0, 0.0);
        assert!(!w.collides(&fp, &free));
        let c = w.clearance(&fp, &free, 50.0);
        assert!((c - (45.0 - 32.0)).abs() < 1e-6, "{c}");
        let hit = Pose::new(44.0, 50.0, 0.0);
        assert!(w.collides(&fp, &hit));
        assert!(w.clearance(&fp, &hit, 50.0) < 0.0);
        assert!(w.collides(&fp, &Pose::new(1.0, 50.0, 0.0)), "outside bounds");
    }

    #[test]
    fn nearest_point_of_each_obstacle() {
        let w = world();
        let fp = Footprint::new(4.0, 2.0, 0.0);
        let mut seen = vec![];
        w.for_each_near(&fp, &Pose::new(30.0, 65.0, 0.0), 30.0, |p| seen.push(p));
        assert_eq!(seen.len(), 2);
        for p in seen {
            assert!((p.on_footprint - p.on_obstacle).length() - p.distance.abs() < 1e-6);
            assert!(p.away.dot(p.on_footprint - p.on_obstacle) > 0.0);
        }
    }

    #[test]
    fn neighbour_distances_are_parrys_within_tolerance() {
        let obstacles = (0..40)
            .map(|i| {
                let (x, y) = (5.0 + (i % 8) as f64 * 12.0, 5.0 + (i / 8) as f64 * 18.0);
                let shape = match i % 4 {
                    0 => Shape::Rectangle { center: [x, y], size: [6.0, 3.0], angle: 0.0 },
                    1 => Shape::Rectangle { center: [x, y], size: [4.0, 7.0], angle: 0.1 * i as f64 },
                    2 => Shape::Circle { center: [x, y], radius: 2.0 },
                    // A U: a compound of convex parts.
                    _ => Shape::Polygon {
                        points: vec![
                            [x, y],
                            [x + 6.0, y],
                            [x + 6.0, y + 5.0],
                            [x + 4.0, y + 5.0],
                            [x + 4.0, y + 2.0],
                            [x + 2.0, y + 2.0],
                            [x + 2.0, y + 5.0],
                            [x, y + 5.0],
                        ],
                    },
                };
                Obstacle::new(i, shape)
            })
            .collect();
        let w = World::new(Bounds::new(0.0, 0.0, 100.0, 100.0), obstacles).unwrap();
        let fp = Footprint::new(4.5, 2.0, 1.2);
        let tol = |d: f64| 1e-6 * (1.0 + d.abs());
        for k in 0..3000 {
            let pose = Pose::new((k % 97) as f64 * 1.03, (k / 30) as f64 * 1.01, k as f64 * 0.61);
            let radius = [0.0, 2.0, 10.0][k % 3];
            let mut got = std::collections::HashMap::new();
            w.for_each_near(&fp, &pose, radius, |p| {
                got.insert(p.index, p);
            });
            let place = fp.placement(&pose);
            for j in w.bvh.intersect_aabb(&w.query_aabb(&fp, &pose, radius)) {
                let c = &w.colliders[j as usize];
                let theirs = query::contact(&place, fp.shape(), &c.pose, c.shape.as_ref(), radius).unwrap();
                match (got.remove(&(j as usize)), theirs) {
                    (Some(p), Some(ct)) => {
                        assert!(
                            (p.distance - ct.dist).abs() <= tol(ct.dist),
                            "{} vs {} at {pose:?}",
                            p.distance,
                            ct.dist
                        );
                        if ct.dist > 1e-3 {
                            assert!((p.away + ct.normal1).length() < 1e-5, "direction at {pose:?}");
                        }
                    }
                    (Some(p), None) => assert!(p.distance >= radius - tol(radius), "{p:?}"),
                    (None, Some(ct)) => assert!(ct.dist >= radius - tol(radius), "{ct:?}"),
                    (None, None) => {}
                }
            }
            assert!(got.is_empty(), "only obstacles the index returns: {pose:?}");
        }
    }

    #[test]
    fn a_shared_neighbourhood_finds_what_a_fresh_query_finds() {
        let obstacles = (0..60)
            .map(|i| {
                let (x, y) = (4.0 + (i % 10) as f64 * 9.5, 4.0 + (i / 10) as f64 * 15.0);
                Obstacle::new(i, Shape::Rectangle { center: [x, y], size: [5.0, 3.0], angle: 0.2 * i as f64 })
            })
            .collect();
        let w = World::new(Bounds::new(0.0, 0.0, 100.0, 100.0), obstacles).unwrap();
        let fp = Footprint::new(4.5, 2.0, 1.2);
        let mut hood = Neighbourhood::default();
        // A wandering walk with steps of 0.5 m and the odd jump.
        let (mut x, mut y, mut th) = (10.0f64, 10.0f64, 0.0f64);
        for k in 0..4000 {
            th += ((k * 7919) % 13) as f64 * 0.05 - 0.3;
            x = (x + 0.5 * th.cos()).rem_euclid(100.0);
            y = (y + 0.5 * th.sin()).rem_euclid(100.0);
            if k % 500 == 0 {
                x = (x + 37.0) % 100.0;
            }
            let pose = Pose::new(x, y, th);
            for radius in [10.0, 3.0] {
                let mut fresh = vec![];
                w.for_each_near(&fp, &pose, radius, |p| fresh.push((p.index, p.distance.to_bits())));
                fresh.sort_unstable();
                let mut shared = vec![];
                w.for_each_near_in(&mut hood, &fp, &pose, radius, |p| shared.push((p.index, p.distance.to_bits())));
                assert_eq!(shared, fresh, "at {pose:?}, radius {radius}");
            }
        }
    }

    /// The field's lean query against the full one, over boxes (the lean closed form),
    /// discs and polygons (the full one, reduced), on a walk that touches some of them.
    #[test]
    fn separations_are_the_proximities() {
        let obstacles = (0..60)
            .map(|i| {
                let (x, y) = (4.0 + (i % 10) as f64 * 9.5, 4.0 + (i / 10) as f64 * 15.0);
                let shape = match i % 4 {
                    0 => Shape::Circle { center: [x, y], radius: 2.0 },
                    1 => Shape::Polygon { points: vec![[x - 2.0, y - 1.0], [x + 3.0, y], [x, y + 2.5]] },
                    _ => Shape::Rectangle { center: [x, y], size: [5.0, 3.0], angle: 0.2 * i as f64 },
                };
                Obstacle::new(i, shape)
            })
            .collect();
        let w = World::new(Bounds::new(0.0, 0.0, 100.0, 100.0), obstacles).unwrap();
        let fp = Footprint::new(4.5, 2.0, 1.2);
        let (mut hood, mut lean_hood) = (Neighbourhood::default(), Neighbourhood::default());
        let (mut x, mut y, mut th) = (10.0f64, 10.0f64, 0.0f64);
        let mut overlaps = 0;
        for k in 0..4000 {
            th += ((k * 7919) % 13) as f64 * 0.05 - 0.3;
            x = (x + 0.5 * th.cos()).rem_euclid(100.0);
            y = (y + 0.5 * th.sin()).rem_euclid(100.0);
            let pose = Pose::new(x, y, th);
            let rect = fp.oriented_box(&pose);
            let mut full = vec![];
            w.for_each_near_box(&mut hood, &rect, 10.0, |p| full.push((p.index, p.distance, p.away)));
            let mut lean = vec![];
            w.for_each_separation_box(&mut lean_hood, &rect, 10.0, |i, d, away| lean.push((i, d, away)));
            assert_eq!(lean.len(), full.len(), "at {pose:?}");
            for (&(i, d, away), &(j, e, toward)) in lean.iter().zip(&full) {
                assert_eq!(i, j);
                assert!((d - e).abs() <= 1e-12 * (1.0 + e.abs()), "{d} vs {e} at {pose:?}");
                if e.abs() > 1e-6 {
                    assert!((away - toward).length() <= 1e-9, "{away:?} vs {toward:?} at {pose:?}");
                }
                overlaps += usize::from(e < 0.0);
            }
        }
        assert!(overlaps > 0, "the walk meets some obstacles");
    }

    #[test]
    fn a_ray_stops_at_the_nearest_obstacle_it_may_skip() {
        use crate::geometry::{vec2, Shape};
        let w = World::new(
            Bounds::new(0.0, 0.0, 100.0, 100.0),
            vec![
                Obstacle::new(1, Shape::Circle { center: [30.0, 50.0], radius: 2.0 }),
                Obstacle::new(2, Shape::Rectangle { center: [60.0, 50.0], size: [4.0, 10.0], angle: 0.0 }),
            ],
        )
        .unwrap();
        let (o, east) = (vec2(10.0, 50.0), vec2(1.0, 0.0));
        assert!((w.ray_hit(o, east, 100.0, None).unwrap() - 18.0).abs() < 1e-9);
        assert!((w.ray_hit(o, east, 100.0, Some(ObstacleId(1))).unwrap() - 48.0).abs() < 1e-9);
        assert_eq!(w.ray_hit(o, east, 10.0, None), None, "out of reach");
        assert_eq!(w.ray_hit(o, vec2(0.0, 1.0), 100.0, None), None, "the bounds do not stop rays");
        assert_eq!(w.ray_hit(vec2(30.0, 50.0), east, 5.0, None), Some(0.0), "from inside");
    }

    #[test]
    fn clearance_outside_the_bounds_next_to_a_polygon_does_not_panic() {
        let u = Shape::Polygon {
            points: vec![
                [1.0, 10.0],
                [7.0, 10.0],
                [7.0, 16.0],
                [5.0, 16.0],
                [5.0, 12.0],
                [3.0, 12.0],
                [3.0, 16.0],
                [1.0, 16.0],
            ],
        };
        let w = World::new(Bounds::new(0.0, 0.0, 50.0, 50.0), vec![Obstacle::new(0, u)]).unwrap();
        let fp = Footprint::new(4.0, 2.0, 0.0);
        // Centre 0.5 m inside the left bound: corners 1.5 m outside; the U is 0.5 m away.
        let c = w.clearance(&fp, &Pose::new(0.5, 13.0, 0.0), 20.0);
        assert!((c + 1.5).abs() < 1e-9, "{c}");
        // Overlapping the U's left arm deeper than the bounds violation.
        let c = w.clearance(&fp, &Pose::new(1.8, 14.0, 0.0), 20.0);
        assert!(c < -0.2, "{c}");
    }

    #[test]
    fn duplicate_ids_are_rejected() {
        let r = Shape::Circle { center: [5.0, 5.0], radius: 1.0 };
        let e = World::new(Bounds::new(0.0, 0.0, 10.0, 10.0), vec![Obstacle::new(1, r.clone()), Obstacle::new(1, r)]);
        assert!(e.unwrap_err().to_string().contains("duplicate obstacle id 1"));
    }

    #[test]
    fn edits_keep_ids_stable() {
        let mut w = world();
        let id = w.fresh_id();
        w.add(Obstacle::new(id.0, Shape::Circle { center: [80.0, 20.0], radius: 2.0 })).unwrap();
        w.remove(ObstacleId(1)).unwrap();
        assert_eq!(w.index_of(ObstacleId(2)), Some(0));
        assert_eq!(w.index_of(id), Some(1));
        assert!(w.disc_collides(vec2(80.0, 20.0), 0.5));
        assert!(!w.disc_collides(vec2(50.0, 50.0), 0.5), "removed obstacle no longer collides");
        assert!(w.segment_collides(vec2(70.0, 20.0), vec2(90.0, 20.0), 0.1));
    }

    #[test]
    fn widening_clearance_search_equals_one_wide_query() {
        let w = world();
        let fp = Footprint::new(4.0, 2.0, 1.0);
        for i in 0..400 {
            let pose = Pose::new(5.0 + (i % 20) as f64 * 4.5, 5.0 + (i / 20) as f64 * 4.5, i as f64 * 0.37);
            let mut wide = 20.0f64;
            for c in fp.corners(&pose) {
                wide = wide.min(w.bounds().inner_distance(c));
            }
            w.for_each_near(&fp, &pose, 20.0, |p| wide = wide.min(p.distance));
            assert_eq!(w.clearance(&fp, &pose, 20.0), wide, "pose {pose:?}");
        }
    }

    #[test]
    fn point_clearance_is_negative_depth_inside() {
        let w = world();
        // 2 m inside the left edge of the 10 x 10 square centred at (50, 50).
        let d = w.point_clearance(vec2(47.0, 50.0), 10.0);
        assert!((d + 2.0).abs() < 1e-9, "{d}");
        assert!((w.point_clearance(vec2(40.0, 50.0), 10.0) - 5.0).abs() < 1e-9);
    }
}
