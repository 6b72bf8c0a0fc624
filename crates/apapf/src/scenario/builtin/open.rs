//! `open`: an easy baseline where naive APF succeeds.

use crate::error::Result;
use crate::geometry::{vec2, Pose, Shape};
use crate::scenario::{GoalRegion, Scenario, Task};
use crate::vehicle::Vehicle;
use crate::world::{Bounds, Obstacle, World};

/// World size (m).
pub const OPEN_SIZE: f64 = 100.0;

/// A 100 x 100 m world with six small obstacles, each at least 10 m from the
/// straight line between start (10, 10) and goal (90, 90).
///
/// Nothing blocks the attractive force (eq. 2), so naive APF reaches the goal:
/// the baseline against which `trap` shows the local minimum of Fig. 8c, and a
/// quick smoke test for every planner. Seedless.
pub fn open() -> Result<Scenario> {
    let obstacles = vec![
        Obstacle::new(0, Shape::Circle { center: [30.0, 70.0], radius: 3.0 }),
        Obstacle::new(1, Shape::Circle { center: [70.0, 30.0], radius: 3.0 }),
        Obstacle::new(2, Shape::Circle { center: [40.0, 62.0], radius: 2.0 }),
        Obstacle::new(3, Shape::Circle { center: [60.0, 38.0], radius: 2.0 }),
        Obstacle::new(4, Shape::aabb_rect(vec2(18.0, 40.0), vec2(24.0, 46.0))),
        Obstacle::new(5, Shape::Rectangle { center: [78.0, 55.0], size: [8.0, 3.0], angle: 0.6 }),
    ];
    let world = World::new(Bounds::new(0.0, 0.0, OPEN_SIZE, OPEN_SIZE), obstacles)?;
    let task =
        Task { start: Pose::new(10.0, 10.0, std::f64::consts::FRAC_PI_4), goal: GoalRegion::point(90.0, 90.0, 3.0) };
    Scenario::new("open", world, Vehicle::paper_car(), task)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn obstacles_stay_ten_metres_off_the_straight_line() {
        let s = open().unwrap();
        let (a, b) = (s.problem.task.start.position(), s.problem.task.goal.position());
        assert!(!s.world.segment_collides(a, b, 9.9));
    }
}
