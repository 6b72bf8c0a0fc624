//! Scripted driving scenarios for the closed-loop simulation (`crate::sim`):
//! a scenario plus timed events and hidden obstacles (not on the prior map; the
//! vehicle's sensor reveals them).
//!
//! - `street-drive`: a small 120 x 40 m street (fast; tests and the quick demo).
//! - `city-drive`: paper-city (seed 1 by default) with a parked car that appears on
//!   the likely route at t = 5 s, a van that appears and then pulls forward, and
//!   hidden objects near the route.

use super::paper_city;
use crate::error::{Error, Result};
use crate::geometry::{polyline_length, vec2, Footprint, Pose, Shape, Vec2};
use crate::io::Event;
use crate::planner::apa_apf::ApaApf;
use crate::planner::{Planner, Termination};
use crate::scenario::{GoalRegion, Scenario, Task};
use crate::vehicle::Vehicle;
use crate::world::{Bounds, MoveTarget, Obstacle, World, WorldUpdate};

/// A scenario with its script: events (in time order) and hidden obstacles.
#[derive(Clone, Debug)]
pub struct DriveScript {
    pub scenario: Scenario,
    pub events: Vec<Event>,
    pub hidden: Vec<Obstacle>,
}

/// Name and one-line description of every scripted driving scenario.
pub fn list_scripted() -> Vec<(&'static str, &'static str)> {
    vec![
        (
            "street-drive",
            "120 x 40 m street: a parked car appears on the route at t = 2 s, a cart appears and moves onto it, \
             a hidden bin lies near it (the sensor reveals it)",
        ),
        (
            "city-drive",
            "paper-city with a script: a double-parked car appears on the route at t = 5 s, a van appears and \
             pulls forward, hidden objects near the route; parameter seed=N (default 1)",
        ),
    ]
}

/// A parked car's footprint (m): length, width.
const PARKED_CAR: [f64; 2] = [4.5, 2.0];

/// `street-drive`: a 16 m wide street between two pairs of buildings, start at the
/// west end, goal at the east end. At t = 2 s a parked car appears on the straight
/// route (x = 42 m); at t = 6 s a cart appears north of the route and at t = 9 s it
/// moves onto it (x = 100 m); a bin (hidden, r = 0.6 m) lies near the route at
/// x = 80 m. A safe route exists throughout.
pub fn street_drive() -> Result<DriveScript> {
    let obstacles = vec![
        Obstacle::new(1, Shape::aabb_rect(vec2(30.0, 0.0), vec2(50.0, 12.0))),
        Obstacle::new(2, Shape::aabb_rect(vec2(30.0, 28.0), vec2(50.0, 40.0))),
        Obstacle::new(3, Shape::aabb_rect(vec2(70.0, 0.0), vec2(90.0, 12.0))),
        Obstacle::new(4, Shape::aabb_rect(vec2(70.0, 28.0), vec2(90.0, 40.0))),
    ];
    let world = World::new(Bounds::new(0.0, 0.0, 120.0, 40.0), obstacles)?;
    let task = Task { start: Pose::new(5.0, 20.0, 0.0), goal: GoalRegion::point(112.0, 20.0, 3.0) };
    let scenario = Scenario::new("street-drive", world, Vehicle::paper_car(), task)?;
    let car = Shape::Rectangle { center: [42.0, 19.0], size: PARKED_CAR, angle: 0.0 };
    let events = vec![
        Event { time: 2.0, action: WorldUpdate::Add(Obstacle::new(100, car)) },
        Event {
            time: 6.0,
            action: WorldUpdate::Add(Obstacle::new(101, Shape::Circle { center: [100.0, 30.0], radius: 1.0 })),
        },
        Event {
            time: 9.0,
            action: WorldUpdate::Move { id: crate::world::ObstacleId(101), target: MoveTarget::To(vec2(100.0, 21.0)) },
        },
    ];
    let hidden = vec![Obstacle::new(200, Shape::Circle { center: [80.0, 21.5], radius: 0.6 })];
    Ok(DriveScript { scenario, events, hidden })
}

