//! Known answers given at once: a goal walled off from the start is `unreachable` and
//! a car nosed into a pocket is `blocked_start`, for every planner, with the reason
//! in `status_detail`, instead of a full-budget `no_prior_path` or `timeout`.

use apapf::geometry::{Pose, Shape};
use apapf::planner::registry::{self, PlannerOptions, PLANNERS};
use apapf::planner::{Status, Termination};
use apapf::scenario::{GoalRegion, Scenario, Task};
use apapf::vehicle::Vehicle;
use apapf::world::{Bounds, Obstacle, World};
use std::time::Instant;

fn rect(id: u64, min: [f64; 2], max: [f64; 2]) -> Obstacle {
    let center = [0.5 * (min[0] + max[0]), 0.5 * (min[1] + max[1])];
    Obstacle::new(id, Shape::Rectangle { center, size: [max[0] - min[0], max[1] - min[1]], angle: 0.0 })
}

/// A goal inside a closed box of walls.
fn walled_off_goal() -> Scenario {
    let walls = vec![
        rect(1, [60.0, 30.0], [100.0, 32.0]),
        rect(2, [60.0, 68.0], [100.0, 70.0]),
        rect(3, [60.0, 30.0], [62.0, 70.0]),
        rect(4, [98.0, 30.0], [100.0, 70.0]),
    ];
    let world = World::new(Bounds::new(0.0, 0.0, 120.0, 100.0), walls).unwrap();
    let task = Task { start: Pose::new(10.0, 50.0, 0.0), goal: GoalRegion::point(80.0, 50.0, 2.0) };
    Scenario::new("walled-off", world, Vehicle::paper_car(), task).unwrap()
}

/// The car with its nose in a pocket just wider than itself, a wall 1.5 m ahead.
fn nosed_into_a_pocket() -> Scenario {
    let walls = vec![
        rect(1, [25.5, 46.0], [27.0, 54.0]),
        rect(2, [17.0, 47.8], [27.0, 48.6]),
        rect(3, [17.0, 51.4], [27.0, 52.2]),
    ];
    let world = World::new(Bounds::new(0.0, 0.0, 100.0, 100.0), walls).unwrap();
    let task = Task { start: Pose::new(20.0, 50.0, 0.0), goal: GoalRegion::point(80.0, 50.0, 2.0) };
    Scenario::new("pocket", world, Vehicle::paper_car(), task).unwrap()
}

#[test]
fn a_walled_off_goal_is_unreachable_for_apa_apf_at_once_with_the_component_sizes() {
    let s = walled_off_goal();
    let mut p = registry::create("apa-apf", &s, &PlannerOptions::default()).unwrap();
    let t0 = Instant::now();
    let status = p.solve(&Termination::time_secs(30.0));
    assert_eq!(status, Status::Unreachable);
    // Not the 30 s budget: the proof takes milliseconds (a generous bound for loaded CI).
    assert!(t0.elapsed().as_secs_f64() < 10.0, "{:?}", t0.elapsed());
    let detail = p.status_detail().expect("the reason");
    assert!(detail.contains("cells") && detail.contains("m^2"), "{detail}");
    assert!(p.best().is_none());
}

#[test]
fn rrt_planners_say_unreachable_instead_of_timeout() {
    let s = walled_off_goal();
    for name in ["rrt", "rrt-star", "informed-rrt-star"] {
        let mut p = registry::create(name, &s, &PlannerOptions::default()).unwrap();
        let status = p.solve(&Termination::time_secs(0.3));
        assert_eq!(status, Status::Unreachable, "{name}");
        assert!(p.status_detail().is_some(), "{name}");
    }
}

#[test]
fn a_car_nosed_into_a_pocket_is_a_blocked_start_for_the_planners_that_drive_the_car() {
    let s = nosed_into_a_pocket();
    for name in ["apa-apf", "naive-apf"] {
        let mut p = registry::create(name, &s, &PlannerOptions::default()).unwrap();
        assert_eq!(p.solve(&Termination::time_secs(5.0)), Status::BlockedStart, "{name}");
        let detail = p.status_detail().expect("the reason");
        assert!(detail.contains("forward arcs"), "{name}: {detail}");
    }
}

#[test]
fn a_reachable_goal_is_not_diagnosed() {
    let s = apapf::scenario::builtin::load("trap").unwrap();
    for (name, _) in PLANNERS {
        let mut p = registry::create(name, &s, &PlannerOptions::default()).unwrap();
        let status = p.solve(&Termination::Iterations(2).or(Termination::time_secs(2.0)));
        assert!(!matches!(status, Status::Unreachable | Status::BlockedStart), "{name}: {status:?}");
        assert_eq!(p.status_detail(), None, "{name}");
    }
}
