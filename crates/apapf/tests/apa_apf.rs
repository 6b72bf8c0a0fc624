//! APA-APF end to end: it reaches the goal where naive APF is caught (Fig. 8f),
//! its anytime cost never increases, and one seed gives one plan.

use apapf::geometry::Vec2;
use apapf::optimize::bank::PriorPathSource;
use apapf::optimize::evaluate;
use apapf::optimize::ga::GaConfig;
use apapf::planner::apa_apf::{ApaApf, ApaApfConfig};
use apapf::planner::naive::NaiveApf;
use apapf::planner::{Planner, Status, Termination};
use apapf::scenario::builtin;
use apapf::world::World;

fn small_config(threads: usize) -> ApaApfConfig {
    ApaApfConfig {
        ga: GaConfig { population: 24, elites: 2, ..GaConfig::default() },
        threads,
        ..ApaApfConfig::default()
    }
}

fn check_valid(spec: &str, plan: &apapf::planner::Plan) {
    let s = builtin::load(spec).unwrap();
    let m = evaluate(&s, &plan.poses);
    assert!(m.collision_free, "{spec}: plan collides (min clearance {})", m.min_clearance);
    assert!(m.drivable, "{spec}: max curvature {} > {}", m.max_curvature, s.problem.vehicle.max_curvature());
    assert!(m.reaches_goal, "{spec}: does not end in the goal region");
}

#[test]
fn reaches_the_goal_on_trap_where_naive_apf_is_caught() {
    let s = builtin::load("trap").unwrap();
    let mut naive = NaiveApf::new(&s);
    let st = naive.solve(&Termination::Iterations(1));
    assert!(matches!(st, Status::LocalMinimum { .. }), "naive: {st}");
    let mut p = ApaApf::new(&s, 3, small_config(1)).unwrap();
    let st = p.solve(&Termination::Iterations(3));
    assert_eq!(st, Status::Reached);
    check_valid("trap", &p.best().unwrap());
}

#[test]
fn reaches_the_goal_on_several_paper_city_seeds() {
    for seed in 0..4 {
        let spec = format!("paper-city:seed={seed}");
        let s = builtin::load(&spec).unwrap();
        let mut p = ApaApf::new(&s, 1, small_config(2)).unwrap();
        let st = p.solve(&Termination::FirstSolution.or(Termination::Iterations(6)));
        assert_eq!(st, Status::Reached, "{spec}");
        check_valid(&spec, &p.best().unwrap());
    }
}

#[test]
fn only_plans_cheaper_than_the_best_keep_their_poses_and_the_best_plan_is_whole() {
    let spec = "paper-city:seed=2";
    let s = builtin::load(spec).unwrap();
    let mut p = ApaApf::new(&s, 5, small_config(1)).unwrap();
    assert_eq!(p.solve(&Termination::Iterations(4)), Status::Reached);
    let best = p.best().unwrap();
    check_valid(spec, &best);
    let best_cost = evaluate(&s, &best.poses).cost;
    // The population's memory is its genes and scores, not one plan per individual.
    let population = p.ga().population();
    assert!(population.iter().all(|i| i.eval.payload.poses.is_empty() && i.eval.payload.clearances.is_empty()));
    assert!(population
        .iter()
        .any(|i| i.eval.valid && i.eval.cost.is_finite() && i.eval.cost >= best_cost * (1.0 - 1e-9)));
    // The next generation still finds and keeps improvements.
    p.solve(&Termination::Iterations(3));
    check_valid(spec, &p.best().unwrap());
    assert!(evaluate(&s, &p.best().unwrap().poses).cost <= best_cost);
}

#[test]
fn anytime_best_cost_never_increases_and_solve_resumes() {
    let s = builtin::load("paper-city:seed=2").unwrap();
    let mut p = ApaApf::new(&s, 5, small_config(2)).unwrap();
    p.solve(&Termination::Iterations(2));
    let g1 = p.progress()["generations"];
    p.solve(&Termination::Iterations(3));
    assert!(p.progress()["generations"] >= g1 + 3.0, "resumed, not restarted");
    let costs: Vec<f64> = p.history().iter().map(|r| r.best_cost).collect();
    assert!(costs.iter().any(|c| c.is_finite()));
    for w in costs.windows(2) {
        assert!(w[1] <= w[0] || w[0].is_infinite(), "cost went up: {costs:?}");
    }
    let times: Vec<f64> = p.history().iter().map(|r| r.time_s).collect();
    assert!(times.windows(2).all(|w| w[1] >= w[0]));
}

