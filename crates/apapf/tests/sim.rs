//! Closed-loop driving simulation: the vehicle reaches the goal around
//! scripted and hidden obstacles without touching any (checked by our own
//! separating-axis test on the logged trajectory, not `World::collides`), the log is
//! reproducible, and a blocked route makes the vehicle stop and say why.

use apapf::geometry::{vec2, Shape, Vec2};
use apapf::io::Event;
use apapf::scenario::builtin::{load_script, street_drive};
use apapf::sim::{simulate, PlanningBudget, SimConfig, SimLog, SimStatus};
use apapf::world::{Obstacle, WorldUpdate};

fn config() -> SimConfig {
    SimConfig { budget: PlanningBudget::Generations(2), max_time_s: 60.0, stuck_cycles: 10, ..SimConfig::default() }
}

/// Corners of the vehicle's footprint at `[t, x, y, theta]`.
fn car_corners(log: &SimLog, row: &[f64; 4]) -> Vec<Vec2> {
    let v = &log.vehicle;
    let (c, s) = (row[3].cos(), row[3].sin());
    let (back, front, half) = (-v.rear_overhang, v.length - v.rear_overhang, 0.5 * v.width);
    [(back, -half), (front, -half), (front, half), (back, half)]
        .iter()
        .map(|&(a, b)| vec2(row[1] + a * c - b * s, row[2] + a * s + b * c))
        .collect()
}

/// Convex pieces of a shape as polygons (circles as a circumscribed 32-gon, so the
/// test is conservative); non-convex polygons are not used by these scenarios.
fn pieces(shape: &Shape) -> Vec<Vec<Vec2>> {
    match shape {
        Shape::Circle { center, radius } => {
            let r = radius / (std::f64::consts::PI / 32.0).cos();
            vec![(0..32)
                .map(|k| {
                    let a = k as f64 * std::f64::consts::TAU / 32.0;
                    vec2(center[0] + r * a.cos(), center[1] + r * a.sin())
                })
                .collect()]
        }
        Shape::Rectangle { center, size, angle } => {
            let (c, s) = (angle.cos(), angle.sin());
            let (hx, hy) = (0.5 * size[0], 0.5 * size[1]);
            vec![[(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
                .iter()
                .map(|&(a, b)| vec2(center[0] + a * c - b * s, center[1] + a * s + b * c))
                .collect()]
        }
        Shape::Polygon { points } => vec![points.iter().map(|p| vec2(p[0], p[1])).collect()],
        Shape::Compound { parts } => parts.iter().flat_map(pieces).collect(),
    }
}

/// Separating-axis test of two convex polygons: true if they overlap.
fn overlap(a: &[Vec2], b: &[Vec2]) -> bool {
    for poly in [a, b] {
        for i in 0..poly.len() {
            let e = poly[(i + 1) % poly.len()] - poly[i];
            let axis = vec2(-e.y, e.x);
            let project = |p: &[Vec2]| {
                p.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
                    let d = q.dot(axis);
                    (lo.min(d), hi.max(d))
                })
            };
            let (alo, ahi) = project(a);
            let (blo, bhi) = project(b);
            if ahi < blo || bhi < alo {
                return false;
            }
        }
    }
    true
}

/// Every logged pose against every obstacle of the final true world.
fn collisions(log: &SimLog) -> Vec<String> {
    let polys: Vec<(u64, Vec<Vec2>)> =
        log.final_obstacles.iter().flat_map(|o| pieces(&o.shape).into_iter().map(move |p| (o.id.0, p))).collect();
    let mut out = Vec::new();
    for row in &log.trajectory {
        let car = car_corners(log, row);
        for (id, p) in &polys {
            if overlap(&car, p) {
                out.push(format!("t = {:.2}: obstacle {id}", row[0]));
            }
        }
    }
    out
}

#[test]
fn the_independent_checker_sees_an_overlap() {
    let square = |x: f64| vec![vec2(x, 0.0), vec2(x + 1.0, 0.0), vec2(x + 1.0, 1.0), vec2(x, 1.0)];
    assert!(overlap(&square(0.0), &square(0.5)));
    assert!(!overlap(&square(0.0), &square(1.5)));
    // A diamond whose corner pokes into the square's side.
    let diamond = vec![vec2(1.9, 0.5), vec2(2.5, -0.1), vec2(3.1, 0.5), vec2(2.5, 1.1)];
    assert!(!overlap(&square(0.0), &diamond));
    assert!(overlap(&square(1.0), &diamond));
}

