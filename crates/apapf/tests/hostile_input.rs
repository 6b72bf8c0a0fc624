//! Hostile input: NaN, infinities, huge and negative numbers, oversized polygons,
//! and tasks that cannot be driven, given to the file readers and the API. Each one
//! gets an `Error::Invalid` naming the argument or file (the messages are quoted in
//! docs/reliability.md), or, where the input is legal but absurd, a bounded run:
//! never a panic, a hang or an unbounded allocation.
//!
//! Not repeated here (see tests/maps.rs `malformed_maps_are_explained`): the
//! 100000 x 100000 grid header, a ROS YAML pointing outside its folder or at a
//! missing image. Malformed scenario-file fields (NaN/inf/negative sizes, bad
//! polygons, start/goal placement) are in tests/scenario_files.rs.

use apapf::field::Weights;
use apapf::geometry::{Pose, Shape, MAX_POLYGON_VERTICES};
use apapf::io::{parse_scenario_str, ScenarioFormat};
use apapf::optimize::bank::PriorPathBank;
use apapf::optimize::evaluate;
use apapf::optimize::ga::GaConfig;
use apapf::planner::apa_apf::{ApaApf, ApaApfConfig};
use apapf::planner::rollout::{rollout, RolloutConfig, MAX_ROLLOUT_STEPS};
use apapf::planner::{Planner, Termination};
use apapf::scenario::{GoalRegion, Scenario, Task};
use apapf::vehicle::Vehicle;
use apapf::world::{Bounds, Obstacle, World};
use apapf::{geometry::vec2, Error};
use std::time::{Duration, Instant};

fn world() -> World {
    World::new(
        Bounds::new(0.0, 0.0, 100.0, 60.0),
        vec![Obstacle::new(1, Shape::Circle { center: [50.0, 30.0], radius: 5.0 })],
    )
    .unwrap()
}

fn task(start: Pose, goal: [f64; 2]) -> Task {
    Task { start, goal: GoalRegion::point(goal[0], goal[1], 2.0) }
}

fn scenario_error(start: Pose, goal: [f64; 2]) -> String {
    Scenario::new("hostile", world(), Vehicle::paper_car(), task(start, goal)).unwrap_err().to_string()
}

fn ok_scenario() -> Scenario {
    Scenario::new("hostile", world(), Vehicle::paper_car(), task(Pose::new(10.0, 30.0, 0.0), [90.0, 30.0])).unwrap()
}

fn small_apa() -> ApaApfConfig {
    ApaApfConfig {
        ga: GaConfig { population: 4, elites: 1, ..GaConfig::default() },
        max_rrt_iterations: 2,
        ..ApaApfConfig::default()
    }
}

fn assert_message(e: impl std::fmt::Display, expected: &str) {
    let e = e.to_string();
    assert!(e.contains(expected), "expected {expected:?} in: {e}");
}

const TOML_BASE: &str = "bounds = { min = [0, 0], max = [100, 60] }\nstart = { x = 5, y = 30, theta = 0 }\ngoal = { x = 95, y = 30, tolerance = 2 }\n";

fn toml_error(text: &str) -> String {
    parse_scenario_str(text, ScenarioFormat::Toml, "hostile.toml").unwrap_err().to_string()
}

