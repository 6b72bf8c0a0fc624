//! Clearance map, grid route and unreachable diagnosis on 1024 x 1024 occupancy
//! grids (rooms of 32 x 32 cells with 4-cell doors and random furniture, seeded):
//! at 1 m/cell (a 1024 x 1024-cell clearance map for the paper car) and at
//! 2 m/cell (2048 m square; the memory budget gives 1 m cells, 2048 x 2048).
//! Targets: map <= 20 ms, route <= 10 ms, diagnosis < 0.1 s.
//!
//! `cargo bench -p apapf --bench clearance -- --warm-up-time 1 --measurement-time 3`

use apapf::geometry::{vec2, Pose, Shape};
use apapf::io::{grid_world, Cell, GridConversion, OccupancyGrid};
use apapf::optimize::bank::PriorPathSource;
use apapf::planner::diagnosis::diagnose;
use apapf::planner::route::{find_route, GridRouteConfig, GridRouteSource, Penalty, RouteCost, RouteSearch};
use apapf::scenario::builtin;
use apapf::scenario::{GoalRegion, Scenario, Task};
use apapf::vehicle::Vehicle;
use apapf::world::{ClearanceMap, Obstacle, WorldUpdate};
use criterion::{criterion_group, criterion_main, Criterion};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

const SIDE: usize = 1024;
const ROOM: usize = 32;

/// Rooms with four-cell doors in every wall and a few random blocks per room.
fn rooms(resolution: f64) -> OccupancyGrid {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut cells = vec![Cell::Free; SIDE * SIDE];
    for r in 0..SIDE {
        for c in 0..SIDE {
            let wall_x = c % ROOM == 0 && !(ROOM / 2..ROOM / 2 + 4).contains(&(r % ROOM));
            let wall_y = r % ROOM == 0 && !(ROOM / 2..ROOM / 2 + 4).contains(&(c % ROOM));
            if wall_x || wall_y {
                cells[r * SIDE + c] = Cell::Occupied;
            }
        }
    }
    // Start and goal rooms stay empty.
    for room in 1..(SIDE / ROOM) * (SIDE / ROOM) - 1 {
        let (x0, y0) = ((room % (SIDE / ROOM)) * ROOM, (room / (SIDE / ROOM)) * ROOM);
        for _ in 0..2 {
            let (c, r) = (x0 + rng.random_range(4..ROOM - 8), y0 + rng.random_range(4..ROOM - 8));
            for dr in 0..3 {
                for dc in 0..3 {
                    cells[(r + dr) * SIDE + c + dc] = Cell::Occupied;
                }
            }
        }
    }
    OccupancyGrid::new(SIDE, SIDE, resolution, Pose::new(0.0, 0.0, 0.0), cells).expect("valid grid")
}

fn scenario(resolution: f64, walled_goal: bool) -> Scenario {
    let g = rooms(resolution);
    let mut world = grid_world(&g, &GridConversion::default()).expect("valid world");
    let (a, b) = (g.cell_center(8, 8), g.cell_center(SIDE - 9, SIDE - 9));
    if walled_goal {
        // A closed box around the goal.
        let (lo, hi) = (b - vec2(12.0, 12.0) * resolution, b + vec2(12.0, 12.0) * resolution);
        let t = resolution;
        for (p, q) in [
            (lo, vec2(hi.x, lo.y + t)),
            (vec2(lo.x, hi.y - t), hi),
            (lo, vec2(lo.x + t, hi.y)),
            (vec2(hi.x - t, lo.y), hi),
        ] {
            let id = world.fresh_id();
            WorldUpdate::Add(Obstacle { id, shape: Shape::aabb_rect(p, q) }).apply(&mut world).expect("wall");
        }
    }
    let car = Vehicle::paper_car();
    let task = Task { start: Pose::new(a.x, a.y, 0.0), goal: GoalRegion::point(b.x, b.y, 2.0 * resolution) };
    Scenario::new("rooms-1024", world, car, task).expect("valid scenario")
}

