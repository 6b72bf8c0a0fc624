//! The grid prior-path source (routes on the clearance map) where the paper's RRT
//! rarely finds a path: one-cell doors and mazes at 4 m/cell with the paper car,
//! synthetic and real (MovingAI den312d, maze512-32-9 from `APAPF_DATA`, skipped
//! when absent), and a walled-off goal diagnosed at once.

mod common;

use apapf::geometry::{Pose, Vec2};
use apapf::io::{
    grid_world, load_movingai_map, load_movingai_scen, movingai_task_scenario, GridConversion, OccupancyGrid,
};
use apapf::optimize::bank::PriorPathSource;
use apapf::optimize::evaluate;
use apapf::optimize::ga::GaConfig;
use apapf::planner::apa_apf::{ApaApf, ApaApfConfig};
use apapf::planner::diagnosis::{diagnose, Diagnosis};
use apapf::planner::prior::{prior_source, PriorKind};
use apapf::planner::route::{simplify::overlap, GridRouteConfig, GridRouteSource};
use apapf::planner::{Planner, Status, Termination};
use apapf::scenario::{GoalRegion, Scenario, Task};
use apapf::vehicle::Vehicle;
use apapf::world::{Obstacle, World, WorldUpdate};
use common::data_dir;

use std::time::Instant;

/// A 4 m/cell grid from text rows (first line = top row); `#` blocked.
fn grid(rows: &[&str]) -> OccupancyGrid {
    OccupancyGrid::from_text(rows, 4.0, Pose::new(0.0, 0.0, 0.0)).unwrap()
}

/// [`ROOMS`] with a second door: the two rooms join at rows 5 and 8 from the top.
fn two_doors() -> Scenario {
    let mut rows = ROOMS;
    rows[2] = "#.............#";
    scenario(&grid(&rows), (3, 7), (11, 3))
}

/// Scenario from cell `start` to cell `goal` (column, row from the bottom), heading
/// chosen as for MovingAI tasks.
fn scenario(g: &OccupancyGrid, start: (usize, usize), goal: (usize, usize)) -> Scenario {
    let world = grid_world(g, &GridConversion::default()).unwrap();
    let car = Vehicle::paper_car();
    let (a, b) = (g.cell_center(start.0, start.1), g.cell_center(goal.0, goal.1));
    let theta = apapf::io::choose_start_heading(&world, &car, a, b, 2.0).unwrap();
    let task = Task { start: Pose::new(a.x, a.y, theta), goal: GoalRegion::point(b.x, b.y, 8.0) };
    Scenario::new("synthetic", world, car, task).unwrap()
}

/// Two rooms joined by one one-cell (4 m) door; start and goal in different rooms.
const ROOMS: [&str; 11] = [
    "###############",
    "#......#......#",
    "#......#......#",
    "#......#......#",
    "#......#......#",
    "#.............#",
    "#......#......#",
    "#......#......#",
    "#......#......#",
    "#......#......#",
    "###############",
];

/// A maze of 2-cell (8 m) corridors.
const MAZE: [&str; 13] = [
    "#################",
    "#..#.........#..#",
    "#..#.........#..#",
    "#..#..#..#...#..#",
    "#..#..#..#...#..#",
    "#.....#..#......#",
    "#.....#..#......#",
    "#######..########",
    "#...............#",
    "#...............#",
    "#..##########...#",
    "#..#........#...#",
    "#################",
];

fn config() -> ApaApfConfig {
    ApaApfConfig { ga: GaConfig { population: 24, elites: 2, ..GaConfig::default() }, ..ApaApfConfig::default() }
}

/// Asserts the route's segments keep the disc of `radius` free (checked exactly).
fn assert_keeps_clearance(world: &World, points: &[Vec2], radius: f64, what: &str) {
    assert!(points.len() >= 2, "{what}: {points:?}");
    for s in points.windows(2) {
        assert!(!world.segment_collides(s[0], s[1], radius), "{what}: segment {s:?} collides at radius {radius}");
    }
}

/// APA-APF with `source` until a first valid plan or `generations`.
fn solve(s: &Scenario, source: Option<Box<dyn PriorPathSource>>, generations: u64) -> Status {
    solve_seeded(s, source, generations, 11)
}