#[test]
fn street_drive_reaches_the_goal_around_scripted_and_hidden_obstacles() {
    let s = street_drive().unwrap();
    let log = simulate(&s.scenario, &s.events, &s.hidden, &config(), 3).unwrap();
    assert_eq!(log.status, SimStatus::Reached, "{}", log.reason);
    assert!(s.scenario.problem.task.goal.contains(&apapf::geometry::Pose::new(
        log.trajectory.last().unwrap()[1],
        log.trajectory.last().unwrap()[2],
        log.trajectory.last().unwrap()[3]
    )));
    assert_eq!(collisions(&log), Vec::<String>::new());
    // The parked car landed on the plan and was answered; the sensor found the bin.
    assert_eq!(log.events.len(), 3);
    assert!(log.events.iter().all(|e| e.known_to_planner && e.error.is_none()));
    assert!(log.replans.iter().any(|r| r.cause == "event add 100"), "{:?}", log.replans);
    let bin = &log.hidden[0];
    assert!(bin.revealed_at.is_some(), "the sensor never saw the bin");
    assert!(log.replans.iter().any(|r| r.cause == "sensor add 200"));
    // The car passed the parked car (x = 42) and the bin (x = 80) and kept moving.
    assert!(log.distance_m > 100.0, "{}", log.distance_m);
    assert!(log.replans.iter().all(|r| r.latency_ms.is_some_and(|l| l >= 0.0)));
}

#[test]
fn generations_mode_is_deterministic() {
    let s = street_drive().unwrap();
    let c = SimConfig { record_timing: false, ..config() };
    let a = simulate(&s.scenario, &s.events, &s.hidden, &c, 11).unwrap().to_json();
    let b = simulate(&s.scenario, &s.events, &s.hidden, &c, 11).unwrap().to_json();
    assert_eq!(a, b);
    assert!(a.contains("\"latency_ms\": null"));
}

#[test]
fn a_fully_blocked_street_stops_the_vehicle_and_says_why() {
    let s = street_drive().unwrap();
    // A wall across the whole world at x = 60 m, dropped at t = 1 s.
    let wall = Obstacle::new(300, Shape::aabb_rect(vec2(59.0, 0.0), vec2(61.0, 40.0)));
    let events = vec![Event { time: 1.0, action: WorldUpdate::Add(wall) }];
    let log = simulate(&s.scenario, &events, &[], &config(), 5).unwrap();
    assert_eq!(log.status, SimStatus::Stopped, "{}", log.reason);
    assert!(log.reason.contains("no valid plan") || log.reason.contains("known obstacle"), "{}", log.reason);
    assert!(log.replans.iter().any(|r| r.cause == "event add 300" && !r.valid));
    assert_eq!(collisions(&log), Vec::<String>::new());
    let last = log.trajectory.last().unwrap();
    assert!(last[1] < 59.0 - 0.0, "the vehicle stays before the wall: x = {}", last[1]);
    assert_braking_within(&log, s.scenario.problem.vehicle.max_brake);
}

/// No logged speed falls faster than the vehicle's braking limit.
fn assert_braking_within(log: &SimLog, max_brake: f64) {
    for w in log.speeds.windows(2) {
        let (dt, dv) = (w[1][0] - w[0][0], w[1][1] - w[0][1]);
        assert!(dv >= -max_brake * dt - 1e-9, "{} -> {} m/s in {dt} s at t = {}", w[0][1], w[1][1], w[1][0]);
    }
}

#[test]
fn regression_a_goal_time_window_counts_from_the_start_of_the_drive_not_from_each_replan() {
    // The planner's clock restarts at every cycle; the goal's window stayed "12-16 s
    // from now", so the arrival kept moving away and the car crawled or stopped short.
    use apapf::geometry::Pose;
    use apapf::scenario::{GoalRegion, Scenario, Task};
    use apapf::vehicle::Vehicle;
    use apapf::world::{Bounds, World};
    let world = World::new(Bounds::new(0.0, 0.0, 120.0, 40.0), vec![]).unwrap();
    let vehicle = Vehicle { max_speed: Some(7.5), ..Vehicle::paper_car() };
    // 90 m: 18 s at the cruise's 5 m/s, so arriving in time means speeding up.
    let goal = GoalRegion { time: Some([12.0, 16.0]), ..GoalRegion::point(100.0, 20.0, 2.0) };
    let task = Task { start: Pose::new(10.0, 20.0, 0.0), goal };
    let scenario = Scenario::new("timed road", world, vehicle, task).unwrap();
    let log = simulate(&scenario, &[], &[], &config(), 2).unwrap();
    assert_eq!(log.status, SimStatus::Reached, "{}", log.reason);
    let cycle = log.settings.cycle_s;
    assert!((12.0 - cycle..=16.0 + cycle).contains(&log.time_s), "arrived at {} s", log.time_s);
}