#[test]
fn non_finite_and_misplaced_tasks_are_rejected_naming_the_field() {
    assert_message(
        scenario_error(Pose::new(f64::NAN, 30.0, 0.0), [90.0, 30.0]),
        "start.x: must be a finite number, got NaN",
    );
    assert_message(
        scenario_error(Pose::new(10.0, 30.0, f64::INFINITY), [90.0, 30.0]),
        "start.theta: must be a finite number, got inf",
    );
    assert_message(
        scenario_error(Pose::new(10.0, 30.0, 0.0), [f64::NEG_INFINITY, 30.0]),
        "goal.x: must be a finite number, got -inf",
    );
    assert_message(
        scenario_error(Pose::new(-1e6, 30.0, 0.0), [90.0, 30.0]),
        "start: start (-1000000, 30) is outside the world bounds",
    );
    assert_message(
        scenario_error(Pose::new(10.0, 30.0, 0.0), [90.0, 1e9]),
        "goal: goal (90, 1000000000) is outside the world bounds",
    );
    assert_message(
        scenario_error(Pose::new(50.0, 30.0, 0.0), [90.0, 30.0]),
        "start: the vehicle at the start (50, 30, 0) overlaps an obstacle or the bounds",
    );
    assert_message(
        scenario_error(Pose::new(10.0, 30.0, 0.0), [50.0, 31.0]),
        "goal: goal (50, 31) is inside an obstacle",
    );
    // The start touching the bounds: the car sticks out of the world.
    assert_message(scenario_error(Pose::new(0.0, 30.0, 0.0), [90.0, 30.0]), "overlaps an obstacle or the bounds");
    let s = ok_scenario();
    assert_message(
        s.with_task(Some(Pose::new(10.0, f64::NAN, 0.0)), None).unwrap_err(),
        "start.y: must be a finite number",
    );
    assert_message(s.with_task(None, Some(vec2(50.0, 30.0))).unwrap_err(), "inside an obstacle");
    let mut g = GoalRegion::point(90.0, 30.0, -2.0);
    assert_message(g.validate().unwrap_err(), "tolerance");
    g.tolerance = f64::NAN;
    assert!(g.validate().is_err());
}

#[test]
fn non_finite_negative_or_huge_vehicle_and_planner_settings_are_rejected() {
    let bad = |f: fn(&mut Vehicle), expected: &str| {
        let mut v = Vehicle::paper_car();
        f(&mut v);
        assert_message(ok_scenario().with_vehicle(v).unwrap_err(), expected);
    };
    bad(|v| v.speed = f64::NAN, "vehicle.speed: must be a finite number, got NaN");
    bad(|v| v.speed = -5.0, "vehicle.speed: must be positive, got -5");
    bad(|v| v.length = f64::INFINITY, "vehicle.length: must be a finite number, got inf");
    bad(|v| v.max_steer = 3.0, "vehicle.max_steer: must be below pi/2");
    bad(|v| v.dt = 0.0, "vehicle.dt: must be positive, got 0");
    bad(|v| v.rear_overhang = 1e300, "vehicle.rear_overhang: must be in [0, length)");
    let s = ok_scenario();
    for (ga, expected) in [
        (GaConfig { population: 0, ..GaConfig::default() }, "population: must be at least 2"),
        (
            GaConfig { crossover_probability: f64::NAN, ..GaConfig::default() },
            "crossover_probability: must be in [0, 1]",
        ),
        (GaConfig { mutation_sigma: f64::INFINITY, ..GaConfig::default() }, "mutation_sigma: must be finite and >= 0"),
        (
            GaConfig { gene_min: f64::NEG_INFINITY, ..GaConfig::default() },
            "gene_min: gene range must be finite with min < max",
        ),
    ] {
        assert_message(
            ApaApf::new(&s, 1, ApaApfConfig { ga, ..ApaApfConfig::default() }).err().expect("rejected"),
            expected,
        );
    }
    assert_message(
        ApaApf::new(&s, 1, ApaApfConfig { bank_capacity: 0, ..small_apa() }).err().expect("rejected"),
        "capacity: must be at least 1",
    );
    assert_message(
        Weights::uniform(f64::NAN, 1.0, 1.0, 1).validate().unwrap_err(),
        "weights.attractive: must be a finite non-negative number, got NaN",
    );
    assert_message(
        Weights::uniform(1.0, 1.0, -3.0, 1).validate().unwrap_err(),
        "weights.default_repulsive: must be a finite non-negative number, got -3",
    );
    assert!(PriorPathBank::new(vec2(f64::NAN, 0.0), vec2(1.0, 1.0)).is_err());
}