fn solve_seeded(s: &Scenario, source: Option<Box<dyn PriorPathSource>>, generations: u64, seed: u64) -> Status {
    let mut p = ApaApf::new(s, seed, config()).unwrap();
    if let Some(src) = source {
        p = p.with_source(src);
    }
    let st = p.solve(&Termination::FirstSolution.or(Termination::Iterations(generations)));
    if st == Status::Reached {
        let m = evaluate(s, &p.best().unwrap().poses);
        assert!(m.collision_free && m.drivable && m.reaches_goal, "{}: reported reached but {m:?}", s.name);
    }
    st
}

fn grid_source(s: &Scenario) -> Box<dyn PriorPathSource> {
    prior_source(PriorKind::Grid, s, 11, &config().rrt).unwrap()
}

#[test]
fn a_one_cell_door_and_a_maze_get_a_route_that_keeps_the_clearance() {
    for (name, rows, start, goal) in [("rooms", &ROOMS[..], (3, 7), (11, 3)), ("maze", &MAZE[..], (1, 10), (15, 1))] {
        let s = scenario(&grid(rows), start, goal);
        let mut src = GridRouteSource::for_scenario(&s, GridRouteConfig::default()).unwrap();
        let (a, b) = (s.problem.task.start.position(), s.problem.task.goal.position());
        let path = src.next_path(&s.world, a, b).unwrap_or_else(|| panic!("{name}: no route"));
        assert_eq!((path[0], *path.last().unwrap()), (a, b), "{name}");
        let radius = src.radius().unwrap();
        assert!(radius >= 0.5 * s.problem.vehicle.width, "{name}: {radius}");
        assert_keeps_clearance(&s.world, &path, radius, name);
        assert_eq!(diagnose(&s).unwrap(), None, "{name}: the car fits");
    }
}

#[test]
fn apa_apf_with_the_grid_source_reaches_the_goal_through_a_door_and_a_maze() {
    // The maze's U-turns in 8 m corridors are at the edge of what the paper car
    // (3.5 m turning radius) can drive, and whether 30 generations find weights for
    // them depends on the seed: most seeds must.
    for (name, rows, start, goal) in [("rooms", &ROOMS[..], (3, 7), (11, 3)), ("maze", &MAZE[..], (1, 10), (15, 1))] {
        let s = scenario(&grid(rows), start, goal);
        let rrt = solve(&s, None, 30);
        let reached: Vec<u64> =
            (0..8).filter(|&seed| solve_seeded(&s, Some(grid_source(&s)), 30, seed) == Status::Reached).collect();
        eprintln!("{name}: rrt {rrt}, grid reached on seeds {reached:?}");
        assert!(reached.len() >= 6, "{name}: grid reached on seeds {reached:?} of 0..8");
    }
}

#[test]
fn later_calls_give_routes_of_another_homotopy() {
    // Two doors: the second route goes through the other one.
    let s = two_doors();
    let mut src = GridRouteSource::for_scenario(&s, GridRouteConfig::default()).unwrap();
    let (a, b) = (s.problem.task.start.position(), s.problem.task.goal.position());
    let first = src.next_path(&s.world, a, b).unwrap();
    let second = src.next_path(&s.world, a, b).expect("an alternative through the other door");
    let radius = src.radius().unwrap();
    assert_keeps_clearance(&s.world, &second, radius, "second");
    let through = |p: &[Vec2], y: f64| {
        p.windows(2).any(|w| {
            (w[0].x - 30.0) * (w[1].x - 30.0) <= 0.0 && {
                let t = (30.0 - w[0].x) / (w[1].x - w[0].x);
                ((w[0].y + t * (w[1].y - w[0].y)) - y).abs() < 4.0
            }
        })
    };
    // Door rows 5 and 8 from the top: centres at y = 22 and y = 34.
    assert!(through(&first, 22.0) != through(&second, 22.0), "{first:?} / {second:?}");
    assert!(overlap(&second, &first, 2.0, 1.0) < 0.7);
    // Sources run dry rather than repeat themselves, and do so quickly.
    let t = Instant::now();
    let mut more = 0;
    while src.next_path(&s.world, a, b).is_some() {
        more += 1;
        assert!(more <= GridRouteConfig::default().alternatives);
    }
    assert!(src.next_path(&s.world, a, b).is_none());
    eprintln!("{more} more routes, {:.1} ms", t.elapsed().as_secs_f64() * 1e3);
}

