//! Moving aside for traffic: when the vehicle's paths reach the goal but no speed
//! profile keeps clear of a moving obstacle (an oncoming car on its line, a car
//! parked on it for good), waiting cannot help and the path itself must change. The
//! prior path is bent around the place where the vehicle, driving it at cruise
//! speed, first meets the obstacle, with the obstacle's shape at that moment: the
//! same detour [`crate::planner::repair`] makes around a new static obstacle. The
//! moving obstacles' repulsion at their predicted positions
//! ([`crate::field::ForceField::moving_repulsion`]) then keeps the rollout off it.

use super::replanning::Attempt;
use super::ApaApf;
use crate::error::{require_finite, Result};
use crate::geometry::{Pose, Shape, Vec2};
use crate::planner::repair::detours_around;
use crate::planner::rrt::prior_path_radius;
use crate::planner::speed_profile::MAX_EXPANSIONS;
use crate::planner::{Plan, Status};
use crate::problem::validity::{needs_timing, time_path};
use crate::problem::Problem;
use crate::world::{MovingObstacle, World};
use std::time::Instant;

/// Metres the detour leaves the path before the meeting place and rejoins it after,
/// in paper-car lengths (scaled by the vehicle length).
const DETOUR_LEAD_LENGTHS: f64 = 1.2;

/// The shape of the first moving obstacle that the vehicle meets driving `poses` at
/// cruise speed (as the rollout assumes), where it is then.
pub fn first_meeting(world: &World, problem: &Problem, poses: &[Pose]) -> Option<Shape> {
    let fp = problem.vehicle.footprint();
    let speed = problem.vehicle.speed;
    let mut s = 0.0;
    poses.iter().enumerate().find_map(|(i, p)| {
        if i > 0 {
            s += (p.position() - poses[i - 1].position()).length();
        }
        let t = s / speed;
        world.moving().iter().find(|m| m.overlaps(&fp, p, t, 0.0)).and_then(|m| m.shape_at(t))
    })
}

/// Detours of `prior` around the first meeting of `poses` (its rollout) with a
/// moving obstacle, shortest first, each free of the static obstacles for a disc of
/// `radius`. Empty when the rollout meets none at cruise speed, or no side is free.
pub fn detours_for_traffic(
    world: &World,
    problem: &Problem,
    poses: &[Pose],
    prior: &[Vec2],
    radius: f64,
) -> Vec<Vec<Vec2>> {
    let Some(shape) = first_meeting(world, problem, poses) else { return Vec::new() };
    let lead = DETOUR_LEAD_LENGTHS * problem.vehicle.length;
    detours_around(world, prior, &shape, radius, 0.5 * problem.vehicle.width, lead)
}