/// The paper's city (polygons and circles, 0.225 m cells for the paper car): the map
/// and the route the `grid` prior path starts from.
fn paper_city(c: &mut Criterion) {
    let s = builtin::paper_city(0).expect("paper-city");
    let map = ClearanceMap::for_vehicle(&s.world, &s.problem.vehicle).expect("map");
    eprintln!("paper-city: clearance map {} x {} cells of {:.3} m", map.cols(), map.rows(), map.cell());
    c.bench_function("clearance map, paper-city", |b| {
        b.iter(|| black_box(ClearanceMap::for_vehicle(&s.world, &s.problem.vehicle).expect("map").cols()))
    });
    let mut source = GridRouteSource::for_scenario(&s, GridRouteConfig::default()).expect("source");
    let (a, g) = (s.problem.task.start.position(), s.problem.task.goal.position());
    c.bench_function("first grid prior path (map included), paper-city", |b| {
        b.iter(|| {
            source = GridRouteSource::for_scenario(&s, GridRouteConfig::default()).expect("source");
            black_box(source.next_path(&s.world, a, g).expect("a route").len())
        })
    });
}

fn benches(c: &mut Criterion) {
    for resolution in [1.0, 2.0] {
        let s = scenario(resolution, false);
        let map = ClearanceMap::for_vehicle(&s.world, &s.problem.vehicle).expect("map");
        eprintln!(
            "{resolution} m/cell: clearance map {} x {} cells of {} m, {} obstacles",
            map.cols(),
            map.rows(),
            map.cell(),
            s.world.obstacles().len()
        );
        let cap = ClearanceMap::max_distance_for(&s.problem.vehicle);
        if resolution == 1.0 {
            c.bench_function("clearance map, 1024x1024 grid at 1 m/cell, 1024x1024 cells of 1 m", |b| {
                b.iter(|| black_box(ClearanceMap::new(&s.world, 1.0, cap).expect("map").cols()))
            });
        }
        let label = format!("{} x {} cells of {} m", map.cols(), map.rows(), map.cell());
        c.bench_function(&format!("clearance map, 1024x1024 grid at {resolution} m/cell, {label}"), |b| {
            b.iter(|| black_box(ClearanceMap::for_vehicle(&s.world, &s.problem.vehicle).expect("map").cols()))
        });
        let radius = 0.5 * s.problem.vehicle.width + 0.1;
        let cost = RouteCost {
            radius,
            preferred: radius + s.problem.vehicle.min_turning_radius(),
            weight: 1.0,
            turning_radius: s.problem.vehicle.min_turning_radius(),
            goal_reach: 0.0,
            // The grid source's first try: half a cell diagonal of room.
            room: 0.5 * std::f64::consts::SQRT_2 * map.cell(),
        };
        let (a, g) = (s.problem.task.start.position(), s.problem.task.goal.position());
        let mut search = RouteSearch::default();
        let route = find_route(&map, &s.world, a, g, &cost, &Penalty::default(), &mut search).expect("a route");
        eprintln!(
            "route {:.0} m, {} vertices, (blocks, cells) expanded {:?}, fell back to the whole map: {}",
            route.length,
            route.points.len(),
            search.expanded(),
            search.fell_back()
        );
        c.bench_function(&format!("grid route corner to corner, 1024x1024 grid at {resolution} m/cell"), |b| {
            b.iter(|| {
                black_box(
                    find_route(&map, &s.world, a, g, &cost, &Penalty::default(), &mut search).expect("route").length,
                )
            })
        });
        let walled = scenario(resolution, true);
        assert!(diagnose(&walled).expect("map").is_some(), "the boxed goal is unreachable");
        c.bench_function(
            &format!("unreachable diagnosis (map included), 1024x1024 grid at {resolution} m/cell"),
            |b| b.iter(|| black_box(diagnose(&walled).expect("map"))),
        );
        let mut local = map.clone();
        let mut moved = s.world.clone();
        let id = moved.fresh_id();
        let post = Shape::Circle { center: [a.x + 20.0, a.y + 20.0], radius: 1.5 };
        WorldUpdate::Add(Obstacle { id, shape: post }).apply(&mut moved).expect("post");
        c.bench_function(&format!("clearance map local update (add + remove a post), {resolution} m/cell"), |b| {
            b.iter(|| {
                local.update(&moved).expect("update");
                black_box(local.update(&s.world).expect("update").recomputed_cells)
            })
        });
    }
}

criterion_group!(clearance, paper_city, benches);
criterion_main!(clearance);