#[test]
fn regression_a_fast_car_left_without_a_plan_brakes_instead_of_stopping_dead() {
    // Once a wall closed the street, the car stood still in the next step whatever its
    // speed (10 m/s to 0 in 0.1 s), which also let traffic run into it from behind.
    let mut s = street_drive().unwrap();
    s.scenario.problem.vehicle.speed = 10.0;
    let wall = Obstacle::new(300, Shape::aabb_rect(vec2(59.0, 0.0), vec2(61.0, 40.0)));
    let events = vec![Event { time: 1.0, action: WorldUpdate::Add(wall) }];
    let log = simulate(&s.scenario, &events, &[], &config(), 5).unwrap();
    assert_eq!(log.status, SimStatus::Stopped, "{}", log.reason);
    assert_eq!(collisions(&log), Vec::<String>::new());
    assert_braking_within(&log, s.scenario.problem.vehicle.max_brake);
    let slowing = log.speeds.iter().filter(|v| v[1] > 0.5 && v[1] < 9.5).count();
    assert!(slowing >= 15, "10 m/s to 0 at 4 m/s^2 takes 25 steps of 0.1 s: {slowing} between");
    let last = log.trajectory.last().unwrap();
    assert!(last[1] + 4.0 < 59.0, "it stops before the wall: x = {}", last[1]);
}

#[test]
fn city_drive_script_loads() {
    let script = load_script("city-drive:seed=1").unwrap().unwrap();
    assert_eq!(script.scenario.name, "city-drive:seed=1");
    assert_eq!(script.events.len(), 3);
    assert_eq!(script.hidden.len(), 2);
    assert!(load_script("trap").unwrap().is_none());
    assert!(load_script("city-drive:speed=3").is_err());
}

/// `[[hidden]]` in a scenario file: loaded, saved and loaded again, and in the
/// simulation revealed by the sensor and driven around; bad ids are rejected.
#[test]
fn hidden_obstacles_from_a_scenario_file_are_sensed_and_avoided() {
    use apapf::io::{parse_scenario_file_str, scenario_file_to_json, scenario_file_to_toml, ScenarioFormat};
    let text = include_str!("data/hidden_box.toml");
    let f = parse_scenario_file_str(text, ScenarioFormat::Toml, "hidden.toml").unwrap();
    assert_eq!(f.hidden.len(), 1);
    assert_eq!(f.scenario.world.obstacles().len(), 1, "the planner's map has no hidden obstacle");
    for (again, format) in
        [(scenario_file_to_toml(&f), ScenarioFormat::Toml), (scenario_file_to_json(&f), ScenarioFormat::Json)]
    {
        let g = parse_scenario_file_str(&again, format, "again").unwrap();
        assert_eq!(g.hidden, f.hidden);
    }
    let log = simulate(&f.scenario, &f.events, &f.hidden, &config(), 1).unwrap();
    assert_eq!(log.status, SimStatus::Reached, "{}", log.reason);
    assert!(log.hidden[0].revealed_at.is_some(), "the sensor never saw the box");
    assert!(log.replans.iter().any(|r| r.cause == "sensor add 50"), "{:?}", log.replans);
    assert_eq!(collisions(&log), Vec::<String>::new());

    for (bad, message) in [
        (text.replace("id = 50\n", ""), "hidden.toml: hidden[0].id: missing required field"),
        (text.replace("id = 50\n", "id = 1\n"), "hidden.toml: hidden[0].id: id 1 is already used"),
        (text.replace("size = [2, 3]", "size = [2, -3]"), "hidden.toml: hidden[0].size"),
    ] {
        let e = parse_scenario_file_str(&bad, ScenarioFormat::Toml, "hidden.toml").unwrap_err().to_string();
        assert!(e.starts_with(message), "{e}");
    }
}

#[test]
fn a_set_stop_flag_ends_the_run_as_interrupted() {
    let flag = apapf::planner::StopFlag::new();
    flag.stop();
    let s = street_drive().unwrap().scenario;
    let log = simulate(&s, &[], &[], &SimConfig { stop: Some(flag), ..config() }, 0).unwrap();
    assert_eq!(log.status, SimStatus::Interrupted);
    assert_eq!(log.cycles, 0, "no cycle is planned after the request");
}
