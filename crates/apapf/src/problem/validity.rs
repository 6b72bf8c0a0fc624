//! The validity checker: the one definition of a valid plan (footprint collision-free
//! along the swept motion, inside the bounds, in the goal region, drivable) and the
//! status that says which check a plan fails and where. Planners ask it instead of
//! re-stating the rule; the evaluator ([`crate::optimize::evaluator`]) measures the
//! facts it decides on.

use super::Problem;
use crate::geometry::Pose;
use crate::optimize::{evaluate_in, EvaluatorConfig, Metrics};
use crate::planner::speed_profile::{speed_profile, GoalTiming, ProfileOutcome, TimedPath, MAX_EXPANSIONS};
use crate::planner::{Plan, Status};
use crate::world::World;

/// Latest arrival a speed profile looks for beyond the cruise time (s): room to wait
/// for traffic.
pub const PROFILE_SLACK_S: f64 = 60.0;

/// Whether plans need a speed profile to be valid: the world has moving obstacles,
/// or the goal a time window or a speed interval. Otherwise a plan is driven at the
/// vehicle's speed throughout.
pub fn needs_timing(world: &World, problem: &Problem) -> bool {
    let goal = &problem.task.goal;
    !world.moving().is_empty() || goal.time.is_some() || goal.speed.is_some()
}

/// Times the path `poses`, valid in space with `metrics`: the earliest speed profile,
/// from the vehicle's speed, that meets every moving obstacle's trajectory and the
/// goal's timing; with none, `metrics` become not collision-free where the profile
/// got stuck, and the answer is `None`.
pub fn time_path(
    world: &World,
    problem: &Problem,
    poses: &[Pose],
    metrics: &mut Metrics,
    max_expansions: usize,
) -> Option<TimedPath> {
    let v = &problem.vehicle;
    let goal = &problem.task.goal;
    let horizon = goal.time.map_or(0.0, |t| t[1]).max(metrics.length / v.speed + PROFILE_SLACK_S);
    let timing = GoalTiming { time: goal.time, speed: goal.speed };
    match speed_profile(world, v, poses, problem.initial_speed(), &timing, horizon, max_expansions) {
        ProfileOutcome::Timed(timed) => Some(timed),
        ProfileOutcome::Blocked { at, .. } => {
            blocked_in_time(metrics, &at);
            None
        }
    }
}

/// Scores a plan whose poses carry their own `times` (any planner's, e.g. OMPL's or a
/// file's): the evaluator's metrics, and among moving obstacles not collision-free
/// from the first pose that meets one at its time. Only the given instants are
/// checked: a plan of coarse steps can pass through a car between them (this crate's
/// profiles keep a margin for that, [`crate::planner::speed_profile`]).
pub fn evaluate_timed(
    world: &World,
    problem: &Problem,
    poses: &[Pose],
    times: &[f64],
    config: &EvaluatorConfig,
) -> Metrics {
    let mut metrics = evaluate_in(world, problem, poses, config);
    let fp = problem.vehicle.footprint();
    if let Some(hit) = poses.iter().zip(times).find(|(p, &t)| world.moving_collides(&fp, p, t, 0.0)) {
        blocked_in_time(&mut metrics, hit.0);
    }
    metrics
}

/// `metrics` of a path whose timing failed, blocked at `at`: not collision-free there.
fn blocked_in_time(metrics: &mut Metrics, at: &Pose) {
    metrics.collision_free = false;
    metrics.valid = false;
    metrics.collision_at = Some([at.x, at.y]);
}

/// The status a plan deserves: the planner's own status unless it claims `Reached`,
/// in which case `Reached` only if the metrics say valid, else the first failed check
/// (collision, then drivability, then the goal region) with its place.
pub fn verdict(own: Status, metrics: &Metrics, plan: &Plan) -> Status {
    if own != Status::Reached || metrics.valid {
        return own;
    }
    let at = |p: Option<[f64; 2]>| p.unwrap_or_else(|| plan.poses.last().map_or([0.0; 2], |q| [q.x, q.y]));
    if !metrics.collision_free {
        let [x, y] = at(metrics.collision_at);
        return Status::Collision { x, y };
    }
    if !metrics.drivable {
        let [x, y] = at(metrics.not_drivable_at);
        return Status::NotDrivable { x, y };
    }
    let [x, y] = at(None);
    Status::GoalMissed { x, y }
}