#[test]
fn same_seed_same_plan_whatever_the_thread_count() {
    let s = builtin::load("paper-city:seed=1").unwrap();
    let run = |threads: usize| {
        let mut p = ApaApf::new(&s, 11, small_config(threads)).unwrap();
        p.solve(&Termination::Iterations(12));
        eprintln!("{:?}", p.progress());
        p.best().map(|b| b.poses)
    };
    let a = run(1);
    assert!(a.is_some());
    assert_eq!(a, run(1), "one thread, one seed: identical");
    // One thread runs on the calling thread; two on a pool of two.
    let b = run(2);
    assert_eq!(b, run(2), "two threads, one seed: identical");
    assert_eq!(a, b, "two threads give the one-thread result");
}

#[test]
fn with_only_the_trivial_prior_path_it_is_caught_like_naive_apf() {
    // A source that never finds a path leaves the bank with the start -> goal segment.
    struct Nothing;
    impl PriorPathSource for Nothing {
        fn next_path(&mut self, _: &World, _: Vec2, _: Vec2) -> Option<Vec<Vec2>> {
            None
        }
    }
    let s = builtin::load("trap").unwrap();
    let mut p = ApaApf::new(&s, 3, small_config(1)).unwrap().with_source(Box::new(Nothing));
    let st = p.solve(&Termination::Iterations(3));
    assert!(p.best().is_none(), "no valid plan through the U");
    assert_eq!(st, Status::NoPriorPath);
}

#[test]
fn improvement_callback_sees_every_new_best() {
    use std::sync::{Arc, Mutex};
    let s = builtin::load("trap").unwrap();
    let seen = Arc::new(Mutex::new(Vec::new()));
    let sink = seen.clone();
    let mut p = ApaApf::new(&s, 2, small_config(1)).unwrap();
    p.set_on_improvement(Box::new(move |r| sink.lock().unwrap().push(r.best_cost)));
    p.solve(&Termination::Iterations(3));
    let v = seen.lock().unwrap().clone();
    assert!(!v.is_empty());
    assert!(v.windows(2).all(|w| w[1] < w[0]), "strict improvements: {v:?}");
    assert_eq!(*v.last().unwrap(), p.progress()["best cost"]);
}

/// A 0.4 m robot through a 1.5 m doorway: with the car's absolute 1 m prior-path
/// margin the disc (1.2 m radius) cannot pass and APA-APF never gets a prior path
/// (found on ROS maps by the peer bench); the margin scaled to the robot passes.
#[test]
fn regression_small_robot_prior_paths_fit_doorways_the_car_margin_closes() {
    use apapf::geometry::{Pose, Shape};
    use apapf::scenario::{GoalRegion, Scenario, Task};
    use apapf::vehicle::Vehicle;
    use apapf::world::{Bounds, Obstacle};
    // A wall across the room at x = 10 with a 1.5 m gap at y in [7.25, 8.75], off the
    // straight line from start to goal (the bank's seed path).
    let wall = |id, y0: f64, y1: f64| {
        Obstacle::new(id, Shape::Rectangle { center: [10.0, 0.5 * (y0 + y1)], size: [0.3, y1 - y0], angle: 0.0 })
    };
    let world = World::new(Bounds::new(0.0, 0.0, 20.0, 10.0), vec![wall(0, 0.0, 7.25), wall(1, 8.75, 10.0)]).unwrap();
    let task = Task { start: Pose::new(3.0, 5.0, 0.0), goal: GoalRegion::point(17.0, 5.0, 0.5) };
    let s = Scenario::new("doorway", world, Vehicle::small_robot(), task).unwrap();
    let planner = |config: ApaApfConfig| {
        ApaApf::new(&s, 1, ApaApfConfig { ga: GaConfig { population: 24, elites: 2, ..GaConfig::default() }, ..config })
            .unwrap()
    };
    let mut car_margin = planner(ApaApfConfig::default());
    car_margin.solve(&Termination::Iterations(2));
    assert_eq!(car_margin.progress()["bank size"], 1.0, "only the seed path: the car's margin closes the doorway");
    let mut scaled = planner(ApaApfConfig::for_vehicle(&s.problem.vehicle));
    scaled.solve(&Termination::Iterations(2));
    assert!(scaled.progress()["bank size"] > 1.0, "RRT prior paths through the doorway");
    scaled.solve(&Termination::Iterations(10));
    let plan = scaled.best().expect("a plan through the doorway");
    let m = evaluate(&s, &plan.poses);
    assert!(m.is_valid() && m.drivable, "{m:?}");
}
