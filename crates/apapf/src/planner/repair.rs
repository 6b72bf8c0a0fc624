//! Local repair of a prior path around an obstacle that appeared on it, so reactive
//! replanning (paper section V) can keep the tuned weights and the route and only
//! bend the path, instead of searching a new one. A head-on obstacle centred on the
//! path is the potential field's worst case: its repulsion points straight back and
//! has no side to push the vehicle to, so a detour waypoint pair gives the side.

use crate::geometry::{point_segment_distance, Shape, Vec2};
use crate::world::World;

/// Point of `path` at arc length `s` (clamped to the path).
fn point_at(path: &[Vec2], cum: &[f64], s: f64) -> Vec2 {
    let s = s.clamp(0.0, *cum.last().unwrap_or(&0.0));
    for i in 0..path.len() - 1 {
        if s <= cum[i + 1] {
            let seg = cum[i + 1] - cum[i];
            let t = if seg > 0.0 { (s - cum[i]) / seg } else { 0.0 };
            return path[i] + (path[i + 1] - path[i]) * t;
        }
    }
    *path.last().expect("non-empty")
}

/// Detours of `path` around `obstacle`, each collision-free for a disc of `radius`
/// (checked with [`World::segment_collides`] in `world`, which must contain the
/// obstacle), shortest first. Empty if the path does not pass near the obstacle or
/// no side is free.
///
/// The detour leaves the path `lead` metres before the obstacle, passes it at
/// `radius + clearance` beyond its extent on either side, and rejoins `lead`
/// metres after it.
pub fn detours_around(
    world: &World,
    path: &[Vec2],
    obstacle: &Shape,
    radius: f64,
    clearance: f64,
    lead: f64,
) -> Vec<Vec<Vec2>> {
    if path.len() < 2 {
        return Vec::new();
    }
    let c = obstacle.center();
    // Nearest segment and the arc position of the obstacle's projection on it.
    let mut cum = vec![0.0];
    for w in path.windows(2) {
        cum.push(cum.last().copied().unwrap_or(0.0) + (w[1] - w[0]).length());
    }
    let (mut best, mut seg, mut proj) = (f64::INFINITY, 0, path[0]);
    for i in 0..path.len() - 1 {
        let (d, q) = point_segment_distance(c, path[i], path[i + 1]);
        if d < best {
            (best, seg, proj) = (d, i, q);
        }
    }
    let dir = path[seg + 1] - path[seg];
    let len = dir.length();
    if len <= 0.0 {
        return Vec::new();
    }
    let t = dir / len;
    let n = Vec2::new(-t.y, t.x);
    // Extent of the obstacle along t and n, from its parry AABB corners.
    let Ok((pose, shape)) = obstacle.to_parry() else { return Vec::new() };
    let aabb = shape.compute_aabb(&pose);
    let corners = [aabb.mins, Vec2::new(aabb.maxs.x, aabb.mins.y), aabb.maxs, Vec2::new(aabb.mins.x, aabb.maxs.y)];
    let along = corners.iter().map(|p| (*p - c).dot(t).abs()).fold(0.0, f64::max);
    let across = corners.iter().map(|p| (*p - c).dot(n).abs()).fold(0.0, f64::max);
    if best > across + radius + clearance {
        return Vec::new(); // the path already passes clear of it
    }
    let s_c = cum[seg] + (proj - path[seg]).length();
    let total = *cum.last().unwrap_or(&0.0);
    let (s_in, s_out) = ((s_c - along - lead).max(0.0), (s_c + along + lead).min(total));
    let offset = across + radius + clearance;
    let mut out: Vec<(f64, Vec<Vec2>)> = Vec::new();
    for side in [1.0, -1.0] {
        let mut p: Vec<Vec2> = path.iter().zip(&cum).filter(|(_, s)| **s < s_in).map(|(q, _)| *q).collect();
        p.push(point_at(path, &cum, s_in));
        p.push(c + n * (side * offset) - t * (along + radius));
        p.push(c + n * (side * offset) + t * (along + radius));
        p.push(point_at(path, &cum, s_out));
        p.extend(path.iter().zip(&cum).filter(|(_, s)| **s > s_out).map(|(q, _)| *q));
        p.dedup_by(|a, b| (*a - *b).length() < 1e-9);
        if p.windows(2).all(|w| !world.segment_collides(w[0], w[1], radius)) {
            out.push((crate::geometry::polyline_length(&p), p));
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out.into_iter().map(|(_, p)| p).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2;
    use crate::world::{Bounds, Obstacle};

    #[test]
    fn detour_passes_a_box_on_the_path_on_a_free_side() {
        let car = Shape::Rectangle { center: [50.0, 20.0], size: [4.5, 2.0], angle: 0.0 };
        // A wall just below the path: only the upper side is free.
        let wall = Shape::Rectangle { center: [50.0, 16.0], size: [40.0, 2.0], angle: 0.0 };
        let world =
            World::new(Bounds::new(0.0, 0.0, 100.0, 40.0), vec![Obstacle::new(0, car.clone()), Obstacle::new(1, wall)])
                .unwrap();
        let path = [vec2(5.0, 20.0), vec2(95.0, 20.0)];
        let d = detours_around(&world, &path, &car, 1.5, 0.5, 6.0);
        assert_eq!(d.len(), 1, "only the side away from the wall");
        assert!(d[0].iter().any(|p| p.y > 22.9), "passes above, 3 m off the path: {:?}", d[0]);
        assert_eq!(d[0][0], path[0]);
        assert_eq!(*d[0].last().unwrap(), path[1]);
        // A path far from the obstacle needs no detour.
        assert!(detours_around(&world, &[vec2(5.0, 35.0), vec2(95.0, 35.0)], &car, 1.5, 0.5, 6.0).is_empty());
    }
}
