//! Route search on the clearance map: the shortest corridor a disc of the
//! vehicle's half-width (plus margin) can follow from start to goal, as a polyline
//! in metres. It is a prior path for the directive force that finds one-cell doors
//! and maze corridors at once, where sampling rarely threads them.
//!
//! - [`astar`]: A* over raster cells ([`CellSearch`]).
//! - [`simplify`]: string pulling and corner easing on the map.
//! - [`GridRouteSource`]: the [`crate::optimize::bank::PriorPathSource`] that gives the
//!   best route, then alternatives of other homotopy.
//!
//! Soundness: a cell is passable when its value is at least `radius + s sqrt(2) / 2`
//! (`s` the cell size), so the disc is free along every step between passable
//! neighbours (each point of a step is within half a diagonal of its ends). The
//! pieces from the start and to the goal are checked exactly with
//! `World::segment_collides`; shortcuts by the map's proven bound.

pub mod astar;
pub mod simplify;
mod source;

pub use astar::{CellPath, CellSearch};
pub use source::{GridRouteConfig, GridRouteSource};

use crate::geometry::{polyline_length, Vec2};
use crate::world::{ClearanceMap, World};

/// What a route must keep and what it prefers.
#[derive(Clone, Debug, PartialEq)]
pub struct RouteCost {
    /// Disc radius the route must keep free (m).
    pub radius: f64,
    /// Clearance (m) below which a cell costs extra, so routes keep to the middle of
    /// wide streets and swing wide around corners where there is room.
    pub preferred: f64,
    /// Extra cost per metre in a cell at the hard minimum, falling linearly to 0 at
    /// `preferred` (0: plain shortest route).
    pub weight: f64,
    /// Turning radius used to ease corners (m; 0: no easing).
    pub turning_radius: f64,
}

impl RouteCost {
    /// Weight of a cell of clearance `v` (infinite when the disc does not fit).
    pub fn cell_weight(&self, map: &ClearanceMap, v: f64) -> f64 {
        let hard = self.radius + 0.5 * std::f64::consts::SQRT_2 * map.cell();
        if v < hard {
            return f64::INFINITY;
        }
        let span = (self.preferred - hard).max(1e-9);
        1.0 + self.weight * ((self.preferred - v) / span).clamp(0.0, 1.0)
    }
}

/// A route found on the clearance map.
#[derive(Clone, Debug, PartialEq)]
pub struct Route {
    /// Polyline from the start to the goal (m), simplified and eased.
    pub points: Vec<Vec2>,
    /// Its length (m).
    pub length: f64,
    /// The cell route it was simplified from (cell centres between start and goal).
    pub cell_points: Vec<Vec2>,
    /// Cells the search expanded.
    pub expanded: usize,
}

/// Passable cells within `reach` of `p` that a straight free segment joins to `p`,
/// nearest first (at most `limit` exact segment checks), with the segment lengths.
fn anchors(
    map: &ClearanceMap,
    world: &World,
    cost: &RouteCost,
    extra: &dyn Fn(usize) -> f64,
    p: Vec2,
    reach: f64,
    limit: usize,
) -> Vec<(usize, f64)> {
    let lo = map.nearest_cell(p - Vec2::splat(reach));
    let hi = map.nearest_cell(p + Vec2::splat(reach));
    let mut near = Vec::new();
    for r in lo.1..=hi.1 {
        for c in lo.0..=hi.0 {
            let d = (map.cell_center(c, r) - p).length();
            let i = r * map.cols() + c;
            if d <= reach && (cost.cell_weight(map, map.value(c, r)) + extra(i)).is_finite() {
                near.push((i, d));
            }
        }
    }
    near.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    near.into_iter()
        .take(limit)
        .filter(|&(i, _)| !world.segment_collides(p, map.cell_center(i % map.cols(), i / map.cols()), cost.radius))
        .collect()
}