impl ApaApf {
    /// What the vehicle knows of the traffic now, for closed-loop driving
    /// ([`crate::sim`]): its own `speed` (m/s, where the next speed profile starts),
    /// the moving obstacles predicted from now on (their time 0 is now, like the plan's)
    /// and the goal's arrival window in that clock (the task's window less the time
    /// driven so far).
    /// Call it after [`ApaApf::set_start`]. A moving obstacle seen for the first time
    /// gets its own repulsive gene; the best plan is timed again among the new
    /// predictions and dropped if no profile clears them; the population is re-scored
    /// in the next generation.
    ///
    /// # Errors
    /// A speed that is not finite and non-negative, or two obstacles with one id;
    /// nothing changes then.
    pub fn set_traffic(&mut self, speed: f64, moving: Vec<MovingObstacle>, goal_time: Option<[f64; 2]>) -> Result<()> {
        require_finite("speed", speed)?;
        if speed < 0.0 {
            return Err(crate::Error::argument("speed", format!("must be >= 0, got {speed}")));
        }
        if let Some([lo, hi]) = goal_time {
            if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi) {
                return Err(crate::Error::argument(
                    "goal_time",
                    format!("need 0 <= earliest <= latest, got [{lo}, {hi}]"),
                ));
            }
        }
        // `set_moving` checks the ids before it changes anything, so a refused set
        // leaves the world as it was without a copy of it (this runs every sim cycle).
        self.world.set_moving(moving)?;
        for m in self.world.moving() {
            if !self.gene_ids.contains(&m.id) {
                let gene = super::DEFAULT_MOVING_REPULSIVE.log10();
                self.gene_ids.push(m.id);
                self.pending_genes.push(gene);
                if let Some(b) = self.best.as_mut() {
                    b.genes.push(gene);
                }
            }
        }
        self.problem.start_speed = Some(speed);
        self.problem.task.goal.time = goal_time;
        self.gene_of_index = super::chromosome::gene_of_index(&self.world, &self.gene_ids);
        self.population_stale = true;
        self.traffic_detours = 0;
        let Some(mut b) = self.best.take() else { return Ok(()) };
        // The poses change below (timed or not), so the clearances known for them go.
        b.clearances = Vec::new();
        let mut path = b.plan.poses.clone();
        path.dedup();
        let mut metrics = b.metrics.clone();
        if !needs_timing(&self.world, &self.problem) {
            b.plan = Plan::from_poses("apa-apf", Status::Reached, path, self.problem.vehicle.dt);
            self.best = Some(b);
        } else if let Some(timed) = time_path(&self.world, &self.problem, &path, &mut metrics, MAX_EXPANSIONS) {
            b.plan = Plan::from_timed("apa-apf", Status::Reached, timed);
            self.best = Some(b);
        } else {
            // No profile clears the new predictions (an oncoming car on the plan): move
            // aside at once with the best weights on the detours, as a reactive replan
            // does for a new static obstacle; the GA gets them in the bank too.
            let radius = prior_path_radius(&self.world, &self.problem, self.config.rrt.margin);
            let detours = detours_for_traffic(&self.world, &self.problem, &path, &b.prior, radius);
            let attempts: Vec<Attempt> =
                detours.iter().map(|d| Attempt { genes: b.genes.clone(), prior: d.clone(), id: None }).collect();
            for d in detours {
                // A detour the bank refuses (full of shorter paths) is simply not banked.
                let _ = self.bank.insert(d);
            }
            let start = self.problem.task.start;
            self.offer_first(attempts, &[start], &[], 0.0, Instant::now());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2;
    use crate::scenario::{GoalRegion, Task};
    use crate::vehicle::Vehicle;
    use crate::world::{Bounds, MovingObstacle, Trajectory};

    #[test]
    fn an_oncoming_car_is_met_where_both_arrive_and_detoured_around_there() {
        let mut world = World::new(Bounds::new(0.0, 0.0, 200.0, 40.0), vec![]).unwrap();
        let car = Shape::Rectangle { center: [0.0, 0.0], size: [4.5, 2.0], angle: 0.0 };
        let traj = Trajectory::ConstantVelocity { start: [140.0, 20.0, std::f64::consts::PI], velocity: [-6.0, 0.0] };
        world.set_moving(vec![MovingObstacle::new(9, car, traj).unwrap()]).unwrap();
        let vehicle = Vehicle::paper_car();
        let step = vehicle.step_length();
        let task = Task { start: Pose::new(10.0, 20.0, 0.0), goal: GoalRegion::point(190.0, 20.0, 2.0) };
        let problem = Problem::new(vehicle, task);
        let poses: Vec<Pose> = (0..360).map(|i| Pose::new(10.0 + i as f64 * step, 20.0, 0.0)).collect();
        let Some(Shape::Rectangle { center, .. }) = first_meeting(&world, &problem, &poses) else { panic!() };
        // Closing at 5 + 6 m/s from 130 m apart, less the two bodies: near x = 70.
        assert!((center[0] - 70.0).abs() < 6.0 && (center[1] - 20.0).abs() < 1e-9, "{center:?}");
        let prior = [vec2(10.0, 20.0), vec2(190.0, 20.0)];
        let detours = detours_for_traffic(&world, &problem, &poses, &prior, 1.5);
        assert_eq!(detours.len(), 2, "both sides are free");
        let widest = detours[0].iter().map(|p| (p.y - 20.0).abs()).fold(0.0, f64::max);
        assert!(widest > 2.5, "off the car's line: {:?}", detours[0]);
        // A car that never comes needs no detour.
        world.set_moving(vec![]).unwrap();
        assert!(detours_for_traffic(&world, &problem, &poses, &prior, 1.5).is_empty());
    }
}