#[test]
fn nan_and_infinite_numbers_in_scenario_files_are_rejected() {
    assert_message(
        toml_error(&TOML_BASE.replace("max = [100, 60]", "max = [1e400, 60]")),
        "hostile.toml: TOML syntax error at line 1, column 33: floating-point number overflowed",
    );
    assert_message(
        toml_error(&TOML_BASE.replace("theta = 0", "theta = nan")),
        "hostile.toml: start.theta: must be a finite number",
    );
    assert_message(
        toml_error(&TOML_BASE.replace("min = [0, 0]", "min = [-inf, 0]")),
        "hostile.toml: bounds.min[0]: must be a finite number",
    );
    assert_message(
        toml_error(&format!("{TOML_BASE}vehicle = {{ preset = \"paper-car\", speed = -1e6 }}\n")),
        "hostile.toml: vehicle.speed: must be positive, got -1000000",
    );
    assert_message(toml_error(&format!("{TOML_BASE}[[obstacles]]\nid = 1\ntype = \"circle\"\ncenter = [20, 10]\nradius = 1\n[[events]]\ntime = inf\naction = \"remove\"\nid = 1\n")), "hostile.toml: events[0].time: must be a finite number");
    assert_message(
        toml_error(&format!(
            "{TOML_BASE}[[obstacles]]\ntype = \"rectangle\"\ncenter = [20, 10]\nsize = [2, 2]\nangle = nan\n"
        )),
        "hostile.toml: obstacles[0].angle: must be a finite number",
    );
}

/// One million vertices on a circle: rejected by the documented limit before any
/// O(n log n) work, through the API and through a (55 MB) JSON scenario file.
#[test]
fn a_million_vertex_polygon_is_rejected_fast_by_the_vertex_limit() {
    let n = 1_000_000;
    assert!(n > MAX_POLYGON_VERTICES);
    let points: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let a = i as f64 / n as f64 * std::f64::consts::TAU;
            [50.0 + 10.0 * a.cos(), 30.0 + 10.0 * a.sin()]
        })
        .collect();
    let t = Instant::now();
    let e = Shape::Polygon { points: points.clone() }.validate().unwrap_err();
    assert!(t.elapsed() < Duration::from_millis(500), "{:?}", t.elapsed());
    assert_eq!(e.to_string(), "points: polygon has 1000000 vertices, more than the limit of 100000");
    let list: Vec<String> = points.iter().map(|p| format!("[{},{}]", p[0], p[1])).collect();
    let text = format!(
        "{{\"bounds\":{{\"min\":[0,0],\"max\":[100,60]}},\"start\":{{\"x\":5,\"y\":30,\"theta\":0}},\"goal\":{{\"x\":95,\"y\":30,\"tolerance\":2}},\"obstacles\":[{{\"type\":\"polygon\",\"points\":[{}]}}]}}",
        list.join(",")
    );
    let t = Instant::now();
    let e = parse_scenario_str(&text, ScenarioFormat::Json, "big.json").unwrap_err();
    assert!(t.elapsed() < Duration::from_secs(30), "{:?}", t.elapsed());
    assert_eq!(
        e.to_string(),
        "big.json: obstacles[0].points: polygon has 1000000 vertices, more than the limit of 100000"
    );
    // At the limit it is accepted (a 100000-gon circle is simple).
    let at_limit: Vec<[f64; 2]> = points.iter().step_by(10).copied().collect();
    assert_eq!(at_limit.len(), MAX_POLYGON_VERTICES);
    Shape::Polygon { points: at_limit }.validate().unwrap();
}

fn budget(seconds: f64) -> Duration {
    match Termination::time_secs(seconds) {
        Termination::Time(d) => d,
        other => panic!("not a time budget: {other:?}"),
    }
}

#[test]
fn regression_time_budget_of_infinite_or_huge_seconds_does_not_panic() {
    // Found by the hostile battery: Duration::from_secs_f64 panicked on inf and 1e30.
    assert_eq!(budget(f64::INFINITY), Duration::MAX);
    assert_eq!(budget(1e30), Duration::MAX);
    assert_eq!(budget(f64::NAN), Duration::ZERO);
    assert_eq!(budget(-1.0), Duration::ZERO);
    assert_eq!(budget(1.5), Duration::from_millis(1500));
}