#[test]
fn a_world_update_blocking_the_door_moves_the_route_to_the_other_door() {
    let s = two_doors();
    let mut src = GridRouteSource::for_scenario(&s, GridRouteConfig::default()).unwrap();
    let (a, b) = (s.problem.task.start.position(), s.problem.task.goal.position());
    let first = src.next_path(&s.world, a, b).unwrap();
    // Close the door the first route used.
    let crossing = first.windows(2).find(|w| (w[0].x - 30.0) * (w[1].x - 30.0) <= 0.0).unwrap();
    let t = (30.0 - crossing[0].x) / (crossing[1].x - crossing[0].x);
    let y = crossing[0].y + t * (crossing[1].y - crossing[0].y);
    let door_y = if (y - 22.0).abs() < (y - 34.0).abs() { 22.0 } else { 34.0 };
    let mut world = s.world.clone();
    let plug = apapf::geometry::Shape::aabb_rect(Vec2::new(28.0, door_y - 2.0), Vec2::new(32.0, door_y + 2.0));
    WorldUpdate::Add(Obstacle { id: world.fresh_id(), shape: plug }).apply(&mut world).unwrap();
    let after = src.next_path(&world, a, b).expect("the other door");
    assert_keeps_clearance(&world, &after, src.radius().unwrap(), "after the update");
    let fresh =
        GridRouteSource::for_scenario(&Scenario { world: world.clone(), ..s.clone() }, GridRouteConfig::default())
            .unwrap()
            .next_path(&world, a, b)
            .unwrap();
    assert_eq!(after, fresh, "a locally updated map routes like a fresh one");
}

#[test]
fn a_walled_off_goal_is_unreachable_at_once() {
    let mut rows = ROOMS;
    rows[5] = "#......#......#";
    let s = scenario(&grid(&rows), (3, 7), (11, 3));
    let t = Instant::now();
    let d = diagnose(&s).unwrap();
    let took = t.elapsed();
    match &d {
        Some(Diagnosis::Unreachable { start_component_cells, goal_component_cells, .. }) => {
            assert!(*start_component_cells > 0 && *goal_component_cells > 0);
        }
        other => panic!("expected unreachable, got {other:?}"),
    }
    eprintln!("{} ({:.2} ms)", d.unwrap().message(), took.as_secs_f64() * 1e3);
    // The grid source gives up at once instead of burning its budget.
    let mut src = grid_source(&s);
    let (a, b) = (s.problem.task.start.position(), s.problem.task.goal.position());
    assert!(src.next_path(&s.world, a, b).is_none());
    assert!(src.next_path(&s.world, a, b).is_none());
}

/// `.scen` tasks on a real map at 4 m/cell with the paper car: the first of each
/// of `buckets`, then the tasks from `hard` (start and goal cells).
fn real_tasks(map: &str, buckets: &[u32], hard: &[([usize; 2], [usize; 2])]) -> Option<Vec<Scenario>> {
    let dir = data_dir()?.join("movingai");
    let g = load_movingai_map(&dir.join(map), 4.0).unwrap();
    let world = grid_world(&g, &GridConversion::default()).unwrap();
    let tasks = load_movingai_scen(&dir.join(format!("{map}.scen"))).unwrap();
    let car = Vehicle::paper_car();
    let name = |t: &apapf::io::ScenTask| format!("{map} b{} {:?}->{:?}", t.bucket, t.start, t.goal);
    let mut out = Vec::new();
    for &bucket in buckets {
        let first = tasks
            .iter()
            .filter(|t| t.bucket == bucket)
            .find_map(|t| movingai_task_scenario(&name(t), &g, &world, t, &car).ok());
        out.extend(first);
    }
    for (start, goal) in hard {
        let t = tasks.iter().find(|t| t.start == *start && t.goal == *goal).expect("the task is in the .scen file");
        out.push(movingai_task_scenario(&name(t), &g, &world, t, &car).unwrap());
    }
    Some(out)
}

