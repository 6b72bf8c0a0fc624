//! Plans among moving obstacles: a car crossing the path is waited for (or passed
//! behind), a slower lead car is followed, never rear-ended; the goal's time window
//! and speed interval are met; `[[moving]]` tables of scenario files round-trip.

use apapf::io::{parse_scenario_file_str, scenario_file_to_toml, ScenarioFile, ScenarioFormat};
use apapf::planner::registry::{self, PlannerOptions};
use apapf::planner::{Plan, Status, Termination};
use apapf::scenario::{GoalRegion, Scenario};

/// A 200 x 40 m road with a start at x = 10 and a goal at x = 90, with `extra` TOML.
fn road(extra: &str) -> Scenario {
    let text = format!(
        r#"
name = "road"
bounds = {{ min = [0.0, 0.0], max = [200.0, 40.0] }}
vehicle = {{ preset = "paper-car" }}
start = {{ x = 10.0, y = 20.0, theta = 0.0 }}
goal = {{ x = 90.0, y = 20.0, tolerance = 2.0 }}
{extra}
"#
    );
    parse_scenario_file_str(&text, ScenarioFormat::Toml, "road.toml").unwrap().scenario
}

const CROSSING: &str = r#"
[[moving]]
shape = { type = "rectangle", center = [0.0, 0.0], size = [4.5, 2.0] }
start = [50.0, -10.0, 1.5707963]
velocity = [0.0, 4.0]
"#;

const SLOW_LEAD: &str = r#"
[[moving]]
shape = { type = "rectangle", center = [0.0, 0.0], size = [4.5, 2.0] }
waypoints = [[0.0, 25.0, 20.0, 0.0], [60.0, 205.0, 20.0, 0.0]]
"#;

fn solved(s: &Scenario, planner: &str) -> Plan {
    let mut p = registry::create(planner, s, &PlannerOptions::default()).unwrap();
    let status = p.solve(&Termination::FirstSolution.or(Termination::time_secs(20.0)));
    assert_eq!(status, Status::Reached, "{planner}: {:?}", p.status_detail());
    p.best().unwrap()
}

/// No pose of the plan, at its time, touches a moving obstacle.
fn clear_in_time(s: &Scenario, plan: &Plan) -> bool {
    let fp = s.problem.vehicle.footprint();
    plan.poses.iter().zip(&plan.times).all(|(p, &t)| !s.world.moving_collides(&fp, p, t, 0.0))
}

#[test]
fn a_crossing_car_is_waited_for_by_every_planner() {
    let s = road(CROSSING);
    // It crosses y = 20 at x = 50 at t = 7.5 s; at 5 m/s the car would be there at 8 s.
    for planner in ["apa-apf", "rrt"] {
        let plan = solved(&s, planner);
        assert!(clear_in_time(&s, &plan), "{planner}");
        assert_eq!(plan.poses.len(), plan.times.len());
        assert_eq!(plan.poses.len(), plan.speeds.len());
        let at = |t: f64| plan.poses[plan.times.iter().position(|&x| x >= t).unwrap()];
        // While the crossing car is on the road (t = 6.9-8.1 s) the car is short of it, or past it.
        assert!(at(7.5).x + 4.0 < 49.0 || at(7.5).x - 1.0 > 51.0, "{planner}: x = {} at 7.5 s", at(7.5).x);
    }
}

#[test]
fn a_slower_lead_car_is_followed_not_rear_ended() {
    let s = road(SLOW_LEAD);
    let plan = solved(&s, "apa-apf");
    assert!(clear_in_time(&s, &plan));
    let lead_speed = 3.0;
    let arrival = *plan.times.last().unwrap();
    // The lead car's rear passes x = 94 (our front at the goal) at t = (94 + 2.25 - 25) / 3.
    assert!(arrival >= (94.0 + 2.25 - 25.0 - 2.0) / lead_speed - 1.0, "arrived at {arrival} s");
    let v = &s.problem.vehicle;
    for w in plan.speeds.windows(2) {
        let a = (w[1] - w[0]) / v.dt;
        assert!(a <= v.max_accel + 1e-9 && a >= -v.max_brake - 1e-9, "{a} m/s^2");
    }
}