/// The cheapest route for `cost` from `start` to `goal` on `map` (built from
/// `world`), with `extra(cell)` added to each cell's weight (alternatives raise it
/// near earlier routes). `None` when no passable corridor joins them, or start or
/// goal has no free segment to a passable cell within `2 radius + 2 s`.
pub fn find_route(
    map: &ClearanceMap,
    world: &World,
    start: Vec2,
    goal: Vec2,
    cost: &RouteCost,
    extra: &dyn Fn(usize) -> f64,
    search: &mut CellSearch,
) -> Option<Route> {
    if world.disc_collides(start, cost.radius) || world.disc_collides(goal, cost.radius) {
        return None;
    }
    let s = map.cell();
    let reach = 2.0 * (cost.radius + s);
    let starts = anchors(map, world, cost, extra, start, reach, 32);
    let targets = anchors(map, world, cost, extra, goal, reach, 32);
    let goal_cell = map.cell_of(goal)?;
    let goal_index = goal_cell.1 * map.cols() + goal_cell.0;
    let values = map.values();
    let path = search.run(
        map.cols(),
        map.rows(),
        s,
        |i| cost.cell_weight(map, f64::from(values[i])) + extra(i),
        &starts,
        &targets,
        goal_index,
        reach / s + 2.0,
    )?;
    let centre = |i: usize| map.cell_center(i % map.cols(), i / map.cols());
    let mut cell_points = vec![start];
    cell_points.extend(path.cells.iter().map(|&i| centre(i)));
    cell_points.push(goal);
    // A shortcut keeps the clearance the cell route had along the part it replaces
    // (less a cell diagonal of quantisation), up to the preferred clearance.
    let bound: Vec<f64> = cell_points.iter().map(|&p| map.clearance_bound(p).unwrap_or(0.0)).collect();
    let slack = std::f64::consts::SQRT_2 * s;
    let need = |i: usize, j: usize| {
        let kept = bound[i..=j].iter().copied().fold(f64::INFINITY, f64::min).min(cost.preferred);
        (kept - slack).max(cost.radius)
    };
    let kept = simplify::pull_string(map, &cell_points, need);
    let mut pulled: Vec<Vec2> = kept.iter().map(|&i| cell_points[i]).collect();
    // A vertex keeps the clearance of both segments it joins.
    let seg_need: Vec<f64> = kept.windows(2).map(|w| need(w[0], w[1])).collect();
    let vertex_need: Vec<f64> = (0..kept.len())
        .map(|k| {
            let before = if k > 0 { seg_need[k - 1] } else { f64::INFINITY };
            before.min(seg_need.get(k).copied().unwrap_or(f64::INFINITY))
        })
        .collect();
    for _ in 0..3 {
        simplify::tighten(map, &mut pulled, &vertex_need);
    }
    let points = if cost.turning_radius > 0.0 {
        simplify::ease_corners(map, &pulled, cost.turning_radius, cost.radius)
    } else {
        pulled
    };
    let direct = !world.segment_collides(start, goal, cost.radius);
    let points = if direct && polyline_length(&points) > (goal - start).length() { vec![start, goal] } else { points };
    Some(Route { length: polyline_length(&points), points, cell_points, expanded: search.expanded() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{vec2, Shape};
    use crate::world::{Bounds, Obstacle};

    /// A 4 m wide door in a wall across x = 50.
    fn door_world() -> World {
        let wall = |y0, y1| Shape::aabb_rect(vec2(48.0, y0), vec2(52.0, y1));
        World::new(
            Bounds::new(0.0, 0.0, 100.0, 60.0),
            vec![Obstacle::new(0, wall(0.0, 8.0)), Obstacle::new(1, wall(12.0, 60.0))],
        )
        .unwrap()
    }

    fn cost(radius: f64, turn: f64) -> RouteCost {
        RouteCost { radius, preferred: radius + turn, weight: 1.0, turning_radius: turn }
    }

    #[test]
    fn threads_a_door_and_keeps_the_clearance() {
        let w = door_world();
        let map = ClearanceMap::new(&w, 0.25, 12.0).unwrap();
        let (a, b) = (vec2(10.0, 40.0), vec2(90.0, 50.0));
        let mut search = CellSearch::default();
        for turn in [0.0, 3.5] {
            let r = find_route(&map, &w, a, b, &cost(1.3, turn), &|_| 0.0, &mut search).expect("through the door");
            assert_eq!((r.points[0], *r.points.last().unwrap()), (a, b));
            for s in r.points.windows(2) {
                assert!(!w.segment_collides(s[0], s[1], 1.3), "segment {s:?} collides");
            }
            assert!(r.points.iter().any(|p| (p.x - 50.0).abs() < 6.0 && (p.y - 10.0).abs() < 3.0), "{:?}", r.points);
            // Simplified far below the cell route's vertex count, and not much longer than
            // the taut string through the door (about 100.6 m).
            assert!(r.points.len() < 12 && r.points.len() < r.cell_points.len() / 10, "{:?}", r.points);
            assert!(r.length < 112.0, "{}", r.length);
        }
        // A disc wider than the door does not fit.
        assert!(find_route(&map, &w, a, b, &cost(2.1, 0.0), &|_| 0.0, &mut search).is_none());
    }

    #[test]
    fn the_plain_cost_gives_the_shortest_route_and_clearance_weight_stays_off_walls() {
        // A pillar in the open: the shortest route grazes it, the weighted one keeps off.
        let w = World::new(
            Bounds::new(0.0, 0.0, 60.0, 40.0),
            vec![Obstacle::new(0, Shape::aabb_rect(vec2(25.0, 10.0), vec2(35.0, 30.0)))],
        )
        .unwrap();
        let map = ClearanceMap::new(&w, 0.25, 12.0).unwrap();
        let (a, b) = (vec2(5.0, 20.0), vec2(55.0, 20.0));
        let mut search = CellSearch::default();
        let plain = RouteCost { radius: 1.0, preferred: 1.0, weight: 0.0, turning_radius: 0.0 };
        let short = find_route(&map, &w, a, b, &plain, &|_| 0.0, &mut search).unwrap();
        // Taut string around the inflated pillar: 2 * hypot(20, 11) + 10 ~ 55.65 m.
        let taut = 2.0 * 20.0f64.hypot(11.0) + 10.0;
        assert!(short.length >= taut - 0.01 && short.length < taut + 1.0, "{} {:?}", short.length, short.points);
        let wide = find_route(&map, &w, a, b, &cost(1.0, 4.0), &|_| 0.0, &mut search).unwrap();
        let min_clear = |pts: &[Vec2]| {
            pts.windows(2)
                .flat_map(|s| (0..=20).map(move |k| s[0] + (s[1] - s[0]) * (k as f64 / 20.0)))
                .map(|p| w.point_clearance(p, 20.0))
                .fold(f64::INFINITY, f64::min)
        };
        assert!(min_clear(&wide.points) > min_clear(&short.points) + 1.0, "{:?}", wide.points);
    }
}
