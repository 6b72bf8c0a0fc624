//! `trap`: the local-minimum scenario of paper Fig. 8c.

use crate::error::Result;
use crate::geometry::{vec2, Pose, Shape};
use crate::scenario::{GoalRegion, Scenario, Task};
use crate::vehicle::Vehicle;
use crate::world::{Bounds, Obstacle, World};

/// World size (m).
pub const TRAP_SIZE: [f64; 2] = [100.0, 60.0];
/// Outer corners of the U-shaped obstacle (m).
pub const TRAP_U_MIN: [f64; 2] = [40.0, 20.0];
pub const TRAP_U_MAX: [f64; 2] = [62.0, 40.0];
/// Wall thickness of the U (m).
pub const TRAP_WALL: f64 = 2.0;

/// A 100 x 60 m world with a U-shaped obstacle between start and goal, its
/// opening facing the start (paper Fig. 8c).
///
/// The vehicle starts at (10, 30) facing the goal at (90, 30), which lies 28 m
/// straight behind the U's closed end. The attractive force (eq. 2) points through
/// the cavity, so naive APF drives in and is caught where attraction and the
/// closed end's repulsion balance. The cavity is 16 m wide and 20 m deep
/// (x 40..60, y 22..38, 2 m walls) so the 5 x 2.5 m paper car (turning radius
/// ~4.1 m) enters without touching it; 20 m wide passages above and below the U
/// let RRT and APA-APF go around. Two small obstacles away from the straight line
/// give the genetic algorithm more repulsive weights to tune. Seedless.
pub fn trap() -> Result<Scenario> {
    let (x0, y0) = (TRAP_U_MIN[0], TRAP_U_MIN[1]);
    let (x1, y1) = (TRAP_U_MAX[0], TRAP_U_MAX[1]);
    let t = TRAP_WALL;
    // Counter-clockwise, opening on the -x side.
    let u = Shape::Polygon {
        points: vec![
            [x0, y0],
            [x1, y0],
            [x1, y1],
            [x0, y1],
            [x0, y1 - t],
            [x1 - t, y1 - t],
            [x1 - t, y0 + t],
            [x0, y0 + t],
        ],
    };
    let obstacles = vec![
        Obstacle::new(0, u),
        Obstacle::new(1, Shape::Circle { center: [24.0, 50.0], radius: 2.0 }),
        Obstacle::new(2, Shape::aabb_rect(vec2(76.0, 8.0), vec2(80.0, 12.0))),
    ];
    let world = World::new(Bounds::new(0.0, 0.0, TRAP_SIZE[0], TRAP_SIZE[1]), obstacles)?;
    let task = Task { start: Pose::new(10.0, 30.0, 0.0), goal: GoalRegion::point(90.0, 30.0, 3.0) };
    Scenario::new("trap", world, Vehicle::paper_car(), task)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_line_to_the_goal_runs_through_the_cavity_into_the_closed_end() {
        let s = trap().unwrap();
        let start = s.problem.task.start.position();
        let goal = s.problem.task.goal.position();
        assert!(s.world.segment_collides(start, goal, 0.01));
        // The line is free up to the inner face of the closed end...
        let inner_face = TRAP_U_MAX[0] - TRAP_WALL;
        assert!(!s.world.segment_collides(start, vec2(inner_face - 0.5, 30.0), 0.01));
        // ...and the cavity is enclosed on three sides.
        for p in [vec2(50.0, 21.0), vec2(50.0, 39.0), vec2(61.0, 30.0)] {
            assert!(s.world.disc_collides(p, 0.01), "{p:?} should be inside the U's wall");
        }
        assert!((s.world.obstacles()[0].shape.area() - (22.0 * 20.0 - 20.0 * 16.0)).abs() < 1e-9);
    }
}