#[test]
fn a_goal_time_window_and_speed_are_met() {
    let base = road("");
    let goal = GoalRegion { time: Some([25.0, 27.0]), speed: Some([0.0, 1.0]), ..base.problem.task.goal.clone() };
    let plan = solved(&base.with_goal(goal).unwrap(), "apa-apf");
    let (t, v) = (*plan.times.last().unwrap(), *plan.speeds.last().unwrap());
    assert!((25.0..=27.0 + 1e-9).contains(&t), "arrives at {t} s");
    assert!(v <= 1.0 + 1e-9, "arrives at {v} m/s");
}

#[test]
fn a_parked_car_in_a_one_lane_tunnel_is_a_collision_not_a_plan() {
    let walls = r#"
[[obstacles]]
type = "rectangle"
center = [100.0, 10.0]
size = [200.0, 17.0]
[[obstacles]]
type = "rectangle"
center = [100.0, 31.0]
size = [200.0, 17.0]
[[moving]]
shape = { type = "rectangle", center = [0.0, 0.0], size = [4.5, 2.0] }
start = [50.0, 20.0, 0.0]
velocity = [0.0, 0.0]
"#;
    let s = road(walls);
    let mut p = registry::create("rrt", &s, &PlannerOptions::default()).unwrap();
    let status = p.solve(&Termination::FirstSolution.or(Termination::time_secs(3.0)));
    assert_ne!(status, Status::Reached, "a car standing in the only lane for ever blocks it");
    let mut apa = registry::create("apa-apf", &s, &PlannerOptions::default()).unwrap();
    let status = apa.solve(&Termination::time_secs(1.0));
    let Status::Collision { x, .. } = status else { panic!("{status:?}: not no_prior_path nor timeout") };
    assert!(x < 50.0, "stuck before the parked car at x = {x}");
    assert!(apa.status_detail().unwrap().contains("speed profile"), "{:?}", apa.status_detail());
}

#[test]
fn regression_an_oncoming_car_in_the_lane_is_a_collision_not_no_prior_path() {
    // An 8 m street, a car coming the other way along its middle, met half-way: either
    // a path passes it (and is clear of it in time) or the status says why none does.
    let street = r#"
[[obstacles]]
type = "rectangle"
center = [100.0, 8.0]
size = [200.0, 16.0]
[[obstacles]]
type = "rectangle"
center = [100.0, 32.0]
size = [200.0, 16.0]
[[moving]]
shape = { type = "rectangle", center = [0.0, 0.0], size = [4.5, 2.0] }
start = [120.0, 20.0, 3.14159]
velocity = [-6.0, 0.0]
"#;
    let s = road(street);
    let mut apa = registry::create("apa-apf", &s, &PlannerOptions::default()).unwrap();
    match apa.solve(&Termination::time_secs(1.0)) {
        Status::Reached => assert!(clear_in_time(&s, &apa.best().unwrap())),
        Status::Collision { .. } => assert!(apa.status_detail().unwrap().contains("speed profile")),
        other => panic!("{other:?}: neither a plan nor the reason there is none"),
    }
}

/// A car coming the other way straight along our line: no speed profile escapes it
/// (it reaches a car that waits), so the path itself has to move aside.
const ONCOMING: &str = r#"
[[moving]]
shape = { type = "rectangle", center = [0.0, 0.0], size = [4.5, 2.0] }
start = [140.0, 20.0, 3.14159265]
velocity = [-6.0, 0.0]
"#;

#[test]
fn an_oncoming_car_on_our_line_is_passed_beside_it() {
    let s = road(ONCOMING);
    let plan = solved(&s, "apa-apf");
    assert!(clear_in_time(&s, &plan));
    // Where the two meet, the plan is off the car's line by more than the half-widths.
    let fp = s.problem.vehicle.footprint();
    let meet = plan
        .poses
        .iter()
        .zip(&plan.times)
        .min_by(|a, b| {
            let gap = |(p, t): &(&apapf::geometry::Pose, &f64)| (fp.center(p).x - (140.0 - 6.0 * **t)).abs();
            gap(a).total_cmp(&gap(b))
        })
        .unwrap();
    assert!((fp.center(meet.0).y - 20.0).abs() > 2.0, "passes at y = {}", fp.center(meet.0).y);
}