#[test]
fn regression_rollout_step_limit_is_capped_in_a_huge_world() {
    // Found by the hostile battery: a 1e12 m world made the default step limit
    // (3 x (distance + 50 m) / step) ~1e13 steps, i.e. a hang.
    let w = World::new(
        Bounds::new(0.0, 0.0, 1e12, 1e12),
        vec![Obstacle::new(1, Shape::Circle { center: [5e11, 5e11], radius: 5.0 })],
    )
    .unwrap();
    let s = Scenario::new("huge", w, Vehicle::paper_car(), task(Pose::new(10.0, 25.0, 0.0), [9e11, 9e11])).unwrap();
    let t = Instant::now();
    let r = rollout(&s, &Weights::naive_default(1), None, &RolloutConfig::default());
    assert!(r.poses.len() <= MAX_ROLLOUT_STEPS + 1, "{} poses", r.poses.len());
    assert!(t.elapsed() < Duration::from_secs(120), "{:?}", t.elapsed());
}

#[test]
fn regression_rollout_with_a_vanishing_vehicle_step_is_bounded() {
    // Found by the hostile battery: dt = 1e-300 s made the default step limit
    // usize::MAX and the car never moved far enough to detect a stall: a hang.
    let mut v = Vehicle::small_robot();
    v.dt = 1e-300;
    let s = Scenario::new("tiny-step", world(), v, task(Pose::new(10.0, 30.0, 0.0), [90.0, 30.0])).unwrap();
    let r = rollout(&s, &Weights::naive_default(1), None, &RolloutConfig::default());
    assert!(r.poses.len() <= MAX_ROLLOUT_STEPS + 1, "{} poses", r.poses.len());
    assert!(!evaluate(&s, &r.poses).reaches_goal);
}

#[test]
fn regression_evaluate_terminates_on_overflowing_and_huge_poses() {
    // Found by the hostile battery: a segment whose length overflows to inf made the
    // resampling loop forever, and a 1e300 m segment tried to sample it every 0.5 m.
    let s = ok_scenario();
    for poses in [
        vec![Pose::new(-1e308, 0.0, 0.0), Pose::new(1e308, 0.0, 0.0)],
        vec![Pose::new(10.0, 30.0, 0.0), Pose::new(1e300, 30.0, 0.0)],
        vec![Pose::new(10.0, 30.0, 0.0), Pose::new(f64::NAN, 30.0, 0.0), Pose::new(f64::INFINITY, 1.0, 0.0)],
    ] {
        let t = Instant::now();
        let m = evaluate(&s, &poses);
        assert!(t.elapsed() < Duration::from_secs(20), "{poses:?}: {:?}", t.elapsed());
        assert!(!m.collision_free && !m.is_valid(), "{poses:?}: {m:?}");
    }
    // Ordinary plans are sampled as before (spacing 0.5 m on a 100 m world).
    let m = evaluate(&s, &[Pose::new(10.0, 10.0, 0.0), Pose::new(90.0, 10.0, 0.0)]);
    assert!((m.length - 80.0).abs() < 1e-9 && m.collision_free, "{m:?}");
}

#[test]
fn non_finite_weights_and_poses_never_give_a_valid_plan() {
    let s = ok_scenario();
    for w in [
        Weights::uniform(f64::NAN, 0.0, 20.0, 1),
        Weights::uniform(1.0, f64::INFINITY, 20.0, 1),
        Weights::uniform(1e308, 1e308, 1e308, 1),
        Weights::uniform(-1.0, -200.0, -20.0, 1),
    ] {
        let prior = [vec2(10.0, 30.0), vec2(50.0, 50.0), vec2(90.0, 30.0)];
        for prior in [None, Some(&prior[..])] {
            let r = rollout(&s, &w, prior, &RolloutConfig::default());
            let m = evaluate(&s, &r.poses);
            assert!(r.poses.iter().all(Pose::is_finite), "{w:?}");
            if m.is_valid() {
                assert!(m.min_clearance > 0.0);
            }
        }
    }
    let m = evaluate(&s, &[]);
    assert!(!m.is_valid());
    // A prior path with non-finite vertices is refused by the planner's bank.
    let mut p = ApaApf::new(&s, 1, small_apa()).unwrap();
    assert!(p.add_prior_path(vec![vec2(10.0, 30.0), vec2(f64::NAN, 1.0), vec2(90.0, 30.0)]).is_err());
}