/// `city-drive:seed=N`: paper-city `N` (default 1) with obstacles placed along the
/// first plan APA-APF (seed `N`, the simulation's default settings) finds, so they
/// land on or near the route the vehicle starts to drive:
/// - t = 5 s: a double-parked car appears at 25 % of the route, overlapping the
///   plan's footprint by 0.5 m on the kerb side;
/// - t = 10 s: a van appears at the kerb at 60 %; at t = 16 s it pulls 6 m forward;
/// - hidden: a bin 1.5 m beside the route at 45 %, a parked car at the kerb at 80 %.
///
/// # Errors
/// When the RRT finds no route (not for the shipped seeds) or a placement fails.
pub fn city_drive(seed: u64) -> Result<DriveScript> {
    let mut scenario = paper_city(seed)?;
    scenario.name = format!("city-drive:seed={seed}");
    let world = &scenario.world;
    // The route APA-APF itself takes first (the simulation's planner settings and
    // seed), so "on the route" means on the plan the vehicle starts to drive.
    let mut apa = ApaApf::new(&scenario, seed, crate::sim::default_planner())?;
    apa.solve(&Termination::FirstSolution.or(Termination::time_secs(60.0)));
    let route: Vec<Vec2> = apa
        .best()
        .map(|p| p.positions())
        .ok_or_else(|| Error::Internal(format!("city-drive: APA-APF found no route in paper-city seed {seed}")))?;
    let length = polyline_length(&route);
    let base = world.fresh_id().0.max(1000);
    let kerb = |fraction: f64| -> Result<Shape> { kerb_car(world, &route, fraction * length) };
    let car = double_parked(world, &route, 0.25 * length)?;
    let van = kerb(0.60)?;
    let van_ahead = kerb_car(world, &route, 0.60 * length + 6.0)?;
    let events = vec![
        Event { time: 5.0, action: WorldUpdate::Add(Obstacle::new(base, car)) },
        Event { time: 10.0, action: WorldUpdate::Add(Obstacle::new(base + 1, van)) },
        Event {
            time: 16.0,
            action: WorldUpdate::Move { id: crate::world::ObstacleId(base + 1), target: MoveTarget::Shape(van_ahead) },
        },
    ];
    let (p, d) = point_at(&route, 0.45 * length);
    let side = vec2(-d.y, d.x);
    let bin = Shape::Circle { center: [p.x + 1.5 * side.x, p.y + 1.5 * side.y], radius: 0.6 };
    let hidden = vec![Obstacle::new(base + 2, bin), Obstacle::new(base + 3, kerb(0.80)?)];
    // The script must leave the start and the goal free.
    let fp = scenario.problem.vehicle.footprint();
    let mut check = world.clone();
    for o in events
        .iter()
        .filter_map(|e| if let WorldUpdate::Add(o) = &e.action { Some(o.clone()) } else { None })
        .chain(hidden.clone())
    {
        check.add(o)?;
    }
    if check.collides(&fp, &scenario.problem.task.start)
        || check.point_clearance(scenario.problem.task.goal.position(), 1.0) <= 0.0
    {
        return Err(Error::Internal(format!(
            "city-drive: a scripted obstacle covers the start or the goal (seed {seed})"
        )));
    }
    Ok(DriveScript { scenario, events, hidden })
}

/// The point `s` metres along `path` and the unit direction there.
fn point_at(path: &[Vec2], s: f64) -> (Vec2, Vec2) {
    let mut left = s.max(0.0);
    for w in path.windows(2) {
        let seg = (w[1] - w[0]).length();
        if seg > 1e-9 && left <= seg {
            let d = (w[1] - w[0]) / seg;
            return (w[0] + d * left, d);
        }
        left -= seg;
    }
    let n = path.len();
    let d = (path[n - 1] - path[n - 2]).normalize_or_zero();
    (path[n - 1], d)
}

/// A car parallel to the route `s` metres along it, shifted toward the nearer kerb
/// so it overlaps a vehicle of width 2.5 m driving the route by 0.5 m (a
/// double-parked car the plan must avoid), as long as it keeps 0.3 m from buildings.
fn double_parked(world: &World, route: &[Vec2], s: f64) -> Result<Shape> {
    let (p, d) = point_at(route, s);
    let normal = vec2(-d.y, d.x);
    let heading = d.y.atan2(d.x);
    let fp = Footprint::new(PARKED_CAR[0], PARKED_CAR[1], 0.0);
    // The nearer kerb: the side whose wall is closer to the route point.
    let wall = |sign: f64| {
        (1..=120)
            .map(|k| 0.25 * k as f64)
            .find(|&o| world.point_clearance(p + normal * sign * o, 1.0) <= 0.0)
            .unwrap_or(f64::INFINITY)
    };
    let sign = if wall(1.0) <= wall(-1.0) { 1.0 } else { -1.0 };
    let offset = 1.25 + 0.5 * PARKED_CAR[1] - 0.5;
    for k in 0..=8 {
        let c = p + normal * sign * (offset - 0.25 * k as f64);
        if world.clearance(&fp, &Pose::new(c.x, c.y, heading), 1.0) >= 0.3 {
            return Ok(Shape::Rectangle { center: [c.x, c.y], size: PARKED_CAR, angle: heading });
        }
    }
    Err(Error::Internal(format!("city-drive: no room for a double-parked car near ({:.1}, {:.1})", p.x, p.y)))
}

/// A parked car parallel to the route `s` metres along it, pushed sideways toward
/// the nearer kerb until 0.4 m from the buildings (a street-side parking spot).
fn kerb_car(world: &World, route: &[Vec2], s: f64) -> Result<Shape> {
    let (p, d) = point_at(route, s);
    let normal = vec2(-d.y, d.x);
    let heading = d.y.atan2(d.x);
    let fp = Footprint::new(PARKED_CAR[0], PARKED_CAR[1], 0.0);
    let mut best: Option<(f64, Vec2)> = None;
    for sign in [1.0, -1.0] {
        // Farthest offset on this side that keeps 0.4 m from everything.
        let mut last_free = None;
        for k in 0..=40 {
            let c = p + normal * (sign * 0.25 * k as f64);
            if world.clearance(&fp, &Pose::new(c.x, c.y, heading), 1.0) < 0.4 {
                break;
            }
            last_free = Some((0.25 * k as f64, c));
        }
        if let Some((off, c)) = last_free {
            // The nearer kerb: the smaller offset that still reaches a wall.
            if off < 10.0 && best.is_none_or(|(b, _)| off < b) {
                best = Some((off, c));
            }
        }
    }
    let (_, c) =
        best.ok_or_else(|| Error::Internal(format!("city-drive: no kerb place near ({:.1}, {:.1})", p.x, p.y)))?;
    Ok(Shape::Rectangle { center: [c.x, c.y], size: PARKED_CAR, angle: heading })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scripts_are_consistent() {
        for script in [street_drive().unwrap(), city_drive(1).unwrap()] {
            let mut w = script.scenario.world.clone();
            for h in &script.hidden {
                w.add(h.clone()).unwrap();
            }
            for e in &script.events {
                e.apply(&mut w).unwrap();
            }
            assert!(script.events.windows(2).all(|p| p[0].time <= p[1].time));
        }
    }
}