/// On every task the route exists and keeps the clearance, and APA-APF with the
/// grid source reaches the goal; on the `hard` tasks (found by running the default
/// RRT source's 30 iterations on every task of the maps) APA-APF with RRT does not.
fn real_map_routes_and_plans(map: &str, buckets: &[u32], hard: &[([usize; 2], [usize; 2])]) {
    let Some(scenarios) = real_tasks(map, buckets, hard) else { return };
    let first_hard = scenarios.len() - hard.len();
    for (k, s) in scenarios.iter().enumerate() {
        let (a, b) = (s.problem.task.start.position(), s.problem.task.goal.position());
        let t = Instant::now();
        let mut src = GridRouteSource::for_scenario(s, GridRouteConfig::default()).unwrap();
        let built = t.elapsed();
        let route = src.next_path(&s.world, a, b);
        let routed = t.elapsed() - built;
        match (&route, diagnose(s).unwrap()) {
            (Some(p), None) => assert_keeps_clearance(&s.world, p, src.radius().unwrap(), &s.name),
            (r, d) => panic!("{}: route {r:?} but diagnosis {d:?}", s.name),
        }
        let rrt = solve(s, None, 30);
        let grid = solve(s, Some(grid_source(s)), 30);
        eprintln!(
            "{}: map {:.1} ms, route {:.1} ms; APA-APF with rrt: {rrt}, with grid: {grid}",
            s.name,
            built.as_secs_f64() * 1e3,
            routed.as_secs_f64() * 1e3
        );
        assert_eq!(grid, Status::Reached, "{}", s.name);
        if k >= first_hard {
            assert_ne!(rrt, Status::Reached, "{}: RRT was expected to fail here", s.name);
        }
    }
}

#[test]
fn real_dao_rooms_den312d() {
    real_map_routes_and_plans("den312d.map", &[10, 24, 28], &[([10, 11], [61, 60])]);
}

#[test]
fn real_maze512_32_9() {
    real_map_routes_and_plans("maze512-32-9.map", &[30, 45], &[([502, 498], [395, 440])]);
}

#[test]
fn regression_a_goal_in_a_corridor_a_hair_wider_than_the_car_gets_a_route() {
    // Paris_1_256 at 3 m/cell, task 1050: the goal is in a one-cell (3 m) pocket on the
    // map's edge, 0.25 m wider than the paper car on each side. The route search once
    // demanded half a cell diagonal more and found nothing, so APA-APF ran its whole
    // budget on the straight seed and said `no_prior_path`.
    let Some(dir) = data_dir() else { return };
    let dir = dir.join("movingai");
    let g = load_movingai_map(&dir.join("Paris_1_256.map"), 3.0).unwrap();
    let world = grid_world(&g, &GridConversion::default()).unwrap();
    let tasks = load_movingai_scen(&dir.join("Paris_1_256.map.scen")).unwrap();
    let car = Vehicle::paper_car();
    let s = movingai_task_scenario("Paris_1_256 task 1050", &g, &world, &tasks[1050], &car).unwrap();
    assert_eq!(s.problem.task.goal.position(), Vec2::new(766.5, 103.5), "the task of the bug");
    let mut src = GridRouteSource::for_scenario(&s, GridRouteConfig::default()).unwrap();
    let (a, b) = (s.problem.task.start.position(), s.problem.task.goal.position());
    let path = src.next_path(&s.world, a, b).expect("a route into the pocket");
    assert_eq!((path[0], *path.last().unwrap()), (a, b));
    let radius = src.radius().unwrap();
    assert!(radius >= 0.5 * car.width, "{radius}");
    assert_keeps_clearance(&s.world, &path, radius, "into the pocket");
}

#[test]
fn a_gap_narrower_than_the_car_is_no_prior_path_in_the_words_of_the_grid_search() {
    // A 2.4 m gap for the 2.5 m wide car: too narrow, but the diagnosis (which allows
    // for the map's rounding) cannot prove it, so the planner runs and finds no route.
    let wall = |y0: f64, y1: f64| apapf::geometry::Shape::aabb_rect(Vec2::new(29.9, y0), Vec2::new(30.7, y1));
    let world = World::new(
        apapf::world::Bounds::new(0.0, 0.0, 60.0, 40.0),
        vec![Obstacle::new(0, wall(0.0, 18.8)), Obstacle::new(1, wall(21.2, 40.0))],
    )
    .unwrap();
    let task = Task { start: Pose::new(10.0, 20.0, 0.0), goal: GoalRegion::point(50.0, 20.0, 3.0) };
    let s = Scenario::new("narrow gap", world, Vehicle::paper_car(), task).unwrap();
    assert_eq!(diagnose(&s).unwrap(), None, "not provably unreachable");
    let mut p = ApaApf::new(&s, 11, ApaApfConfig { prior: PriorKind::Grid, ..config() }).unwrap();
    assert_eq!(p.solve(&Termination::Iterations(3)), Status::NoPriorPath);
    let detail = p.status_detail().expect("a reason");
    assert!(detail.contains("grid route search") && !detail.contains("RRT"), "{detail}");
}