/// Finite but absurd: bounds of +-1e308 (their width overflows to inf) load, and
/// APA-APF runs one generation without panicking.
#[test]
fn huge_finite_bounds_load_and_plan_without_panic() {
    let text = TOML_BASE.replace("min = [0, 0], max = [100, 60]", "min = [-1e308, -1e308], max = [1e308, 1e308]");
    let s = parse_scenario_str(&text, ScenarioFormat::Toml, "huge.toml").unwrap();
    let mut p = ApaApf::new(&s, 1, small_apa()).unwrap();
    let _ = p.solve(&Termination::Iterations(1).or(Termination::time_secs(30.0)));
    if let Some(plan) = p.best() {
        assert!(evaluate(&s, &plan.poses).is_valid());
    }
}

#[test]
fn errors_from_hostile_input_are_user_errors() {
    let e: Error = Shape::Circle { center: [f64::NAN, 0.0], radius: 1.0 }.validate().unwrap_err();
    assert!(e.is_user_error());
    assert_message(e, "finite");
    assert_message(
        Shape::Rectangle { center: [0.0, 0.0], size: [-1.0, 1.0], angle: 0.0 }.validate().unwrap_err(),
        "positive",
    );
    assert_message(World::new(Bounds::new(0.0, 0.0, f64::NAN, 1.0), vec![]).unwrap_err(), "finite");
}
#[test]
fn regression_goal_at_the_exact_centre_of_a_circle_is_inside_it() {
    // Found by the hostile battery: parry projects a ball's centre onto its boundary
    // as NaN, `f64::min` dropped it, and point_clearance reported the free cap (1 m):
    // a goal exactly at a circular obstacle's centre passed validation.
    let w = world();
    assert!(w.point_clearance(vec2(50.0, 30.0), 1.0) <= 0.0);
    assert!(w.point_clearance(vec2(50.0, 30.0), 20.0) <= 0.0);
    assert_message(
        scenario_error(Pose::new(10.0, 30.0, 0.0), [50.0, 30.0]),
        "goal: goal (50, 30) is inside an obstacle",
    );
}

#[test]
fn regression_prior_path_with_a_far_vertex_does_not_exhaust_memory() {
    // Found by the `planner` fuzz target (oom-21fcefda...): a prior-path vertex at
    // -5e62 m made DirectiveForce::subdivided cut the segment into ~1e62 pieces.
    let s = ok_scenario();
    let prior = [vec2(10.0, 30.0), vec2(-5.019593403392826e62, -5.019593403422758e62), vec2(90.0, 30.0)];
    let t = Instant::now();
    let r = rollout(
        &s,
        &Weights::apa_default(1),
        Some(&prior),
        &RolloutConfig { max_steps: Some(300), ..RolloutConfig::default() },
    );
    assert!(r.poses.len() <= 301);
    assert!(t.elapsed() < Duration::from_secs(30), "{:?}", t.elapsed());
}

/// A start at x = -1e308 must not be reported with all 309 digits of the number.
#[test]
fn regression_huge_coordinates_in_errors_are_printed_short() {
    let e = scenario_error(Pose::new(-1e308, 30.0, 0.0), [90.0, 30.0]);
    assert_message(&e, "start: start (-1e308, 30) is outside the world bounds");
    let e = scenario_error(Pose::new(10.0, 30.0, 0.0), [90.0, 5e62]);
    assert_message(&e, "goal: goal (90, 5e62) is outside the world bounds");
    let v = Vehicle { speed: -1e300, ..Vehicle::paper_car() };
    let e = v.validate().unwrap_err().to_string();
    assert!(e.ends_with("got -1e300") && e.len() < 60, "{e}");
}

#[test]
fn regression_the_clearance_map_cell_of_huge_bounds_is_found_at_once() {
    // Bounds of +-1e308 have an infinite area: the cell search looped for ever, so an
    // APA-APF run diagnosing such a world never returned.
    let w = World::new(Bounds::new(-1e308, -1e308, 1e308, 1e308), vec![]).unwrap();
    let v = apapf::vehicle::Vehicle::paper_car();
    assert_eq!(apapf::world::ClearanceMap::cell_size_for(&w, &v), f64::INFINITY);
    assert!(apapf::world::ClearanceMap::for_vehicle(&w, &v).is_err());
    assert!(!apapf::planner::diagnosis::map_can_prove(&w, &v));
}