#[test]
fn regression_a_car_standing_on_the_start_is_an_invalid_start_at_once() {
    // It used to spend the whole budget and end as a collision "with no speed profile".
    let on_start = r#"
[[moving]]
shape = { type = "rectangle", center = [0.0, 0.0], size = [4.5, 2.0] }
start = [12.0, 20.0, 0.0]
velocity = [0.0, 0.0]
"#;
    let s = road(on_start);
    for planner in ["apa-apf", "rrt"] {
        let mut p = registry::create(planner, &s, &PlannerOptions::default()).unwrap();
        assert_eq!(p.solve(&Termination::time_secs(5.0)), Status::InvalidStart, "{planner}");
    }
}

#[test]
fn moving_tables_round_trip_through_toml() {
    let s = road(&format!("{CROSSING}{SLOW_LEAD}"));
    assert_eq!(s.world.moving().len(), 2);
    let file = ScenarioFile { scenario: s.clone(), events: vec![], hidden: vec![] };
    let again = parse_scenario_file_str(&scenario_file_to_toml(&file), ScenarioFormat::Toml, "again.toml").unwrap();
    assert_eq!(again.scenario.world.moving(), s.world.moving());
}

#[test]
fn a_moving_table_with_both_kinds_of_trajectory_is_refused_with_its_field() {
    let text = r#"
name = "bad"
bounds = { min = [0.0, 0.0], max = [100.0, 40.0] }
start = { x = 10.0, y = 20.0, theta = 0.0 }
goal = { x = 90.0, y = 20.0 }
[[moving]]
shape = { type = "circle", center = [0.0, 0.0], radius = 1.0 }
start = [50.0, 20.0, 0.0]
"#;
    let e = parse_scenario_file_str(text, ScenarioFormat::Toml, "bad.toml").unwrap_err().to_string();
    assert!(e.contains("moving[0]") && e.contains("velocity"), "{e}");
}

mod driving {
    use super::*;
    use apapf::sim::{simulate, PlanningBudget, SimConfig, SimStatus};

    fn drive(s: &Scenario) -> apapf::sim::SimLog {
        let config = SimConfig {
            budget: PlanningBudget::Generations(2),
            max_time_s: 60.0,
            record_timing: false,
            ..SimConfig::default()
        };
        simulate(s, &[], &[], &config, 0).unwrap()
    }

    /// No driven row, at its time, touches a moving obstacle where it truly is then.
    fn clear_of_traffic(s: &Scenario, log: &apapf::sim::SimLog) -> bool {
        let fp = s.problem.vehicle.footprint();
        log.trajectory
            .iter()
            .all(|r| !s.world.moving_collides(&fp, &apapf::geometry::Pose::new(r[1], r[2], r[3]), r[0], 0.0))
    }

    #[test]
    fn a_car_crossing_ahead_while_driving_is_seen_and_waited_for() {
        let s = road(CROSSING);
        let log = drive(&s);
        assert_eq!(log.status, SimStatus::Reached, "{}", log.reason);
        assert!(clear_of_traffic(&s, &log));
        let first = log.sightings.first().expect("the sensor saw the crossing car");
        assert!(first.time < 7.0, "seen at {} s, before it crossed", first.time);
        assert!((first.velocity[1] - 4.0).abs() < 1e-6 && first.velocity[0].abs() < 1e-6, "{:?}", first.velocity);
        // It yielded: slower than cruise at some point before the crossing.
        assert!(log.speeds.iter().any(|r| r[0] < 8.0 && r[1] < s.problem.vehicle.speed - 0.5), "never slowed");
    }

    #[test]
    fn an_oncoming_car_while_driving_is_passed_beside_it() {
        let s = road(ONCOMING);
        let log = drive(&s);
        assert_eq!(log.status, SimStatus::Reached, "{}", log.reason);
        assert!(clear_of_traffic(&s, &log));
        assert!(log.trajectory.iter().any(|r| (r[2] - 20.0).abs() > 2.0), "never left the car's line");
    }

    #[test]
    fn a_drive_among_traffic_is_reproducible() {
        let s = road(CROSSING);
        assert_eq!(drive(&s).to_json(), drive(&s).to_json());
    }
}