/// Scores `plan` in `world`, attaches the metrics and replaces its status by the
/// [`verdict`]; returns that status.
///
/// Where plans need timing ([`needs_timing`]) a valid path is also timed: the plan's
/// poses, times and speeds become its speed profile's, or, with none, it is not
/// collision-free where the profile got stuck.
pub fn check_plan(world: &World, problem: &Problem, plan: &mut Plan, config: &EvaluatorConfig) -> Status {
    let mut metrics = evaluate_in(world, problem, &plan.poses, config);
    if metrics.valid && needs_timing(world, problem) {
        if let Some(timed) = time_path(world, problem, &plan.poses, &mut metrics, MAX_EXPANSIONS) {
            plan.set_timing(timed);
        }
    }
    plan.status = verdict(plan.status, &metrics, plan);
    plan.metrics = Some(metrics);
    plan.status
}

/// What is known about a problem before any search.
#[derive(Clone, Debug, PartialEq)]
pub enum Precheck {
    /// Nothing is known: plan.
    Ready,
    /// The answer is known at once: the status, and the plan when there is one (a
    /// start already in the goal region is its own one-pose plan).
    Done { status: Status, plan: Option<Box<Plan>> },
}

/// Answers what needs no search: a start whose footprint collides or leaves the
/// bounds (`InvalidStart`), a goal inside an obstacle (`InvalidGoal`), a start already
/// in the goal region (`Reached` with the start as the plan).
pub fn precheck(world: &World, problem: &Problem, planner: &str) -> Precheck {
    let task = &problem.task;
    let fp = problem.vehicle.footprint();
    // A moving obstacle on the start at time 0 is as fatal as a static one: no plan
    // can begin there.
    if world.collides(&fp, &task.start) || world.moving_collides(&fp, &task.start, 0.0, 0.0) {
        return Precheck::Done { status: Status::InvalidStart, plan: None };
    }
    if world.point_clearance(task.goal.position(), 1.0) <= 0.0 {
        return Precheck::Done { status: Status::InvalidGoal, plan: None };
    }
    if task.goal.contains(&task.start) {
        let mut plan = Plan::from_poses(planner, Status::Reached, vec![task.start], problem.vehicle.dt);
        let status = check_plan(world, problem, &mut plan, &EvaluatorConfig::default());
        return Precheck::Done { status, plan: Some(Box::new(plan)) };
    }
    Precheck::Ready
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Pose, Shape};
    use crate::scenario::Scenario;
    use crate::scenario::{GoalRegion, Task};
    use crate::vehicle::Vehicle;
    use crate::world::{Bounds, Obstacle};

    fn scenario(goal: GoalRegion) -> Scenario {
        let wall = Obstacle::new(0, Shape::Rectangle { center: [50.0, 50.0], size: [4.0, 30.0], angle: 0.0 });
        let world = World::new(Bounds::new(0.0, 0.0, 100.0, 100.0), vec![wall]).unwrap();
        Scenario::new("v", world, Vehicle::paper_car(), Task { start: Pose::new(10.0, 50.0, 0.0), goal }).unwrap()
    }

    fn straight(s: &Scenario, to_x: f64) -> Plan {
        let poses = (0..=((to_x - 10.0) * 2.0) as usize).map(|i| Pose::new(10.0 + 0.5 * i as f64, 50.0, 0.0)).collect();
        Plan::from_poses("test", Status::Reached, poses, s.problem.vehicle.dt)
    }

    #[test]
    fn regression_a_colliding_plan_that_reaches_the_goal_is_not_reached() {
        let s = scenario(GoalRegion::point(90.0, 50.0, 2.0));
        let mut plan = straight(&s, 90.0);
        let status = check_plan(&s.world, &s.problem, &mut plan, &EvaluatorConfig::default());
        let Status::Collision { x, .. } = status else { panic!("{status:?}") };
        // The car's front reaches the wall's face (x = 48) with its rear axle near 44.
        assert!((40.0..50.0).contains(&x), "first contact at x = {x}");
        assert!(!plan.metrics.as_ref().unwrap().valid);
    }

    #[test]
    fn a_corner_no_car_can_turn_is_not_drivable_where_it_bends() {
        let s = scenario(GoalRegion::point(30.0, 80.0, 2.0));
        let poses = vec![
            Pose::new(10.0, 50.0, 0.0),
            Pose::new(30.0, 50.0, 0.0),
            Pose::new(30.0, 80.0, std::f64::consts::FRAC_PI_2),
        ];
        let mut plan = Plan::from_poses("test", Status::Reached, poses, 0.1);
        let status = check_plan(&s.world, &s.problem, &mut plan, &EvaluatorConfig::default());
        let Status::NotDrivable { x, y } = status else { panic!("{status:?}") };
        assert!((x - 30.0).abs() < 1.0 && (y - 50.0).abs() < 1.0, "({x}, {y})");
    }

    #[test]
    fn a_valid_plan_keeps_reached_and_other_statuses_are_kept() {
        let s = scenario(GoalRegion::point(40.0, 50.0, 2.0));
        let mut plan = straight(&s, 40.0);
        assert_eq!(check_plan(&s.world, &s.problem, &mut plan, &EvaluatorConfig::default()), Status::Reached);
        let mut caught = straight(&s, 30.0);
        caught.status = Status::LocalMinimum { x: 30.0, y: 50.0 };
        assert_eq!(check_plan(&s.world, &s.problem, &mut caught, &EvaluatorConfig::default()), caught.status);
    }

    #[test]
    fn a_timed_plan_through_a_moving_car_is_not_collision_free_but_the_same_path_later_is() {
        use crate::world::{MovingObstacle, Trajectory};
        let mut s = scenario(GoalRegion::point(40.0, 50.0, 2.0));
        let car = Shape::Rectangle { center: [0.0, 0.0], size: [4.5, 2.0], angle: 0.0 };
        // Crosses y = 50 at x = 25 at t = 5 s, gone from the road by t = 6 s.
        let crossing =
            Trajectory::ConstantVelocity { start: [25.0, 30.0, std::f64::consts::FRAC_PI_2], velocity: [0.0, 4.0] };
        s.world.set_moving(vec![MovingObstacle::new(9, car, crossing).unwrap()]).unwrap();
        let plan = straight(&s, 40.0);
        let (poses, config) = (&plan.poses, EvaluatorConfig::default());
        // At 5 m/s the car is at x = 25 at t = 3 s; 2 s later it meets the crossing car.
        let late: Vec<f64> = plan.times.iter().map(|t| t + 2.0).collect();
        let m = evaluate_timed(&s.world, &s.problem, poses, &late, &config);
        assert!(!m.collision_free && !m.valid && m.collision_at.is_some());
        let early: Vec<f64> = plan.times.iter().map(|t| t + 10.0).collect();
        assert!(evaluate_timed(&s.world, &s.problem, poses, &early, &config).valid);
    }

    #[test]
    fn a_start_in_the_goal_region_is_answered_at_once() {
        let s = scenario(GoalRegion::point(11.0, 50.0, 2.0));
        let Precheck::Done { status, plan } = precheck(&s.world, &s.problem, "x") else { panic!("not answered") };
        assert_eq!(status, Status::Reached);
        assert_eq!(plan.unwrap().poses.len(), 1);
        let far = scenario(GoalRegion::point(90.0, 50.0, 2.0));
        assert_eq!(precheck(&far.world, &far.problem, "x"), Precheck::Ready);
    }
}
